//! Writing a ROS 2 bag: MCAP with profile `ros2`, CDR messages, `ros2msg` schemas, rosbag2's
//! channel metadata, zstd-compressed chunks, statistics and indexes.

use crate::convert::{BagTopic, ChannelMetadata, Qos};
use crate::error::BagError;
use crate::reader::{Bag, BagMessage};
use rosi_driver::msg::{RosMessage, encode};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// Uncompressed size at which a chunk is closed and written, bytes. A crash loses at most the
/// open chunk: about a second of the rail run without the LiDAR, one or two clouds with it.
pub const CHUNK_SIZE: u64 = 1024 * 1024;

/// The channel metadata key rosbag2 reads the QoS from.
pub const QOS_KEY: &str = "offered_qos_profiles";

/// Messages written per topic.
pub type TopicCounts = BTreeMap<String, u64>;

/// Writes ROS 2 messages into an MCAP file; each topic's schema and channel are added with its
/// first message. [`finish`](Self::finish) writes the summary; a writer that is dropped
/// unfinished finishes itself (ignoring errors), so even an unwinding panic leaves a complete
/// file.
pub struct BagWriter<W: Write + Seek = BufWriter<File>> {
    path: PathBuf,
    writer: mcap::Writer<W>,
    channels: HashMap<String, u16>,
    counts: TopicCounts,
}

impl<W: Write + Seek> core::fmt::Debug for BagWriter<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("BagWriter")
            .field("path", &self.path)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl BagWriter {
    /// Creates the bag `path`, which must not exist: a recording, or the only copy of a
    /// crashed one given to [`recover`], is never overwritten ([`BagError::Exists`]).
    pub fn create(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create_new(&path).map_err(|source| match source.kind() {
            std::io::ErrorKind::AlreadyExists => BagError::Exists { path: path.clone() },
            _ => BagError::Io {
                path: path.clone(),
                source,
            },
        })?;
        Self::new(BufWriter::new(file), path)
    }
}

