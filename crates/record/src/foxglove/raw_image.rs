//! `foxglove.RawImage`: an uncompressed colour or depth image.

use super::{foxglove_schema, schema};
use crate::proto::{Fields, Proto, Value, decode_time};
use crate::{Encode, RecordError, Schema};

/// The pixel layouts the pipeline produces, by their Foxglove (ROS `sensor_msgs`) names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageEncoding {
    /// 8-bit red, green, blue (`rgb8`).
    Rgb8,
    /// 8-bit blue, green, red (`bgr8`).
    Bgr8,
    /// 8-bit grey (`mono8`).
    Mono8,
    /// 16-bit unsigned depth, little-endian, in the camera's depth units (`16UC1`).
    Depth16,
    /// 32-bit float depth in metres, little-endian (`32FC1`).
    Depth32F,
}

impl ImageEncoding {
    /// The encoding string Foxglove reads.
    pub fn as_str(self) -> &'static str {
        match self {
            ImageEncoding::Rgb8 => "rgb8",
            ImageEncoding::Bgr8 => "bgr8",
            ImageEncoding::Mono8 => "mono8",
            ImageEncoding::Depth16 => "16UC1",
            ImageEncoding::Depth32F => "32FC1",
        }
    }

    /// The encoding named by a Foxglove encoding string (`rgb8`, `16UC1`, ...).
    pub fn parse(s: &str) -> Option<ImageEncoding> {
        [
            ImageEncoding::Rgb8,
            ImageEncoding::Bgr8,
            ImageEncoding::Mono8,
            ImageEncoding::Depth16,
            ImageEncoding::Depth32F,
        ]
        .into_iter()
        .find(|e| e.as_str() == s)
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> u32 {
        match self {
            ImageEncoding::Rgb8 | ImageEncoding::Bgr8 => 3,
            ImageEncoding::Mono8 => 1,
            ImageEncoding::Depth16 => 2,
            ImageEncoding::Depth32F => 4,
        }
    }
}

/// `foxglove.RawImage`: `height` rows of `step` bytes, the first `width * bytes_per_pixel` of
/// each row holding pixels. Foxglove's Image panel shows it directly (depth with a colour map).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawImage<'a> {
    /// Capture time, ns.
    pub timestamp_ns: u64,
    /// The optical frame the image is in (e.g. `camera_optical`), for the 3D panel.
    pub frame_id: &'a str,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Pixel layout.
    pub encoding: ImageEncoding,
    /// Bytes per row, at least `width * bytes_per_pixel`.
    pub step: u32,
    /// The pixels, at least `step * height` bytes (exactly that many are written).
    pub data: &'a [u8],
}

foxglove_schema!(RawImage<'_>, "foxglove.RawImage", "RawImage.bin");

impl RawImage<'_> {
    /// Checks that `step` fits a row and `data` holds every row, so Foxglove does not misdraw.
    pub fn validate(&self) -> Result<(), RecordError> {
        let invalid = |reason: String| Err(RecordError::InvalidMessage { schema: Self::SCHEMA_NAME, reason });
        let row = u64::from(self.width) * u64::from(self.encoding.bytes_per_pixel());
        if u64::from(self.step) < row {
            return invalid(format!(
                "step {} B is shorter than a row of {} {} pixels ({row} B)",
                self.step,
                self.width,
                self.encoding.as_str()
            ));
        }
        let need = u64::from(self.step) * u64::from(self.height);
        if (self.data.len() as u64) < need {
            return invalid(format!("data is {} B, step * height needs {need} B", self.data.len()));
        }
        Ok(())
    }
}

impl<'a> RawImage<'a> {
    /// Decodes a recorded `foxglove.RawImage`, borrowing the pixels and frame id from `bytes`;
    /// fails naming what is missing or malformed, and checks the result like [`Self::validate`].
    pub fn decode(bytes: &'a [u8]) -> Result<RawImage<'a>, RecordError> {
        let invalid = |reason: String| RecordError::InvalidMessage { schema: Self::SCHEMA_NAME, reason };
        let mut image = RawImage {
            timestamp_ns: 0,
            frame_id: "",
            width: 0,
            height: 0,
            encoding: ImageEncoding::Rgb8,
            step: 0,
            data: &[],
        };
        let mut encoding = None;
        let mut f = Fields::new(bytes);
        while let Some((field, value)) = f.next_field().map_err(invalid)? {
            match (field, value) {
                (1, Value::Len(t)) => image.timestamp_ns = decode_time(t).map_err(invalid)?,
                (2, Value::Fixed32(w)) => image.width = w,
                (3, Value::Fixed32(h)) => image.height = h,
                (4, Value::Len(e)) => {
                    let e = std::str::from_utf8(e).map_err(|_| invalid("encoding is not UTF-8".into()))?;
                    encoding = Some(ImageEncoding::parse(e).ok_or_else(|| invalid(format!("unknown encoding `{e}`")))?);
                }
                (5, Value::Fixed32(s)) => image.step = s,
                (6, Value::Len(d)) => image.data = d,
                (7, Value::Len(id)) => {
                    image.frame_id = std::str::from_utf8(id).map_err(|_| invalid("frame_id is not UTF-8".into()))?;
                }
                _ => {}
            }
        }
        image.encoding = encoding.ok_or_else(|| invalid("no encoding".into()))?;
        if image.width == 0 || image.height == 0 {
            return Err(invalid(format!("{} x {} pixels", image.width, image.height)));
        }
        image.validate()?;
        Ok(image)
    }
}

impl Encode for RawImage<'_> {
    const SCHEMA_NAME: &'static str = RawImage::SCHEMA_NAME;

    fn schema() -> Schema<'static> {
        schema(RawImage::SCHEMA_NAME, RawImage::DESCRIPTOR)
    }

    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError> {
        self.validate()?;
        let len = self.step as usize * self.height as usize;
        buf.reserve(len + 64);
        let mut m = Proto::new(buf);
        m.time(1, self.timestamp_ns);
        m.fixed32(2, self.width);
        m.fixed32(3, self.height);
        m.string(4, self.encoding.as_str());
        m.fixed32(5, self.step);
        m.bytes(6, &self.data[..len]);
        m.string(7, self.frame_id);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_returns_what_was_encoded_with_the_pixels_borrowed() {
        let pixels: Vec<u8> = (0..4 * 3 * 2).map(|i| i as u8).collect();
        let image = RawImage {
            timestamp_ns: 1_700_000_000_000_000_001,
            frame_id: "camera_optical",
            width: 4,
            height: 3,
            encoding: ImageEncoding::Depth16,
            step: 8,
            data: &pixels,
        };
        let mut bytes = Vec::new();
        image.encode(&mut bytes).unwrap();
        assert_eq!(RawImage::decode(&bytes).unwrap(), image);
        assert!(RawImage::decode(&bytes[..bytes.len() - 20]).is_err(), "cut inside the pixels");
        let mut renamed = bytes.clone();
        let at = renamed.windows(5).position(|w| w == b"16UC1").expect("the encoding string");
        renamed[at + 2] = b'X';
        let err = RawImage::decode(&renamed).unwrap_err().to_string();
        assert!(err.contains("16XC1"), "{err}");
    }
}
