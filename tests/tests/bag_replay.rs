//! MCAP recording and replay end to end: a bag of `rosi-cli sim --scenario rail` replays with
//! `--fast --compare` to zero difference, and so does one of `sim --scenario rail --odom`
//! with the odometry node recomputing `/odom` from the recorded clouds; the python `mcap` and
//! `rosbags` readers decode every message of it with its schemas; a bag written by `rosbags`
//! is replayed, and so is one of the robot's own topics, read through the robot's profile.
//!
//! The python peers (crates/rosi-bag/ci/install-peers.sh) are skipped with a reason when
//! missing, unless `ROSI_REQUIRE_PEERS=1`.

#![allow(clippy::unwrap_used, clippy::panic)]

use rosi_bag::{Bag, BagInfo, BagTopic, BagWriter, TopicInfo};
use rosi_bus::{
    ControllerStatus, FlipperCommand, GroundTruth, Imu, JointState, Odometry, PointCloud,
    TractionCommand,
};
use rosi_cli::record::{RUN_METADATA, RecordedRun};
use rosi_cli::replay::{ReplayError, ReplayOptions, replay};
use rosi_cli::sim::odometry::OdometrySetup;
use rosi_cli::sim::run::run_recording;
use rosi_cli::sim::{ControllerKind, RunConfig};
use rosi_kinematics::RobotGeometry;
use rosi_sim::ScenarioKind;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

#[path = "../support/bags.rs"]
mod bags;
#[path = "../support/peers.rs"]
mod peers;
use bags::assert_nothing_lost;
use peers::require;

/// The rail run's bag, recorded once for all tests of this file, and what a full read of it
/// found (topics, counts, times, metadata).
struct RailBag {
    _dir: tempfile::TempDir,
    path: PathBuf,
    info: BagInfo,
}

impl RailBag {
    /// The bag's `/clock` topic: one message per control period.
    fn clock(&self) -> &TopicInfo {
        self.info.topic("/clock").unwrap()
    }
}

fn rail_bag() -> &'static RailBag {
    static BAG: OnceLock<RailBag> = OnceLock::new();
    BAG.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rail.mcap");
        let config = RunConfig {
            record: Some(path.clone()),
            ..RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc)
        };
        let (outcome, recording) = run_recording(&config, &mut |_| {}).unwrap();
        let recording = recording.expect("a recording");
        eprint!("{recording}");
        assert_nothing_lost(&recording, &path);
        let info = Bag::open(&path).unwrap().info().unwrap();
        // One clock tick, one command of each kind and one status per control period.
        let ticks = info.topic("/clock").unwrap().count;
        assert_eq!(ticks, recording.ticks);
        assert_eq!(ticks, outcome.samples.len() as u64);
        for topic in [
            "/joint_states",
            "/rosi/sensors/imu",
            "/rosi/ground_truth",
            "/rosi/actuation/rotationalArms_speed",
            "/rosi/actuation/traction_speed",
            "/rosi/controller_status",
        ] {
            assert_eq!(info.topic(topic).unwrap().count, ticks, "{topic}");
        }
        RailBag {
            _dir: dir,
            path,
            info,
        }
    })
}

/// The commands and controller status of the bag at `path`: per topic, each message's log
/// time and CDR payload.
fn outputs_of(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let topics = [
        FlipperCommand::ROS_TOPIC,
        TractionCommand::ROS_TOPIC,
        ControllerStatus::ROS_TOPIC,
    ];
    let mut outputs: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for (topic, _, log_time, data) in messages_of(path) {
        if topics.contains(&topic.as_str()) {
            outputs.entry(topic).or_default().push((log_time, data));
        }
    }
    outputs
}

