//! rosbag2's SQLite storage (`.db3`, the default of `ros2 bag record` before Iron) into MCAP.
//!
//! A Humble robot's `ros2 bag record` writes a folder of `NAME_0.db3`, `NAME_1.db3`, ...
//! (split by size or duration) and a `metadata.yaml`. [`import_sqlite`] reads one such file or
//! the `.db3` files of such a folder, in the order of their split number, and writes every
//! message into a finished MCAP bag as rosbag2's MCAP storage would: each topic a channel
//! with its type as its `ros2msg` schema, `cdr` messages, its `offered_qos_profiles`, and
//! each message's receive time (rosbag2's `timestamp`) as its log and publish time; messages
//! numbered from 1 per topic; a message compressed on its own (`--compression-mode message`,
//! zstd) is decompressed. The schema text is the bag's own where it has one (the
//! `message_definitions` table of storage version 8 and later), else this crate's definition
//! of the type where it knows it, else empty: `rosi-cli replay` and this crate's reader go by
//! the type's name.

use crate::convert::{BagTopic, ChannelMetadata};
use crate::error::BagError;
use crate::reader::{BagMessage, ChannelInfo};
use crate::writer::{BagWriter, QOS_KEY, TopicCounts};
use rosi_driver::msg::RosMessage;
use rosi_driver::msg::rosi_interfaces::RosiJointArray;
use rusqlite::{Connection, OpenFlags};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The `.db3` files of `input` (one file, or a folder's), in the order rosbag2 split them.
fn db3_files(input: &Path) -> Result<Vec<PathBuf>, BagError> {
    let bad = |reason: String| BagError::Rosbag2 {
        path: input.to_path_buf(),
        reason,
    };
    if !input.is_dir() {
        return Ok(vec![input.to_path_buf()]);
    }
    let entries = std::fs::read_dir(input).map_err(|e| bad(format!("cannot list: {e}")))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| bad(format!("cannot list: {e}")))?.path();
        if path.extension().is_some_and(|e| e == "db3") {
            files.push(path);
        }
    }
    if files.is_empty() {
        let compressed = std::fs::read_dir(input)
            .map_err(|e| bad(format!("cannot list: {e}")))?
            .filter_map(Result::ok)
            .any(|e| e.path().to_string_lossy().ends_with(".db3.zstd"));
        return Err(bad(if compressed {
            "its .db3 files are compressed whole (`--compression-mode file`): decompress \
             them with `zstd -d` first"
                .into()
        } else {
            "a folder without .db3 files".into()
        }));
    }
    // `NAME_<k>.db3`: by k, then by name.
    let split = |path: &PathBuf| {
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let k = stem
            .rsplit_once('_')
            .and_then(|(_, k)| k.parse::<u64>().ok());
        (k, path.clone())
    };
    files.sort_by_key(split);
    Ok(files)
}

/// The zstd frame's magic number, little endian: rosbag2's `--compression-mode message` stores
/// each message so, where a CDR message begins with its encapsulation header.
const ZSTD_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];

/// The CDR message of a stored `data`, decompressed if rosbag2 compressed it.
fn payload(data: Vec<u8>) -> std::io::Result<Vec<u8>> {
    if data.starts_with(&ZSTD_MAGIC) {
        zstd::decode_all(data.as_slice())
    } else {
        Ok(data)
    }
}

/// This crate's definition (its `.msg` text with its dependencies) of the ROS 2 type `name`.
fn known_definition(name: &str) -> Option<String> {
    let definitions = [
        <rosi_bus::Clock as BagTopic>::Ros::DEFINITION,
        <rosi_bus::JointState as BagTopic>::Ros::DEFINITION,
        <rosi_bus::Imu as BagTopic>::Ros::DEFINITION,
        <rosi_bus::PointCloud as BagTopic>::Ros::DEFINITION,
        <rosi_bus::LaserScan as BagTopic>::Ros::DEFINITION,
        <rosi_bus::GroundTruth as BagTopic>::Ros::DEFINITION,
        <rosi_bus::Odometry as BagTopic>::Ros::DEFINITION,
        <rosi_bus::ControllerStatus as BagTopic>::Ros::DEFINITION,
        RosiJointArray::DEFINITION,
    ];
    definitions
        .into_iter()
        .find(|d| d.full_name() == name)
        .map(|d| d.schema_text())
}

/// One `.db3` file, open read-only.
struct Db3 {
    path: PathBuf,
    connection: Connection,
}

impl Db3 {
    fn open(path: &Path) -> Result<Self, BagError> {
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let connection =
            Connection::open_with_flags(path, flags).map_err(|e| BagError::Rosbag2 {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            connection,
        })
    }

    fn error(&self, what: &str, e: impl std::fmt::Display) -> BagError {
        BagError::Rosbag2 {
            path: self.path.clone(),
            reason: format!("{what}: {e}"),
        }
    }

