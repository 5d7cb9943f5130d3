//! Writing every topic and reading it back bit for bit; the ROS 2 layout of the file; the
//! errors of damaged files, and a proptest over mutated files that must never panic.

#![allow(clippy::unwrap_used, clippy::panic)]

use proptest::prelude::*;
use rosi_bag::{Bag, BagError, BagMessage, BagTopic, BagWriter, QOS_KEY};
use rosi_bus::{
    Clock, CloudPoint, ControllerStatus, FlipperCommand, GroundTruth, Header, Imu, JointArray,
    JointState, LaserScan, Odometry, PointCloud, PoseMsg, TractionCommand, TwistMsg,
};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Points of the clouds of the round-trip bags (several chunks in 40 messages).
const BIG: u32 = 5000;

/// Values whose bits a lossy conversion would change (not representable in f32, negative zero,
/// NaN).
const AWKWARD: [f64; 4] = [0.1, -0.0, 1.0 / 3.0, f64::NAN];
/// The same, finite (the joint arrays of the commands refuse non-finite speeds, as the driver
/// does).
const FINITE_AWKWARD: [f64; 4] = [0.1, -0.0, 1.0 / 3.0, 1e-300];

fn header(k: u64) -> Header {
    Header {
        stamp_ns: 1_000_000_007 + k * 50_000_000,
        seq: k,
    }
}

fn joints(k: u64) -> JointState {
    let a = |s: f64| JointArray {
        position: [0.1 * s, -0.2, 1.0 / 3.0, 1e-300],
        velocity: [s, 2.0, -3.0, -0.0],
        effort: [0.5, 0.25, 7.0, 1e10],
    };
    JointState {
        header: header(k),
        wheels: a(k as f64),
        flippers: a(-(k as f64)),
    }
}

fn imu(k: u64) -> Imu {
    Imu {
        header: header(k),
        orientation: [0.1, 0.2, 0.3, 0.927_361_849_549_570_4],
        angular_velocity: [1.0 / 7.0, -0.0, k as f64],
        linear_acceleration: [0.01, 0.02, 9.81],
    }
}

fn status(k: u64) -> ControllerStatus {
    ControllerStatus {
        header: header(k),
        state_code: (k % 6) as u8,
        reference: AWKWARD[3],
        output: 0.4 + k as f64 * 1e-9,
        predicted: AWKWARD[0],
        error: AWKWARD[2],
        command: AWKWARD,
    }
}

fn pose(k: u64) -> (PoseMsg, TwistMsg) {
    (
        PoseMsg {
            position: [k as f64 * 0.1, -1.0 / 3.0, 0.3],
            orientation: [0.0, 0.1, 0.0, 0.994_987_437_106_620],
        },
        TwistMsg {
            linear: [0.13, 0.0, -0.0],
            angular: [1e-12, 0.2, 0.3],
        },
    )
}

fn scan(k: u64) -> LaserScan {
    let ranges: Vec<f32> = (0..1081).map(|i| 0.5 + i as f32 * 0.01).collect();
    LaserScan::new(
        header(k),
        (-135.0f64).to_radians(),
        0.25f64.to_radians(),
        0.1,
        30.0,
        &ranges,
    )
    .unwrap()
}

/// A cloud of `points` points.
fn cloud(k: u64, points: u32) -> Box<PointCloud> {
    let mut cloud = PointCloud::new_boxed();
    cloud.header = header(k);
    for i in 0..points {
        cloud
            .push(CloudPoint {
                position: [i as f32 * 0.1, -(i as f32) / 3.0, 0.1],
                intensity: (i % 256) as f32,
                time_offset_ns: i * 55_296 + 7,
                ring: (i % 16) as u16,
            })
            .unwrap();
    }
    cloud
}