#[test]
fn the_rail_bag_replays_bit_for_bit() {
    let bag = rail_bag();
    let dir = tempfile::tempdir().unwrap();
    // Without --compare the replay takes its clock from the bag's index, not from a first
    // pass through it: its recording holds the very commands of the run.
    let again = dir.path().join("replayed.mcap");
    let indexed = replay(&ReplayOptions {
        record: Some(again.clone()),
        ..ReplayOptions::fast(&bag.path)
    })
    .unwrap();
    assert_eq!(indexed.recording.as_ref().unwrap().lost(), 0);
    let recorded = outputs_of(&bag.path);
    assert_eq!(recorded.len(), 3);
    assert_eq!(outputs_of(&again), recorded);
    let report = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&bag.path)
    })
    .unwrap();
    assert_eq!(report.ticks, indexed.ticks);
    assert_eq!(report.published, indexed.published);
    eprint!("{report}");
    assert!(
        report
            .missing
            .iter()
            .all(|t| *t == "/velodyne_points" || *t == "/scan")
    );
    assert_eq!(report.comparisons.len(), 3);
    for c in &report.comparisons {
        assert!(c.recorded > 200, "{}: {} recorded", c.topic, c.recorded);
        assert_eq!(c.max_difference, 0.0, "{}", c.topic);
        assert!(c.identical(), "{c:?}");
    }
    assert!(report.identical());
    // The replay's own bag replays to the same commands again.
    let second = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&again)
    })
    .unwrap();
    assert!(second.identical(), "{second}");
    eprintln!(
        "replay speed: {:.1}x real time ({:.2} s of the rail run in {:.2} s)",
        report.duration_s / report.wall_s,
        report.duration_s,
        report.wall_s
    );
}

#[test]
fn a_bag_without_an_index_or_with_a_damaged_one_replays_the_same() {
    let bag = rail_bag();
    // The footer's summary start set to 0: a finished bag that says it has no summary, so
    // the replay reads it through before its first tick.
    let mut bytes = std::fs::read(&bag.path).unwrap();
    // The footer ends the file before the 8-byte end magic: summary start (u64), summary
    // offset start (u64), CRC (u32).
    let summary_start = bytes.len() - 8 - 20;
    bytes[summary_start..summary_start + 8].copy_from_slice(&0u64.to_le_bytes());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-index.mcap");
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(Bag::open(&path).unwrap().index().unwrap(), None);
    // The summary start pointing into a chunk: a damaged index, which the replay leaves for
    // the messages themselves.
    bytes[summary_start..summary_start + 8].copy_from_slice(&1000u64.to_le_bytes());
    let damaged = dir.path().join("damaged-index.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    assert!(Bag::open(&damaged).unwrap().index().is_err());
    // The summary intact, but the first log time of every message index (the clock's too)
    // u64::MAX ns: paced in real time, the replay had waited 584 years for that tick.
    let mut bytes = std::fs::read(&bag.path).unwrap();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        // A message index: opcode 0x07, then the channel id (u16), the entries' byte count
        // (u32) and the entries (log time, offset), u64 each.
        if bytes[at] == 0x07 && length >= 6 + 16 {
            let first = at + 9 + 6;
            bytes[first..first + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        }
        at += 9 + length;
    }
    let wrong_times = dir.path().join("wrong-times.mcap");
    std::fs::write(&wrong_times, &bytes).unwrap();
    assert!(Bag::open(&wrong_times).unwrap().index().is_err());
    let clock = bag.clock();
    for path in [path, damaged, wrong_times] {
        let report = replay(&ReplayOptions {
            compare: true,
            ..ReplayOptions::fast(&path)
        })
        .unwrap();
        assert_eq!(report.ticks, clock.count);
        // The clock's span and one tick (0.05 s).
        let span_s = (clock.last_ns - clock.first_ns) as f64 * 1e-9;
        let beyond = report.duration_s - span_s;
        assert!((0.0..0.1).contains(&beyond), "{report}");
        assert_eq!(report.comparisons.len(), 3);
        assert!(report.identical(), "{report}");
        let matched = report.comparisons.iter().all(|c| c.matched > 200);
        assert!(matched, "{report}");
    }
}

/// The rail bag written again as `name` in `dir`, each message changed by `edit` or, where it
/// returns false, left out.
fn rail_bag_edited(
    dir: &Path,
    name: &str,
    mut edit: impl FnMut(&mut rosi_bag::BagMessage) -> bool,
) -> PathBuf {
    let bag = Bag::open(&rail_bag().path).unwrap();
    let path = dir.join(name);
    let mut writer = BagWriter::create(&path).unwrap();
    for msg in bag.messages() {
        let mut msg = msg.unwrap();
        if edit(&mut msg) {
            writer.write_message(&msg).unwrap();
        }
    }
    for (name, metadata) in &rail_bag().info.metadata {
        writer.write_metadata(name, metadata.clone()).unwrap();
    }
    writer.finish().unwrap();
    path
}

/// The rail bag with every message logged after `from_s` (s after its first) `jump_s` later,
/// without its `/clock` unless `keep_clock`.
fn with_clock_jump(dir: &Path, from_s: f64, jump_s: f64, keep_clock: bool) -> PathBuf {
    let mut first = None;
    let name = format!("jump-{jump_s}-{keep_clock}.mcap");
    rail_bag_edited(dir, &name, |msg| {
        let first = *first.get_or_insert(msg.log_time);
        if msg.log_time - first > (from_s * 1e9) as u64 {
            msg.log_time += (jump_s * 1e9) as u64;
        }
        keep_clock || msg.channel.topic != "/clock"
    })
}

#[test]
fn a_clock_of_another_period_is_followed_at_the_controllers() {
    // Every other /clock message left out (the last kept): the replay still ticks every
    // control period, and gives back the recorded commands bit for bit (it had ticked on the
    // clock messages: half the ticks).
    let clock = rail_bag().clock();
    let dir = tempfile::tempdir().unwrap();
    let mut k = 0;
    let path = rail_bag_edited(dir.path(), "sparse-clock.mcap", |msg| {
        if msg.channel.topic != "/clock" {
            return true;
        }
        k += 1;
        k % 2 == 1 || k == clock.count
    });
    let report = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&path)
    })
    .unwrap();
    assert_eq!(report.ticks, clock.count, "{report}");
    assert!(report.identical(), "{report}");
}