    /// Whether the file has the table `name`.
    fn has_table(&self, name: &str) -> Result<bool, BagError> {
        self.connection
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                [name],
                |row| row.get::<_, i64>(0),
            )
            .map(|n| n > 0)
            .map_err(|e| self.error("not a rosbag2 SQLite bag", e))
    }

    /// The bag's own definitions (`message_definitions`, storage version 8 and later) of the
    /// types in `ros2msg`, by type name.
    fn definitions(&self) -> Result<BTreeMap<String, String>, BagError> {
        if !self.has_table("message_definitions")? {
            return Ok(BTreeMap::new());
        }
        let mut statement = self
            .connection
            .prepare(
                "SELECT topic_type, encoded_message_definition FROM message_definitions \
                 WHERE encoding = 'ros2msg'",
            )
            .map_err(|e| self.error("message_definitions", e))?;
        let rows = statement
            .query_map([], |row| Ok((row.get(0)?, row.get(1)?)))
            .map_err(|e| self.error("message_definitions", e))?;
        rows.collect::<Result<_, _>>()
            .map_err(|e| self.error("message_definitions", e))
    }

    /// The topics, by their id in this file: each one's channel.
    fn channels(&self) -> Result<BTreeMap<i64, Arc<ChannelInfo>>, BagError> {
        if !self.has_table("topics")? || !self.has_table("messages")? {
            return Err(self.error(
                "not a rosbag2 SQLite bag",
                "it has no `topics` and `messages` tables",
            ));
        }
        let definitions = self.definitions()?;
        let columns: Vec<String> = {
            let statement = self
                .connection
                .prepare("SELECT * FROM topics LIMIT 0")
                .map_err(|e| self.error("topics", e))?;
            statement.column_names().map(str::to_owned).collect()
        };
        // rosbag2 before Foxy has no QoS column.
        let qos = if columns.iter().any(|c| c == "offered_qos_profiles") {
            "offered_qos_profiles"
        } else {
            "''"
        };
        let mut statement = self
            .connection
            .prepare(&format!(
                "SELECT id, name, type, serialization_format, {qos} FROM topics"
            ))
            .map_err(|e| self.error("topics", e))?;
        let rows = statement
            .query_map([], |row| {
                Ok((
                    row.get::<_, i64>(0)?,
                    row.get::<_, String>(1)?,
                    row.get::<_, String>(2)?,
                    row.get::<_, String>(3)?,
                    row.get::<_, String>(4)?,
                ))
            })
            .map_err(|e| self.error("topics", e))?;
        let mut channels = BTreeMap::new();
        for row in rows {
            let (id, topic, type_name, format, qos) = row.map_err(|e| self.error("topics", e))?;
            if format != "cdr" {
                return Err(self.error(
                    &format!("topic {topic}"),
                    format!("its messages are {format:?}, not CDR"),
                ));
            }
            let schema_text = definitions
                .get(&type_name)
                .cloned()
                .or_else(|| known_definition(&type_name))
                .unwrap_or_default();
            let mut metadata = ChannelMetadata::new();
            if !qos.is_empty() {
                metadata.insert(QOS_KEY.to_owned(), qos);
            }
            let channel = ChannelInfo {
                topic,
                schema_name: type_name,
                schema_encoding: "ros2msg".to_owned(),
                schema_text,
                message_encoding: "cdr".to_owned(),
                metadata,
            };
            channels.insert(id, Arc::new(channel));
        }
        Ok(channels)
    }
}

/// Writes every message of the rosbag2 SQLite bag `input` (a `.db3` file, or a folder of them)
/// into the new MCAP bag `output` ([module docs](self)); returns the messages per topic. An
/// `output` that exists is refused ([`BagError::Exists`]); where the import fails, the `output`
/// it began is removed.
pub fn import_sqlite(input: &Path, output: &Path) -> Result<TopicCounts, BagError> {
    let files = db3_files(input)?;
    let writer = BagWriter::create(output)?;
    let imported = write_all(&files, writer);
    if imported.is_err() {
        // Not a bag to keep: it was created here, and holds only part of the messages.
        let _ = std::fs::remove_file(output);
    }
    imported
}

/// Writes the messages of `files` with `writer`, and finishes it.
fn write_all(files: &[PathBuf], mut writer: BagWriter) -> Result<TopicCounts, BagError> {
    // Each topic's channel of the first file that has it, and its messages so far.
    let mut channels: BTreeMap<String, (Arc<ChannelInfo>, u32)> = BTreeMap::new();
    for path in files {
        let db3 = Db3::open(path)?;
        let mut ids = BTreeMap::new();
        for (id, channel) in db3.channels()? {
            let known = channels
                .entry(channel.topic.clone())
                .or_insert_with(|| (Arc::clone(&channel), 0));
            if known.0.schema_name != channel.schema_name {
                return Err(db3.error(
                    &format!("topic {}", channel.topic),
                    format!(
                        "of type {}, where an earlier file has {}",
                        channel.schema_name, known.0.schema_name
                    ),
                ));
            }
            ids.insert(id, channel.topic.clone());
        }
        let mut statement = db3
            .connection
            .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
            .map_err(|e| db3.error("messages", e))?;
        let mut rows = statement.query([]).map_err(|e| db3.error("messages", e))?;
        while let Some(row) = rows.next().map_err(|e| db3.error("messages", e))? {
            let read = |e| db3.error("messages", e);
            let topic_id: i64 = row.get(0).map_err(read)?;
            let timestamp: i64 = row.get(1).map_err(read)?;
            let data = payload(row.get(2).map_err(read)?).map_err(|e| {
                db3.error(
                    "messages",
                    format!("a zstd message that does not decompress: {e}"),
                )
            })?;
            let (channel, count) = ids
                .get(&topic_id)
                .and_then(|topic| channels.get_mut(topic))
                .ok_or_else(|| {
                    db3.error(
                        "messages",
                        format!("a message of topic id {topic_id}, not in topics"),
                    )
                })?;
            let log_time = u64::try_from(timestamp).map_err(|_| {
                db3.error(
                    &format!("topic {}", channel.topic),
                    format!("a message received at {timestamp} ns, before 1970"),
                )
            })?;
            *count += 1;
            writer.write_message(&BagMessage {
                channel: Arc::clone(channel),
                sequence: *count,
                log_time,
                publish_time: log_time,
                data,
            })?;
        }
    }
    writer.finish()
}
