//! Reading a bag: every record is checked, and whatever is wrong is named (the file, the
//! chunk and its byte offset, the topic).
//!
//! [`Bag::open`] requires a finished file (footer and end magic). [`Bag::open_recovering`]
//! reads an unfinished one (a crash, a kill) up to the end of its last complete record: with
//! chunked writing, every message of every chunk that was written whole.

use crate::convert::{BagTopic, ChannelMetadata};
use crate::error::BagError;
use mcap::records::{self, Record, op};
use rosi_driver::msg::{RosMessage, decode};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The MCAP magic, at the start and at the end of a finished file.
pub(crate) const MAGIC: &[u8] = mcap::MAGIC;
/// The largest uncompressed chunk this reader accepts, bytes (rosbag2 writes chunks of
/// 768 KiB, this crate of 1 MiB); a larger size is taken for damage rather than allocated.
pub const MAX_CHUNK_SIZE: u64 = 256 * 1024 * 1024;
/// Opcode and length that precede every record body, bytes.
pub(crate) const RECORD_PREFIX: usize = 9;

/// A topic of the bag as its channel record describes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The topic, for example `/rosi/sensors/imu`.
    pub topic: String,
    /// The schema name, the ROS 2 type (for example `sensor_msgs/msg/Imu`); empty if none.
    pub schema_name: String,
    /// The schema encoding (`ros2msg` for ROS 2).
    pub schema_encoding: String,
    /// The schema text.
    pub schema_text: String,
    /// The message encoding (`cdr` for ROS 2).
    pub message_encoding: String,
    /// The channel metadata (QoS, ...).
    pub metadata: ChannelMetadata,
}

/// One message of the bag.
#[derive(Debug, Clone)]
pub struct BagMessage {
    /// Its channel.
    pub channel: Arc<ChannelInfo>,
    /// The MCAP sequence number (the bus sequence number for bags of this crate).
    pub sequence: u32,
    /// When it was logged, ns (the bus stamp for bags of this crate).
    pub log_time: u64,
    /// When it was published, ns.
    pub publish_time: u64,
    /// The CDR payload.
    pub data: Vec<u8>,
}

impl BagMessage {
    /// Whether this is a message of `T`'s topic.
    pub fn is<T: BagTopic>(&self) -> bool {
        self.channel.topic == T::ROS_TOPIC
    }

    /// Decodes the ROS 2 message of this topic into the bus message `out` (every field is
    /// written). The channel must carry `T::Ros` in `ros2msg`/`cdr`, else it is
    /// [`BagError::UnknownSchema`].
    pub fn decode_into<T: BagTopic>(&self, out: &mut T) -> Result<(), BagError> {
        check_channel::<T::Ros>(&self.channel)?;
        let ros: T::Ros = decode(&self.data).map_err(|source| BagError::Decode {
            topic: self.channel.topic.clone(),
            sequence: self.sequence,
            source,
        })?;
        T::fill_from_ros(&ros, &self.channel.metadata, out).map_err(|source| BagError::Convert {
            topic: self.channel.topic.clone(),
            sequence: self.sequence,
            source,
        })
    }

    /// Decodes the bus message of a topic whose type is small enough for the stack.
    pub fn decode<T: BagTopic + Default>(&self) -> Result<T, BagError> {
        let mut out = T::default();
        self.decode_into(&mut out)?;
        Ok(out)
    }
}

/// `Ok` if `channel` carries `R` in `ros2msg` schemas and `cdr` messages.
pub fn check_channel<R: RosMessage>(channel: &ChannelInfo) -> Result<(), BagError> {
    let expected = R::DEFINITION.full_name();
    if channel.schema_name == expected
        && channel.schema_encoding == "ros2msg"
        && channel.message_encoding == "cdr"
    {
        Ok(())
    } else {
        Err(BagError::UnknownSchema {
            topic: channel.topic.clone(),
            schema: channel.schema_name.clone(),
            schema_encoding: channel.schema_encoding.clone(),
            message_encoding: channel.message_encoding.clone(),
            expected,
        })
    }
}

/// An open bag. A file is memory-mapped, not read into a buffer: a bag of a long run (the
/// simulated VLP-16 alone logs about 6.4 GB an hour, compressed) is paged in as it is read,
/// as the kernel's page cache, which it can drop again under memory pressure.
#[derive(Debug)]
pub struct Bag {
    path: PathBuf,
    bytes: Storage,
    complete: bool,
}

