//! Bad input gives clear typed errors, never a panic.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig, SimError};

fn flat_sim() -> Sim {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors());
    Sim::new(config).expect("a valid configuration")
}

#[test]
fn an_unknown_scenario_lists_the_valid_ones() {
    let err = Scenario::named("stairs").unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, SimError::UnknownScenario { .. }));
    for name in ["flat", "step", "rail", "inspection"] {
        assert!(message.contains(name), "{message}");
        assert!(Scenario::named(name).is_ok());
    }
}

#[test]
fn impossible_scenario_parameters_are_refused() {
    let step = Scenario::new(ScenarioKind::Step);
    for bad in [
        step.with_height(-0.1),
        step.with_height(f64::NAN),
        step.with_friction(0.0),
        step.with_friction(2.5),
        step.with_friction(-1.0),
    ] {
        let err = Sim::new(SimConfig::new(bad)).unwrap_err();
        assert!(matches!(err, SimError::InvalidParameter { .. }), "{err}");
    }
    assert!(step.with_friction(2.0).validate().is_ok());
}

#[test]
fn speeds_above_the_robots_maximum_are_refused() {
    let mut sim = flat_sim();
    let g = sim.geometry().clone();
    let err = sim
        .set_body_velocity(g.drive.max_linear_speed * 1.5, 0.0)
        .unwrap_err();
    assert!(matches!(err, SimError::SpeedAboveMaximum { .. }), "{err}");
    assert!(err.to_string().contains("linear speed"));
    let too_fast_wheel = g.modules[0].wheel_velocity_limit * 1.1;
    assert!(matches!(
        sim.set_wheel_speeds([too_fast_wheel, 0.0, 0.0, 0.0]),
        Err(SimError::SpeedAboveMaximum { .. })
    ));
    let too_fast_flipper = g.flipper_limits().velocity * 1.1;
    assert!(matches!(
        sim.set_flipper_speeds([0.0, 0.0, 0.0, -too_fast_flipper]),
        Err(SimError::SpeedAboveMaximum { .. })
    ));
    assert!(sim.set_flipper_speeds([f64::NAN; 4]).is_err());
    // Speeds within the limits are accepted, up to the robot's maximum linear speed (the wheel
    // limit is that speed through the skid-steer model).
    assert!(sim.set_body_velocity(g.drive.max_linear_speed, 0.0).is_ok());
    assert!(
        sim.set_wheel_speeds([g.modules[0].wheel_velocity_limit; 4])
            .is_ok()
    );
}

#[test]
fn bad_configurations_are_refused() {
    let flat = Scenario::new(ScenarioKind::Flat);
    assert!(Sim::new(SimConfig::new(flat).with_physics_rate(0.0)).is_err());
    assert!(Sim::new(SimConfig::new(flat).with_flipper_angles([3.5; 4])).is_err());
    let mut sensors = SensorConfig::default();
    sensors.imu.gyro_noise = -1.0;
    assert!(Sim::new(SimConfig::new(flat).with_sensors(sensors)).is_err());
}
