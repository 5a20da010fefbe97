//! Protobuf wire-format encoding, by hand, for the few Foxglove messages this crate writes.
//!
//! Encoding protobuf takes five primitives (varint, fixed32, fixed64, length-delimited,
//! packed repeated), so a hand-written encoder replaces `prost` and its derive macro. Fields
//! are written in field-number order and proto3 defaults (0, "", empty) are left out, which is
//! what the reference implementation does: `tests/golden.rs` compares the bytes with Python
//! protobuf's output. Sub-messages are always written, even when empty, as the reference
//! implementation does for a set message field.

const VARINT: u32 = 0;
const FIXED64: u32 = 1;
const LEN: u32 = 2;
const FIXED32: u32 = 5;

/// A protobuf message being encoded into a byte buffer.
pub(crate) struct Proto<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Proto<'a> {
    /// Encodes into the end of `buf`.
    pub(crate) fn new(buf: &'a mut Vec<u8>) -> Self {
        Proto { buf }
    }

    fn varint(&mut self, mut value: u64) {
        while value >= 0x80 {
            self.buf.push((value as u8) | 0x80);
            value >>= 7;
        }
        self.buf.push(value as u8);
    }

    fn tag(&mut self, field: u32, wire_type: u32) {
        self.varint(u64::from((field << 3) | wire_type));
    }

    /// `uint32`/`uint64`/`int64` (non-negative values) and `bool`.
    pub(crate) fn uint(&mut self, field: u32, value: u64) {
        if value != 0 {
            self.tag(field, VARINT);
            self.varint(value);
        }
    }

    /// `int32`/`int64`/`enum`: negative values take ten bytes (two's complement), as specified.
    pub(crate) fn int(&mut self, field: u32, value: i64) {
        self.uint(field, value as u64);
    }

    /// `bool`.
    pub(crate) fn bool(&mut self, field: u32, value: bool) {
        self.uint(field, u64::from(value));
    }

    /// `fixed32`.
    pub(crate) fn fixed32(&mut self, field: u32, value: u32) {
        if value != 0 {
            self.tag(field, FIXED32);
            self.buf.extend_from_slice(&value.to_le_bytes());
        }
    }

    /// `double`. Only +0.0 is left out, so -0.0 survives the round trip.
    pub(crate) fn double(&mut self, field: u32, value: f64) {
        if value.to_bits() != 0 {
            self.tag(field, FIXED64);
            self.buf.extend_from_slice(&value.to_le_bytes());
        }
    }

    /// `string`.
    pub(crate) fn string(&mut self, field: u32, value: &str) {
        self.bytes(field, value.as_bytes());
    }

    /// `bytes`: copied straight into the buffer (an image is copied once here).
    pub(crate) fn bytes(&mut self, field: u32, value: &[u8]) {
        if !value.is_empty() {
            self.tag(field, LEN);
            self.varint(value.len() as u64);
            self.buf.extend_from_slice(value);
        }
    }

    /// `repeated double`, packed (the proto3 default).
    pub(crate) fn packed_doubles(&mut self, field: u32, values: &[f64]) {
        if !values.is_empty() {
            self.tag(field, LEN);
            self.varint(8 * values.len() as u64);
            for value in values {
                self.buf.extend_from_slice(&value.to_le_bytes());
            }
        }
    }

    /// A sub-message (or one element of a repeated one), written even when empty.
    ///
    /// The body goes into a scratch buffer first because its length prefix comes before it;
    /// sub-messages here are small (poses, colours), the large `bytes` fields are top-level.
    pub(crate) fn message(&mut self, field: u32, body: impl FnOnce(&mut Proto<'_>)) {
        let mut scratch = Vec::new();
        body(&mut Proto::new(&mut scratch));
        self.tag(field, LEN);
        self.varint(scratch.len() as u64);
        self.buf.extend_from_slice(&scratch);
    }

    /// A `google.protobuf.Timestamp` (or `Duration`) from nanoseconds: seconds and nanos.
    pub(crate) fn time(&mut self, field: u32, ns: u64) {
        self.message(field, |m| {
            m.uint(1, ns / 1_000_000_000);
            m.uint(2, ns % 1_000_000_000);
        });
    }

    /// A `foxglove.Vector3`.
    pub(crate) fn vector3(&mut self, field: u32, v: [f64; 3]) {
        self.message(field, |m| {
            m.double(1, v[0]);
            m.double(2, v[1]);
            m.double(3, v[2]);
        });
    }

    /// A `foxglove.Quaternion`, `[x, y, z, w]`.
    pub(crate) fn quaternion(&mut self, field: u32, q: [f64; 4]) {
        self.message(field, |m| {
            m.double(1, q[0]);
            m.double(2, q[1]);
            m.double(3, q[2]);
            m.double(4, q[3]);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(f: impl FnOnce(&mut Proto<'_>)) -> Vec<u8> {
        let mut buf = Vec::new();
        f(&mut Proto::new(&mut buf));
        buf
    }

    #[test]
    fn varints_follow_the_spec_examples() {
        // From the protobuf encoding guide: 150 in field 1 is 08 96 01.
        assert_eq!(encode(|p| p.uint(1, 150)), [0x08, 0x96, 0x01]);
        assert_eq!(encode(|p| p.uint(1, 0)), [] as [u8; 0], "proto3 leaves defaults out");
        assert_eq!(encode(|p| p.int(1, -1)), [0x08, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01]);
        assert_eq!(encode(|p| p.uint(16, 1)), [0x80, 0x01, 0x01], "field 16 needs a two-byte tag");
    }

    #[test]
    fn fixed_and_length_delimited_fields() {
        assert_eq!(encode(|p| p.fixed32(2, 640)), [0x15, 0x80, 0x02, 0x00, 0x00]);
        assert_eq!(encode(|p| p.string(2, "testing")), [0x12, 0x07, b't', b'e', b's', b't', b'i', b'n', b'g']);
        assert_eq!(encode(|p| p.double(1, 1.0)), [0x09, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
        assert_eq!(encode(|p| p.double(1, -0.0)).len(), 9, "-0.0 is not the default");
        assert_eq!(encode(|p| p.packed_doubles(5, &[1.0])), [0x2a, 0x08, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
        assert_eq!(encode(|p| p.message(3, |_| {})), [0x1a, 0x00], "an empty sub-message is still written");
        assert_eq!(encode(|p| p.time(1, 1_500_000_000)), [0x0a, 0x08, 0x08, 0x01, 0x10, 0x80, 0xca, 0xb5, 0xee, 0x01]);
    }
}