/// A bag of `n` messages on every topic (clouds of `points` points) and a run description,
/// in a temporary folder.
fn bag_file(n: u64, points: u32) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.mcap");
    let mut writer = BagWriter::create(&path).unwrap();
    writer
        .write_metadata("rosi_run", [("scenario".into(), "rail".into())].into())
        .unwrap();
    for k in 0..n {
        writer
            .write(&Clock {
                header: header(k),
                tick: k,
                step_ns: 50_000_000,
            })
            .unwrap();
        writer.write(&joints(k)).unwrap();
        writer.write(&imu(k)).unwrap();
        writer.write(&*cloud(k, points)).unwrap();
        writer.write(&scan(k)).unwrap();
        let (p, t) = pose(k);
        writer
            .write(&GroundTruth {
                header: header(k),
                pose: p,
                twist: t,
            })
            .unwrap();
        writer
            .write(&Odometry {
                header: header(k),
                pose: p,
                twist: t,
            })
            .unwrap();
        writer
            .write(&FlipperCommand {
                header: header(k),
                speed: FINITE_AWKWARD,
            })
            .unwrap();
        writer
            .write(&TractionCommand {
                header: header(k),
                speed: [1.0 / 3.0, 0.1, -0.0, 1e-9],
            })
            .unwrap();
        writer.write(&status(k)).unwrap();
    }
    let counts = writer.finish().unwrap();
    assert_eq!(counts.len(), 10);
    assert!(counts.values().all(|&c| c == n));
    (dir, path)
}

