//! Plain CDR (OMG XCDR1) as ROS 2 serializes messages, in a bag and on the wire.
//!
//! A message is a 4-byte encapsulation header, then its fields in declaration order. Each
//! primitive is aligned to its own size (1, 2, 4 or 8), measured from the end of the header; a
//! string is a `u32` length counting its NUL, the bytes and the NUL; a sequence is a `u32`
//! element count, then the elements; a fixed array is its elements alone. Nested structs add
//! no alignment of their own and nothing pads the end.
//!
//! The header's first two bytes name the representation: `00 01` little-endian, what every
//! ROS 2 middleware writes on x86 and ARM, and `00 00` big-endian. [`Reader`] takes both (the
//! byte order is a flag on each primitive read; byte arrays need no swap), [`Writer`] writes
//! little-endian. Parameter-list and XCDR2 representations are refused: ROS 2 does not use them
//! for its message types.

mod error;
mod reader;
mod writer;

pub use error::CdrError;
pub use reader::Reader;
pub use writer::Writer;

/// The encapsulation header of little-endian plain CDR.
pub const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// The encapsulation header of big-endian plain CDR.
pub const HEADER_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];
/// Bytes before the first field; alignment is measured from here.
pub const HEADER_LEN: usize = 4;
