//! Reading a recording back: [`Reader`] streams it, [`read`] collects it into a [`Recording`].
//!
//! Both read the file front to back with the mcap crate's sans-I/O `LinearReader`, so they
//! need neither the summary nor the footer, which a crashed recorder never wrote. Top-level
//! records are taken whole (chunks unopened); each chunk is then decompressed and CRC-checked
//! in full before any of its messages is yielded, so a chunk is all or nothing. When the file
//! ends partway through a record, reading stops at the last complete one and reports the rest
//! as unreadable ([`Reader::unreadable_bytes`]). A record that claims more bytes than the file
//! holds is never allocated for.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::McapError;
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::{RecordError, RunMetadata};

/// Whether this build decompresses zstd chunks (the `zstd` feature); lz4 is always built in.
const READS_ZSTD: bool = cfg!(feature = "zstd");

/// A channel as declared in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The channel id in the file.
    pub id: u16,
    /// The topic (the service name).
    pub topic: String,
    /// `protobuf`, `json`, ...
    pub message_encoding: String,
    /// The schema name (`foxglove.RawImage`), empty for a channel without schema.
    pub schema_name: String,
    /// `protobuf`, `jsonschema`, ..., empty for a channel without schema.
    pub schema_encoding: String,
    /// The schema definition.
    pub schema_data: Vec<u8>,
}

/// One message read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedMessage {
    /// The channel it was on.
    pub channel: Arc<ChannelInfo>,
    /// Its sequence number on that channel (1, 2, ... as written by [`crate::RecordWriter`]).
    pub sequence: u32,
    /// When the recorder received it, ns.
    pub log_time_ns: u64,
    /// When it was sent, ns.
    pub publish_time_ns: u64,
    /// The encoded message.
    pub data: Vec<u8>,
}

impl RecordedMessage {
    /// The channel's topic.
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }
}

/// A metadata record: a name and string key/values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MetadataRecord {
    /// The record's name (`reachline.run`).
    pub name: String,
    /// Its entries.
    pub entries: BTreeMap<String, String>,
}

/// What a [`Reader`] yields, in file order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    /// A channel was declared (before its first message).
    Channel(Arc<ChannelInfo>),
    /// A message.
    Message(RecordedMessage),
    /// A metadata record.
    Metadata(MetadataRecord),
}

/// Streams a recording's channels, messages and metadata, front to back, tolerating a cut-off
/// end. Iterate it; afterwards [`Self::truncated`] says whether the file ended early.
pub struct Reader<R: Read + Seek = BufReader<File>> {
    path: PathBuf,
    file: R,
    file_len: u64,
    /// Bytes handed to `linear` so far.
    fed: u64,
    /// The end of the last complete top-level record.
    consumed: u64,
    /// Whether the file's last 8 bytes are the MCAP magic, i.e. the writer finished it.
    ends_with_magic: bool,
    linear: LinearReader,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    channels: BTreeMap<u16, Arc<ChannelInfo>>,
    pending: VecDeque<Event>,
    chunks: u64,
    done: bool,
    truncated: bool,
}

const MAGIC: &[u8] = mcap::MAGIC;
/// The opcode and length before every record's body.
const RECORD_PREFIX: u64 = 9;
/// LZ4's best case is about 255:1; a chunk claiming to inflate beyond this is corrupt.
const MAX_INFLATION: u64 = 256;

impl Reader<BufReader<File>> {
    /// Opens `path`. Fails if it cannot be read or does not start with the MCAP magic; an
    /// empty file, or a prefix of the magic, is a recording cut off before it began.
    pub fn open(path: impl AsRef<Path>) -> Result<Reader<BufReader<File>>, RecordError> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|source| RecordError::Read { path: path.to_path_buf(), source })?;
        Reader::new(BufReader::new(file), path)
    }
}

