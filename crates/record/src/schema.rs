//! [`Schema`] (what a channel carries) and [`Encode`] (a typed message that knows its schema).

use crate::RecordError;

/// How a schema, and so every message on its channels, is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SchemaEncoding {
    /// Schema: a serialized `google.protobuf.FileDescriptorSet`; messages: protobuf.
    Protobuf,
    /// Schema: a JSON Schema document; messages: UTF-8 JSON objects.
    JsonSchema,
}

impl SchemaEncoding {
    /// The MCAP schema encoding (`protobuf`, `jsonschema`), from the MCAP well-known registry.
    pub fn schema_encoding(self) -> &'static str {
        match self {
            SchemaEncoding::Protobuf => "protobuf",
            SchemaEncoding::JsonSchema => "jsonschema",
        }
    }

    /// The MCAP message encoding that goes with it (`protobuf`, `json`).
    pub fn message_encoding(self) -> &'static str {
        match self {
            SchemaEncoding::Protobuf => "protobuf",
            SchemaEncoding::JsonSchema => "json",
        }
    }
}

/// The schema of a channel: its name (`foxglove.RawImage`, `reachline.LatencyRecord`), how it
/// is encoded, and its definition, which readers such as Foxglove use to decode the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schema<'a> {
    /// The fully qualified name; Foxglove picks its built-in panels by it.
    pub name: &'a str,
    /// Protobuf or JSON.
    pub encoding: SchemaEncoding,
    /// The FileDescriptorSet bytes or the JSON Schema text.
    pub data: &'a [u8],
}

/// A typed message: its schema, and how to encode one.
///
/// Implemented by the Foxglove builders ([`crate::foxglove`]) and the project messages
/// ([`crate::reachline`]), so callers never hand-write protobuf or JSON.
pub trait Encode {
    /// The schema name, checked against the channel's on every write.
    const SCHEMA_NAME: &'static str;

    /// The schema to register the channel with ([`crate::RecordWriter::add_channel`]).
    fn schema() -> Schema<'static>;

    /// Appends the encoded message to `buf`, or says why the message is invalid.
    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError>;
}
