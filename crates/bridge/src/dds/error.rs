//! Why a DDS operation failed.

use rustdds::dds::{CreateError, ReadError, WriteError};

/// Why a participant, writer or reader could not be made, or a sample not written or taken.
#[derive(Debug, thiserror::Error)]
pub enum DdsError {
    /// The participant could not start (its UDP ports, or its threads).
    #[error("DDS participant on domain {domain_id}: {source}")]
    Participant {
        /// The domain.
        domain_id: u16,
        /// What rustdds says.
        #[source]
        source: CreateError,
    },
    /// Not a ROS 2 topic name.
    #[error("topic {topic:?}: {why} (e.g. \"/reachline/target\")")]
    BadTopic {
        /// The name as given.
        topic: String,
        /// What is wrong.
        why: &'static str,
    },
    /// Not a ROS 2 message type name.
    #[error("message type {ros_type:?} is not package/msg/Name (e.g. \"geometry_msgs/msg/PoseStamped\")")]
    BadType {
        /// The name as given.
        ros_type: String,
    },
    /// A [`super::Qos::Reliable`] depth below 1.
    #[error("topic {topic}: history depth {depth} must be at least 1")]
    BadDepth {
        /// The ROS topic.
        topic: String,
        /// The depth given.
        depth: i32,
    },
    /// rustdds refused the topic, publisher, subscriber, writer or reader.
    #[error("topic {topic}: creating the {what}: {source}")]
    Create {
        /// The ROS topic.
        topic: String,
        /// Which entity: "topic", "data writer" or "data reader".
        what: &'static str,
        /// What rustdds says.
        #[source]
        source: CreateError,
    },
    /// Bytes that do not start with a little-endian CDR header (`00 01 00 00`), the only
    /// encoding a writer sends.
    #[error("topic {topic}: {len} bytes starting {start:02x?} are not little-endian CDR (header 00 01 ..)")]
    NotCdr {
        /// The ROS topic.
        topic: String,
        /// The length of the bytes.
        len: usize,
        /// Their first (up to 4) bytes.
        start: Vec<u8>,
    },
    /// rustdds could not send a sample.
    #[error("topic {topic}: writing: {source}")]
    Write {
        /// The ROS topic.
        topic: String,
        /// What rustdds says.
        #[source]
        source: WriteError<()>,
    },
    /// rustdds could not hand over a sample (e.g. one in XCDR2 or another encoding this reader
    /// does not take; the next call goes on with the next sample).
    #[error("topic {topic}: reading: {source}")]
    Read {
        /// The ROS topic.
        topic: String,
        /// What rustdds says.
        #[source]
        source: ReadError,
    },
    /// The wait on the readers failed (its epoll could not be made or waited on).
    #[error("waiting on the DDS readers: {source}")]
    Wait {
        /// What the OS says.
        #[source]
        source: std::io::Error,
    },
}