impl<R: Read + Seek> Reader<R> {
    /// Reads a recording from `source` (a file, or bytes in a `Cursor`); `path` names it in
    /// errors.
    pub fn new(mut file: R, path: impl Into<PathBuf>) -> Result<Reader<R>, RecordError> {
        let path = path.into();
        let io = |source| RecordError::Read { path: path.clone(), source };
        let file_len = file.seek(SeekFrom::End(0)).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        let mut head = vec![0; MAGIC.len().min(file_len as usize)];
        file.read_exact(&mut head).map_err(io)?;
        if head[..] != MAGIC[..head.len()] {
            return Err(RecordError::BadMagic { path });
        }
        let mut ends_with_magic = false;
        if file_len >= 2 * MAGIC.len() as u64 {
            let mut tail = [0; 8];
            file.seek(SeekFrom::End(-(MAGIC.len() as i64))).map_err(io)?;
            file.read_exact(&mut tail).map_err(io)?;
            ends_with_magic = tail == MAGIC;
        }
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            // No record is longer than the file. Without a limit, a corrupt length near
            // u64::MAX overflows inside the mcap crate's reader (found by `tools/fuzz`, kept in
            // fuzz/regressions/mcap/record_length_overflow).
            .with_record_length_limit(usize::try_from(file_len).unwrap_or(usize::MAX));
        Ok(Reader {
            path,
            file,
            file_len,
            fed: 0,
            // A partial magic counts as unreadable.
            consumed: if file_len >= MAGIC.len() as u64 { MAGIC.len() as u64 } else { 0 },
            ends_with_magic,
            linear: LinearReader::new_with_options(options),
            schemas: HashMap::new(),
            channels: BTreeMap::new(),
            pending: VecDeque::new(),
            chunks: 0,
            done: false,
            truncated: false,
        })
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The channels declared so far, by id.
    pub fn channels(&self) -> &BTreeMap<u16, Arc<ChannelInfo>> {
        &self.channels
    }

    /// Chunks read so far.
    pub fn chunks(&self) -> u64 {
        self.chunks
    }

    /// Whether the file ended before its footer (a recorder that crashed or was killed).
    /// Meaningful once iteration has ended.
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// Bytes after the last complete record, which could not be read (0 when the file is
    /// complete, or was cut between records).
    pub fn unreadable_bytes(&self) -> u64 {
        if self.truncated { self.file_len - self.consumed } else { 0 }
    }

    fn corrupt(&self, offset: u64, reason: impl std::fmt::Display) -> RecordError {
        RecordError::Corrupt { path: self.path.clone(), offset, reason: reason.to_string() }
    }

    /// The file ended before the record at `self.consumed` was complete.
    fn cut_off(&mut self) -> Result<(), RecordError> {
        if self.ends_with_magic {
            return Err(self.corrupt(
                self.consumed,
                "a record runs past the end of the file, yet the file ends with the MCAP end magic \
                 (it was finished, not cut off): a length field is damaged",
            ));
        }
        self.truncated = true;
        self.done = true;
        Ok(())
    }

    fn next_event(&mut self) -> Result<Option<Event>, RecordError> {
        loop {
            if let Some(event) = self.pending.pop_front() {
                return Ok(Some(event));
            }
            if self.done {
                return Ok(None);
            }
            let (opcode, data) = match self.linear.next_event() {
                None => {
                    self.done = true;
                    self.consumed = self.file_len;
                    return Ok(None);
                }
                // Longer than the whole file (the reader's record length limit): it cannot be
                // completed either, so the same as running into the end of the file.
                Some(Err(McapError::UnexpectedEof | McapError::RecordTooLarge { .. })) => {
                    self.cut_off()?;
                    continue;
                }
                Some(Err(err)) => return Err(self.corrupt(self.consumed, err)),
                Some(Ok(LinearReadEvent::ReadRequest(need))) => {
                    let remaining = self.file_len - self.fed;
                    if remaining == 0 {
                        // End of file: the reader decides whether that was a clean end.
                        self.linear.notify_read(0);
                    } else if need as u64 > remaining {
                        // The record cannot be completed; do not load (or allocate) it.
                        self.cut_off()?;
                    } else {
                        let buf = self.linear.insert(need);
                        if let Err(source) = self.file.read_exact(buf) {
                            return Err(RecordError::Read { path: self.path.clone(), source });
                        }
                        self.linear.notify_read(need);
                        self.fed += need as u64;
                    }
                    continue;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => (opcode, data.to_vec()),
            };
            let offset = self.consumed;
            self.consumed += RECORD_PREFIX + data.len() as u64;
            if opcode == op::CHUNK {
                self.read_chunk(offset, &data)?;
                self.chunks += 1;
            } else {
                let record = mcap::parse_record(opcode, &data).map_err(|e| self.corrupt(offset, e))?;
                self.handle(offset, record)?;
            }
        }
    }

    /// Decompresses a whole chunk, checks its CRC, then queues its records.
    fn read_chunk(&mut self, offset: u64, body: &[u8]) -> Result<(), RecordError> {
        let header = match mcap::parse_record(op::CHUNK, body) {
            Ok(Record::Chunk { header, .. }) => header,
            Ok(other) => return Err(self.corrupt(offset, format!("expected a chunk, parsed {:?}", other.opcode()))),
            Err(e) => return Err(self.corrupt(offset, e)),
        };
        // Told apart from damage, so a reader can say how to convert the file.
        let readable = match header.compression.as_str() {
            "" | "lz4" => true,
            "zstd" => READS_ZSTD,
            _ => false,
        };
        if !readable {
            let compression = header.compression.clone();
            return Err(RecordError::UnsupportedCompression { path: self.path.clone(), offset, compression });
        }
        let limit = (body.len() as u64).saturating_mul(MAX_INFLATION).max(1 << 20);
        if header.uncompressed_size > limit {
            return Err(self.corrupt(
                offset,
                format!(
                    "the chunk claims to inflate to {} B from {} B, beyond what {} can produce",
                    header.uncompressed_size,
                    header.compressed_size,
                    if header.compression.is_empty() { "an uncompressed chunk" } else { &header.compression }
                ),
            ));
        }
        let mut record = Vec::with_capacity(RECORD_PREFIX as usize + body.len());
        record.push(op::CHUNK);
        record.extend_from_slice(&(body.len() as u64).to_le_bytes());
        record.extend_from_slice(body);
        let mut src = &record[..];
        let mut inner = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_skip_start_magic(true)
                .with_skip_end_magic(true)
                .with_prevalidate_chunk_crcs(true)
                .with_record_length_limit(limit as usize),
        );
        while let Some(event) = inner.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let n = need.min(src.len());
                    inner.insert(n).copy_from_slice(&src[..n]);
                    inner.notify_read(n);
                    src = &src[n..];
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    let record = mcap::parse_record(opcode, data)
                        .map_err(|e| self.corrupt(offset, format!("in the chunk: {e}")))?;
                    self.handle(offset, record)?;
                }
                Err(e) => return Err(self.corrupt(offset, format!("in the chunk: {e}"))),
            }
        }
        Ok(())
    }

    fn handle(&mut self, offset: u64, record: Record<'_>) -> Result<(), RecordError> {
        match record {
            Record::Schema { header, data } => {
                if header.id == 0 {
                    return Err(self.corrupt(offset, "a schema with id 0 (reserved for none)"));
                }
                self.schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(channel) => {
                let (schema_name, schema_encoding, schema_data) = match channel.schema_id {
                    0 => Default::default(),
                    id => match self.schemas.get(&id) {
                        Some(schema) => schema.clone(),
                        None => {
                            return Err(self.corrupt(
                                offset,
                                format!("channel `{}` refers to undeclared schema {id}", channel.topic),
                            ));
                        }
                    },
                };
                let info = ChannelInfo {
                    id: channel.id,
                    topic: channel.topic,
                    message_encoding: channel.message_encoding,
                    schema_name,
                    schema_encoding,
                    schema_data,
                };
                match self.channels.get(&info.id) {
                    // The summary section repeats every channel.
                    Some(known) if **known == info => {}
                    Some(known) => {
                        return Err(self.corrupt(
                            offset,
                            format!(
                                "channel {} is declared as `{}` and again as `{}`",
                                info.id, known.topic, info.topic
                            ),
                        ));
                    }
                    None => {
                        let info = Arc::new(info);
                        self.channels.insert(info.id, info.clone());
                        self.pending.push_back(Event::Channel(info));
                    }
                }
            }
            Record::Message { header, data } => {
                let Some(channel) = self.channels.get(&header.channel_id).cloned() else {
                    return Err(self.corrupt(
                        offset,
                        format!("a message on channel {}, which was never declared", header.channel_id),
                    ));
                };
                self.pending.push_back(Event::Message(RecordedMessage {
                    channel,
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    data: data.into_owned(),
                }));
            }
            Record::Metadata(metadata) => self
                .pending
                .push_back(Event::Metadata(MetadataRecord { name: metadata.name, entries: metadata.metadata })),
            // Header, indexes, statistics, attachments, data end, footer, private records:
            // nothing a reader of messages needs, and the linear reader has checked the CRCs.
            _ => {}
        }
        Ok(())
    }
}

