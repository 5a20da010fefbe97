//! `foxglove.FrameTransforms`: the frame tree (world, body, camera), for Foxglove's 3D panel.

use super::{finite, foxglove_schema, schema};
use crate::proto::{Fields, Proto, Value, decode_doubles, decode_time};
use crate::{Encode, RecordError, Schema};

/// One edge of the frame tree: `X_PC`, the child frame's pose in the parent frame, so
/// `p_P = X_PC * p_C` (the project's monogram convention; Foxglove's is the same).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTransform<'a> {
    /// Time the transform holds at, ns.
    pub timestamp_ns: u64,
    /// Parent frame P (e.g. `world`).
    pub parent_frame_id: &'a str,
    /// Child frame C (e.g. `base_link`).
    pub child_frame_id: &'a str,
    /// `p_PC`: the child's origin in the parent frame, m.
    pub translation: [f64; 3],
    /// `q_PC`: the child's orientation, unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

/// `foxglove.FrameTransforms`: several transforms in one message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTransforms<'a> {
    /// The transforms.
    pub transforms: &'a [FrameTransform<'a>],
}

foxglove_schema!(FrameTransforms<'_>, "foxglove.FrameTransforms", "FrameTransforms.bin");

/// Decodes a recorded `foxglove.FrameTransforms` into its transforms (frame ids borrowed from
/// `bytes`); fails naming what is malformed, or a non-finite translation or rotation.
pub fn decode_frame_transforms(bytes: &[u8]) -> Result<Vec<FrameTransform<'_>>, RecordError> {
    fn text<'b>(b: &'b [u8], what: &str) -> Result<&'b str, RecordError> {
        std::str::from_utf8(b).map_err(|_| RecordError::InvalidMessage {
            schema: FrameTransforms::SCHEMA_NAME,
            reason: format!("{what} is not UTF-8"),
        })
    }
    let schema = FrameTransforms::SCHEMA_NAME;
    let invalid = |reason: String| RecordError::InvalidMessage { schema, reason };
    let mut out = Vec::new();
    let mut f = Fields::new(bytes);
    while let Some((field, value)) = f.next_field().map_err(invalid)? {
        let (1, Value::Len(body)) = (field, value) else { continue };
        let mut t = FrameTransform {
            timestamp_ns: 0,
            parent_frame_id: "",
            child_frame_id: "",
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        let mut g = Fields::new(body);
        while let Some((field, value)) = g.next_field().map_err(invalid)? {
            match (field, value) {
                (1, Value::Len(b)) => t.timestamp_ns = decode_time(b).map_err(invalid)?,
                (2, Value::Len(b)) => t.parent_frame_id = text(b, "parent_frame_id")?,
                (3, Value::Len(b)) => t.child_frame_id = text(b, "child_frame_id")?,
                (4, Value::Len(b)) => t.translation = decode_doubles::<3>(b).map_err(invalid)?,
                (5, Value::Len(b)) => t.rotation = decode_doubles::<4>(b).map_err(invalid)?,
                _ => {}
            }
        }
        finite(schema, "translation", &t.translation)?;
        finite(schema, "rotation", &t.rotation)?;
        out.push(t);
    }
    Ok(out)
}

impl Encode for FrameTransforms<'_> {
    const SCHEMA_NAME: &'static str = FrameTransforms::SCHEMA_NAME;

    fn schema() -> Schema<'static> {
        schema(FrameTransforms::SCHEMA_NAME, FrameTransforms::DESCRIPTOR)
    }

    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError> {
        for t in self.transforms {
            finite(Self::SCHEMA_NAME, "translation", &t.translation)?;
            finite(Self::SCHEMA_NAME, "rotation", &t.rotation)?;
        }
        let mut m = Proto::new(buf);
        for t in self.transforms {
            m.message(1, |m| {
                m.time(1, t.timestamp_ns);
                m.string(2, t.parent_frame_id);
                m.string(3, t.child_frame_id);
                m.vector3(4, t.translation);
                m.quaternion(5, t.rotation);
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_returns_what_was_encoded() {
        let tf = [
            FrameTransform {
                timestamp_ns: 1_700_000_000_123_456_789,
                parent_frame_id: "world",
                child_frame_id: "base_link",
                translation: [1.5, -0.25, 0.0],
                rotation: [0.0, 0.0, 0.38268343236508984, 0.9238795325112867],
            },
            FrameTransform {
                timestamp_ns: 5,
                parent_frame_id: "base_link",
                child_frame_id: "camera_optical",
                translation: [0.3, 0.0, 0.8],
                rotation: [-0.5, 0.5, -0.5, 0.5],
            },
        ];
        let mut bytes = Vec::new();
        FrameTransforms { transforms: &tf }.encode(&mut bytes).unwrap();
        assert_eq!(decode_frame_transforms(&bytes).unwrap(), tf);
        assert!(decode_frame_transforms(&bytes[..bytes.len() - 3]).is_err(), "cut off");
    }
}
