//! MCAP recordings of a reachline run: what crossed every boundary, openable in Foxglove.
//!
//! A recording is one MCAP file with one channel per boundary, named after its iceoryx2
//! service (`reachline/default/targets`), plus metadata records saying what was run
//! ([`RunMetadata`], `reachline.run`) and how it was recorded ([`RECORDING_METADATA`]). The
//! recorder process (not in this crate) subscribes to the services and calls
//! [`RecordWriter`]; [`read`] and [`Reader`] read a file back, including one a crash cut off.
//!
//! ```no_run
//! use reachline_record::foxglove::{ImageEncoding, RawImage};
//! use reachline_record::{RecordWriter, WriterOptions};
//!
//! # fn main() -> Result<(), reachline_record::RecordError> {
//! let mut writer = RecordWriter::create("run.mcap", WriterOptions::default())?;
//! let frames = writer.add_typed_channel::<RawImage>("reachline/default/frames")?;
//! let pixels = vec![0u8; 640 * 480 * 3];
//! let image = RawImage {
//!     timestamp_ns: 1_000,
//!     frame_id: "camera_optical",
//!     width: 640,
//!     height: 480,
//!     encoding: ImageEncoding::Rgb8,
//!     step: 640 * 3,
//!     data: &pixels,
//! };
//! writer.write_message(frames, 1_000, &image)?;
//! writer.finish()?;
//! let recording = reachline_record::read("run.mcap")?;
//! assert_eq!(recording.message_counts["reachline/default/frames"], 1);
//! # Ok(())
//! # }
//! ```
//!
//! # Encoding: protobuf for Foxglove's messages, JSON for the project's
//!
//! Foxglove's well-known schemas ([`foxglove`]: `foxglove.RawImage`, `CameraCalibration`,
//! `FrameTransforms`, `SceneUpdate`, `Log`) are written as **protobuf**, with a hand-written
//! encoder (`proto.rs`, about a hundred lines) and the FileDescriptorSets from Foxglove's
//! published `foxglove-schemas-protobuf` package as schema data. The alternatives, weighed:
//!
//! - the `foxglove` crate (0.30, same mcap 0.26) with default features off still pulls about
//!   50 crates (prost, prost-derive, prost-types, tracing, parking_lot, itertools, the SDK's
//!   logging context and sinks) for five message types;
//! - `prost` with hand-written message structs needs prost-derive and its itertools, and still
//!   the descriptor bytes; it buys decoding, which replay needs only for `RawImage` and
//!   `FrameTransforms` (a field reader of forty lines in `proto.rs`);
//! - JSON with Foxglove's JSON Schemas needs no new crate but base64-encodes every image
//!   (+33 % bytes and a pass over 1.5 MB per RGB-D frame at 30 Hz) and compresses worse.
//!
//! The hand-written encoder adds no dependency and writes pixels with one copy. Its bytes are
//! pinned against Python protobuf's (`tests/golden.rs`), and
//! `tools/python/check_mcap.py` decodes every message of a file with Foxglove's own schema
//! classes, so a field-number slip cannot go unnoticed.
//!
//! The project's messages ([`reachline`]: latency trails, detections, points, verdicts, ground
//! truth, calibration observations, extrinsic updates) are **JSON** with a JSON Schema each
//! (schema encoding `jsonschema`): they are small, Foxglove plots and shows JSON fields
//! directly, and they stay readable with no schema compiler.
//!
//! # Chunks, compression and crashes
//!
//! Messages go into LZ4-compressed chunks (the mcap crate's `lz4` feature, which builds the
//! C lz4 library; mcap offers no pure-Rust LZ4, and its other codec, zstd, builds a larger C
//! library). A chunk closes at [`WriterOptions::max_chunk_bytes`] (1 MiB) or when its oldest
//! message is [`WriterOptions::max_chunk_duration`] (1 s) old, and is then written whole and
//! flushed, so a crash loses at most about a second. [`read`] of a cut-off file returns every
//! complete chunk and sets [`Recording::truncated`] and [`Recording::unreadable_bytes`].
#![forbid(unsafe_code)]

mod error;
pub mod foxglove;
mod metadata;
mod proto;
pub mod reachline;
mod reader;
mod schema;
#[cfg(test)]
mod testutil;
mod writer;

pub use error::RecordError;
pub use metadata::{FRAMES_METADATA, RECORDING_METADATA, RunMetadata};
pub use reader::{ChannelInfo, Event, MetadataRecord, Reader, RecordedMessage, Recording, read, read_from};
pub use schema::{Encode, Schema, SchemaEncoding};
pub use writer::{ChannelId, Compression, RecordWriter, WriterOptions};
