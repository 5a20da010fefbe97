//! `foxglove.FrameTransforms`: the frame tree (world, body, camera), for Foxglove's 3D panel.

use super::{finite, foxglove_schema, schema};
use crate::proto::Proto;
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
