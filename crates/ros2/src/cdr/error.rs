//! [`CdrError`]: why bytes are not the CDR message they should be.

/// Why a CDR message could not be read. Offsets count from the message's first byte (the
/// encapsulation header included), as a hex dump of it shows them.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Fewer bytes than the encapsulation header.
    #[error("a CDR message of {len} B is shorter than its 4-byte encapsulation header")]
    NoHeader {
        /// The message's length.
        len: usize,
    },
    /// A representation other than plain CDR (`00 00` or `00 01`).
    #[error(
        "CDR encapsulation {id:#06x} is not supported: only plain CDR (0x0001 little-endian, \
         0x0000 big-endian), which ROS 2 uses for its messages"
    )]
    Encapsulation {
        /// The header's first two bytes, big-endian.
        id: u16,
    },
    /// The message ends (or a length field claims more than remains) before a field.
    #[error("CDR message truncated at byte {offset}: {what} needs {need} B, {remain} B remain")]
    Truncated {
        /// Where the field starts.
        offset: usize,
        /// What was being read (`a u32`, `a sequence of 12 f64`).
        what: &'static str,
        /// Bytes it needs (a `u64`: a corrupt count times an element size may exceed `usize`).
        need: u64,
        /// Bytes left in the message.
        remain: usize,
    },
    /// A string whose last byte is not the NUL its length counts.
    #[error("CDR string at byte {offset} ({len} B with its NUL) does not end in NUL")]
    StringNotTerminated {
        /// Where the string's bytes start.
        offset: usize,
        /// Its length field.
        len: u32,
    },
    /// A string that is not UTF-8, which ROS 2's `string` must be.
    #[error("CDR string at byte {offset} is not UTF-8")]
    NotUtf8 {
        /// Where the string's bytes start.
        offset: usize,
    },
    /// A `bool` other than 0 or 1.
    #[error("CDR bool at byte {offset} is {value}, neither 0 nor 1")]
    BadBool {
        /// Where it is.
        offset: usize,
        /// Its byte.
        value: u8,
    },
    /// Bytes after the last field beyond the at most 3 of padding a DDS implementation may add
    /// to round the payload up to 4 bytes: the message is not of the type it was decoded as.
    #[error("{count} B follow the message's last field at byte {offset} (at most 3 B of padding may)")]
    TrailingBytes {
        /// Where the last field ended.
        offset: usize,
        /// How many bytes follow.
        count: usize,
    },
}
