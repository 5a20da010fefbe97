//! [`RecordWriter`]: one MCAP file, one channel per boundary, chunks bounded in bytes and time.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use mcap::records::{MessageHeader, Metadata};

use crate::{Encode, RECORDING_METADATA, RecordError, RunMetadata, Schema};

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Compression {
    /// LZ4 frames: fast enough to keep up with raw 640x480 RGB-D at 30 Hz on one core.
    #[default]
    Lz4,
    /// Uncompressed (for debugging a file with a hex editor).
    None,
}

/// Chunking and compression. A chunk is the unit a crash can lose: it reaches the file whole
/// when it is closed, and a reader of a cut-off file gets every closed chunk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Close the chunk once its uncompressed messages reach this many bytes (default 1 MiB:
    /// about one colour frame, so a frame reaches the disk as soon as it is written).
    pub max_chunk_bytes: u64,
    /// Close the chunk once its oldest message is this much older than the newest one being
    /// written, by log time, or was written this long ago, by the wall clock (default 1 s).
    pub max_chunk_duration: Duration,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: Compression::Lz4,
            max_chunk_bytes: 1024 * 1024,
            max_chunk_duration: Duration::from_secs(1),
        }
    }
}

/// The channel a message goes on, from [`RecordWriter::add_channel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChannelId(pub u16);

struct ChannelEntry {
    topic: String,
    schema_name: String,
    sequence: u32,
}

/// The chunk being filled: what [`WriterOptions`] bounds.
struct OpenChunk {
    bytes: u64,
    oldest_log_time_ns: u64,
    opened: Instant,
}

/// Writes a recording: register one channel per boundary, write messages, [`finish`].
///
/// Schemas and channels go into the file as they are added, metadata records whenever they are
/// written, messages into lz4 chunks that are closed by size ([`WriterOptions::max_chunk_bytes`])
/// and age ([`WriterOptions::max_chunk_duration`], checked on every write and by
/// [`flush_if_due`]). A closed chunk is written in one piece and flushed to the operating
/// system, so a crash of the recording process loses at most the open chunk.
///
/// [`finish`]: RecordWriter::finish
/// [`flush_if_due`]: RecordWriter::flush_if_due
pub struct RecordWriter<W: Write + Seek = BufWriter<File>> {
    mcap: mcap::Writer<W>,
    options: WriterOptions,
    channels: BTreeMap<u16, ChannelEntry>,
    chunk: Option<OpenChunk>,
    /// Whether the mcap writer has an open chunk (schemas and channels go into one too).
    records_pending: bool,
    chunks_written: u64,
    scratch: Vec<u8>,
}

/// MCAP's per-message record overhead (opcode, length, channel, sequence, two times), counted
/// towards the chunk's size.
const MESSAGE_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

impl RecordWriter<BufWriter<File>> {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: impl AsRef<Path>, options: WriterOptions) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| RecordError::Create { path: path.to_path_buf(), source })?;
        RecordWriter::new(BufWriter::new(file), options)
    }
}

