//! rosbag2 SQLite bags into MCAP (`rosi_bag::rosbag2`), on bags laid out as Humble's
//! rosbag2 writes them (storage without `message_definitions`), made here with SQLite itself;
//! the `rosbags` peer's bags are imported end to end in `tests/tests/bag_replay.rs`.

#![allow(clippy::unwrap_used)]

use rosi_bag::rosbag2::import_sqlite;
use rosi_bag::{Bag, BagError, BagTopic};
use rosi_bus::Imu;
use rosi_driver::msg::RosMessage;
use rosi_driver::msg::encode;
use rusqlite::Connection;
use std::path::{Path, PathBuf};

/// Humble's tables (rosbag2 storage version 5: no type hashes, no message definitions).
const HUMBLE_TABLES: &str = "
    CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
    INSERT INTO schema VALUES (3, 'humble');
    CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
        serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
    CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
        timestamp INTEGER NOT NULL, data BLOB NOT NULL);";

/// The CDR of an IMU message stamped `ns`.
fn imu_cdr(ns: u64) -> Vec<u8> {
    let imu = Imu {
        orientation: [0.0, 0.0, 0.0, 1.0],
        ..Imu::default()
    };
    let mut ros = imu.to_ros();
    ros.header.stamp = rosi_driver::msg::builtin_interfaces::Time::from_nanos(ns);
    encode(&ros).unwrap()
}

/// A Humble `.db3` at `path` with the IMU topic (id 1) and the messages `(topic_id,
/// timestamp, data)`; `format` is the topic's serialization format.
fn db3(path: &Path, format: &str, messages: &[(i64, i64, Vec<u8>)]) -> PathBuf {
    let c = Connection::open(path).unwrap();
    c.execute_batch(HUMBLE_TABLES).unwrap();
    c.execute(
        "INSERT INTO topics VALUES (1, '/rosi/sensors/imu', 'sensor_msgs/msg/Imu', ?1, 'qos')",
        [format],
    )
    .unwrap();
    for (topic, timestamp, data) in messages {
        c.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
            rusqlite::params![topic, timestamp, data],
        )
        .unwrap();
    }
    path.to_path_buf()
}

#[test]
fn a_split_humble_bag_is_imported_in_order_with_the_types_definitions() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("run");
    std::fs::create_dir(&folder).unwrap();
    // Split in three; _10 after _2 (by number, not by name), each file by receive time.
    let at = |k: i64| (1, 1_000 + k, imu_cdr(k as u64));
    db3(&folder.join("run_10.db3"), "cdr", &[at(21), at(20)]);
    db3(&folder.join("run_0.db3"), "cdr", &[at(1), at(0)]);
    // One message compressed on its own, as `--compression-mode message` stores it.
    let zstd_at = |k: i64| {
        (
            1,
            1_000 + k,
            zstd::encode_all(&imu_cdr(k as u64)[..], 3).unwrap(),
        )
    };
    db3(&folder.join("run_2.db3"), "cdr", &[zstd_at(10)]);
    std::fs::write(
        folder.join("metadata.yaml"),
        "rosbag2_bagfile_information: {}\n",
    )
    .unwrap();
    let out = dir.path().join("run.mcap");
    let counts = import_sqlite(&folder, &out).unwrap();
    assert_eq!(counts["/rosi/sensors/imu"], 5);
    let bag = Bag::open(&out).unwrap();
    let mut seen = Vec::new();
    for msg in bag.messages() {
        let msg = msg.unwrap();
        let c = &msg.channel;
        assert_eq!(c.schema_name, "sensor_msgs/msg/Imu");
        assert_eq!(
            (c.schema_encoding.as_str(), c.message_encoding.as_str()),
            ("ros2msg", "cdr")
        );
        // Humble's bag has no definitions: the crate's own.
        assert_eq!(
            c.schema_text,
            <Imu as BagTopic>::Ros::DEFINITION.schema_text()
        );
        assert_eq!(c.metadata["offered_qos_profiles"], "qos");
        let imu: Imu = msg.decode().unwrap();
        seen.push((msg.sequence, msg.log_time, imu.header.stamp_ns));
    }
    let want: Vec<_> = [0, 1, 10, 20, 21]
        .into_iter()
        .enumerate()
        .map(|(i, k)| (i as u32 + 1, 1_000 + k, k))
        .collect();
    assert_eq!(seen, want);
    // The `.db3` given alone is one file's messages.
    let one = dir.path().join("one.mcap");
    let counts = import_sqlite(&folder.join("run_2.db3"), &one).unwrap();
    assert_eq!(counts["/rosi/sensors/imu"], 1);
}

#[test]
fn a_bag_that_cannot_be_imported_is_named_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mcap");
    let cases = [
        (
            db3(&dir.path().join("json.db3"), "json", &[(1, 0, vec![1])]),
            "topic /rosi/sensors/imu: its messages are \"json\", not CDR",
        ),
        (
            db3(&dir.path().join("old.db3"), "cdr", &[(1, -5, imu_cdr(0))]),
            "a message received at -5 ns, before 1970",
        ),
        (
            db3(&dir.path().join("orphan.db3"), "cdr", &[(7, 0, imu_cdr(0))]),
            "a message of topic id 7, not in topics",
        ),
    ];
    for (input, says) in cases {
        let err = import_sqlite(&input, &out).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, BagError::Rosbag2 { .. }), "{err:?}");
        assert!(
            text.contains(says) && text.contains(&*input.to_string_lossy()),
            "{text}"
        );
        assert!(!out.exists(), "{text}: a partial output was left");
    }
    // Not SQLite at all, and a SQLite file without rosbag2's tables.
    let text_file = dir.path().join("notes.db3");
    std::fs::write(&text_file, "not a database").unwrap();
    let empty = dir.path().join("empty.db3");
    Connection::open(&empty)
        .unwrap()
        .execute_batch("CREATE TABLE t(x);")
        .unwrap();
    for (input, says) in [
        (&text_file, "not a rosbag2 SQLite bag"),
        (&empty, "it has no `topics` and `messages` tables"),
    ] {
        let text = import_sqlite(input, &out).unwrap_err().to_string();
        assert!(text.contains(says), "{text}");
        assert!(!out.exists());
    }
    // A folder of whole-file compressed `.db3.zstd` (`--compression-mode file`).
    let zipped = dir.path().join("zipped");
    std::fs::create_dir(&zipped).unwrap();
    std::fs::write(zipped.join("run_0.db3.zstd"), [0x28, 0xb5, 0x2f, 0xfd]).unwrap();
    let text = import_sqlite(&zipped, &out).unwrap_err().to_string();
    assert!(
        text.contains("decompress them with `zstd -d` first"),
        "{text}"
    );
    // An existing output is not overwritten.
    std::fs::write(&out, "keep").unwrap();
    let input = db3(&dir.path().join("good.db3"), "cdr", &[(1, 0, imu_cdr(0))]);
    assert!(matches!(
        import_sqlite(&input, &out),
        Err(BagError::Exists { .. })
    ));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    // The MCAP reader, given the `.db3`, says what it is and what to do.
    let text = Bag::open(&input).unwrap_err().to_string();
    assert!(
        text.contains("a rosbag2 SQLite bag, not MCAP: `rosi-cli bag import"),
        "{text}"
    );
}
