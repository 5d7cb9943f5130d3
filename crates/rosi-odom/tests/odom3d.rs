//! 3D odometry on synthetic VLP-16 revolutions in a hall with pillars, for a slow ground robot:
//! 0.05 m/s and 0.3 m/s straight runs (0.5 and 3 cm between revolutions), with per-point time.

use nalgebra::{Point3, Vector3};
use rosi_kinematics::Pose;
use rosi_odom::odom3d::{LidarPoint, MeasuredMotion, NoEstimate3, Odometry3d, Odometry3dConfig};
use rosi_odom::synthetic::{Hall, Vlp16};
use rosi_odom::wheel_scale::WheelScaleConfig;

/// Sensor height above the floor: ROSI's base_link (wheels on the floor) plus the VLP-16 mount.
fn sensor_height() -> f64 {
    let g = rosi_kinematics::RobotGeometry::rosi();
    g.wheel_radius - g.modules[0].wheel_center.z + g.sensors.lidar.translation.z
}

/// Runs `scans` revolutions at `speed` (m/s) along a hall and returns (estimated, true)
/// distances from the first revolution, m.
fn run(speed: f64, scans: usize) -> (f64, f64) {
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let start = Point3::new(1.0, 0.3, sensor_height());
    let mut odom = Odometry3d::new(Odometry3dConfig::default());
    let mut last = None;
    for k in 0..scans {
        let stamp = k as f64 * lidar.period;
        let pose_at = |t: f64| {
            Pose::new(
                start.coords + Vector3::new(speed * (stamp + t), 0.0, 0.0),
                nalgebra::Rotation3::identity(),
            )
        };
        let points = lidar.scan(&hall, pose_at, k as u64);
        let e = odom
            .process(stamp, &points, MeasuredMotion::default())
            .expect("estimate");
        assert_eq!(e.stats.non_finite, 0);
        last = Some(e);
    }
    let e = last.expect("scans");
    let truth = speed * (scans - 1) as f64 * lidar.period;
    println!(
        "{speed} m/s: estimated {:.4} m, true {truth:.4} m, error {:+.2} %, lateral {:+.4} m, twist {:.4} m/s",
        e.pose.translation.norm(),
        100.0 * (e.pose.translation.norm() - truth) / truth,
        e.pose.translation.y,
        e.twist.linear.x
    );
    (e.pose.translation.norm(), truth)
}

#[test]
fn slow_run_distance_within_2_percent() {
    let (est, truth) = run(0.05, 40);
    assert!((est - truth).abs() < 0.02 * truth, "{est} vs {truth}");
}

#[test]
fn faster_run_distance_within_2_percent() {
    let (est, truth) = run(0.3, 40);
    assert!((est - truth).abs() < 0.02 * truth, "{est} vs {truth}");
}

#[test]
fn bad_points_are_dropped_and_empty_scans_give_no_estimate() {
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let height = sensor_height();
    let at = |_t: f64| {
        Pose::new(
            Vector3::new(1.0, 0.0, height),
            nalgebra::Rotation3::identity(),
        )
    };
    let mut points = lidar.scan(&hall, at, 1);
    let n = points.len();
    let nan = LidarPoint {
        position: Point3::new(f32::NAN, 0.0, 0.0),
        time: 0.0,
        ring: 0,
    };
    let inf = LidarPoint {
        position: Point3::new(1.0, f32::INFINITY, 0.0),
        time: 0.0,
        ring: 0,
    };
    points.extend([nan, inf, nan]);
    let mut odom = Odometry3d::new(Odometry3dConfig::default());
    // A NaN or infinite stamp is refused, and does not start the odometry.
    for stamp in [f64::NAN, f64::NEG_INFINITY] {
        let r = odom.process(stamp, &points, MeasuredMotion::default());
        assert!(
            matches!(r, Err(NoEstimate3::NonFiniteStamp { .. })),
            "{r:?}"
        );
    }
    assert!(odom.pose().is_none());
    // So is a NaN or infinite measured motion.
    let nan_step = MeasuredMotion {
        rotation: None,
        translation: Some(Vector3::new(f64::NAN, 0.0, 0.0)),
    };
    let inf_turn = MeasuredMotion {
        rotation: Some(nalgebra::Rotation3::from_matrix_unchecked(
            nalgebra::Matrix3::from_element(f64::INFINITY),
        )),
        translation: None,
    };
    for motion in [nan_step, inf_turn] {
        let r = odom.process(0.0, &points, motion);
        assert!(
            matches!(r, Err(NoEstimate3::NonFiniteMotion { .. })),
            "{r:?}"
        );
    }
    assert!(odom.pose().is_none());
    let e = odom
        .process(0.0, &points, MeasuredMotion::default())
        .expect("first scan");
    assert_eq!((e.stats.input, e.stats.non_finite), (n + 3, 3));
    let r = odom.process(0.1, &[nan; 500], MeasuredMotion::default());
    assert!(
        matches!(
            r,
            Err(NoEstimate3::TooFewPoints {
                valid: 0,
                non_finite: 500
            })
        ),
        "{r:?}"
    );
    assert!(matches!(
        odom.process(0.1, &[], MeasuredMotion::default()),
        Err(NoEstimate3::TooFewPoints { valid: 0, .. })
    ));
    // A lone wall constrains nothing along it: no estimate, not a jump.
    let wall: Vec<LidarPoint> = (0..2000)
        .map(|i| LidarPoint {
            position: Point3::new(3.0, -5.0 + 0.005 * i as f32, 0.0),
            time: 0.0,
            ring: 0,
        })
        .collect();
    let mut odom = Odometry3d::new(Odometry3dConfig::default());
    odom.process(0.0, &wall, MeasuredMotion::default())
        .expect("first scan starts the map");
    assert!(odom.process(0.1, &wall, MeasuredMotion::default()).is_err());
    assert_eq!(odom.pose(), Some(Pose::identity()));
}

