//! The 3D odometry on simulated data: rapier's world and rosi-sim's ray-cast VLP-16.
//!
//! - Straight runs at 0.05 m/s and 0.3 m/s (1-3 cm between revolutions, where the ring arcs
//!   on the floor move with the sensor) along the inspection hall (30 x 12 m, pillars,
//!   cabinets, a conveyor): the estimated distance within 2 % of the true one. They run in
//!   the hall, not in the `flat` scenario, because `flat` is an empty plane: the floor alone
//!   leaves x, y and yaw unobservable to any LiDAR odometry: scan matching alone (IMU, no
//!   wheels) then reports "degenerate geometry" for every revolution, and with the wheel
//!   speeds the node's prior carries those directions, both checked below.
//! - The `inspection` scenario through `rosi_cli::sim::run` with the odometry node as a third
//!   lock-step participant: out over the rail (pitch jolts) to the inspection point and back;
//!   RPE below 1 % of the distance travelled, final position error below 0.5 % of the path.

use rosi_bus::PointCloud;
use rosi_cli::sim::odometry::OdometrySetup;
use rosi_cli::sim::{ControllerKind, RunConfig, run};
use rosi_kinematics::{Pose, RobotGeometry, SideSpeeds, SkidSteer};
use rosi_odom::icp3d::RegistrationError;
use rosi_odom::node::{OdometryCore, OdometryNodeConfig};
use rosi_odom::odom3d::NoEstimate3;
use rosi_odom::wheel::ForwardSpeeds;
use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};
use std::time::Instant;

/// What [`drive_straight`] saw.
struct StraightRun {
    /// Distance from the first estimate to the last, m.
    estimated: f64,
    /// True distance over the same revolutions, m.
    truth: f64,
    /// The revolutions without an estimate.
    failures: Vec<NoEstimate3>,
    /// The wheel odometry's distance over the same revolutions, m.
    wheels: f64,
    /// The fewest directions the geometry left to the prior, over the estimates after the
    /// first (which starts the map).
    least_prior_directions: usize,
}

/// Drives `sim` straight at `speed` (m/s) for `duration` s of simulated time with the
/// odometry core on its VLP-16 and IMU, and on the wheel speeds if `wheels`.
fn drive_straight(scenario: ScenarioKind, speed: f64, duration: f64, wheels: bool) -> StraightRun {
    let geometry = RobotGeometry::rosi();
    let setup = OdometrySetup::for_geometry(&geometry);
    let sensors = SensorConfig::for_geometry(&geometry)
        .without_ray_sensors()
        .with_lidar(Some(setup.lidar()));
    let config = SimConfig::new(Scenario::new(scenario)).with_sensors(sensors);
    let mut sim = Sim::with_geometry(config, geometry.clone()).expect("sim");
    let mut node_config = OdometryNodeConfig::for_geometry(&geometry);
    if !wheels {
        node_config.wheels = None;
    }
    let mut core = OdometryCore::new(node_config);
    let mut least_prior_directions = usize::MAX;
    let drive = SkidSteer::from_geometry(&geometry);
    let mut speeds = ForwardSpeeds::new(0);
    let mut wheels = 0.0;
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
        if readings.joint_state {
            let joints = sim.joint_state();
            core.add_joint_state(joints);
            let sides = SideSpeeds::from_modules(joints.wheels.velocity);
            speeds.push(joints.header.stamp_ns, drive.body_velocity(sides).0);
        }
        if readings.point_cloud && sim.time_ns() > settle_ns {
            sim.copy_point_cloud_into(&mut cloud);
            match core.process(&cloud) {
                Ok(e) => {
                    if let Some((previous, _)) = last {
                        least_prior_directions =
                            least_prior_directions.min(e.stats.prior_directions);
                        let previous: &rosi_odom::node::BaseEstimate = &previous;
                        wheels += speeds
                            .distance(previous.stamp_ns, e.stamp_ns)
                            .unwrap_or(0.0);
                    }
                    let truth = sim.pose();
                    first.get_or_insert((e.stamp_ns, truth));
                    last = Some((e, truth));
                }
                Err(why) => failures.push(why),
            }
        }
    }
    let (Some((_, t0)), Some((e, t1))) = (first, last) else {
        return StraightRun {
            estimated: 0.0,
            truth: 0.0,
            failures,
            wheels,
            least_prior_directions,
        };
    };
    // The truth is read at the end of the revolution, the estimate refers to its middle: the
    // same offset at both ends, so the distances compare.
    let truth = (t1.translation - t0.translation).norm();
    let estimated = e.pose.translation.norm();
    println!(
        "{scenario:?} at {speed} m/s: estimated {estimated:.4} m, true {truth:.4} m, error {:+.2} %, \
         lateral {:+.4} m, {} revolutions without estimate, wheel odometry {wheels:.4} m",
        100.0 * (estimated - truth) / truth,
        e.pose.translation.y,
        failures.len()
    );
    StraightRun {
        estimated,
        truth,
        failures,
        wheels,
        least_prior_directions,
    }
}

