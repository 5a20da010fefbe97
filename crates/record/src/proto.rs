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

/// One field of a message being decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value<'a> {
    /// A varint (`uint*`, `int*`, `bool`, `enum`).
    Varint(u64),
    /// 8 bytes (`double`, `fixed64`).
    Fixed64(u64),
    /// Length-delimited (`string`, `bytes`, a sub-message, a packed repeated field).
    Len(&'a [u8]),
    /// 4 bytes (`fixed32`, `float`).
    Fixed32(u32),
}

impl<'a> Value<'a> {
    pub(crate) fn double(self) -> Option<f64> {
        match self {
            Value::Fixed64(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }
}

/// Reads a message's fields in order: the inverse of [`Proto`] for the wire types it writes.
/// Decoding is for replay, which reads back what this crate wrote; a malformed field is an error
/// naming its byte offset, never a panic.
pub(crate) struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Fields { bytes, at: 0 }
    }

    fn varint(&mut self) -> Result<u64, String> {
        let mut value = 0u64;
        for shift in (0..64).step_by(7) {
            let Some(&b) = self.bytes.get(self.at) else { return Err(format!("varint cut off at byte {}", self.at)) };
            self.at += 1;
            value |= u64::from(b & 0x7f) << shift;
            if b < 0x80 {
                return Ok(value);
            }
        }
        Err(format!("varint longer than ten bytes at byte {}", self.at))
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format!("{n} bytes at byte {} run past the message's {} bytes", self.at, self.bytes.len()));
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    /// The next field number and value; `None` at the end of the message.
    pub(crate) fn next_field(&mut self) -> Result<Option<(u32, Value<'a>)>, String> {
        if self.at >= self.bytes.len() {
            return Ok(None);
        }
        let tag = self.varint()?;
        let field = u32::try_from(tag >> 3).map_err(|_| format!("field number too large at byte {}", self.at))?;
        let value = match (tag & 7) as u32 {
            VARINT => Value::Varint(self.varint()?),
            FIXED64 => Value::Fixed64(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes"))),
            LEN => {
                let n = usize::try_from(self.varint()?).map_err(|_| "length too large".to_string())?;
                Value::Len(self.take(n)?)
            }
            FIXED32 => Value::Fixed32(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes"))),
            other => return Err(format!("wire type {other} at byte {}", self.at)),
        };
        Ok(Some((field, value)))
    }
}

/// A `google.protobuf.Timestamp` sub-message as nanoseconds.
pub(crate) fn decode_time(bytes: &[u8]) -> Result<u64, String> {
    let (mut seconds, mut nanos) = (0u64, 0u64);
    let mut f = Fields::new(bytes);
    while let Some((field, value)) = f.next_field()? {
        match (field, value) {
            (1, Value::Varint(s)) => seconds = s,
            (2, Value::Varint(n)) => nanos = n,
            _ => {}
        }
    }
    seconds.checked_mul(1_000_000_000).and_then(|s| s.checked_add(nanos)).ok_or_else(|| "timestamp overflows".into())
}

/// Up to `N` doubles of a `Vector3`/`Quaternion` sub-message, by field number 1..=N.
pub(crate) fn decode_doubles<const N: usize>(bytes: &[u8]) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    let mut f = Fields::new(bytes);
    while let Some((field, value)) = f.next_field()? {
        let k = field as usize;
        if let (true, Some(v)) = ((1..=N).contains(&k), value.double()) {
            out[k - 1] = v;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_reads_back_what_encoding_wrote() {
        let bytes = encode(|p| {
            p.uint(1, 150);
            p.double(2, -2.5);
            p.fixed32(3, 640);
            p.string(4, "rgb8");
            p.time(5, 1_500_000_007);
        });
        let mut f = Fields::new(&bytes);
        assert_eq!(f.next_field().unwrap(), Some((1, Value::Varint(150))));
        assert_eq!(f.next_field().unwrap().unwrap().1.double(), Some(-2.5));
        assert_eq!(f.next_field().unwrap(), Some((3, Value::Fixed32(640))));
        assert_eq!(f.next_field().unwrap(), Some((4, Value::Len(b"rgb8"))));
        let Some((5, Value::Len(t))) = f.next_field().unwrap() else { panic!("a timestamp") };
        assert_eq!(decode_time(t).unwrap(), 1_500_000_007);
        assert_eq!(f.next_field().unwrap(), None);
        // Cut anywhere inside a field: an error, not a panic.
        for cut in 1..bytes.len() {
            let mut f = Fields::new(&bytes[..cut]);
            let mut result = Ok(Some((0, Value::Varint(0))));
            while let Ok(Some(_)) = result {
                result = f.next_field();
            }
            if result.is_err() {
                continue;
            }
            assert!(matches!(result, Ok(None)), "cut {cut}");
        }
        assert!(Fields::new(&[0x0a, 0x05, 1]).next_field().unwrap_err().contains("run past"));
    }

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