/// Bitwise equality of two f64 arrays (NaN == NaN, 0 != -0).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn every_topic_round_trips_bit_for_bit() {
    let (_dir, path) = bag_file(5, BIG);
    let bag = Bag::open(&path).unwrap();
    let mut seen = 0;
    for msg in bag.messages() {
        let msg = msg.unwrap();
        let k = u64::from(msg.sequence);
        assert_eq!(msg.log_time, header(k).stamp_ns);
        assert_eq!(msg.publish_time, header(k).stamp_ns);
        let stamp = |h: &Header| assert_eq!(h.stamp_ns, header(k).stamp_ns);
        seen += 1;
        match msg.channel.topic.as_str() {
            Clock::ROS_TOPIC => stamp(&msg.decode::<Clock>().unwrap().header),
            JointState::ROS_TOPIC => {
                let j: JointState = msg.decode().unwrap();
                let e = joints(k);
                stamp(&j.header);
                for (a, b) in [(j.wheels, e.wheels), (j.flippers, e.flippers)] {
                    assert!(same_bits(&a.position, &b.position));
                    assert!(same_bits(&a.velocity, &b.velocity));
                    assert!(same_bits(&a.effort, &b.effort));
                }
            }
            Imu::ROS_TOPIC => {
                let i: Imu = msg.decode().unwrap();
                let e = imu(k);
                stamp(&i.header);
                assert!(same_bits(&i.orientation, &e.orientation));
                assert!(same_bits(&i.angular_velocity, &e.angular_velocity));
                assert!(same_bits(&i.linear_acceleration, &e.linear_acceleration));
            }
            PointCloud::ROS_TOPIC => {
                let mut c = PointCloud::new_boxed();
                msg.decode_into(&mut *c).unwrap();
                stamp(&c.header);
                assert_eq!(c.points(), cloud(k, BIG).points());
            }
            LaserScan::ROS_TOPIC => {
                let s: LaserScan = msg.decode().unwrap();
                let e = scan(k);
                stamp(&s.header);
                assert_eq!(s.angle_min.to_bits(), e.angle_min.to_bits());
                assert_eq!(s.angle_increment.to_bits(), e.angle_increment.to_bits());
                assert_ne!(
                    f64::from(e.angle_min as f32),
                    e.angle_min,
                    "a lossy test value"
                );
                assert_eq!(s.ranges(), e.ranges());
                assert_eq!((s.range_min, s.range_max), (e.range_min, e.range_max));
            }
            GroundTruth::ROS_TOPIC | Odometry::ROS_TOPIC => {
                let (p, t) = if msg.is::<GroundTruth>() {
                    let g: GroundTruth = msg.decode().unwrap();
                    stamp(&g.header);
                    (g.pose, g.twist)
                } else {
                    let o: Odometry = msg.decode().unwrap();
                    stamp(&o.header);
                    (o.pose, o.twist)
                };
                let (ep, et) = pose(k);
                assert!(same_bits(&p.position, &ep.position));
                assert!(same_bits(&p.orientation, &ep.orientation));
                assert!(same_bits(&t.linear, &et.linear));
                assert!(same_bits(&t.angular, &et.angular));
            }
            FlipperCommand::ROS_TOPIC => {
                let c: FlipperCommand = msg.decode().unwrap();
                stamp(&c.header);
                assert!(same_bits(&c.speed, &FINITE_AWKWARD));
            }
            TractionCommand::ROS_TOPIC => {
                let c: TractionCommand = msg.decode().unwrap();
                stamp(&c.header);
                assert!(same_bits(&c.speed, &[1.0 / 3.0, 0.1, -0.0, 1e-9]));
            }
            ControllerStatus::ROS_TOPIC => {
                let s: ControllerStatus = msg.decode().unwrap();
                let e = status(k);
                stamp(&s.header);
                assert_eq!(s.state_code, e.state_code);
                assert!(same_bits(
                    &[s.reference, s.output, s.predicted, s.error],
                    &[e.reference, e.output, e.predicted, e.error]
                ));
                assert!(same_bits(&s.command, &e.command));
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(seen, 50);
}

#[test]
fn the_file_is_what_ros2_tools_expect() {
    let (_dir, path) = bag_file(3, BIG);
    let bytes = std::fs::read(&path).unwrap();
    // Header record: profile "ros2".
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    let mcap::records::Record::Header(header) = header else {
        panic!("the first record is not the header");
    };
    assert_eq!(header.profile, "ros2");
    // Summary: statistics, chunk indexes, a schema on every channel.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 30);
    assert_eq!(stats.channel_count, 10);
    assert!(!summary.chunk_indexes.is_empty());
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    assert_eq!(summary.metadata_indexes.len(), 1);
    for channel in summary.channels.values() {
        assert_eq!(channel.message_encoding, "cdr");
        let schema = channel.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "ros2msg");
        let qos = &channel.metadata[QOS_KEY];
        assert!(qos.starts_with("- history: 1\n  depth: "), "{qos}");
        let text = std::str::from_utf8(&schema.data).unwrap();
        if schema.name == "nav_msgs/msg/Odometry" {
            let sep = format!("{}\nMSG: geometry_msgs/msg/Pose\n", "=".repeat(80));
            assert!(text.contains(&sep), "{text}");
        }
        if schema.name == "rosi_msgs/msg/ControllerStatus" {
            assert!(text.contains("float64[4] command\n"));
            assert!(text.contains("MSG: builtin_interfaces/msg/Time\n"));
        }
    }
    let info = Bag::open(&path).unwrap().info().unwrap();
    assert_eq!(info.messages(), 30);
    assert_eq!(info.metadata("rosi_run").unwrap()["scenario"], "rail");
    assert_eq!(
        info.topic("/joint_states").unwrap().type_name,
        "sensor_msgs/msg/JointState"
    );
}

#[test]
fn the_bag_topics_and_commands_are_those_of_the_rosi_profile() {
    let profile = rosi_driver::Profile::rosi().unwrap();
    let t = &profile.topics;
    assert_eq!(Imu::ROS_TOPIC, t.imu);
    assert_eq!(PointCloud::ROS_TOPIC, t.point_cloud);
    assert_eq!(LaserScan::ROS_TOPIC, t.laser_scan);
    assert_eq!(FlipperCommand::ROS_TOPIC, t.arms_speed);
    assert_eq!(TractionCommand::ROS_TOPIC, t.traction_speed);
    // A command in the bag is exactly what the driver sends the robot.
    let speed = [0.1, -0.2, 0.3, -0.4];
    let cmd = FlipperCommand {
        header: header(1),
        speed,
    };
    let raw =
        rosi_driver::mapping::speeds_to_raw(speed, &profile.joints.flippers, cmd.to_ros().header);
    assert_eq!(cmd.to_ros(), raw);
}

/// Writes `bytes` as a file and opens it (mapped, as any bag file is), recovering or not.
/// The file is removed at once; its map stays readable.
fn open_bytes(bytes: &[u8], recovering: bool) -> Result<Bag, BagError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("damaged.mcap");
    std::fs::write(&path, bytes).unwrap();
    let file = if recovering {
        Bag::open_recovering(&path)
    } else {
        Bag::open(&path)
    };
    // The same from a buffer in memory.
    let buffer = Bag::from_bytes(bytes.to_vec(), path, recovering);
    assert_eq!(
        file.as_ref().map(Bag::size).map_err(ToString::to_string),
        buffer.as_ref().map(Bag::size).map_err(ToString::to_string)
    );
    file
}