/// The wall clock at the rail bag's time 0 in [`robot_bag`], ns (2026-12-25).
const WALL_NS: u64 = 1_798_156_800_000_000_000;

/// The bag at `source` as `ros2 bag record` on the robot would have recorded the same run,
/// written as `name` in `dir`: the robot's own topics of the shipped profile (flipper
/// positions and track speeds as raw joint arrays, the IMU, the VLP-16's clouds), headers
/// stamped on the wall clock at the samples' times, logged 2 ms later (their reception),
/// without the other bus topics, the clock, the run description or the commands; but with the
/// ground truth (on the same wall clock, logged at its stamps), which a robot has not, for the
/// odometry's evaluation. The replay's ticks begin at the first ground truth, 2 ms before the
/// first telemetry arrives: each input reaches the controller a tick after the bus bag's.
/// Each topic's messages are numbered from 1 (their MCAP sequence); the flipper-position
/// message `three_joints` (if any) has only three joints.
fn robot_bag(source: &Path, dir: &Path, name: &str, three_joints: Option<u32>) -> PathBuf {
    use rosi_bag::Qos;
    use rosi_driver::mapping::{angles_to_raw, imu_from_bus, speeds_to_raw};
    use rosi_driver::msg::builtin_interfaces::Time;
    use rosi_driver::msg::std_msgs::Header;
    let profile = rosi_driver::Profile::rosi().unwrap();
    let (t, maps) = (&profile.topics, &profile.joints);
    let path = dir.join(name);
    let mut writer = BagWriter::create(&path).unwrap();
    let mut sequences: BTreeMap<String, u32> = BTreeMap::new();
    for msg in Bag::open(source).unwrap().messages() {
        let msg = msg.unwrap();
        let logged = WALL_NS + msg.log_time + 2_000_000;
        let seq = sequences.entry(msg.channel.topic.clone()).or_default();
        *seq += 1;
        let seq = *seq;
        if msg.is::<JointState>() {
            let joints: JointState = msg.decode().unwrap();
            let h = Header {
                stamp: Time::from_nanos(WALL_NS + joints.header.stamp_ns),
                frame_id: String::new(),
            };
            let speeds = speeds_to_raw(joints.wheels.velocity, &maps.wheels, h.clone());
            let mut arms = angles_to_raw(joints.flippers.position, &maps.flippers, h);
            if three_joints == Some(seq) {
                arms.joint_array.pop();
            }
            for (topic, array) in [
                (&t.traction_joints_velocity, &speeds),
                (&t.arms_joints_position, &arms),
            ] {
                writer
                    .write_ros(topic, Qos::Sensor, array, seq, logged)
                    .unwrap();
            }
        } else if msg.is::<Imu>() {
            let mut imu: Imu = msg.decode().unwrap();
            imu.header.stamp_ns += WALL_NS;
            let ros = imu_from_bus(&imu, imu.to_ros().header);
            writer
                .write_ros(&t.imu, Qos::Sensor, &ros, seq, logged)
                .unwrap();
        } else if msg.is::<PointCloud>() {
            let mut cloud = PointCloud::new_boxed();
            msg.decode_into(&mut *cloud).unwrap();
            cloud.header.stamp_ns += WALL_NS;
            writer
                .write_ros(&t.point_cloud, Qos::Sensor, &cloud.to_ros(), seq, logged)
                .unwrap();
        } else if msg.is::<GroundTruth>() {
            let mut truth: GroundTruth = msg.decode().unwrap();
            truth.header.stamp_ns += WALL_NS;
            // Logged at its stamp: an outside reference, not received from the robot.
            writer.write(&truth).unwrap();
        }
    }
    writer.finish().unwrap();
    path
}