impl<R: Read + Seek> Iterator for Reader<R> {
    type Item = Result<Event, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self.next_event() {
            Ok(event) => event.map(Ok),
            Err(err) => {
                // An error ends the stream.
                self.done = true;
                self.pending.clear();
                Some(Err(err))
            }
        }
    }
}

/// A recording read into memory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recording {
    /// The file.
    pub path: PathBuf,
    /// Every channel, by id.
    pub channels: BTreeMap<u16, Arc<ChannelInfo>>,
    /// Every message, in file order.
    pub messages: Vec<RecordedMessage>,
    /// Every metadata record, in file order.
    pub metadata: Vec<MetadataRecord>,
    /// Messages read per topic (topics without messages are listed with 0).
    pub message_counts: BTreeMap<String, u64>,
    /// Chunks read.
    pub chunks: u64,
    /// The file ended before its footer: the recorder did not finish it.
    pub truncated: bool,
    /// Bytes at the end that could not be read (a partly written record).
    pub unreadable_bytes: u64,
}

impl Recording {
    /// The entries of the first metadata record called `name`.
    pub fn metadata_named(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.iter().find(|m| m.name == name).map(|m| &m.entries)
    }

    /// The `reachline.run` record, if the file has one.
    pub fn run(&self) -> Result<Option<RunMetadata>, RecordError> {
        self.metadata_named(RunMetadata::NAME).map(RunMetadata::from_map).transpose()
    }

