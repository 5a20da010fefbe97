//! [`Reader`]: fields out of CDR bytes, borrowing strings and byte sequences from them.

use super::{CdrError, HEADER_LEN};

/// Reads a CDR message field by field. Every read checks the bytes remain first, so a truncated
/// or lying message is an error, never a panic, and a length field is checked against what
/// remains before anything is allocated for it.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    little_endian: bool,
}

macro_rules! primitive {
    ($(#[$doc:meta])* $name:ident, $ty:ty, $what:literal) => {
        $(#[$doc])*
        pub fn $name(&mut self) -> Result<$ty, CdrError> {
            let b = self.array::<{ size_of::<$ty>() }>($what)?;
            Ok(if self.little_endian { <$ty>::from_le_bytes(b) } else { <$ty>::from_be_bytes(b) })
        }
    };
}

impl<'a> Reader<'a> {
    /// A reader of `bytes`, a whole message: refused unless it starts with a plain-CDR
    /// encapsulation header.
    pub fn new(bytes: &'a [u8]) -> Result<Self, CdrError> {
        let Some(header) = bytes.get(..HEADER_LEN) else {
            return Err(CdrError::NoHeader { len: bytes.len() });
        };
        // The options (bytes 2 and 3) carry at most the count of end padding: nothing to read.
        let little_endian = match [header[0], header[1]] {
            [0x00, 0x01] => true,
            [0x00, 0x00] => false,
            id => return Err(CdrError::Encapsulation { id: u16::from_be_bytes(id) }),
        };
        Ok(Self { bytes, pos: HEADER_LEN, little_endian })
    }

    /// Whether the message is little-endian (encapsulation `00 01`).
    pub fn is_little_endian(&self) -> bool {
        self.little_endian
    }

    /// The offset of the next byte to read, from the message's first byte.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// Ends the message: only up to 3 bytes of end padding may remain.
    pub fn finish(self) -> Result<(), CdrError> {
        match self.remaining() {
            0..=3 => Ok(()),
            count => Err(CdrError::TrailingBytes { offset: self.pos, count }),
        }
    }

    fn truncated(&self, what: &'static str, need: u64) -> CdrError {
        CdrError::Truncated { offset: self.pos, what, need, remain: self.remaining() }
    }

    /// Skips the padding before a primitive of `size` bytes.
    fn align(&mut self, size: usize, what: &'static str) -> Result<(), CdrError> {
        let pad = (size - (self.pos - HEADER_LEN) % size) % size;
        if pad > self.remaining() {
            return Err(self.truncated(what, (pad + size) as u64));
        }
        self.pos += pad;
        Ok(())
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], CdrError> {
        if n > self.remaining() {
            return Err(self.truncated(what, n as u64));
        }
        let out = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    /// `N` bytes aligned to `N` (the bytes of one primitive).
    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], CdrError> {
        self.align(N, what)?;
        let mut out = [0; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    primitive!(
        /// An `uint8` (`byte`, `char`).
        u8, u8, "a u8"
    );
    primitive!(
        /// An `uint16`.
        u16, u16, "a u16"
    );
    primitive!(
        /// An `uint32`.
        u32, u32, "a u32"
    );
    primitive!(
        /// An `int32`.
        i32, i32, "an i32"
    );
    primitive!(
        /// An `uint64`.
        u64, u64, "a u64"
    );
    primitive!(
        /// A `float32`.
        f32, f32, "an f32"
    );
    primitive!(
        /// A `float64`.
        f64, f64, "an f64"
    );

    /// A `bool`: 0 or 1, anything else refused (as Fast-CDR does).
    pub fn bool(&mut self) -> Result<bool, CdrError> {
        let offset = self.pos;
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(CdrError::BadBool { offset, value }),
        }
    }

    /// A `string`, borrowed. A length of 0 (no NUL) is read as empty, as some middlewares
    /// write an empty string that way.
    pub fn string(&mut self) -> Result<&'a str, CdrError> {
        let len = self.u32()?;
        if len == 0 {
            return Ok("");
        }
        let offset = self.pos;
        let bytes = self.take(len as usize, "a string")?;
        let (text, nul) = bytes.split_at(bytes.len() - 1);
        if nul != [0] {
            return Err(CdrError::StringNotTerminated { offset, len });
        }
        std::str::from_utf8(text).map_err(|_| CdrError::NotUtf8 { offset })
    }

    /// A sequence's element count, refused if `count * min_element_bytes` exceeds what
    /// remains: a caller may then reserve `count` elements without a lying count making it
    /// allocate more than the message's size allows.
    pub fn seq_len(&mut self, min_element_bytes: usize) -> Result<usize, CdrError> {
        let count = self.u32()? as usize;
        let need = count as u64 * min_element_bytes as u64;
        if need > self.remaining() as u64 {
            return Err(self.truncated("a sequence", need));
        }
        Ok(count)
    }

    /// A sequence of `T`, each element read by `read`. `min_element_bytes` (at least 1) is
    /// the fewest bytes an element takes on the wire, bounding a lying count as
    /// [`Reader::seq_len`] does before the `Vec` is reserved.
    pub fn seq<T>(
        &mut self,
        min_element_bytes: usize,
        mut read: impl FnMut(&mut Self) -> Result<T, CdrError>,
    ) -> Result<Vec<T>, CdrError> {
        let n = self.seq_len(min_element_bytes)?;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            out.push(read(self)?);
        }
        Ok(out)
    }

    /// `n` bytes, unaligned and borrowed (the elements of a `uint8[]`).
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        self.take(n, "a byte array")
    }

    /// A `uint8[]` sequence, borrowed.
    pub fn byte_seq(&mut self) -> Result<&'a [u8], CdrError> {
        let n = self.seq_len(1)?;
        self.take(n, "a byte sequence")
    }

    /// A `float64[N]` fixed array.
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }

    /// A `float64[]` sequence.
    pub fn f64_seq(&mut self) -> Result<Vec<f64>, CdrError> {
        let n = self.seq_len(size_of::<f64>())?;
        (0..n).map(|_| self.f64()).collect()
    }
}