/// The bytes of a bag: a file mapped read-only, or a buffer given by the caller.
#[derive(Debug)]
enum Storage {
    Mapped(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl Storage {
    fn as_slice(&self) -> &[u8] {
        match self {
            Self::Mapped(map) => map,
            Self::Owned(bytes) => bytes,
        }
    }
}

impl Bag {
    /// Opens a finished bag; an unfinished (truncated) one is [`BagError::Truncated`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let bag = Self::read(path.as_ref())?;
        if !bag.complete {
            return Err(BagError::Truncated {
                size: bag.size(),
                path: bag.path,
            });
        }
        Ok(bag)
    }

    /// Opens a bag that may be unfinished: its messages end with the last complete record.
    pub fn open_recovering(path: impl AsRef<Path>) -> Result<Self, BagError> {
        Self::read(path.as_ref())
    }

    /// A bag from bytes in memory; `path` names it in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: PathBuf, recovering: bool) -> Result<Self, BagError> {
        Self::from_storage(Storage::Owned(bytes), path, recovering)
    }

    fn from_storage(bytes: Storage, path: PathBuf, recovering: bool) -> Result<Self, BagError> {
        let slice = bytes.as_slice();
        if !slice.starts_with(MAGIC) {
            if slice.starts_with(b"SQLite format 3\0") {
                return Err(BagError::Sqlite { path });
            }
            return Err(BagError::NotMcap { path });
        }
        let complete = slice.len() >= 2 * MAGIC.len() + RECORD_PREFIX && slice.ends_with(MAGIC);
        if !complete && !recovering {
            return Err(BagError::Truncated {
                path,
                size: slice.len() as u64,
            });
        }
        Ok(Self {
            path,
            bytes,
            complete,
        })
    }

    fn read(path: &Path) -> Result<Self, BagError> {
        let io = |source| BagError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let metadata = file.metadata().map_err(io)?;
        // A directory opens, but cannot be mapped ("No such device").
        if !metadata.is_file() {
            return Err(io(std::io::Error::other(
                if path.join("metadata.yaml").is_file() {
                    "a rosbag2 folder, not a bag: give its .mcap file, or `rosi-cli bag import` \
                 the folder of .db3 files"
                } else if metadata.is_dir() {
                    "a folder, not a bag"
                } else {
                    "not a regular file"
                },
            )));
        }
        let bytes = if metadata.len() == 0 {
            // Nothing to map (mapping zero bytes is an error on some systems).
            Storage::Owned(Vec::new())
        } else {
            // SAFETY: the map is read-only and only read through `&[u8]`. The one hazard is
            // another process truncating the file while it is mapped (reads past the new end
            // fault); a bag is only ever appended to while it is recorded, and the map keeps
            // the length the file had when it was opened.
            Storage::Mapped(unsafe { memmap2::Mmap::map(&file) }.map_err(io)?)
        };
        Self::from_storage(bytes, path.to_path_buf(), true)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the file was finished (footer and end magic present).
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The size of the file, bytes.
    pub fn size(&self) -> u64 {
        self.bytes.as_slice().len() as u64
    }

    /// The file's bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        self.bytes.as_slice()
    }

    /// The messages in file order, each chunk checked (CRC, decompression, records) as it is
    /// reached. An error ends the iteration.
    pub fn messages(&self) -> Messages<'_> {
        Messages {
            path: &self.path,
            buf: self.bytes.as_slice(),
            pos: MAGIC.len(),
            chunk: 0,
            pending: VecDeque::new(),
            schemas: HashMap::new(),
            channels: HashMap::new(),
            metadata: Vec::new(),
            strict: self.complete,
            done: false,
        }
    }

    /// Reads the whole bag: topics, types, counts, times, metadata records.
    pub fn info(&self) -> Result<BagInfo, BagError> {
        let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
        let mut messages = self.messages();
        for msg in messages.by_ref() {
            let msg = msg?;
            let entry = topics
                .entry(msg.channel.topic.clone())
                .or_insert_with(|| TopicInfo {
                    topic: msg.channel.topic.clone(),
                    type_name: msg.channel.schema_name.clone(),
                    count: 0,
                    first_ns: msg.log_time,
                    last_ns: msg.log_time,
                });
            entry.count += 1;
            entry.first_ns = entry.first_ns.min(msg.log_time);
            entry.last_ns = entry.last_ns.max(msg.log_time);
        }
        Ok(BagInfo {
            path: self.path.clone(),
            size: self.size(),
            complete: self.complete,
            chunks: messages.chunk,
            topics: topics.into_values().collect(),
            metadata: messages.metadata,
        })
    }
}

/// A topic's summary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic.
    pub topic: String,
    /// Its ROS 2 type (the schema name).
    pub type_name: String,
    /// Messages.
    pub count: u64,
    /// Log time of the first message, ns.
    pub first_ns: u64,
    /// Log time of the last message, ns.
    pub last_ns: u64,
}

