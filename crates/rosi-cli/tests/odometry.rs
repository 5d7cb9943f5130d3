//! The 3D odometry on simulated data: rapier's world and rosi-sim's ray-cast VLP-16.
//!
//! - Straight runs at 0.05 m/s and 0.3 m/s (1-3 cm between revolutions, where the ring arcs
//!   on the floor move with the sensor) along the inspection hall (30 x 12 m, pillars,
//!   cabinets, a conveyor): the estimated distance within 2 % of the true one. They run in
//!   the hall, not in the `flat` scenario, because `flat` is an empty plane: the floor alone
//!   leaves x, y and yaw unobservable to any LiDAR odometry (the node then reports
//!   "degenerate geometry" for every revolution, checked below).
//! - The `inspection` scenario through `rosi_cli::sim::run` with the odometry node as a third
//!   lock-step participant: out over the rail (pitch jolts) to the inspection point and back;
//!   RPE below 1 % of the distance travelled, final position error below 0.5 % of the path.

use rosi_bus::PointCloud;
use rosi_cli::sim::odometry::OdometrySetup;
use rosi_cli::sim::{ControllerKind, RunConfig, run};
use rosi_kinematics::{Pose, RobotGeometry};
use rosi_odom::icp3d::RegistrationError;
use rosi_odom::node::{OdometryCore, OdometryNodeConfig};
use rosi_odom::odom3d::NoEstimate3;
use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};
use std::time::Instant;

/// Drives `sim` straight at `speed` (m/s) for `duration` s of simulated time with the
/// odometry core on its VLP-16 and IMU; returns (estimated, true) distances from the first
/// estimate to the last one, m, and the number of revolutions without an estimate.
fn drive_straight(
    scenario: ScenarioKind,
    speed: f64,
    duration: f64,
) -> (f64, f64, Vec<NoEstimate3>) {
    let geometry = RobotGeometry::rosi();
    let setup = OdometrySetup::for_geometry(&geometry);
    let sensors = SensorConfig::for_geometry(&geometry)
        .without_ray_sensors()
        .with_lidar(Some(setup.lidar()));
    let config = SimConfig::new(Scenario::new(scenario)).with_sensors(sensors);
    let mut sim = Sim::with_geometry(config, geometry.clone()).expect("sim");
    let mut core = OdometryCore::new(OdometryNodeConfig::for_geometry(&geometry));
    let mut cloud = PointCloud::new_boxed();
    let mut first: Option<(u64, Pose)> = None;
    let mut last = None;
    let mut failures = Vec::new();
    // Let the robot settle on its tracks before driving.
    let settle_ns = 500_000_000;
    while sim.time_ns() < (settle_ns as f64 + duration * 1e9) as u64 {
        if sim.time_ns() >= settle_ns {
            sim.set_body_velocity(speed, 0.0).expect("speed");
        }
        let readings = sim.step();
        if readings.imu {
            core.add_imu(sim.imu());
        }
        if readings.point_cloud && sim.time_ns() > settle_ns {
            sim.copy_point_cloud_into(&mut cloud);
            match core.process(&cloud) {
                Ok(e) => {
                    let truth = sim.pose();
                    first.get_or_insert((e.stamp_ns, truth));
                    last = Some((e, truth));
                }
                Err(why) => failures.push(why),
            }
        }
    }
    let (Some((_, t0)), Some((e, t1))) = (first, last) else {
        return (0.0, 0.0, failures);
    };
    // The truth is read at the end of the revolution, the estimate refers to its middle: the
    // same offset at both ends, so the distances compare.
    let truth = (t1.translation - t0.translation).norm();
    let estimated = e.pose.translation.norm();
    println!(
        "{scenario:?} at {speed} m/s: estimated {estimated:.4} m, true {truth:.4} m, error {:+.2} %, \
         lateral {:+.4} m, {} revolutions without estimate",
        100.0 * (estimated - truth) / truth,
        e.pose.translation.y,
        failures.len()
    );
    (estimated, truth, failures)
}

fn straight_run_within_2_percent(speed: f64, duration: f64) {
    let wall = Instant::now();
    let (est, truth, failures) = drive_straight(ScenarioKind::Inspection, speed, duration);
    println!("wall time {:.1} s", wall.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "{failures:?}");
    assert!(
        truth > 0.8 * speed * duration,
        "the robot did not drive: {truth} m"
    );
    assert!((est - truth).abs() < 0.02 * truth, "{est} m vs {truth} m");
}

#[test]
fn slow_straight_run_distance_within_2_percent() {
    straight_run_within_2_percent(0.05, 20.0);
}

#[test]
fn fast_straight_run_distance_within_2_percent() {
    straight_run_within_2_percent(0.3, 10.0);
}

#[test]
fn an_empty_plane_gives_no_estimate_not_a_jump() {
    let (est, _, failures) = drive_straight(ScenarioKind::Flat, 0.3, 3.0);
    assert!(!failures.is_empty());
    assert!(
        failures.iter().all(|f| matches!(
            f,
            NoEstimate3::Registration(RegistrationError::Degenerate { .. })
        )),
        "{failures:?}"
    );
    assert_eq!(est, 0.0);
}

#[test]
fn inspection_run_rpe_below_1_percent_and_final_error_below_half_a_percent() {
    let geometry = RobotGeometry::rosi();
    // Half the VLP-16's azimuth resolution (0.4 deg, 14,400 rays a revolution) keeps the
    // 150 s run near 40 s in the dev profile on a loaded machine; at 0.2 deg it took 75 s.
    // `rosi-cli sim --scenario inspection --odom` runs the full resolution.
    let setup = OdometrySetup {
        azimuth_resolution_deg: 0.4,
        ..OdometrySetup::for_geometry(&geometry)
    };
    let config = RunConfig {
        odometry: Some(setup),
        ..RunConfig::new(ScenarioKind::Inspection, ControllerKind::Pfc)
    };
    let wall = Instant::now();
    let outcome = run(&config, &mut |_| {}).expect("run");
    let report = &outcome.report;
    print!("{}", report.summary());
    println!("wall time {:.1} s", wall.elapsed().as_secs_f64());
    let odom = report.odometry.as_ref().expect("odometry figures");
    assert!(odom.path_m > 30.0, "{odom:?}");
    assert_eq!(odom.estimates, odom.revolutions, "{odom:?}");
    assert!(odom.rpe_1m_percent < 1.0, "{odom:?}");
    assert!(odom.final_error_percent < 0.5, "{odom:?}");
}
