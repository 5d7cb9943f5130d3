//! The wheels' ground contact (the closed loop's "back on its wheels" criterion): a robot
//! driving on flat ground with its flippers raised presses on each of its four wheels, but
//! for a step now and then (rapier's contacts of a rigid four-wheel stance come and go), and
//! flippers pushed down lift every wheel off the ground until they are raised again; the
//! angle at which they start to is the model's `flipper_floor_angle`.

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

/// Holds the flippers at `target` (rad) for `seconds` by commanding each a speed
/// proportional to its error, as the controller's law does every period (a zero speed alone
/// lets a loaded flipper's motor creep); returns what [`run`] does.
fn hold(sim: &mut Sim, target: [f64; 4], seconds: f64) -> (f64, [usize; 4]) {
    let steps = (seconds / sim.dt()).round() as usize;
    let limit = sim.geometry().flipper_limits().velocity;
    let (mut longest_off, mut pressed) = (0.0f64, [0usize; 4]);
    for _ in 0..steps {
        let angles = sim.flipper_angles();
        let speeds = std::array::from_fn(|i| (20.0 * (target[i] - angles[i])).clamp(-limit, limit));
        sim.set_flipper_speeds(speeds).expect("a feasible command");
        let (off, p) = run(sim, sim.dt());
        longest_off = longest_off.max(off);
        for (sum, one) in pressed.iter_mut().zip(p) {
            *sum += one;
        }
    }
    (longest_off, pressed)
}

#[test]
fn the_wheels_carry_the_robot_below_the_flipper_floor_angle_and_not_past_it() {
    let geometry = rosi_kinematics::RobotGeometry::rosi();
    let floor = rosi_kinematics::ModuleId::ALL.map(|id| {
        geometry
            .flipper_floor_angle(id)
            .expect("ROSI's flippers reach the floor")
    });
    // 1 deg either side: each tip pulley 0.7 cm above, or below, the floor under the wheels
    // (the flippers' collision box, instead of the track around pulleys, would touch at
    // 10.3 deg; the tip contact point alone at 16.8 deg).
    let margin = 1f64.to_radians();
    let below = floor.map(|a| a - margin);
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors())
        .with_flipper_angles(below);
    let mut sim = Sim::new(config).expect("a valid configuration");
    hold(&mut sim, below, 0.5);
    let (longest_off, _) = hold(&mut sim, below, 1.0);
    println!(
        "at {:?} rad: a wheel off the ground for at most {longest_off:.3} s",
        sim.flipper_angles()
    );
    assert!(longest_off <= 0.02, "{longest_off} s");

    let past = floor.map(|a| a + margin);
    hold(&mut sim, past, 1.0);
    let (_, pressed) = hold(&mut sim, past, 1.0);
    println!(
        "at {:?} rad: the wheels pressed in {pressed:?} steps",
        sim.flipper_angles()
    );
    assert_eq!(pressed, [0; 4]);
}