/// What a bag holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagInfo {
    /// The file.
    pub path: PathBuf,
    /// Its size, bytes.
    pub size: u64,
    /// Whether it was finished.
    pub complete: bool,
    /// Chunks read.
    pub chunks: usize,
    /// The topics, by name.
    pub topics: Vec<TopicInfo>,
    /// The metadata records: name and key/value pairs.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

impl BagInfo {
    /// Messages in all.
    pub fn messages(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// Log times of the first and the last message, ns (`None` for an empty bag).
    pub fn span_ns(&self) -> Option<(u64, u64)> {
        let first = self.topics.iter().map(|t| t.first_ns).min()?;
        let last = self.topics.iter().map(|t| t.last_ns).max()?;
        Some((first, last))
    }

    /// The topic `name`, if present.
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.topic == name)
    }

    /// The metadata record `name`, if present.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }
}

impl std::fmt::Display for BagInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "file      {}", self.path.display())?;
        writeln!(
            f,
            "size      {} bytes, {} chunks{}",
            self.size,
            self.chunks,
            if self.complete {
                ""
            } else {
                " (UNFINISHED: read up to the last complete chunk)"
            }
        )?;
        match self.span_ns() {
            Some((a, b)) => writeln!(
                f,
                "duration  {:.3} s ({:.3} s .. {:.3} s)",
                (b - a) as f64 * 1e-9,
                a as f64 * 1e-9,
                b as f64 * 1e-9
            )?,
            None => writeln!(f, "duration  - (no messages)")?,
        }
        writeln!(f, "messages  {}", self.messages())?;
        let width = self.topics.iter().map(|t| t.topic.len()).max().unwrap_or(0);
        for t in &self.topics {
            writeln!(f, "  {:width$}  {:>7}  {}", t.topic, t.count, t.type_name)?;
        }
        for (name, map) in &self.metadata {
            writeln!(f, "metadata  {name}")?;
            for (k, v) in map {
                match v.lines().count() {
                    0 | 1 => writeln!(f, "  {k} = {v}")?,
                    n => writeln!(f, "  {k} = ({n} lines)")?,
                }
            }
        }
        Ok(())
    }
}

/// A schema record as read.
#[derive(Debug)]
struct SchemaRec {
    name: String,
    encoding: String,
    text: String,
}

/// The messages of a bag in file order ([`Bag::messages`]).
#[derive(Debug)]
pub struct Messages<'a> {
    path: &'a Path,
    buf: &'a [u8],
    pos: usize,
    chunk: usize,
    pending: VecDeque<BagMessage>,
    schemas: HashMap<u16, SchemaRec>,
    channels: HashMap<u16, Arc<ChannelInfo>>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    strict: bool,
    done: bool,
}

/// Runs `f`, turning a panic of the MCAP parser on malformed bytes into an error message.
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|_| Err("malformed record (the MCAP parser gave up)".to_owned()))
}

/// The record at `pos` of `buf`: its opcode and body; `None` if `buf` ends inside it.
pub(crate) fn record_at(buf: &[u8], pos: usize) -> Option<(u8, &[u8])> {
    let prefix = buf.get(pos..pos.checked_add(RECORD_PREFIX)?)?;
    let mut len = [0u8; 8];
    len.copy_from_slice(&prefix[1..]);
    let start = pos + RECORD_PREFIX;
    let end = start.checked_add(usize::try_from(u64::from_le_bytes(len)).ok()?)?;
    Some((prefix[0], buf.get(start..end)?))
}

/// Parses a record body.
pub(crate) fn parse(opcode: u8, body: &[u8]) -> Result<Record<'static>, String> {
    guarded(|| {
        mcap::parse_record(opcode, body)
            .map(Record::into_owned)
            .map_err(|e| e.to_string())
    })
}

/// The records of a chunk record body, decompressed and checked (size, CRC) here rather than
/// by the MCAP crate, so that a damaged size is an error, not an allocation.
fn chunk_records(body: &[u8]) -> Result<Vec<(u8, Record<'static>)>, String> {
    let Record::Chunk { header, data } =
        guarded(|| mcap::parse_record(op::CHUNK, body).map_err(|e| e.to_string()))?
    else {
        return Err("not a chunk".to_owned());
    };
    let size = header.uncompressed_size;
    if size > MAX_CHUNK_SIZE {
        return Err(format!(
            "declares {size} bytes uncompressed, more than the {MAX_CHUNK_SIZE} this reader \
             accepts"
        ));
    }
    let plain = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => zstd::bulk::decompress(&data, size as usize).map_err(|e| format!("zstd: {e}"))?,
        other => return Err(format!("unsupported compression {other:?} (zstd or none)")),
    };
    if plain.len() as u64 != size {
        return Err(format!(
            "{} bytes uncompressed, the chunk declares {size}",
            plain.len()
        ));
    }
    if header.uncompressed_crc != 0 && crc32fast::hash(&plain) != header.uncompressed_crc {
        return Err("CRC mismatch".to_owned());
    }
    let mut records = Vec::new();
    let mut pos = 0;
    while pos < plain.len() {
        let (opcode, body) = record_at(&plain, pos)
            .ok_or_else(|| format!("record at byte {pos} of the chunk runs past its end"))?;
        pos += RECORD_PREFIX + body.len();
        if matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
            records.push((opcode, parse(opcode, body)?));
        }
    }
    Ok(records)
}