#[test]
fn a_bag_of_the_robots_own_topics_replays_through_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    let bus = replay(&ReplayOptions::fast(&rail_bag().path)).unwrap();
    let path = robot_bag(&rail_bag().path, dir.path(), "robot.mcap", None);
    let report = replay(&ReplayOptions::fast(&path)).unwrap();
    eprint!("{report}");
    let profile = rosi_driver::Profile::rosi().unwrap();
    let t = &profile.topics;
    assert_eq!(
        report.robot_topics,
        [
            (t.arms_joints_position.clone(), "/joint_states"),
            (t.traction_joints_velocity.clone(), "/joint_states"),
            (t.imu.clone(), "/rosi/sensors/imu"),
        ]
    );
    assert!(report.dropped.is_empty(), "{report}");
    let count = |topic: &str| rail_bag().info.topic(topic).unwrap().count;
    assert_eq!(report.published["/joint_states"], count("/joint_states"));
    assert_eq!(
        report.published["/rosi/sensors/imu"],
        count("/rosi/sensors/imu")
    );
    // The controller goes through the bus bag's sequence. Its inputs reach it a tick later
    // (`robot_bag`), and its distances come from wheel angles integrated from the track
    // speeds (held between the 20 Hz messages), not from the simulated encoders: each change
    // comes within two control periods of the bus replay's.
    let changes = |log: &rosi_cli::sim::controller::ControllerLog| {
        log.transitions
            .iter()
            .map(|c| (c.from, c.to, c.at_ns as f64 * 1e-9))
            .collect::<Vec<_>>()
    };
    let (want, got) = (changes(&bus.controller), changes(&report.controller));
    eprintln!("transitions (from, to, s): {got:?}, the bus bag's {want:?}");
    assert_eq!(want.len(), 4, "{want:?}");
    assert_eq!(got.len(), want.len(), "{got:?} against {want:?}");
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.0, g.1), (w.0, w.1), "{got:?} against {want:?}");
        assert!((g.2 - w.2).abs() <= 0.1 + 1e-9, "{got:?} against {want:?}");
    }
    // A flipper-position message the bridge would drop is dropped, named and counted.
    let damaged = robot_bag(&rail_bag().path, dir.path(), "damaged.mcap", Some(200));
    let report = replay(&ReplayOptions::fast(&damaged)).unwrap();
    eprint!("{report}");
    assert_eq!(report.dropped.len(), 1, "{report}");
    let (topic, dropped) = &report.dropped[0];
    assert_eq!(topic, &t.arms_joints_position);
    assert_eq!(dropped.count, 1);
    assert!(
        dropped.first_reason.starts_with("message 200: "),
        "{dropped:?}"
    );
    assert_eq!(
        report.published["/joint_states"],
        count("/joint_states") - 1
    );
    // The bag has no run description: it replays with the run it is given (as `rosi-cli run`
    // takes it), and its replay's recording describes that run.
    let given = RecordedRun::live(
        ControllerKind::Qp,
        rosi_cli::live::Preset::Step,
        Some(0.1),
        None,
        Default::default(),
    )
    .unwrap();
    let again = dir.path().join("again.mcap");
    replay(&ReplayOptions {
        run: Some(given.clone()),
        record: Some(again.clone()),
        ..ReplayOptions::fast(&path)
    })
    .unwrap();
    let info = Bag::open(&again).unwrap().info().unwrap();
    let described = RecordedRun::from_metadata(info.metadata(RUN_METADATA), None).unwrap();
    assert_eq!(described, given);
    // A bag that describes its own run refuses another.
    let err = replay(&ReplayOptions {
        run: Some(given),
        ..ReplayOptions::fast(&rail_bag().path)
    })
    .unwrap_err();
    assert!(
        matches!(&err, ReplayError::Description { reason, .. } if reason.contains("describes its run")),
        "{err}"
    );
}

