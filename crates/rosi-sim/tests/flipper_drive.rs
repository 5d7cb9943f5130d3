//! The flipper drives under load: the robot standing on its four flipper tips on flat ground,
//! commanded to stop its flippers. The joint motor alone lets the loaded front pair creep up
//! (the solver's two iterations do not converge on the multibody motor); the servo's position
//! loop holds them where the commands left them.

use rosi_sim::{FlipperDrive, Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// Lowers every flipper from 0.1 rad to at least 0.3 rad (the robot then stands on its tips:
/// past the 0.2 rad floor angle), commands them to stop and returns how far each flipper turns
/// in the next `seconds`, rad, and how far the commands had left each one behind when they
/// stopped, rad.
fn stand_and_stop(drive: FlipperDrive, seconds: f64) -> ([f64; 4], [f64; 4]) {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors())
        .with_flipper_angles([0.1; 4])
        .with_flipper_drive(drive);
    let mut sim = Sim::new(config).expect("a valid configuration");
    for _ in 0..(0.5 / sim.dt()).round() as usize {
        sim.step();
    }
    let speed = 0.2;
    sim.set_flipper_speeds([speed; 4])
        .expect("a feasible command");
    let mut commanded = 0.1;
    while sim.flipper_angles().iter().any(|a| *a < 0.3) {
        sim.step();
        commanded += speed * sim.dt();
    }
    sim.set_flipper_speeds([0.0; 4])
        .expect("a feasible command");
    let before = sim.flipper_angles();
    let lag = before.map(|a| commanded - a);
    for _ in 0..(seconds / sim.dt()).round() as usize {
        sim.step();
    }
    assert_eq!(sim.wheels_on_ground(), [false; 4], "standing on the tips");
    let after = sim.flipper_angles();
    (std::array::from_fn(|i| after[i] - before[i]), lag)
}

#[test]
fn the_servo_holds_loaded_flippers_where_the_motor_alone_lets_them_creep() {
    let (creep, _) = stand_and_stop(FlipperDrive::Motor, 4.0);
    println!("motor: turned {creep:?} rad in 4 s");
    // The front pair (modules 1 and 3) turns up by about 0.03 rad/s.
    assert!(creep[0] < -0.08 && creep[2] < -0.08, "{creep:?}");

    let (held, lag) = stand_and_stop(FlipperDrive::Servo, 4.0);
    println!("servo: turned {held:?} rad in 4 s, behind the commands by {lag:?} rad");
    // The loop holds a creep of 0.03 rad/s 0.0015 rad behind its angle (0.03 / SERVO_GAIN):
    // the flippers settle within twice that, a thirtieth of the motor's turn.
    assert!(held.iter().all(|r| r.abs() < 0.003), "{held:?}");
    // While lowering at 0.2 rad/s, each flipper within 0.01 rad of the commands integrated.
    assert!(lag.iter().all(|l| l.abs() < 0.01), "{lag:?}");
}
