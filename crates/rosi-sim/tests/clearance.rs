//! The chassis-obstacle clearance and contact getters (the success criterion of the closed
//! loop): the clearance is the known gap at the start, driving into the step without lifting
//! the body makes the chassis touch it, and standing a centimetre from it does not.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

#[test]
fn driving_into_the_step_without_lifting_touches_it() {
    let step = Scenario::new(ScenarioKind::Step);
    let config = SimConfig::new(step)
        .with_sensors(SensorConfig::default().without_ray_sensors())
        .with_flipper_angles([-0.6; 4]);
    let mut sim = Sim::new(config).expect("a valid configuration");
    let g = sim.geometry().clone();
    let front = g.chassis.box_pose.translation.x + g.chassis.size.x / 2.0;
    let gap = step.obstacle_distance - front;
    assert!(
        (sim.chassis_clearance() - gap).abs() < 0.01,
        "{} vs {gap}",
        sim.chassis_clearance()
    );
    assert!(!sim.chassis_touches_obstacle());
    // Tips raised high, driving straight at the step face: the front wheels stall at the step
    // (taller than their radius) and the chassis nose meets the block.
    sim.set_flipper_speeds([-g.flipper_limits().velocity; 4])
        .expect("a feasible command");
    sim.set_body_velocity(0.3, 0.0).expect("a feasible command");
    let mut touched = false;
    for _ in 0..(6.0 / sim.dt()) as usize {
        sim.step();
        touched |= sim.chassis_touches_obstacle();
    }
    println!(
        "clearance at the end {:.4} m, touched {touched}",
        sim.chassis_clearance()
    );
    assert!(touched);
    assert!(sim.chassis_clearance() < 0.005);
}

#[test]
fn a_chassis_a_centimetre_from_the_step_does_not_touch_it() {
    let step = Scenario::new(ScenarioKind::Step);
    let config = SimConfig::new(step).with_sensors(SensorConfig::default().without_ray_sensors());
    let mut sim = Sim::new(config).expect("a valid configuration");
    // Creep up to the step until the chassis is within a centimetre of it (inside rapier's
    // 2 cm prediction distance, where it keeps contacts that do not push), then stand.
    let gap = 0.01;
    sim.set_body_velocity(0.05, 0.0)
        .expect("a feasible command");
    let mut touched = false;
    let mut steps = 0;
    while sim.chassis_clearance() > gap {
        sim.step();
        touched |= sim.chassis_touches_obstacle();
        steps += 1;
        assert!(steps < (30.0 / sim.dt()) as usize, "never reached the step");
    }
    sim.set_body_velocity(0.0, 0.0).expect("a feasible command");
    for _ in 0..(1.0 / sim.dt()) as usize {
        sim.step();
        touched |= sim.chassis_touches_obstacle();
    }
    let clearance = sim.chassis_clearance();
    println!("clearance {clearance:.4} m, touched {touched}");
    assert!(clearance > 0.002 && clearance <= gap, "{clearance}");
    assert!(!touched);
}