#[test]
fn a_bag_whose_clock_jumps_is_refused_with_the_jump() {
    let dir = tempfile::tempdir().unwrap();
    // Decades (a robot's clock set by NTP after boot): a tick grid over the jump had been
    // 283 GB, and the replay aborted allocating it.
    let decades = 56.0 * 365.25 * 86400.0;
    for (jump_s, keep_clock, what) in [
        (decades, false, "the inputs"),
        (61.0, false, "the inputs"),
        (decades, true, "the /clock messages"),
    ] {
        let path = with_clock_jump(dir.path(), 10.0, jump_s, keep_clock);
        let err = replay(&ReplayOptions::fast(&path)).unwrap_err();
        let ReplayError::ClockGap {
            what: found,
            after_s,
            gap_s,
            ..
        } = &err
        else {
            panic!("expected a clock gap, got {err}");
        };
        assert_eq!(*found, what, "{err}");
        // The gap begins at the last message before the jump, within a tick (0.05 s) of 10 s,
        // and lasts the jump and that tick.
        assert!((9.95..=10.0).contains(after_s), "{err}");
        assert!((*gap_s - jump_s).abs() <= 0.05 + 1e-6 * jump_s, "{err}");
        assert!(err.to_string().contains("clock jumped"), "{err}");
    }
    // Within the limit the replay ticks through the gap: 59 s more at 20 Hz.
    let path = with_clock_jump(dir.path(), 10.0, 59.0, false);
    let report = replay(&ReplayOptions::fast(&path)).unwrap();
    assert_eq!(report.ticks, rail_bag().clock().count + 59 * 20, "{report}");
}