impl<W: Write + Seek> RecordWriter<W> {
    /// Writes a recording into `sink`. The sink is never seeked: chunks are assembled in memory
    /// and appended, so the bytes on disk are always a prefix of a valid file.
    pub fn new(sink: W, options: WriterOptions) -> Result<Self, RecordError> {
        let compression = match options.compression {
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let mcap = mcap::WriteOptions::new()
            .compression(compression)
            .profile("")
            .library(concat!("reachline-record ", env!("CARGO_PKG_VERSION")))
            // This writer closes chunks itself, by size and by age.
            .chunk_size(None)
            // Buffer each chunk and append it whole: no placeholder headers on disk mid-chunk.
            .disable_seeking(true)
            .create(sink)
            .map_err(RecordError::Write)?;
        Ok(RecordWriter {
            mcap,
            options,
            channels: BTreeMap::new(),
            chunk: None,
            records_pending: false,
            chunks_written: 0,
            scratch: Vec::new(),
        })
    }

    /// Adds the channel for `topic` (the service name, `reachline/default/targets`) with its
    /// schema. Each topic gets one channel; a second is [`RecordError::DuplicateTopic`].
    pub fn add_channel(&mut self, topic: &str, schema: &Schema<'_>) -> Result<ChannelId, RecordError> {
        if topic.is_empty() {
            return Err(RecordError::EmptyTopic);
        }
        if self.channels.values().any(|c| c.topic == topic) {
            return Err(RecordError::DuplicateTopic { topic: topic.to_string() });
        }
        let schema_id = self
            .mcap
            .add_schema(schema.name, schema.encoding.schema_encoding(), schema.data)
            .map_err(RecordError::Write)?;
        let id = self
            .mcap
            .add_channel(schema_id, topic, schema.encoding.message_encoding(), &BTreeMap::new())
            .map_err(RecordError::Write)?;
        self.records_pending = true;
        self.channels
            .insert(id, ChannelEntry { topic: topic.to_string(), schema_name: schema.name.to_string(), sequence: 0 });
        Ok(ChannelId(id))
    }

    /// Adds the channel for `topic` with `M`'s schema.
    pub fn add_typed_channel<M: Encode>(&mut self, topic: &str) -> Result<ChannelId, RecordError> {
        self.add_channel(topic, &M::schema())
    }

    /// Writes an encoded message. `log_time_ns` is when the recorder received it (what a
    /// player orders by); `publish_time_ns` when it was sent (the last hop's send time, or the
    /// capture time).
    pub fn write(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let entry = self.channels.get_mut(&channel.0).ok_or(RecordError::UnknownChannel { channel: channel.0 })?;
        entry.sequence = entry.sequence.wrapping_add(1);
        let sequence = entry.sequence;
        if let Some(chunk) = &self.chunk {
            let span = log_time_ns.saturating_sub(chunk.oldest_log_time_ns);
            if span >= self.duration_ns() || chunk.opened.elapsed() >= self.options.max_chunk_duration {
                self.flush()?;
            }
        }
        let header =
            MessageHeader { channel_id: channel.0, sequence, log_time: log_time_ns, publish_time: publish_time_ns };
        self.mcap.write_to_known_channel(&header, data).map_err(RecordError::Write)?;
        self.records_pending = true;
        let chunk =
            self.chunk.get_or_insert(OpenChunk { bytes: 0, oldest_log_time_ns: log_time_ns, opened: Instant::now() });
        chunk.bytes += MESSAGE_OVERHEAD + data.len() as u64;
        chunk.oldest_log_time_ns = chunk.oldest_log_time_ns.min(log_time_ns);
        if chunk.bytes >= self.options.max_chunk_bytes {
            self.flush()?;
        }
        Ok(())
    }

    /// Encodes and writes a typed message; fails if the channel was registered with another
    /// schema or the message is invalid. Both times are `log_time_ns` (see [`Self::write`]).
    pub fn write_message<M: Encode>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        message: &M,
    ) -> Result<(), RecordError> {
        let entry = self.channels.get(&channel.0).ok_or(RecordError::UnknownChannel { channel: channel.0 })?;
        if entry.schema_name != M::SCHEMA_NAME {
            return Err(RecordError::SchemaMismatch {
                topic: entry.topic.clone(),
                schema: entry.schema_name.clone(),
                message: M::SCHEMA_NAME,
            });
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        let result =
            message.encode(&mut scratch).and_then(|()| self.write(channel, log_time_ns, log_time_ns, &scratch));
        self.scratch = scratch;
        result
    }

    /// Writes a metadata record (closing the open chunk first, as MCAP requires).
    pub fn write_metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), RecordError> {
        self.close_chunk_bookkeeping();
        self.mcap
            .write_metadata(&Metadata { name: name.to_string(), metadata: entries.clone() })
            .map_err(RecordError::Write)?;
        self.mcap.flush().map_err(RecordError::Write)
    }

    /// Writes the `reachline.run` record.
    pub fn write_run(&mut self, run: &RunMetadata) -> Result<(), RecordError> {
        self.write_metadata(RunMetadata::NAME, &run.to_map())
    }

    /// Writes the `reachline.recording` record (subsampling, downscaling and the like).
    pub fn write_recording_metadata(&mut self, entries: &BTreeMap<String, String>) -> Result<(), RecordError> {
        self.write_metadata(RECORDING_METADATA, entries)
    }

    /// Closes the open chunk, if any, and flushes the file to the operating system.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.close_chunk_bookkeeping();
        self.mcap.flush().map_err(RecordError::Write)
    }

    /// Closes the open chunk if it has been open for [`WriterOptions::max_chunk_duration`] of
    /// wall-clock time; returns whether it did. Call it when a wait for input times out, so a
    /// quiet stream does not hold a chunk open indefinitely.
    pub fn flush_if_due(&mut self) -> Result<bool, RecordError> {
        match &self.chunk {
            Some(chunk) if chunk.opened.elapsed() >= self.options.max_chunk_duration => self.flush().map(|()| true),
            _ => Ok(false),
        }
    }

    /// Chunks closed so far: by size, age, [`Self::flush`] or a metadata record (the schema
    /// and channel records go into the next chunk, so adding channels counts too).
    pub fn chunks_written(&self) -> u64 {
        self.chunks_written
    }

    /// Writes the summary (index, statistics) and footer, and returns the sink, flushed.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.close_chunk_bookkeeping();
        self.mcap.finish().map_err(RecordError::Write)?;
        let mut sink = self.mcap.into_inner();
        sink.flush().map_err(|e| RecordError::Write(e.into()))?;
        Ok(sink)
    }

    fn close_chunk_bookkeeping(&mut self) {
        self.chunk = None;
        if std::mem::take(&mut self.records_pending) {
            self.chunks_written += 1;
        }
    }

    fn duration_ns(&self) -> u64 {
        u64::try_from(self.options.max_chunk_duration.as_nanos()).unwrap_or(u64::MAX)
    }
}