/// Drives at 1 m/s (a coarse 1-degree VLP-16, to keep the test short) through 10 m of
/// pillars and on down a bare hall whose ends are out of range (15 m here), so that there
/// the wheels alone carry the motion along it. The wheels read 3.5 % short (the skid-steer
/// model's lambda of 0.965, on tracks that do not slip). Returns the final along-track error
/// (m), the bare stretch's length (m) and the wheel scale at the end.
fn pillars_then_bare_hall(calibrate: bool) -> (f64, f64, f64) {
    let lidar = Vlp16 {
        azimuth_step: 1f64.to_radians(),
        ..Vlp16::default()
    };
    let mut hall = Hall::new(20.0, 10.0, 4.0, 0.4, 2.5);
    hall.interior.min.x = -200.0;
    hall.interior.max.x = 200.0;
    let config = Odometry3dConfig {
        max_range: 15.0,
        wheel_scale: WheelScaleConfig {
            enabled: calibrate,
            ..WheelScaleConfig::default()
        },
        ..Odometry3dConfig::default()
    };
    let mut odom = Odometry3d::new(config);
    let (speed, height) = (1.0, sensor_height());
    let position = |t: f64| Vector3::new(speed * t, 0.3, height);
    let scans = 400;
    let mut last = None;
    for k in 0..scans {
        let stamp = k as f64 * lidar.period;
        let pose_at = |t: f64| Pose::new(position(stamp + t), nalgebra::Rotation3::identity());
        let points = lidar.scan(&hall, pose_at, 300 + k as u64);
        let measured = MeasuredMotion {
            rotation: Some(nalgebra::Rotation3::identity()),
            translation: Some(Vector3::new(0.965 * speed * lidar.period, 0.0, 0.0)),
        };
        let measured = if k > 0 {
            measured
        } else {
            MeasuredMotion::default()
        };
        last = Some(odom.process(stamp, &points, measured).expect("estimate"));
    }
    let e = last.expect("scans");
    let travelled = speed * (e.time - 0.5 * lidar.period);
    // The pillars end at x = 20 - 5 = 15 m, out of range from x = 30 m.
    let bare = speed * scans as f64 * lidar.period - 30.0;
    (e.pose.translation.x - travelled, bare, e.wheel_scale)
}

/// Where the points fix the motion, the wheel scale is learnt; down the bare hall it then
/// keeps the estimate from drifting with the wheels' 3.5 % error.
#[test]
fn a_learnt_wheel_scale_carries_a_bare_hall() {
    let (as_given, bare, scale) = pillars_then_bare_hall(false);
    assert_eq!(scale, 1.0);
    let (calibrated, _, scale) = pillars_then_bare_hall(true);
    println!(
        "bare hall {bare:.1} m: error {as_given:+.3} m with the wheels as given, \
         {calibrated:+.3} m calibrated (scale {scale:.4})"
    );
    // As given, the bare stretch alone loses its 3.5 %.
    assert!(as_given < -0.02 * bare, "{as_given}");
    // Measured: 1.0367 against 1/0.965 = 1.0363, and 1.5 cm after the bare 10 m.
    assert!((scale - 1.0 / 0.965).abs() < 0.003, "{scale}");
    assert!(
        calibrated.abs() < 0.1 * as_given.abs(),
        "{calibrated} vs {as_given}"
    );
}

