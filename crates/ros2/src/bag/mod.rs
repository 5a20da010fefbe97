//! ROS 2 bags with MCAP storage, read front to back.
//!
//! A bag is a directory holding `metadata.yaml` and the `.mcap` files it lists (rosbag2 splits
//! a long recording into several), or a single `.mcap` file. [`Bag::open`] reads every file
//! once to list the topics and count their messages; [`Bag::messages`] streams them again from
//! the start, in file order (the order rosbag2 wrote them: receive order, not sorted by stamp).
//!
//! The MCAP parsing is `reachline_record`'s [`Reader`]: CRCs checked, a file cut off by a
//! killed recorder read up to its last complete chunk ([`Bag::truncated`]), a lying length never
//! allocated for. It reads uncompressed and lz4 chunks, and zstd chunks (what `ros2 bag record
//! -s mcap` writes by default) with the `zstd` feature; without it they are refused with
//! [`BagError::ChunkCompression`], which says how to build or convert. So are sqlite3 storage
//! and rosbag2's file and message compression.

mod error;
mod layout;
mod messages;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use reachline_record::{Event, Reader};

pub use error::BagError;
pub use messages::{BagMessage, Messages};

/// A topic in a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic (`/camera/color/image_raw`).
    pub name: String,
    /// Its message type, the channel's schema name (`sensor_msgs/msg/Image`).
    pub msgtype: String,
    /// Its message encoding (`cdr`).
    pub encoding: String,
    /// Messages on it.
    pub count: u64,
}

/// A file of the bag that ended early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TruncatedFile {
    /// The MCAP file.
    pub path: PathBuf,
    /// Bytes after its last complete record.
    pub unreadable_bytes: u64,
}

/// An opened bag: its files and topics, read once.
#[derive(Debug, Clone)]
pub struct Bag {
    path: PathBuf,
    files: Vec<PathBuf>,
    topics: Vec<TopicInfo>,
    messages: u64,
    time_range_ns: Option<(u64, u64)>,
    truncated: Vec<TruncatedFile>,
}

impl Bag {
    /// Opens the bag directory (or `.mcap` file) at `path` and reads it through once.
    pub fn open(path: &Path) -> Result<Bag, BagError> {
        let files = layout::files(path)?;
        let mut topics: Vec<TopicInfo> = Vec::new();
        let mut by_name = HashMap::new();
        let (mut messages, mut time_range_ns, mut truncated) = (0, None::<(u64, u64)>, Vec::new());
        for file in &files {
            let mut reader = Reader::open(file).map_err(BagError::mcap)?;
            for event in reader.by_ref() {
                match event.map_err(BagError::mcap)? {
                    Event::Channel(channel) => {
                        messages::check_cdr(file, &channel)?;
                        let index = *by_name.entry(channel.topic.clone()).or_insert_with(|| {
                            topics.push(TopicInfo {
                                name: channel.topic.clone(),
                                msgtype: channel.schema_name.clone(),
                                encoding: channel.message_encoding.clone(),
                                count: 0,
                            });
                            topics.len() - 1
                        });
                        let known = &topics[index];
                        if known.msgtype != channel.schema_name {
                            return Err(BagError::TopicTypeConflict {
                                path: file.clone(),
                                topic: channel.topic.clone(),
                                first: known.msgtype.clone(),
                                second: channel.schema_name.clone(),
                            });
                        }
                    }
                    Event::Message(m) => {
                        // The reader yields a channel before its messages, so the topic is known.
                        if let Some(&index) = by_name.get(&m.channel.topic) {
                            topics[index].count += 1;
                        }
                        messages += 1;
                        let t = m.log_time_ns;
                        time_range_ns = Some(time_range_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
                    }
                    Event::Metadata(_) => {}
                }
            }
            if reader.truncated() {
                truncated.push(TruncatedFile { path: file.clone(), unreadable_bytes: reader.unreadable_bytes() });
            }
        }
        Ok(Bag { path: path.to_owned(), files, topics, messages, time_range_ns, truncated })
    }

    /// The path it was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its MCAP files, in reading order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Its topics, in the order they were first declared.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// The topic called `name`.
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.name == name)
    }

    /// Messages in the bag.
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    /// The earliest and latest log time, ns; `None` for a bag without messages.
    pub fn time_range_ns(&self) -> Option<(u64, u64)> {
        self.time_range_ns
    }

    /// The files that ended before their footer (a recorder killed mid-write): their complete
    /// chunks are read, the rest is not.
    pub fn truncated(&self) -> &[TruncatedFile] {
        &self.truncated
    }

    /// Streams every message from the start, in file order.
    pub fn messages(&self) -> Result<Messages, BagError> {
        Messages::new(self.files.clone())
    }
}
