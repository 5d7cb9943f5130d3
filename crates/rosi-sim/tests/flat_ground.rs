//! On flat ground at a commanded (v, omega) the robot moves within 10 % of the skid-steer
//! model's prediction.

use rosi_kinematics::{SkidSteer, wrap_angle};
use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// Drives at (v, omega) through the skid-steer wheel speeds; returns the measured steady
/// (v, omega) and the model's prediction from the commanded wheel speeds.
fn drive(v: f64, omega: f64) -> ((f64, f64), (f64, f64)) {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors());
    let mut sim = Sim::new(config).expect("a valid configuration");
    sim.set_body_velocity(v, omega).expect("a feasible command");
    let run = |sim: &mut Sim, seconds: f64| {
        for _ in 0..(seconds / sim.dt()).round() as usize {
            sim.step();
        }
    };
    // Settle and accelerate, then measure over 4 s of steady motion.
    run(&mut sim, 1.0);
    let (p0, yaw0, t0) = (sim.pose().translation, sim.pose().rpy().z, sim.time_ns());
    let mut yaw_travel = 0.0;
    let mut distance = 0.0;
    let mut last = (p0, yaw0);
    for _ in 0..(4.0 / sim.dt()).round() as usize {
        sim.step();
        let (p, yaw) = (sim.pose().translation, sim.pose().rpy().z);
        // Distance along the heading (signed) and yaw change, step by step.
        let heading = nalgebra::Vector3::new(last.1.cos(), last.1.sin(), 0.0);
        distance += (p - last.0).dot(&heading);
        yaw_travel += wrap_angle(yaw - last.1);
        last = (p, yaw);
    }
    let seconds = (sim.time_ns() - t0) as f64 * 1e-9;
    let wheels = sim.wheel_speeds();
    let sides = rosi_kinematics::SideSpeeds {
        right: wheels[0],
        left: wheels[2],
    };
    let predicted = SkidSteer::from_geometry(sim.geometry()).body_velocity(sides);
    ((distance / seconds, yaw_travel / seconds), predicted)
}

fn assert_within_10_percent(measured: f64, predicted: f64, what: &str) {
    let error = (measured - predicted).abs() / predicted.abs();
    println!(
        "{what}: measured {measured:.4}, skid-steer {predicted:.4}, error {:.1} %",
        100.0 * error
    );
    assert!(
        error <= 0.10,
        "{what}: {measured} vs {predicted} ({:.1} %)",
        100.0 * error
    );
}

#[test]
fn straight_driving_matches_the_skid_steer_model() {
    let (measured, predicted) = drive(0.5, 0.0);
    assert_within_10_percent(measured.0, predicted.0, "v (m/s), straight");
    assert!(
        measured.1.abs() < 0.02,
        "straight driving turned at {} rad/s",
        measured.1
    );
}

#[test]
fn turning_matches_the_skid_steer_model() {
    let (measured, predicted) = drive(0.3, 0.4);
    assert_within_10_percent(measured.0, predicted.0, "v (m/s), turning");
    assert_within_10_percent(measured.1, predicted.1, "omega (rad/s), turning");
}

#[test]
fn an_idle_robot_does_not_fall_asleep_on_a_command() {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors());
    let mut sim = Sim::new(config).expect("a valid configuration");
    // Long enough at rest for rapier to put bodies to sleep (about 2 s of stillness).
    for _ in 0..(5.0 / sim.dt()) as usize {
        sim.step();
    }
    let x0 = sim.pose().translation.x;
    let theta0 = sim.flipper_angles()[0];
    sim.set_body_velocity(0.3, 0.0).expect("a feasible command");
    sim.set_flipper_speeds([-0.2; 4])
        .expect("a feasible command");
    for _ in 0..(1.0 / sim.dt()) as usize {
        sim.step();
    }
    assert!(
        sim.pose().translation.x - x0 > 0.2,
        "moved {}",
        sim.pose().translation.x - x0
    );
    assert!(theta0 - sim.flipper_angles()[0] > 0.15);
}
