//! `foxglove.Log`: a stage's log line, for Foxglove's Log panel.

use super::{foxglove_schema, schema};
use crate::proto::Proto;
use crate::{Encode, RecordError, Schema};

/// Severity, with Foxglove's numbering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LogLevel {
    /// Not known.
    Unknown = 0,
    /// Debug.
    Debug = 1,
    /// Info.
    Info = 2,
    /// Warning.
    Warning = 3,
    /// Error.
    Error = 4,
    /// Fatal.
    Fatal = 5,
}

/// `foxglove.Log`: one log line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Log<'a> {
    /// When it was logged, ns.
    pub timestamp_ns: u64,
    /// Severity.
    pub level: LogLevel,
    /// The text.
    pub message: &'a str,
    /// Who logged it (e.g. the stage: `detect`).
    pub name: &'a str,
    /// Source file, or empty.
    pub file: &'a str,
    /// Source line, or 0.
    pub line: u32,
}

foxglove_schema!(Log<'_>, "foxglove.Log", "Log.bin");

impl Encode for Log<'_> {
    const SCHEMA_NAME: &'static str = Log::SCHEMA_NAME;

    fn schema() -> Schema<'static> {
        schema(Log::SCHEMA_NAME, Log::DESCRIPTOR)
    }

    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError> {
        let mut m = Proto::new(buf);
        m.time(1, self.timestamp_ns);
        m.int(2, self.level as i64);
        m.string(3, self.message);
        m.string(4, self.name);
        m.string(5, self.file);
        m.fixed32(6, self.line);
        Ok(())
    }
}