impl<W: Write + Seek> BagWriter<W> {
    /// A bag written to `sink`; `path` names it in errors.
    pub fn new(sink: W, path: PathBuf) -> Result<Self, BagError> {
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("rosi-bag/", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE))
            .create(sink)
            .map_err(|source| BagError::Write {
                path: path.clone(),
                source,
            })?;
        Ok(Self {
            path,
            writer,
            channels: HashMap::new(),
            counts: TopicCounts::new(),
        })
    }

    /// Writes the bus message `msg` on its topic, logged and published at its stamp
    /// (`header.stamp_ns`, ns), with its bus sequence number.
    pub fn write<T: BagTopic>(&mut self, msg: &T) -> Result<(), BagError> {
        let header = *msg.header();
        if !self.channels.contains_key(T::ROS_TOPIC) {
            let metadata = msg.channel_metadata();
            self.add_channel::<T::Ros>(T::ROS_TOPIC, T::QOS, metadata)?;
        }
        self.write_ros(
            T::ROS_TOPIC,
            T::QOS,
            &msg.to_ros(),
            header.seq as u32,
            header.stamp_ns,
        )
    }

    /// Writes the ROS 2 message `msg` on `topic` (offered with `qos`), logged and published
    /// at `time_ns`, with MCAP sequence number `sequence`.
    pub fn write_ros<R: RosMessage>(
        &mut self,
        topic: &str,
        qos: Qos,
        msg: &R,
        sequence: u32,
        time_ns: u64,
    ) -> Result<(), BagError> {
        let channel_id = match self.channels.get(topic) {
            Some(&id) => id,
            None => self.add_channel::<R>(topic, qos, ChannelMetadata::new())?,
        };
        let data = encode(msg).map_err(|source| BagError::Encode {
            topic: topic.to_owned(),
            source,
        })?;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence,
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                &data,
            )
            .map_err(|e| self.write_error(e))?;
        *self.counts.entry(topic.to_owned()).or_default() += 1;
        Ok(())
    }

    /// Copies the message `msg` of another bag, with its channel (schema, encodings,
    /// metadata), times and sequence number.
    pub fn write_message(&mut self, msg: &BagMessage) -> Result<(), BagError> {
        let channel = &msg.channel;
        let channel_id = match self.channels.get(&channel.topic) {
            Some(&id) => id,
            None => {
                let schema = if channel.schema_name.is_empty() {
                    0
                } else {
                    self.writer
                        .add_schema(
                            &channel.schema_name,
                            &channel.schema_encoding,
                            channel.schema_text.as_bytes(),
                        )
                        .map_err(|e| self.write_error(e))?
                };
                let id = self
                    .writer
                    .add_channel(
                        schema,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )
                    .map_err(|e| self.write_error(e))?;
                self.channels.insert(channel.topic.clone(), id);
                id
            }
        };
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: msg.sequence,
                    log_time: msg.log_time,
                    publish_time: msg.publish_time,
                },
                &msg.data,
            )
            .map_err(|e| self.write_error(e))?;
        *self.counts.entry(channel.topic.clone()).or_default() += 1;
        Ok(())
    }

    /// Adds a metadata record `name` (for example the run configuration).
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), BagError> {
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: name.to_owned(),
                metadata,
            })
            .map_err(|e| self.write_error(e))
    }

    /// Messages written so far, per topic.
    pub fn counts(&self) -> &TopicCounts {
        &self.counts
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the open chunk, writes the summary (schemas, channels, statistics, chunk and
    /// metadata indexes) and the footer, flushes, and returns the counts per topic.
    pub fn finish(mut self) -> Result<TopicCounts, BagError> {
        self.writer.finish().map_err(|e| self.write_error(e))?;
        let counts = std::mem::take(&mut self.counts);
        let path = self.path.clone();
        let mut sink = self.writer.into_inner();
        sink.flush()
            .map_err(|source| BagError::Io { path, source })?;
        Ok(counts)
    }

    fn add_channel<R: RosMessage>(
        &mut self,
        topic: &str,
        qos: Qos,
        mut metadata: ChannelMetadata,
    ) -> Result<u16, BagError> {
        let definition = R::DEFINITION;
        let schema = self
            .writer
            .add_schema(
                &definition.full_name(),
                "ros2msg",
                definition.schema_text().as_bytes(),
            )
            .map_err(|e| self.write_error(e))?;
        metadata.insert(QOS_KEY.to_owned(), qos.offered_qos_profiles());
        let id = self
            .writer
            .add_channel(schema, topic, "cdr", &metadata)
            .map_err(|e| self.write_error(e))?;
        self.channels.insert(topic.to_owned(), id);
        Ok(id)
    }

    fn write_error(&self, source: mcap::McapError) -> BagError {
        BagError::Write {
            path: self.path.clone(),
            source,
        }
    }
}

/// Rewrites the messages of the bag `input`, finished or not (after a crash: every message up
/// to the last complete chunk), into a finished bag `output`, with its metadata records.
/// Returns the counts per topic and whether `input` was finished. An unfinished bag without a
/// complete chunk is refused ([`BagError::NothingToRecover`]) before `output` is made: a bag
/// of no messages would look like a recording of nothing.
pub fn recover(input: &Path, output: &Path) -> Result<(TopicCounts, bool), BagError> {
    let bag = Bag::open_recovering(input)?;
    let mut messages = bag.messages();
    let first = messages.next().transpose()?;
    if first.is_none() && !bag.is_complete() {
        return Err(BagError::NothingToRecover {
            path: input.to_owned(),
        });
    }
    let mut writer = BagWriter::create(output)?;
    for msg in first.map(Ok).into_iter().chain(messages.by_ref()) {
        writer.write_message(&msg?)?;
    }
    for (name, metadata) in messages.metadata() {
        writer.write_metadata(name, metadata.clone())?;
    }
    Ok((writer.finish()?, bag.is_complete()))
}
