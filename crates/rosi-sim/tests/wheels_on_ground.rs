//! The wheels' ground contact (the closed loop's "back on its wheels" criterion): a robot
//! driving on flat ground with its flippers raised presses on each of its four wheels, but
//! for a step now and then (rapier's contacts of a rigid four-wheel stance come and go), and
//! flippers pushed down lift every wheel off the ground until they are raised again.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// Steps the simulation for `seconds`; returns the longest time any wheel went without
/// pressing on the ground, s, and how many steps each wheel pressed.
fn run(sim: &mut Sim, seconds: f64) -> (f64, [usize; 4]) {
    let steps = (seconds / sim.dt()).round() as usize;
    let (mut off, mut pressed, mut longest_off) = ([0usize; 4], [0usize; 4], 0);
    for _ in 0..steps {
        sim.step();
        for (i, pressing) in sim.wheels_on_ground().into_iter().enumerate() {
            off[i] = if pressing { 0 } else { off[i] + 1 };
            pressed[i] += usize::from(pressing);
            longest_off = longest_off.max(off[i]);
        }
    }
    (longest_off as f64 * sim.dt(), pressed)
}

#[test]
fn flippers_pushed_down_lift_the_wheels_and_raised_put_them_back() {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors())
        .with_flipper_angles([-0.6; 4]);
    let mut sim = Sim::new(config).expect("a valid configuration");
    let limits = sim.geometry().flipper_limits();
    // Settle from the spawn gap, then drive.
    run(&mut sim, 0.5);
    sim.set_body_velocity(0.3, 0.0).expect("a feasible command");
    let (longest_off, _) = run(&mut sim, 4.0);
    println!("driving: a wheel off the ground for at most {longest_off:.3} s");
    assert!(longest_off <= 0.02, "{longest_off} s");

    // Tips down past the horizontal to 0.6 rad below it: the robot stands on its flippers.
    sim.set_body_velocity(0.0, 0.0).expect("a feasible command");
    sim.set_flipper_speeds([limits.velocity; 4])
        .expect("a feasible command");
    run(&mut sim, 1.2 / limits.velocity);
    sim.set_flipper_speeds([0.0; 4])
        .expect("a feasible command");
    let (_, pressed) = run(&mut sim, 1.0);
    println!(
        "on the flippers at {:?} rad: the wheels pressed in {pressed:?} steps",
        sim.flipper_angles()
    );
    assert_eq!(pressed, [0; 4]);

    // And back up: the wheels take the robot again.
    sim.set_flipper_speeds([-limits.velocity; 4])
        .expect("a feasible command");
    run(&mut sim, 1.2 / limits.velocity + 0.5);
    let (longest_off, _) = run(&mut sim, 1.0);
    assert!(longest_off <= 0.02, "{longest_off} s");
}