/// Turning at 0.5 rad/s while creeping forward at 0.05 m/s, with the IMU's rotation between
/// revolutions given to the prior: the heading is tracked within 0.01 rad over 0.95 rad;
/// the position within 3 cm (measured: 1.5 cm of 9.5 cm travelled, a known weakness while
/// turning: the constant body twist of the deskew and prior is only first order).
#[test]
fn turning_with_the_imu_rotation_prior() {
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let (speed, rate) = (0.05, 0.5);
    let height = sensor_height();
    let pose_at = |t: f64| {
        let yaw = rate * t;
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        Pose::new(Vector3::new(1.0 + speed * t, 0.3, height), r)
    };
    let mut odom = Odometry3d::new(Odometry3dConfig::default());
    let scans = 20;
    let mut last = None;
    for k in 0..scans {
        let stamp = k as f64 * lidar.period;
        let points = lidar.scan(&hall, |t| pose_at(stamp + t), 100 + k as u64);
        let imu = if k > 0 {
            MeasuredMotion::rotation(nalgebra::Rotation3::from_axis_angle(
                &Vector3::z_axis(),
                rate * lidar.period,
            ))
        } else {
            MeasuredMotion::default()
        };
        last = Some(odom.process(stamp, &points, imu).expect("estimate"));
    }
    let e = last.expect("scans");
    // Poses refer to mid-revolution; the first pose is the odometry frame.
    let t0 = 0.5 * lidar.period;
    let truth = pose_at(t0).inverse().compose(&pose_at(e.time));
    let yaw_err = e.pose.rotation.angle_to(&truth.rotation);
    let pos_err = (e.pose.translation - truth.translation).norm();
    println!(
        "turning: yaw error {:.4} rad, position error {pos_err:.4} m of {:.4} m",
        yaw_err,
        truth.translation.norm()
    );
    assert!(yaw_err < 0.01, "{yaw_err}");
    assert!(pos_err < 0.03, "{pos_err}");
}

/// The node's core on bus messages: a LiDAR mounted ahead of, beside, above and turned
/// (0.4 rad in yaw) against `base_link`, the base turning at 0.3 rad/s while driving at
/// 0.2 m/s, with the IMU's orientation. The base pose and twist come out in `base_link`: a
/// wrong mount conjugation would show as a lever-arm error of the 0.57 rad turn, about 0.18 m.
/// Measured: 1.6 cm position error (the turning weakness of the first-order constant-velocity
/// deskew, as in `turning_with_the_imu_rotation_prior`), 0.002 rad. Not covered: a mount
/// tilted by 0.02/0.03 rad in roll/pitch gave a 0.019 rad rotation error here (open).
/// Fills the bus `cloud` with the synthetic revolution `points` stamped `stamp` (s), `seq`.
fn fill_cloud(cloud: &mut rosi_bus::PointCloud, points: &[LidarPoint], stamp: f64, seq: u64) {
    cloud.clear();
    for p in points {
        cloud
            .push(rosi_bus::CloudPoint {
                position: p.position.coords.into(),
                intensity: 0.0,
                time_offset_ns: (f64::from(p.time) * 1e9).round() as u32,
                ring: p.ring,
            })
            .expect("fits");
    }
    cloud.header = rosi_bus::Header {
        stamp_ns: (stamp * 1e9).round() as u64,
        seq,
    };
}

