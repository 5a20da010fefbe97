//! [`BagError`]: why a bag cannot be read.

use std::path::PathBuf;

use reachline_record::RecordError;

/// What converts a bag this reader refuses into one it reads.
const CONVERT: &str = "convert it to an MCAP bag with uncompressed chunks: \
     `rosbags-convert --src BAG --dst OUT --dst-storage mcap`, or `ros2 bag convert`";

/// Why a bag could not be opened or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A file or directory could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The path is neither a bag directory nor an MCAP file.
    #[error("{} is not a ROS 2 bag: {why}", path.display())]
    NotABag {
        /// The path given.
        path: PathBuf,
        /// What is missing or wrong.
        why: String,
    },
    /// `metadata.yaml` is not what rosbag2 writes.
    #[error("{}: {why}", path.display())]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A storage other than MCAP (rosbag2's older default, sqlite3).
    #[error("{}: storage {storage} is not supported; {CONVERT}", path.display())]
    Storage {
        /// The bag.
        path: PathBuf,
        /// The storage (`sqlite3`).
        storage: String,
    },
    /// rosbag2's file or message compression (`--compression-mode file|message`): the files
    /// or the messages are zstd streams, not MCAP or CDR.
    #[error("{}: rosbag2 {mode} compression ({format}) is not supported; {CONVERT}", path.display())]
    Compressed {
        /// The bag.
        path: PathBuf,
        /// `file` or `message`.
        mode: String,
        /// `zstd`, ...
        format: String,
    },
    /// MCAP chunks compressed with a codec this build lacks: zstd, the MCAP writer's default,
    /// and so what `ros2 bag record -s mcap` writes unless told otherwise, read only with the
    /// `zstd` feature.
    #[error(
        "{}: its MCAP chunks are compressed with a codec this build cannot read ({detail}); \
         build reachline with `--features zstd`, record with `--storage-config-file` \
         setting `compression: \"Lz4\"` (or \"None\"), or {CONVERT}", path.display()
    )]
    ChunkCompression {
        /// The MCAP file.
        path: PathBuf,
        /// Which codec, e.g. chunks compressed with `zstd`.
        detail: String,
    },
    /// The MCAP file is damaged (or not MCAP at all).
    #[error(transparent)]
    Mcap(RecordError),
    /// A topic whose messages are not CDR.
    #[error("{}: topic {topic} is encoded as `{encoding}`, not cdr", path.display())]
    NotCdr {
        /// The MCAP file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its channel's message encoding.
        encoding: String,
    },
    /// A topic declared with two message types.
    #[error("{}: topic {topic} is declared as {first} and again as {second}", path.display())]
    TopicTypeConflict {
        /// The MCAP file of the second declaration.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its first type.
        first: String,
        /// Its other type.
        second: String,
    },
}

impl BagError {
    /// Wraps the MCAP reader's error, telling an unreadable chunk codec apart from damage.
    pub(crate) fn mcap(e: RecordError) -> Self {
        match e {
            RecordError::UnsupportedCompression { path, compression, .. } => {
                BagError::ChunkCompression { path, detail: format!("chunks compressed with `{compression}`") }
            }
            e => BagError::Mcap(e),
        }
    }
}
