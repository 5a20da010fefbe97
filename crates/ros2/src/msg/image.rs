//! `sensor_msgs/msg/Image`, its pixels borrowed from the message bytes.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::Header;

/// `sensor_msgs/msg/Image`. `encoding` and `data` borrow from the decoded bytes: a 640x480
/// frame is not copied until [`crate::pixels`] copies it into the pipeline's buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image<'a> {
    /// Capture time and the optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding (`rgb8`, `16UC1`, ...; `sensor_msgs/image_encodings.hpp`).
    pub encoding: &'a str,
    /// Whether multi-byte pixels are big-endian (the field is a `uint8`; nonzero is true).
    pub is_bigendian: bool,
    /// Bytes per row, at least `width` times the pixel size (more when rows are padded).
    pub step: u32,
    /// `step * height` bytes, row after row.
    pub data: &'a [u8],
}

impl<'a> Image<'a> {
    /// The ROS name.
    pub const TYPE: &'static str = "sensor_msgs/msg/Image";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &'a [u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let image = Self::read(&mut r)?;
        r.finish()?;
        Ok(image)
    }

    /// Reads the layout.
    pub fn read(r: &mut Reader<'a>) -> Result<Self, CdrError> {
        Ok(Image {
            header: Header::read(r)?,
            height: r.u32()?,
            width: r.u32()?,
            encoding: r.string()?,
            is_bigendian: r.u8()? != 0,
            step: r.u32()?,
            data: r.byte_seq()?,
        })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(64 + self.header.frame_id.len() + self.data.len());
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.u32(self.height);
        w.u32(self.width);
        w.string(self.encoding);
        w.u8(u8::from(self.is_bigendian));
        w.u32(self.step);
        w.byte_seq(self.data);
    }
}