#[test]
fn node_core_reports_base_link_pose_and_twist() {
    use rosi_bus::{Header, Imu, PointCloud};
    use rosi_odom::node::{OdometryCore, OdometryNodeConfig};
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let (speed, rate) = (0.2, 0.3);
    let mut config = OdometryNodeConfig::for_geometry(&rosi_kinematics::RobotGeometry::rosi());
    config.lidar_mount = Pose::from_xyz_rpy([0.3, 0.1, 0.25], [0.0, 0.0, 0.4]);
    let base_at = |t: f64| {
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), rate * t);
        Pose::new(Vector3::new(1.0 + speed * t, 0.3, 0.3), r)
    };
    let mut core = OdometryCore::new(config.clone());
    let mut cloud = PointCloud::new_boxed();
    let mut last = None;
    for k in 0..20u64 {
        let stamp = k as f64 * lidar.period;
        for i in 0..10u64 {
            let t = stamp + 0.01 * i as f64;
            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&base_at(t).rotation);
            core.add_imu(&Imu {
                header: Header {
                    stamp_ns: (t * 1e9).round() as u64,
                    seq: 10 * k + i + 1,
                },
                orientation: [q.i, q.j, q.k, q.w],
                ..Imu::default()
            });
        }
        let points = lidar.scan(
            &hall,
            |t| base_at(stamp + t).compose(&config.lidar_mount),
            k,
        );
        fill_cloud(&mut cloud, &points, stamp, k + 1);
        last = Some(core.process(&cloud).expect("estimate"));
    }
    let e = last.expect("scans");
    let t0 = 0.5 * lidar.period;
    let truth = base_at(t0)
        .inverse()
        .compose(&base_at(e.stamp_ns as f64 * 1e-9));
    let pos_err = (e.pose.translation - truth.translation).norm();
    let yaw_err = e.pose.rotation.angle_to(&truth.rotation);
    println!(
        "node core: position error {pos_err:.4} m of {:.3} m, yaw error {yaw_err:.4} rad, twist {:?}",
        truth.translation.norm(),
        e.twist
    );
    assert!(pos_err < 0.025, "{pos_err}");
    assert!(yaw_err < 0.005, "{yaw_err}");
    // The base moves along the world x axis while it turns: in base_link that is turned back.
    let v = base_at(e.stamp_ns as f64 * 1e-9).rotation.inverse() * Vector3::new(speed, 0.0, 0.0);
    assert!((e.twist.linear - v).norm() < 0.02, "{:?} vs {v:?}", e.twist);
    assert!((e.twist.angular.z - rate).abs() < 0.02, "{:?}", e.twist);
}

/// The node running free on a bus of its own: revolutions in, `Odometry` out, until stopped.
#[test]
fn free_running_node_publishes_odometry() {
    use rosi_bus::{Bus, Odometry, PointCloud, unique_prefix};
    use rosi_odom::node::{OdometryNode, OdometryNodeConfig};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::Duration;
    let prefix = unique_prefix("odom-free");
    let stop = Arc::new(AtomicBool::new(false));
    let node = {
        let (prefix, stop) = (prefix.clone(), stop.clone());
        std::thread::spawn(move || {
            let bus = Bus::open(&prefix, "odometry")?;
            let config = OdometryNodeConfig::for_geometry(&rosi_kinematics::RobotGeometry::rosi());
            OdometryNode::new(&bus, config)?.run_free(&stop, Duration::from_millis(20))
        })
    };
    let bus = Bus::open(&prefix, "test").expect("bus");
    let mut out = bus.subscriber::<Odometry>().expect("subscriber");
    let mut clouds = bus.publisher::<PointCloud>().expect("publisher");
    clouds
        .wait_for_subscribers(1, Duration::from_secs(10))
        .expect("the node subscribes");
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let speed = 0.2;
    let mut received = Vec::new();
    for k in 0..3u64 {
        let stamp = k as f64 * lidar.period;
        let at = |t: f64| {
            Pose::new(
                Vector3::new(1.0 + speed * (stamp + t), 0.3, sensor_height()),
                nalgebra::Rotation3::identity(),
            )
        };
        let mut cloud = clouds.loan().expect("loan");
        fill_cloud(&mut cloud, &lidar.scan(&hall, at, k), stamp, 0);
        cloud.send().expect("send");
        let m = out
            .wait(Duration::from_secs(10))
            .expect("bus")
            .expect("odometry");
        received.push(*m);
    }
    stop.store(true, Ordering::Relaxed);
    let log = node.join().expect("no panic").expect("node");
    assert_eq!((log.revolutions, log.estimates), (3, 3));
    let last = received.last().expect("three");
    // 0.2 m/s for two revolutions; the base frame is the sensor frame shifted (no rotation).
    assert!(
        (last.pose.position[0] - 2.0 * speed * lidar.period).abs() < 0.005,
        "{last:?}"
    );
    // Stamped at the middle of the third revolution (its firings span 0 .. 0.09994 s).
    let middle = 200_000_000 + 99_944_444 / 2;
    assert!(last.header.stamp_ns.abs_diff(middle) < 1_000, "{last:?}");
}