impl Messages<'_> {
    /// The metadata records read so far (all of them once the iteration ended).
    pub fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
        &self.metadata
    }

    /// The channel `id` as defined so far.
    pub(crate) fn channel(&self, id: u16) -> Option<&Arc<ChannelInfo>> {
        self.channels.get(&id)
    }

    fn corrupted(&self, what: &'static str, offset: usize, reason: String) -> BagError {
        BagError::Corrupted {
            path: self.path.to_path_buf(),
            what,
            offset: offset as u64,
            reason,
        }
    }

    /// Handles one schema, channel or message record (top level, inside a chunk, or in the
    /// summary); other records are ignored.
    pub(crate) fn take(&mut self, record: Record<'_>) -> Result<(), String> {
        match record {
            Record::Schema { header, data } => {
                if header.id == 0 {
                    return Err("schema with id 0".to_owned());
                }
                let text = String::from_utf8_lossy(&data).into_owned();
                self.schemas.insert(
                    header.id,
                    SchemaRec {
                        name: header.name,
                        encoding: header.encoding,
                        text,
                    },
                );
            }
            Record::Channel(channel) => {
                let schema = match channel.schema_id {
                    0 => None,
                    id => Some(self.schemas.get(&id).ok_or_else(|| {
                        format!(
                            "channel {} refers to schema {id}, which was not defined before it",
                            channel.topic
                        )
                    })?),
                };
                let info = ChannelInfo {
                    schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
                    schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
                    schema_text: schema.map(|s| s.text.clone()).unwrap_or_default(),
                    topic: channel.topic,
                    message_encoding: channel.message_encoding,
                    metadata: channel.metadata,
                };
                self.channels.insert(channel.id, Arc::new(info));
            }
            Record::Message { header, data } => {
                let channel = self.channels.get(&header.channel_id).ok_or_else(|| {
                    format!(
                        "message {} on channel {}, which was not defined before it",
                        header.sequence, header.channel_id
                    )
                })?;
                self.pending.push_back(BagMessage {
                    channel: Arc::clone(channel),
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data: data.into_owned(),
                });
            }
            _ => {}
        }
        Ok(())
    }

    /// Reads the next top-level record; `Ok(false)` at the end of the data section.
    fn advance(&mut self) -> Result<bool, BagError> {
        let start = self.pos;
        let Some((opcode, body)) = record_at(self.buf, start) else {
            return if self.strict {
                Err(BagError::TruncatedRecord {
                    path: self.path.to_path_buf(),
                    offset: start as u64,
                })
            } else {
                Ok(false)
            };
        };
        self.pos = start + RECORD_PREFIX + body.len();
        match opcode {
            op::FOOTER | op::DATA_END => Ok(false),
            op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                let record = parse(opcode, body)
                    .and_then(|record| self.take(record))
                    .map_err(|reason| self.corrupted("record", start, reason));
                record.map(|()| true)
            }
            op::CHUNK => {
                let index = self.chunk;
                self.chunk += 1;
                chunk_records(body)
                    .and_then(|records| {
                        records
                            .into_iter()
                            .try_for_each(|(_, record)| self.take(record))
                    })
                    .map_err(|reason| BagError::CorruptedChunk {
                        path: self.path.to_path_buf(),
                        index,
                        offset: start as u64,
                        reason,
                    })?;
                Ok(true)
            }
            op::METADATA => {
                let record = parse(opcode, body)
                    .map_err(|reason| self.corrupted("metadata record", start, reason))?;
                if let Record::Metadata(records::Metadata { name, metadata }) = record {
                    self.metadata.push((name, metadata));
                }
                Ok(true)
            }
            // Header, message indexes, attachments, private records: not needed here.
            _ => Ok(true),
        }
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(msg) = self.pending.pop_front() {
                return Some(Ok(msg));
            }
            if self.done {
                return None;
            }
            match self.advance() {
                Ok(true) => {}
                Ok(false) => self.done = true,
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}