/// Scan matching alone (no wheels, so the prior cannot stand in for the LiDAR) along the hall.
fn straight_run_within_2_percent(speed: f64, duration: f64) {
    let wall = Instant::now();
    let run = drive_straight(ScenarioKind::Inspection, speed, duration, false);
    println!("wall time {:.1} s", wall.elapsed().as_secs_f64());
    assert!(run.failures.is_empty(), "{:?}", run.failures);
    let (est, truth) = (run.estimated, run.truth);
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
    let run = drive_straight(ScenarioKind::Flat, 0.3, 3.0, false);
    assert!(!run.failures.is_empty());
    assert!(
        run.failures.iter().all(|f| matches!(
            f,
            NoEstimate3::Registration(RegistrationError::Degenerate { .. })
        )),
        "{:?}",
        run.failures
    );
    assert_eq!(run.estimated, 0.0);
}

/// With the wheel speeds the empty plane gives an estimate every revolution: the floor fixes
/// height, roll and pitch, the wheels and the IMU carry x, y and yaw (at least one direction
/// to the prior in every revolution, three in most), so the distance is the wheel odometry's, to 1 % (the lateral noise of the IMU's
/// heading and the mount's lever arm). It is not the true one: the simulated tracks move the
/// body at their surface speed, while the skid-steer model takes `lambda` (0.965) of it, so
/// the wheel odometry reads about 6 % short here; no LiDAR can see that on an empty plane.
#[test]
fn an_empty_plane_with_the_wheels_follows_the_prior() {
    let run = drive_straight(ScenarioKind::Flat, 0.3, 3.0, true);
    assert!(run.failures.is_empty(), "{:?}", run.failures);
    assert!(
        run.least_prior_directions >= 1,
        "{}",
        run.least_prior_directions
    );
    let (est, wheels) = (run.estimated, run.wheels);
    assert!(
        run.truth > 0.8 * 0.3 * 3.0,
        "the robot did not drive: {} m",
        run.truth
    );
    assert!(
        (est - wheels).abs() < 0.01 * wheels,
        "{est} m vs the wheels' {wheels} m"
    );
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
    assert!(odom.rpe_1m.percent.is_some_and(|p| p < 1.0), "{odom:?}");
    // Over 10 m the drift is a smaller share still (the way back registers against the way
    // out), and there are pairs: the path is 40 m.
    assert!(odom.rpe_10m.pairs > 0, "{odom:?}");
    assert!(odom.rpe_10m.percent.is_some_and(|p| p < 1.0), "{odom:?}");
    assert!(odom.final_error_percent < 0.5, "{odom:?}");
    // The hall's walls and pillars fix the motion along the track, so the wheel scale is
    // learnt: the simulated tracks do not slip, and the skid-steer model's lambda (0.965)
    // makes the wheels read short: the scale goes to about 1/0.965 = 1.036 (measured 1.032,
    // here and at full resolution).
    let scale = odom.wheel_scale.expect("a wheel scale");
    assert!((1.015..1.05).contains(&scale), "{scale}");
}