#[test]
fn the_rail_bag_with_odometry_replays_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rail-odom.mcap");
    // A coarse VLP-16 (1 deg, 5,760 rays a revolution) keeps the run and the registrations
    // cheap in the dev profile; the node is the same at any resolution.
    // Parameters other than the defaults: the bag describes them, and the replay runs them.
    let mut setup = OdometrySetup {
        azimuth_resolution_deg: 1.0,
        ..OdometrySetup::for_geometry(&RobotGeometry::rosi())
    };
    setup.node.odometry.registration_voxel = 0.6;
    setup.node.odometry.wheel_scale.window = 1.0 / 3.0;
    let parameters = setup.node.odometry.clone();
    let config = RunConfig {
        record: Some(path.clone()),
        odometry: Some(setup),
        ..RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc)
    };
    let (outcome, recording) = run_recording(&config, &mut |_| {}).unwrap();
    let recording = recording.unwrap();
    eprint!("{recording}{}", outcome.report.summary());
    assert_eq!(recording.lost(), 0, "{recording}");
    let info = Bag::open(&path).unwrap().info().unwrap();
    let meta = info.metadata(RUN_METADATA).unwrap();
    assert!(
        RecordedRun::from_metadata(Some(meta), None)
            .unwrap()
            .odometry
    );
    assert_eq!(meta["lidar_azimuth_resolution_deg"], "1.0");
    let described = RecordedRun::from_metadata(Some(meta), None).unwrap();
    assert_eq!(described.odometry_parameters, parameters);
    let clouds = info.topic(PointCloud::ROS_TOPIC).unwrap().count;
    assert!(clouds > 200, "{clouds} clouds");
    // The rail scenario is a plane with one rail across it: most revolutions leave the
    // motion along the rail unobservable to the LiDAR, and the wheel speeds' prior carries
    // it, so every revolution gives an estimate.
    let recorded_odometry = outcome.report.odometry.as_ref().unwrap();
    assert_eq!(recorded_odometry.revolutions, clouds);
    assert_eq!(recorded_odometry.estimates, clouds, "{recorded_odometry:?}");

    let report = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&path)
    })
    .unwrap();
    eprint!("{report}");
    assert_eq!(report.published[PointCloud::ROS_TOPIC], clouds);
    let topics: Vec<_> = report.comparisons.iter().map(|c| c.topic).collect();
    assert_eq!(
        topics,
        [
            "/rosi/actuation/rotationalArms_speed",
            "/rosi/actuation/traction_speed",
            "/rosi/controller_status",
            Odometry::ROS_TOPIC
        ]
    );
    for c in &report.comparisons {
        let least = if c.topic == Odometry::ROS_TOPIC {
            recorded_odometry.estimates
        } else {
            200
        };
        assert!(c.recorded >= least, "{}: {} recorded", c.topic, c.recorded);
        assert_eq!(c.max_difference, 0.0, "{}", c.topic);
        assert!(c.identical(), "{c:?}");
    }
    // The evaluation against the recorded ground truth is the run's own, every figure and
    // both trajectories.
    assert_eq!(report.odometry.as_ref(), Some(recorded_odometry));

    // The same run as the robot's own bag would hold it (the clouds as the robot's raw
    // PointCloud2, everything stamped on the wall clock: `robot_bag`), replayed with the run
    // the bag described: the clouds go through the bridge's core, and the odometry on them
    // gives the run's own figures and trajectories: the clouds' points and stamps, and the
    // wheels' speeds the odometry integrates, come through unchanged.
    let robot = robot_bag(&path, dir.path(), "rail-odom-robot.mcap", None);
    let report = replay(&ReplayOptions {
        run: Some(described),
        ..ReplayOptions::fast(&robot)
    })
    .unwrap();
    eprint!("{report}");
    assert_eq!(report.published[PointCloud::ROS_TOPIC], clouds);
    assert_eq!(report.odometry.as_ref(), Some(recorded_odometry));
}

#[test]
fn a_changed_command_in_the_bag_is_reported() {
    // The comparison can fail: a bag whose 100th status message differs (the first ones are
    // NaN while the controller waits for data).
    let bag = Bag::open(&rail_bag().path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tampered.mcap");
    let mut writer = rosi_bag::BagWriter::create(&path).unwrap();
    let mut statuses = 0;
    let mut messages = bag.messages();
    for msg in messages.by_ref() {
        let msg = msg.unwrap();
        statuses += u32::from(msg.is::<ControllerStatus>());
        if statuses == 100 && msg.is::<ControllerStatus>() {
            let mut status: ControllerStatus = msg.decode().unwrap();
            assert!(status.output.is_finite());
            status.output += 1e-12;
            writer
                .write_ros(
                    ControllerStatus::ROS_TOPIC,
                    ControllerStatus::QOS,
                    &status.to_ros(),
                    msg.sequence,
                    msg.log_time,
                )
                .unwrap();
        } else {
            writer.write_message(&msg).unwrap();
        }
    }
    for (name, metadata) in messages.metadata() {
        writer.write_metadata(name, metadata.clone()).unwrap();
    }
    writer.finish().unwrap();
    let report = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&path)
    })
    .unwrap();
    assert!(!report.identical());
    let status = report
        .comparisons
        .iter()
        .find(|c| c.topic == ControllerStatus::ROS_TOPIC)
        .unwrap();
    assert_eq!(status.differing, 1);
    assert!(status.max_difference > 0.0 && status.max_difference < 1e-9);
}

