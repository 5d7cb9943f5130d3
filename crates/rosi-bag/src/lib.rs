//! ROS 2 compatible MCAP bags of the ROSI bus.
//!
//! - [`BagWriter`] writes what rosbag2 writes: profile `ros2`, CDR messages, `ros2msg`
//!   schemas (each type's `.msg` text followed by its dependencies, each after a line of 80
//!   `=` and `MSG: pkg/msg/Type`), `offered_qos_profiles` channel metadata, zstd chunks of
//!   [`CHUNK_SIZE`], statistics, chunk, message and metadata indexes, log and publish times
//!   in ns. ROS 2 tools (rosbag2, Foxglove, the python `mcap` and `rosbags` readers) read it.
//! - [`convert`] maps each bus topic to its ROS 2 message and back, losslessly (see there for
//!   the topics, the types and how each bus field is carried).
//! - [`Bag`] reads bags, this crate's or ROS 2 tools', with an error that names the file, the
//!   chunk or the topic at fault ([`BagError`]); [`Bag::index`] reads a finished bag's
//!   channels, message times and metadata from its summary, without decompressing it.
//! - [`rosbag2`] imports rosbag2's SQLite storage (`.db3`, `ros2 bag record` before Iron)
//!   into MCAP.
//! - [`recorder`] is the recorder node: every bus topic into a bag, as a lock-step participant
//!   in simulation (nothing is lost) or free-running on the robot.
//!
//! # After a crash
//!
//! A bag is written chunk by chunk; the summary and the footer come at the end. If the
//! recording process dies, the file ends without them (the open chunk, at most [`CHUNK_SIZE`]
//! of uncompressed messages, is lost). [`Bag::open`] refuses such a file with
//! [`BagError::Truncated`]; [`Bag::open_recovering`] reads every message up to the last
//! complete chunk, and `rosi-cli bag recover CRASHED.mcap FIXED.mcap` rewrites them into a
//! finished bag. A recorder stopped by Ctrl-C (SIGINT) finishes its file before the process
//! exits.

pub mod convert;
pub mod custom_msgs;
mod error;
mod index;
mod reader;
pub mod recorder;
pub mod rosbag2;
mod writer;

pub use convert::{BagTopic, ConvertError, Qos};
pub use error::BagError;
pub use index::{BagIndex, IndexedChannel};
pub use reader::{
    Bag, BagInfo, BagMessage, ChannelInfo, MAX_CHUNK_SIZE, Messages, TopicInfo, check_channel,
};
pub use writer::{BagWriter, CHUNK_SIZE, QOS_KEY, TopicCounts, recover};