/// Decodes `msg` as a `T`.
fn check<T: BagTopic + Default>(msg: &BagMessage) -> Result<(), BagError> {
    msg.decode::<T>().map(|_| ())
}

/// Opens, lists and decodes every message; the count of messages read, or the first error.
fn read_everything(bag: &Bag) -> Result<usize, BagError> {
    let mut n = 0;
    let mut cloud = PointCloud::new_boxed();
    for msg in bag.messages() {
        let msg = msg?;
        match msg.channel.topic.as_str() {
            Clock::ROS_TOPIC => check::<Clock>(&msg)?,
            JointState::ROS_TOPIC => check::<JointState>(&msg)?,
            Imu::ROS_TOPIC => check::<Imu>(&msg)?,
            PointCloud::ROS_TOPIC => msg.decode_into(&mut *cloud)?,
            LaserScan::ROS_TOPIC => check::<LaserScan>(&msg)?,
            GroundTruth::ROS_TOPIC => check::<GroundTruth>(&msg)?,
            Odometry::ROS_TOPIC => check::<Odometry>(&msg)?,
            FlipperCommand::ROS_TOPIC => check::<FlipperCommand>(&msg)?,
            TractionCommand::ROS_TOPIC => check::<TractionCommand>(&msg)?,
            _ => check::<ControllerStatus>(&msg)?,
        }
        n += 1;
    }
    Ok(n)
}

#[test]
fn a_truncated_file_is_refused_and_recovered_up_to_its_last_chunk() {
    let (_dir, path) = bag_file(40, BIG);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() >= 3, "several chunks");
    // Cut in the middle of the third chunk, as a crash would.
    let third = &summary.chunk_indexes[2];
    let cut = (third.chunk_start_offset + third.chunk_length / 2) as usize;
    let err = open_bytes(&bytes[..cut], false).unwrap_err();
    assert!(
        matches!(err, BagError::Truncated { size, .. } if size == cut as u64),
        "{err}"
    );
    assert!(err.to_string().contains("rosi-cli bag recover"), "{err}");
    let bag = open_bytes(&bytes[..cut], true).unwrap();
    assert!(!bag.is_complete());
    let read = read_everything(&bag).unwrap();
    let in_two_chunks: usize = summary.chunk_indexes[..2]
        .iter()
        .map(|c| summary.stream_chunk(&bytes, c).unwrap().count())
        .sum();
    assert_eq!(read, in_two_chunks);
    // Recovery writes a finished bag of exactly those messages.
    let dir = tempfile::tempdir().unwrap();
    let (crashed, fixed) = (
        dir.path().join("crashed.mcap"),
        dir.path().join("fixed.mcap"),
    );
    std::fs::write(&crashed, &bytes[..cut]).unwrap();
    let (counts, finished) = rosi_bag::recover(&crashed, &fixed).unwrap();
    assert!(!finished);
    assert_eq!(counts.values().sum::<u64>() as usize, in_two_chunks);
    let fixed = Bag::open(&fixed).unwrap();
    assert_eq!(read_everything(&fixed).unwrap(), in_two_chunks);
    assert_eq!(
        fixed.info().unwrap().metadata("rosi_run").unwrap()["scenario"],
        "rail"
    );
}