/// The python with the MCAP peers, or why there is none.
fn peer_python() -> Result<PathBuf, String> {
    peers::peer_python(
        "mcap.reader, mcap_ros2.decoder, rosbags.highlevel",
        "crates/rosi-bag/ci/install-peers.sh",
    )
}

/// Runs the peer script `command` on `path`; its JSON output.
fn peer(python: &Path, command: &str, path: &Path) -> serde_json::Value {
    peer_with(python, command, &[path])
}

/// `peer_bag.py COMMAND PATHS...`'s JSON.
fn peer_with(python: &Path, command: &str, paths: &[&Path]) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/rosi-bag/ci/peer_bag.py");
    let out = Command::new(python)
        .arg(script)
        .arg(command)
        .args(paths)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "peer_bag.py {command}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn bits(values: &[f64]) -> serde_json::Value {
    values
        .iter()
        .map(|v| v.to_bits())
        .collect::<Vec<_>>()
        .into()
}

#[test]
fn python_readers_decode_every_message_with_its_schema() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let path = &rail_bag().path;
    let bag = Bag::open(path).unwrap();
    let info = bag.info().unwrap();
    let json = peer(&python, "read", path);
    assert_eq!(json["mcap"]["profile"], "ros2");
    assert_eq!(json["mcap"]["statistics_messages"], info.messages());
    // What the Rust reader decodes of the first messages.
    let first = |topic: &str| {
        bag.messages()
            .map(Result::unwrap)
            .find(|m| m.channel.topic == topic)
            .unwrap()
    };
    let joints: JointState = first(JointState::ROS_TOPIC).decode().unwrap();
    let imu: Imu = first(Imu::ROS_TOPIC).decode().unwrap();
    let status: ControllerStatus = first(ControllerStatus::ROS_TOPIC).decode().unwrap();
    let mut positions = joints.wheels.position.to_vec();
    positions.extend(joints.flippers.position);
    for reader in ["mcap", "rosbags"] {
        let r = &json[reader];
        for t in &info.topics {
            assert_eq!(r["counts"][&t.topic], t.count, "{reader}: {}", t.topic);
        }
        let f = &r["first"];
        assert_eq!(f["/joint_states"]["position"], bits(&positions), "{reader}");
        assert_eq!(
            f["/rosi/sensors/imu"]["orientation"],
            bits(&imu.orientation),
            "{reader}"
        );
        let s = &f["/rosi/controller_status"];
        assert_eq!(s["state"], status.state_code, "{reader}");
        assert_eq!(s["command"], bits(&status.command), "{reader}");
        assert_eq!(s["reference"], status.reference.to_bits(), "{reader}");
    }
}

#[test]
fn a_bag_written_by_rosbags_is_replayed() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rosbags");
    let written = peer(&python, "write", &out);
    let path = out.join("rosbags.mcap");
    let report = replay(&ReplayOptions {
        compare: true,
        ..ReplayOptions::fast(&path)
    })
    .unwrap();
    eprint!("{report}");
    for topic in ["/rosi/sensors/imu", "/joint_states", "/velodyne_points"] {
        assert_eq!(written["counts"][topic], report.published[topic], "{topic}");
    }
    assert_eq!(report.missing, ["/rosi/ground_truth", "/scan"]);
    // 2 s at the controller's 20 Hz: the controller answered every tick. The odometry ran on
    // the clouds: 100 points on a line give no registration, only the first revolution's
    // estimate (the origin of the odometry frame).
    assert_eq!(report.ticks, 40);
    for c in &report.comparisons {
        assert_eq!(c.recorded, 0, "{}", c.topic);
        let recomputed = if c.topic == Odometry::ROS_TOPIC {
            1
        } else {
            40
        };
        assert_eq!(c.recomputed, recomputed, "{}", c.topic);
    }
    assert_eq!(report.comparisons.len(), 4);
}