    /// The messages on `topic`, in file order.
    pub fn messages_on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a RecordedMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic() == topic)
    }
}

/// Reads a whole recording into memory: everything complete, even from a file cut off by a
/// crash (then [`Recording::truncated`] is set). A damaged file is an error naming it.
pub fn read(path: impl AsRef<Path>) -> Result<Recording, RecordError> {
    collect(Reader::open(path)?)
}

/// [`read`] from any seekable source (bytes in memory: `Cursor::new(bytes)`); `path` names it
/// in errors and in [`Recording::path`].
pub fn read_from<R: Read + Seek>(source: R, path: impl Into<PathBuf>) -> Result<Recording, RecordError> {
    collect(Reader::new(source, path)?)
}

fn collect<R: Read + Seek>(mut reader: Reader<R>) -> Result<Recording, RecordError> {
    let mut messages = Vec::new();
    let mut metadata = Vec::new();
    let mut message_counts = BTreeMap::new();
    for event in reader.by_ref() {
        match event? {
            Event::Channel(channel) => {
                message_counts.entry(channel.topic.clone()).or_insert(0);
            }
            Event::Message(message) => {
                *message_counts.entry(message.channel.topic.clone()).or_insert(0) += 1;
                messages.push(message);
            }
            Event::Metadata(record) => metadata.push(record),
        }
    }
    Ok(Recording {
        path: reader.path.clone(),
        channels: reader.channels.clone(),
        messages,
        metadata,
        message_counts,
        chunks: reader.chunks,
        truncated: reader.truncated,
        unreadable_bytes: reader.unreadable_bytes(),
    })
}
