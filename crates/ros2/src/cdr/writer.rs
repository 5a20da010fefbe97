//! [`Writer`]: a CDR message built field by field, little-endian.

use super::{HEADER_LE, HEADER_LEN};

/// Writes a little-endian plain-CDR message: the header, then each field aligned as
/// [`super::Reader`] expects it.
#[derive(Debug, Clone)]
pub struct Writer {
    bytes: Vec<u8>,
}

impl Default for Writer {
    fn default() -> Self {
        Self::with_capacity(64)
    }
}

macro_rules! primitive {
    ($(#[$doc:meta])* $name:ident, $ty:ty) => {
        $(#[$doc])*
        pub fn $name(&mut self, v: $ty) {
            self.align(size_of::<$ty>());
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    };
}

impl Writer {
    /// An empty message (the header alone).
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty message with room for `capacity` bytes of fields.
    pub fn with_capacity(capacity: usize) -> Self {
        let mut bytes = Vec::with_capacity(HEADER_LEN + capacity);
        bytes.extend_from_slice(&HEADER_LE);
        Self { bytes }
    }

    /// The message.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    fn align(&mut self, size: usize) {
        let pad = (size - (self.bytes.len() - HEADER_LEN) % size) % size;
        self.bytes.resize(self.bytes.len() + pad, 0);
    }

    primitive!(
        /// An `uint8`.
        u8, u8
    );
    primitive!(
        /// An `uint16`.
        u16, u16
    );
    primitive!(
        /// An `uint32`.
        u32, u32
    );
    primitive!(
        /// An `int32`.
        i32, i32
    );
    primitive!(
        /// An `uint64`.
        u64, u64
    );
    primitive!(
        /// A `float32`.
        f32, f32
    );
    primitive!(
        /// A `float64`.
        f64, f64
    );

    /// A `bool`, as 0 or 1.
    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }

    /// A `string`: its length with the NUL, the bytes, the NUL.
    ///
    /// # Panics
    /// If it is 4 GiB or longer, which CDR cannot express.
    pub fn string(&mut self, s: &str) {
        self.seq_len(s.len() + 1);
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
    }

    /// A sequence's element count.
    ///
    /// # Panics
    /// If it exceeds `u32::MAX`, which CDR cannot express.
    pub fn seq_len(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("a CDR sequence holds at most u32::MAX elements"));
    }

    /// A sequence: its count, then each element written by `write`.
    ///
    /// # Panics
    /// If it holds more than `u32::MAX` elements, which CDR cannot express.
    pub fn seq<T>(&mut self, items: &[T], mut write: impl FnMut(&T, &mut Self)) {
        self.seq_len(items.len());
        for item in items {
            write(item, self);
        }
    }

    /// Raw bytes, unaligned (the elements of a `uint8[]`).
    pub fn bytes(&mut self, b: &[u8]) {
        self.bytes.extend_from_slice(b);
    }

    /// A `uint8[]` sequence.
    pub fn byte_seq(&mut self, b: &[u8]) {
        self.seq_len(b.len());
        self.bytes(b);
    }

    /// A `float64[N]` fixed array.
    pub fn f64_array(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }

    /// A `float64[]` sequence.
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.seq_len(v.len());
        self.f64_array(v);
    }
}
