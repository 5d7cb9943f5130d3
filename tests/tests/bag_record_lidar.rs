//! Nothing lost with the VLP-16 on: the simulator at full speed (lock-step, no pacing) with
//! every sensor, the 2D laser and the VLP-16 at 10 Hz included, publishes on the bus and the
//! recorder node, the clock's only participant, writes every message.
//!
//! (The sim node of `rosi-cli sim` does not publish the ray sensors yet, so the owner here is
//! a minimal open-loop one: it drives forward and publishes each reading once.)

#![allow(clippy::unwrap_used, clippy::panic)]

use rosi_bag::recorder::{self, Mode, RECORDER_NODE};
use rosi_bag::{Bag, BagTopic, BagWriter};
use rosi_bus::{Bus, ClockOwner, LaserScan, PointCloud, unique_prefix};
use rosi_kinematics::RobotGeometry;
use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};
use std::time::{Duration, Instant};

#[path = "../support/bags.rs"]
mod bags;
use bags::assert_nothing_lost;

/// Simulated time of the run, s.
const DURATION_S: f64 = 10.0;
/// Control period, s.
const PERIOD_S: f64 = 0.05;

#[test]
fn the_recorder_loses_nothing_with_the_lidar_at_full_speed() {
    let geometry = RobotGeometry::rosi();
    let config = SimConfig::new(Scenario::new(ScenarioKind::Rail))
        .with_sensors(SensorConfig::for_geometry(&geometry));
    let mut sim = Sim::with_geometry(config, geometry).unwrap();
    sim.set_body_velocity(0.13, 0.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lidar.mcap");
    let writer = BagWriter::create(&path).unwrap();
    let prefix = unique_prefix("bag-lidar");
    let recorder_prefix = prefix.clone();
    let handle = std::thread::spawn(move || {
        let bus = Bus::open(&recorder_prefix, RECORDER_NODE).unwrap();
        recorder::run_recorder(
            &bus,
            writer,
            Mode::LockStep {
                timeout: Duration::from_secs(10),
            },
        )
    });
    let bus = Bus::open(&prefix, "sim").unwrap();
    let mut joints = bus.publisher().unwrap();
    let mut imu = bus.publisher().unwrap();
    let mut truth = bus.publisher().unwrap();
    let mut cloud = bus.publisher::<PointCloud>().unwrap();
    let mut scan = bus.publisher::<LaserScan>().unwrap();
    let steps = (PERIOD_S / sim.dt()).round() as u32;
    let step_ns = sim.dt_ns() * u64::from(steps);
    let mut clock =
        ClockOwner::lock_step(&bus, &[RECORDER_NODE], step_ns, Duration::from_secs(10)).unwrap();
    clock.wait_for_participants().unwrap();
    let (mut clouds, mut scans, mut points) = (0u64, 0u64, 0u64);
    let (mut new_cloud, mut new_scan) = (false, false);
    let start = Instant::now();
    for _ in 0..(DURATION_S / PERIOD_S).round() as u64 {
        joints.publish(sim.joint_state()).unwrap();
        imu.publish(sim.imu()).unwrap();
        truth.publish(sim.ground_truth()).unwrap();
        if new_cloud {
            let mut loan = cloud.loan().unwrap();
            assert!(sim.copy_point_cloud_into(&mut loan));
            points += loan.len() as u64;
            loan.send().unwrap();
            clouds += 1;
        }
        if new_scan && let Some(s) = sim.laser_scan() {
            scan.publish(s).unwrap();
            scans += 1;
        }
        clock.tick().unwrap();
        (new_cloud, new_scan) = (false, false);
        for _ in 0..steps {
            let readings = sim.step();
            new_cloud |= readings.point_cloud;
            new_scan |= readings.laser_scan;
        }
    }
    drop(clock);
    let summary = handle.join().unwrap().unwrap();
    let wall = start.elapsed().as_secs_f64();
    eprint!("{summary}");
    eprintln!(
        "{clouds} clouds ({points} points), {scans} scans in {wall:.2} s wall ({:.1}x real time)",
        DURATION_S / wall
    );
    assert!(clouds >= 90, "{clouds} clouds in {DURATION_S} s");
    assert!(points > clouds * 10_000, "{points} points");
    assert_nothing_lost(&summary, &path);
    let info = Bag::open(&path).unwrap().info().unwrap();
    assert_eq!(info.topic(PointCloud::ROS_TOPIC).unwrap().count, clouds);
    if scans > 0 {
        assert_eq!(info.topic(LaserScan::ROS_TOPIC).unwrap().count, scans);
    }
}
