//! [`RecordError`]: everything that can go wrong writing or reading a recording.

use std::path::PathBuf;

/// Why writing or reading a recording failed.
///
/// Reading errors name the file, and for a corrupt file the byte offset of the record that is
/// wrong, so a report can say which file to throw away and where it went bad. A file that
/// merely ends early (a crash) is not an error: [`crate::read`] returns what is complete and
/// sets [`crate::Recording::truncated`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The output file could not be created (missing directory, permissions, disk full).
    #[error("cannot create recording {}: {source}", path.display())]
    Create {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Writing to the recording failed (the MCAP writer's error, usually I/O: disk full).
    /// The writer is unusable afterwards; what was flushed before stays readable.
    #[error("cannot write recording: {0}")]
    Write(#[source] mcap::McapError),
    /// A second channel for a topic that already has one: a boundary is recorded once.
    #[error("topic `{topic}` already has a channel in this recording")]
    DuplicateTopic {
        /// The topic.
        topic: String,
    },
    /// A channel's topic is empty, which Foxglove cannot show or select.
    #[error("a channel's topic must not be empty")]
    EmptyTopic,
    /// A write named a channel this writer did not create.
    #[error("channel {channel} was not added to this recording")]
    UnknownChannel {
        /// The channel id passed in.
        channel: u16,
    },
    /// A typed message was written to a channel registered with another schema, which a
    /// reader would decode as garbage.
    #[error("a `{message}` message cannot go on channel `{topic}`, whose schema is `{schema}`")]
    SchemaMismatch {
        /// The channel's topic.
        topic: String,
        /// The channel's schema name.
        schema: String,
        /// The schema name of the message written.
        message: &'static str,
    },
    /// A typed message is inconsistent (e.g. image data shorter than `step * height`); it is
    /// refused rather than written as something Foxglove would misdraw.
    #[error("invalid `{schema}` message: {reason}")]
    InvalidMessage {
        /// The message's schema name.
        schema: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A project message could not be serialized to JSON (a non-finite float, say).
    #[error("cannot encode `{schema}` as JSON: {source}")]
    Json {
        /// The message's schema name.
        schema: &'static str,
        /// serde_json's reason.
        source: serde_json::Error,
    },
    /// The recording file could not be opened or read.
    #[error("cannot read recording {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic bytes: it is not an MCAP file at all.
    #[error("{} is not an MCAP file: it does not start with the MCAP magic bytes", path.display())]
    BadMagic {
        /// The file.
        path: PathBuf,
    },
    /// The file is an MCAP file but a record in it is damaged (bad CRC, impossible length,
    /// undecodable chunk, a message on an undeclared channel, bytes after the end).
    #[error("{} is corrupt at byte {offset}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Where the damaged record starts.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A chunk is compressed with a codec this build does not read (zstd without the `zstd`
    /// feature).
    #[error("{} has a chunk at byte {offset} compressed with `{compression}`; this build reads uncompressed and lz4 chunks (and zstd when built with the `zstd` feature)", path.display())]
    UnsupportedCompression {
        /// The file.
        path: PathBuf,
        /// Where the chunk starts.
        offset: u64,
        /// The chunk's compression, as the file names it.
        compression: String,
    },
    /// A metadata record this crate defines is missing a key or has a malformed value.
    #[error("metadata `{name}`: {reason}")]
    BadMetadata {
        /// The metadata record's name (e.g. `reachline.run`).
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
}