#[test]
fn a_bag_cut_before_its_first_chunk_is_complete_has_nothing_to_recover() {
    let (_dir, path) = bag_file(40, BIG);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let first = &summary.chunk_indexes[0];
    let dir = tempfile::tempdir().unwrap();
    let (crashed, fixed) = (
        dir.path().join("crashed.mcap"),
        dir.path().join("fixed.mcap"),
    );
    // Half way through the first chunk, and where it would have begun.
    let start = first.chunk_start_offset;
    for cut in [start + first.chunk_length / 2, start] {
        std::fs::write(&crashed, &bytes[..cut as usize]).unwrap();
        let err = rosi_bag::recover(&crashed, &fixed).unwrap_err();
        assert!(
            matches!(&err, BagError::NothingToRecover { path } if *path == crashed),
            "cut at {cut}: {err}"
        );
        assert!(err.to_string().contains("first chunk"), "{err}");
        assert!(!fixed.exists(), "no bag of nothing is written");
    }
    // A finished bag of no messages is copied as it is.
    let empty = dir.path().join("empty.mcap");
    let mut writer = BagWriter::create(&empty).unwrap();
    writer
        .write_metadata("rosi_run", [("scenario".into(), "rail".into())].into())
        .unwrap();
    writer.finish().unwrap();
    let copy = dir.path().join("copy.mcap");
    let (counts, finished) = rosi_bag::recover(&empty, &copy).unwrap();
    assert!(finished && counts.is_empty(), "{counts:?}");
    assert_eq!(
        Bag::open(&copy)
            .unwrap()
            .info()
            .unwrap()
            .metadata("rosi_run")
            .unwrap()["scenario"],
        "rail"
    );
}