/// Each message of the bag at `path`: topic, type, log time and CDR payload, in file order.
fn messages_of(path: &Path) -> Vec<(String, String, u64, Vec<u8>)> {
    Bag::open(path)
        .unwrap()
        .messages()
        .map(|msg| {
            let msg = msg.unwrap();
            let c = &msg.channel;
            (
                c.topic.clone(),
                c.schema_name.clone(),
                msg.log_time,
                msg.data,
            )
        })
        .collect()
}

/// rosbag2's SQLite storage, as a Humble robot's `ros2 bag record` writes it, written by the
/// `rosbags` peer from the rail bag and from its robot version (`robot_bag`), and imported
/// (`rosi_bag::rosbag2`): every message comes back with its topic, type, receive time and
/// payload; the rail run replays to its recorded commands bit for bit (its run description,
/// an MCAP record, does not pass through SQLite: the run is the default rail run it was), and
/// the robot's own topics through the profile to the states of their MCAP bag's replay.
#[test]
fn a_rosbag2_sqlite_bag_imports_to_its_messages_and_replays() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let robot_mcap = robot_bag(&rail_bag().path, dir.path(), "robot.mcap", None);
    let mut replays = Vec::new();
    for (name, source) in [("rail", rail_bag().path.as_path()), ("robot", &robot_mcap)] {
        let db3 = dir.path().join(format!("{name}-db3"));
        let written = peer_with(&python, "to-db3", &[source, &db3]);
        let imported = dir.path().join(format!("{name}-imported.mcap"));
        let counts = rosi_bag::rosbag2::import_sqlite(&db3, &imported).unwrap();
        for (topic, n) in &counts {
            assert_eq!(written["counts"][topic], *n, "{name} {topic}");
        }
        let mut want = messages_of(source);
        // SQLite keeps them by receive time (rosbag2's index), the MCAP bag in file order.
        want.sort_by_key(|m| m.2);
        let mut got = messages_of(&imported);
        got.sort_by_key(|m| m.2);
        assert_eq!(got.len(), want.len(), "{name}");
        assert!(got == want, "{name}: the imported messages differ");
        replays.push(
            replay(&ReplayOptions {
                compare: true,
                ..ReplayOptions::fast(&imported)
            })
            .unwrap(),
        );
    }
    let [rail, robot] = &replays[..] else {
        unreachable!()
    };
    eprint!("{rail}{robot}");
    assert_eq!(rail.comparisons.len(), 3);
    assert!(rail.identical(), "{rail}");
    assert_eq!(robot.robot_topics.len(), 3, "{robot}");
    let direct = replay(&ReplayOptions::fast(&robot_mcap)).unwrap();
    let states = |r: &rosi_cli::replay::ReplayReport| {
        r.controller
            .transitions
            .iter()
            .map(|c| (c.from, c.to, c.at_ns))
            .collect::<Vec<_>>()
    };
    assert_eq!(states(robot), states(&direct));
    // A folder without .db3 files, and a file that is not SQLite, are named.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = dir.path().join("never.mcap");
    for (input, says) in [
        (empty.as_path(), "a folder without .db3 files"),
        (rail_bag().path.as_path(), "not a rosbag2 SQLite bag"),
    ] {
        let err = rosi_bag::rosbag2::import_sqlite(input, &out).unwrap_err();
        assert!(err.to_string().contains(says), "{err}");
        assert!(!out.exists(), "{err}: an output was left");
    }
}
