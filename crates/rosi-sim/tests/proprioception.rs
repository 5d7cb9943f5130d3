//! The IMU, encoders and ground truth of a robot at rest on flat ground, and their rates.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

#[test]
fn readings_of_a_robot_at_rest_are_the_truth_within_noise() {
    let sensors = SensorConfig::default().without_ray_sensors();
    let (imu, enc) = (sensors.imu, sensors.encoders);
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat)).with_sensors(sensors);
    let mut sim = Sim::new(config).expect("a valid configuration");
    let (mut imu_count, mut joint_count) = (0, 0);
    let seconds = 1.0;
    for _ in 0..(seconds / sim.dt()).round() as usize {
        let r = sim.step();
        imu_count += usize::from(r.imu);
        joint_count += usize::from(r.joint_state);
    }
    // Rates: one reading per period.
    assert!(
        (imu_count as f64 - seconds * imu.rate_hz).abs() <= 1.0,
        "{imu_count} IMU readings"
    );
    assert!(
        (joint_count as f64 - seconds * enc.rate_hz).abs() <= 1.0,
        "{joint_count} joint states"
    );
    // At rest the accelerometer reads +g along z and the gyro nothing, within bias and noise.
    let m = sim.imu();
    let bound = |noise: f64, bias: f64| 5.0 * (noise + bias) + 1e-3;
    let a = m.linear_acceleration;
    assert!(
        (a[2] - rosi_sim::sensors::GRAVITY).abs() < bound(imu.accel_noise, imu.accel_bias) + 0.05,
        "{a:?}"
    );
    assert!(a[0].abs() < 0.1 && a[1].abs() < 0.1, "{a:?}");
    assert!(
        m.angular_velocity
            .iter()
            .all(|w| w.abs() < bound(imu.gyro_noise, imu.gyro_bias))
    );
    let q = m.orientation;
    assert!(q[3].abs() > 0.999, "{q:?}");
    // Encoders: the true flipper angles within noise; ground truth: the true pose.
    let j = sim.joint_state();
    for (measured, truth) in j.flippers.position.iter().zip(sim.flipper_angles()) {
        assert!((measured - truth).abs() < 5.0 * enc.angle_noise + 1e-3);
    }
    let gt = sim.ground_truth();
    let p = sim.pose().translation;
    assert!(gt.header.stamp_ns <= sim.time_ns());
    assert!((gt.pose.position[2] - p.z).abs() < 1e-3);
}