#[test]
fn a_bag_is_never_overwritten() {
    let (_dir, path) = bag_file(3, 10);
    let before = std::fs::read(&path).unwrap();
    let err = BagWriter::create(&path).unwrap_err();
    assert!(
        matches!(&err, BagError::Exists { path: p } if *p == path),
        "{err}"
    );
    assert!(err.to_string().contains("never overwritten"), "{err}");
    // Recovering a bag into itself would lose it if the rewrite failed half way.
    let err = rosi_bag::recover(&path, &path).unwrap_err();
    assert!(matches!(err, BagError::Exists { .. }), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

#[test]
fn a_corrupted_chunk_is_named() {
    let (_dir, path) = bag_file(40, BIG);
    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let second = &summary.chunk_indexes[1];
    let at = (second.chunk_start_offset + second.chunk_length / 2) as usize;
    bytes[at] ^= 0x5a;
    let bag = open_bytes(&bytes, false).unwrap();
    let err = read_everything(&bag).unwrap_err();
    match &err {
        BagError::CorruptedChunk { index, offset, .. } => {
            assert_eq!(*index, 1);
            assert_eq!(*offset, second.chunk_start_offset);
        }
        other => panic!("expected a corrupted chunk, got {other}"),
    }
    assert!(
        err.to_string().contains("corrupted chunk #1 at byte"),
        "{err}"
    );
}

#[test]
fn an_unknown_schema_and_a_missing_topic_are_named() {
    // A topic of ours with a schema of another type.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foreign.mcap");
    let mut writer = BagWriter::create(&path).unwrap();
    writer
        .write_ros(
            Imu::ROS_TOPIC,
            rosi_bag::Qos::Sensor,
            &joints(0).to_ros(),
            0,
            5,
        )
        .unwrap();
    writer.finish().unwrap();
    let bag = Bag::open(&path).unwrap();
    let msg = bag.messages().next().unwrap().unwrap();
    let err = msg.decode::<Imu>().unwrap_err();
    assert!(matches!(err, BagError::UnknownSchema { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("/rosi/sensors/imu") && text.contains("sensor_msgs/msg/JointState"));
    assert!(text.contains("expected sensor_msgs/msg/Imu"), "{text}");
    // Not an MCAP at all, or nothing.
    for bytes in [&b"hello, world"[..], b""] {
        for recovering in [false, true] {
            let err = open_bytes(bytes, recovering).unwrap_err();
            assert!(matches!(err, BagError::NotMcap { .. }), "{err}");
        }
    }
    // No file.
    let err = Bag::open(dir.path().join("none.mcap")).unwrap_err();
    assert!(matches!(err, BagError::Io { .. }), "{err}");
    // A folder opens as a file on Linux, but cannot be mapped ("No such device"): named.
    for recovering in [false, true] {
        let err = if recovering {
            Bag::open_recovering(dir.path())
        } else {
            Bag::open(dir.path())
        }
        .unwrap_err();
        assert!(matches!(err, BagError::Io { .. }), "{err}");
        assert!(err.to_string().ends_with(": a folder, not a bag"), "{err}");
    }
}

/// Per topic, the log times of its messages as a full read finds them, sorted.
fn times_read(bag: &Bag) -> BTreeMap<String, Vec<u64>> {
    let mut times: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for msg in bag.messages() {
        let msg = msg.unwrap();
        times
            .entry(msg.channel.topic.clone())
            .or_default()
            .push(msg.log_time);
    }
    times.values_mut().for_each(|t| t.sort_unstable());
    times
}

/// The messages and the metadata of `bag` written again by the MCAP crate with `options`.
fn rewritten(bag: &Bag, options: mcap::WriteOptions) -> Bag {
    let mut file = std::io::Cursor::new(Vec::new());
    let mut writer = options.create(&mut file).unwrap();
    let mut ids = BTreeMap::new();
    for msg in bag.messages() {
        let msg = msg.unwrap();
        let c = &msg.channel;
        let id = *ids.entry(c.topic.clone()).or_insert_with(|| {
            let schema = writer
                .add_schema(&c.schema_name, &c.schema_encoding, c.schema_text.as_bytes())
                .unwrap();
            writer
                .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                .unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: msg.sequence,
            log_time: msg.log_time,
            publish_time: msg.publish_time,
        };
        writer.write_to_known_channel(&header, &msg.data).unwrap();
    }
    for (name, metadata) in bag.info().unwrap().metadata {
        let metadata = mcap::records::Metadata { name, metadata };
        writer.write_metadata(&metadata).unwrap();
    }
    writer.finish().unwrap();
    drop(writer);
    open_bytes(&file.into_inner(), false).unwrap()
}

#[test]
fn the_index_holds_what_a_full_read_finds() {
    let (_dir, path) = bag_file(40, BIG);
    let bag = Bag::open(&path).unwrap();
    let info = bag.info().unwrap();
    let index = bag
        .index()
        .unwrap()
        .expect("a bag of this crate has an index");
    assert!(index.chunks >= 3, "several chunks: {}", index.chunks);
    assert_eq!(index.chunks, info.chunks);
    assert_eq!(index.metadata, info.metadata);
    let indexed: BTreeMap<String, Vec<u64>> = index
        .channels
        .iter()
        .map(|c| (c.channel.topic.clone(), c.log_times.clone()))
        .collect();
    assert_eq!(indexed, times_read(&bag));
    // The channels are those the messages carry (types, encodings, QoS).
    let first = bag.messages().next().unwrap().unwrap();
    let same = index
        .channels
        .iter()
        .find(|c| c.channel.topic == first.channel.topic);
    assert_eq!(*same.unwrap().channel, *first.channel);
}

#[test]
fn a_bag_without_a_complete_index_has_none() {
    let (_dir, path) = bag_file(40, BIG);
    let bag = Bag::open(&path).unwrap();
    // Unfinished: no summary.
    let bytes = std::fs::read(&path).unwrap();
    let cut = open_bytes(&bytes[..bytes.len() / 2], true).unwrap();
    assert_eq!(cut.index().unwrap(), None);
    // Messages outside chunks: the statistics count messages no message index lists.
    let unchunked = rewritten(&bag, mcap::WriteOptions::new().use_chunks(false));
    assert_eq!(times_read(&unchunked), times_read(&bag));
    assert_eq!(unchunked.index().unwrap(), None);
    // Chunked but without message indexes, or without statistics.
    for options in [
        mcap::WriteOptions::new().emit_message_indexes(false),
        mcap::WriteOptions::new().emit_statistics(false),
        mcap::WriteOptions::new().emit_summary_records(false),
    ] {
        assert_eq!(rewritten(&bag, options).index().unwrap(), None);
    }
    // Written again whole by the MCAP crate: the same index.
    let again = rewritten(&bag, mcap::WriteOptions::new());
    let (a, b) = (
        again.index().unwrap().unwrap(),
        bag.index().unwrap().unwrap(),
    );
    let times = |i: &rosi_bag::BagIndex| -> Vec<Vec<u64>> {
        i.channels.iter().map(|c| c.log_times.clone()).collect()
    };
    assert_eq!(times(&a), times(&b));
    assert_eq!(a.metadata, b.metadata);
}

#[test]
fn a_damaged_index_is_named() {
    let (_dir, path) = bag_file(40, BIG);
    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let (&channel, &at) = summary.chunk_indexes[1]
        .message_index_offsets
        .iter()
        .next()
        .unwrap();
    let named = |bytes: &[u8], reason: &str| {
        let err = open_bytes(bytes, false).unwrap().index().unwrap_err();
        match &err {
            BagError::Corrupted { what, offset, .. } => {
                assert_eq!(*what, "message index");
                assert_eq!(*offset, at, "channel {channel}");
                assert!(err.to_string().contains(reason), "{err}");
            }
            other => panic!("expected a corrupted message index, got {other}"),
        }
    };
    // The first entry's log time (after the record's opcode and length, the channel id and
    // the entries' byte count) past every message of its chunk, then before them.
    let first_time = at as usize + 9 + 2 + 4;
    let mut late = bytes.clone();
    late[first_time..first_time + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    named(&late, "outside its chunk's messages");
    let start = summary.chunk_indexes[1].message_start_time;
    let mut early = bytes.clone();
    early[first_time..first_time + 8].copy_from_slice(&(start - 1).to_le_bytes());
    named(&early, "outside its chunk's messages");
    bytes[at as usize] = mcap::records::op::MESSAGE;
    named(&bytes, "opcode");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    /// Flipped bytes, cuts and overwritten lengths anywhere in a bag: every reader path
    /// returns an error or data, never panics.
    #[test]
    fn mutated_files_never_panic(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        cut in proptest::option::of(any::<prop::sample::Index>()),
        length in proptest::option::of((any::<prop::sample::Index>(), any::<u64>())),
    ) {
        let mut bytes = SMALL_BAG.with(|b| b.clone());
        for (at, value) in flips {
            let i = at.index(bytes.len());
            bytes[i] ^= value;
        }
        if let Some((at, value)) = length {
            let i = at.index(bytes.len().saturating_sub(8));
            bytes[i..i + 8].copy_from_slice(&value.to_le_bytes());
        }
        if let Some(at) = cut {
            bytes.truncate(at.index(bytes.len()));
        }
        for recovering in [false, true] {
            if let Ok(bag) = open_bytes(&bytes, recovering) {
                let _ = read_everything(&bag);
                let _ = bag.info();
                let _ = bag.index();
            }
        }
    }
}

thread_local! {
    /// A small bag of every topic (2 messages each, clouds of 10 points so that mutations land in
    /// every kind of record), the seed of the mutations.
    static SMALL_BAG: Vec<u8> = {
        let (_dir, path) = bag_file(2, 10);
        std::fs::read(path).unwrap()
    };
}

/// A foreign bag's scan of more beams than a bus scan holds (a SICK microScan3: 2751, 0.1 deg
/// apart) is read as every other beam at twice the increment, each at its own angle; the
/// exact angles of a bag of this crate's metadata did not undo the thinning.
#[test]
fn a_scan_larger_than_a_bus_scan_is_read_thinned_at_its_own_angles() {
    let increment = 0.1f32.to_radians();
    let ros = rosi_driver::msg::sensor_msgs::LaserScan {
        angle_min: -2.4,
        angle_increment: increment,
        range_max: 40.0,
        ranges: (0..2751).map(|i| i as f32).collect(),
        ..Default::default()
    };
    let mut out = LaserScan::default();
    LaserScan::fill_from_ros(&ros, &BTreeMap::new(), &mut out).unwrap();
    assert_eq!(out.ranges().len(), 1376);
    for (k, &beam) in out.ranges().iter().enumerate() {
        // The range is the beam's index in the scan.
        let expected = f64::from(-2.4f32) + f64::from(beam) * f64::from(increment);
        assert!((out.angle(k) - expected).abs() < 1e-12, "beam {beam}");
    }
}
