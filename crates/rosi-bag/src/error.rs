//! The errors of bags: each names the file, the topic or the place in the file that is wrong.

use crate::convert::ConvertError;
use rosi_driver::msg::CdrError;
use std::path::PathBuf;
use thiserror::Error;

/// What went wrong reading or writing a bag.
#[derive(Debug, Error)]
pub enum BagError {
    /// The file could not be read, created or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A bag is to be written where a file exists already: bags are never overwritten.
    #[error("{path} exists already; a bag is never overwritten (remove it or choose another name)")]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// The file does not start with the MCAP magic.
    #[error("{path}: not an MCAP file (no MCAP magic at the start)")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file is a rosbag2 SQLite bag (`.db3`), not MCAP.
    #[error(
        "{path}: a rosbag2 SQLite bag, not MCAP: `rosi-cli bag import {path} OUT.mcap` writes \
         its messages into an MCAP bag"
    )]
    Sqlite {
        /// The file.
        path: PathBuf,
    },
    /// A rosbag2 SQLite bag could not be read.
    #[error("{path}: {reason}")]
    Rosbag2 {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The file has no footer: its writer did not finish it (a crash, a kill, a full disk).
    #[error(
        "{path}: truncated MCAP ({size} bytes, no footer and end magic): the recording was not \
         finished; `rosi-cli bag recover {path} OUT.mcap` keeps every message up to the last \
         complete chunk"
    )]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Its size, bytes.
        size: u64,
    },
    /// An unfinished bag ends before its first chunk is complete: no message can be recovered
    /// from it.
    #[error(
        "{path}: the recording stopped before its first chunk was complete, so no message can be \
         recovered (nothing written)"
    )]
    NothingToRecover {
        /// The file.
        path: PathBuf,
    },
    /// A record of the data section runs past the end of the file.
    #[error("{path}: truncated record at byte {offset} (the file ends inside it)")]
    TruncatedRecord {
        /// The file.
        path: PathBuf,
        /// Offset of the record, bytes from the start of the file.
        offset: u64,
    },
    /// A chunk whose compressed data, CRC or records are damaged.
    #[error("{path}: corrupted chunk #{index} at byte {offset}: {reason}")]
    CorruptedChunk {
        /// The file.
        path: PathBuf,
        /// The chunk's number, 0 for the first chunk of the file.
        index: usize,
        /// Offset of the chunk record, bytes.
        offset: u64,
        /// What the MCAP reader found.
        reason: String,
    },
    /// A record (outside chunks), the summary or the footer is damaged.
    #[error("{path}: corrupted {what} at byte {offset}: {reason}")]
    Corrupted {
        /// The file.
        path: PathBuf,
        /// Which part.
        what: &'static str,
        /// Offset, bytes.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A channel whose schema or encoding this crate cannot decode.
    #[error(
        "topic {topic}: unknown schema {schema:?} (encoding {schema_encoding:?}, messages \
         {message_encoding:?}); expected {expected} in ros2msg/cdr"
    )]
    UnknownSchema {
        /// The topic.
        topic: String,
        /// The schema name in the bag ("" for none).
        schema: String,
        /// The schema encoding in the bag.
        schema_encoding: String,
        /// The message encoding in the bag.
        message_encoding: String,
        /// The type this topic must have.
        expected: String,
    },
    /// A topic the caller needs is not in the bag.
    #[error("{path}: no topic {topic} ({type_name}) in the bag")]
    MissingTopic {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its ROS 2 type.
        type_name: String,
    },
    /// A message payload that is not valid CDR of its schema.
    #[error("topic {topic}, message {sequence}: {source}")]
    Decode {
        /// The topic.
        topic: String,
        /// The message's MCAP sequence number.
        sequence: u32,
        /// The CDR failure.
        source: CdrError,
    },
    /// A message that could not be CDR-encoded.
    #[error("topic {topic}: encoding CDR: {source}")]
    Encode {
        /// The topic.
        topic: String,
        /// The CDR failure.
        source: CdrError,
    },
    /// A message that decodes but does not convert to its bus message.
    #[error("topic {topic}, message {sequence}: {source}")]
    Convert {
        /// The topic.
        topic: String,
        /// The message's MCAP sequence number.
        sequence: u32,
        /// What is wrong.
        source: ConvertError,
    },
    /// The MCAP writer failed.
    #[error("{path}: writing MCAP: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
    },
}
