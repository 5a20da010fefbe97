//! `sensor_msgs/msg/CompressedImage`, as a marker's texture.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::Header;

/// `sensor_msgs/msg/CompressedImage`: an encoded image (PNG, JPEG). Unlike [`super::Image`] it
/// owns its bytes: it is here as a field of [`super::Marker`], which reachline builds and
/// publishes, and which is almost always empty.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CompressedImage {
    /// Capture time and the camera's optical frame.
    pub header: Header,
    /// The encoding: `png`, `jpeg` (image_transport spells out more, `bgr8; jpeg compressed
    /// bgr8`).
    pub format: String,
    /// The encoded image.
    pub data: Vec<u8>,
}

impl CompressedImage {
    /// The ROS name.
    pub const TYPE: &str = "sensor_msgs/msg/CompressedImage";
    /// Bytes of the smallest on the wire (an empty header, `format` and `data`): the bound on
    /// a lying element count.
    pub(crate) const MIN_CDR_BYTES: usize = Header::MIN_CDR_BYTES + 4 + 4;

    /// Reads the layout (`header`, `string format`, `uint8[] data`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(CompressedImage { header: Header::read(r)?, format: r.string()?.to_owned(), data: r.byte_seq()?.to_vec() })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.format);
        w.byte_seq(&self.data);
    }
}
