//! `geometry_msgs/msg/TransformStamped` and `tf2_msgs/msg/TFMessage` (`/tf`, `/tf_static`).

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::Header;

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in `header.frame_id`
/// (`X_PC`, P the parent), at `header.stamp`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformStamped {
    /// When, and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's origin in the parent, metres.
    pub translation: [f64; 3],
    /// The child's orientation in the parent, `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
}

/// Bytes of the smallest `TransformStamped` on the wire (stamp, two frame ids of length 0 as
/// some writers send an empty string, no padding): the bound on a lying element count.
const MIN_TRANSFORM_BYTES: usize = 4 + 4 + 4 + 4 + 7 * 8;

impl TransformStamped {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/TransformStamped";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let t = Self::read(&mut r)?;
        r.finish()?;
        Ok(t)
    }

    /// Reads the layout (`header`, `child_frame_id`, `transform{translation, rotation}`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(TransformStamped {
            header: Header::read(r)?,
            child_frame_id: r.string()?.to_owned(),
            translation: r.f64_array()?,
            rotation_xyzw: r.f64_array()?,
        })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(128);
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.child_frame_id);
        w.f64_array(&self.translation);
        w.f64_array(&self.rotation_xyzw);
    }
}

/// `tf2_msgs/msg/TFMessage`: the transforms published together on `/tf` or `/tf_static`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl TfMessage {
    /// The ROS name.
    pub const TYPE: &str = "tf2_msgs/msg/TFMessage";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let transforms = r.seq(MIN_TRANSFORM_BYTES, TransformStamped::read)?;
        r.finish()?;
        Ok(TfMessage { transforms })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(8 + 128 * self.transforms.len());
        w.seq(&self.transforms, TransformStamped::write);
        w.into_bytes()
    }
}
