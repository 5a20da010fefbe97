//! `ImageHeader`: the user header of an image or depth frame sent as a `[u8]` slice.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::finite;
use crate::{Header, WireError};

/// How an image's bytes encode its pixels ([`ImageHeader::encoding`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Encoding {
    /// 3 bytes per pixel: red, green, blue, 8 bits each.
    Rgb8 = 1,
    /// 2 bytes per pixel: native-endian `u16` raw depth; metres = raw / `depth_units_per_metre`;
    /// 0 means no depth.
    DepthU16 = 2,
    /// 4 bytes per pixel: native-endian `f32` depth in metres; 0 or NaN means no depth.
    DepthF32 = 3,
}

impl Encoding {
    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> u32 {
        match self {
            Encoding::Rgb8 => 3,
            Encoding::DepthU16 => 2,
            Encoding::DepthF32 => 4,
        }
    }

    /// The code stored in [`ImageHeader::encoding`].
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The encoding for a code; `None` for an unknown one (0 is never a code).
    pub fn from_code(code: u32) -> Option<Encoding> {
        match code {
            1 => Some(Encoding::Rgb8),
            2 => Some(Encoding::DepthU16),
            3 => Some(Encoding::DepthF32),
            _ => None,
        }
    }
}

/// The user header of an image or depth frame; the pixels are the sample's `[u8]` payload.
///
/// Rows are `stride_bytes` apart and the payload is exactly `stride_bytes * height` bytes.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.ImageHeader.v3")]
#[repr(C)]
pub struct ImageHeader {
    /// Sequence, capture time, the camera's optical frame, latency trail.
    pub header: Header,
    /// Pixels per row, 1 to [`ImageHeader::MAX_SIDE`].
    pub width: u32,
    /// Rows, 1 to [`ImageHeader::MAX_SIDE`].
    pub height: u32,
    /// An [`Encoding`] code.
    pub encoding: u32,
    /// Bytes from one row's start to the next, at least `width * bytes_per_pixel`.
    pub stride_bytes: u32,
    /// For [`Encoding::DepthU16`]: raw units per metre (1000 for mm, 5000 for TUM), finite and
    /// > 0. For [`Encoding::DepthF32`] it is 1.0 (the values are metres) and for RGB8 it is 0.
    pub depth_units_per_metre: f64,
}

// An image's bytes start right after this header in a sample: its alignment is what aligns a
// depth frame's u16 (the image services ask for no payload alignment of their own).
const _: () = assert!(align_of::<ImageHeader>() == 8 && size_of::<ImageHeader>().is_multiple_of(8));

impl ImageHeader {
    /// The largest width or height accepted: anything bigger is a corrupt header.
    pub const MAX_SIDE: u32 = 8192;

    /// A header for a tightly packed image (`stride_bytes = width * bytes_per_pixel`), with
    /// `depth_units_per_metre` set as the encoding requires (the `depth_units_per_metre`
    /// argument is used only for [`Encoding::DepthU16`]).
    pub fn packed(
        header: Header,
        width: u32,
        height: u32,
        encoding: Encoding,
        depth_units_per_metre: f64,
    ) -> ImageHeader {
        let depth_units_per_metre = match encoding {
            Encoding::Rgb8 => 0.0,
            Encoding::DepthU16 => depth_units_per_metre,
            Encoding::DepthF32 => 1.0,
        };
        ImageHeader {
            header,
            width,
            height,
            encoding: encoding.code(),
            stride_bytes: width.saturating_mul(encoding.bytes_per_pixel()),
            depth_units_per_metre,
        }
    }

    /// The payload length this header describes, `stride_bytes * height`.
    pub fn payload_len(&self) -> usize {
        self.stride_bytes as usize * self.height as usize
    }

    /// The encoding, or the error for an unknown code.
    pub fn encoding(&self) -> Result<Encoding, WireError> {
        Encoding::from_code(self.encoding).ok_or(WireError::UnknownCode { field: "encoding", code: self.encoding })
    }

    /// Checks the header, the encoding, the sizes and the depth scale against a received
    /// payload of `payload_len` bytes.
    pub fn validate(&self, payload_len: usize) -> Result<(), WireError> {
        self.header.validate()?;
        let encoding = self.encoding()?;
        let geometry = |reason| WireError::BadImageGeometry {
            width: self.width,
            height: self.height,
            stride_bytes: self.stride_bytes,
            payload_len,
            reason,
        };
        if !(1..=Self::MAX_SIDE).contains(&self.width) || !(1..=Self::MAX_SIDE).contains(&self.height) {
            return Err(geometry("width and height must be 1 to 8192"));
        }
        let row = u64::from(self.width) * u64::from(encoding.bytes_per_pixel());
        if u64::from(self.stride_bytes) < row {
            return Err(geometry("stride is shorter than a row of pixels"));
        }
        if u64::from(self.stride_bytes) > 2 * row + 64 {
            return Err(geometry("stride is more than twice a row (plus 64 B) of pixels"));
        }
        if u64::from(self.stride_bytes) * u64::from(self.height) != payload_len as u64 {
            return Err(geometry("stride * height is not the payload length"));
        }
        let scale = self.depth_units_per_metre;
        match encoding {
            Encoding::Rgb8 if scale != 0.0 => {
                Err(WireError::OutOfRange { field: "depth_units_per_metre", value: scale, allowed: "0 for RGB8" })
            }
            Encoding::DepthU16 if finite("depth_units_per_metre", scale)? <= 0.0 => Err(WireError::OutOfRange {
                field: "depth_units_per_metre",
                value: scale,
                allowed: "> 0 for DEPTH_U16",
            }),
            Encoding::DepthF32 if scale != 1.0 => Err(WireError::OutOfRange {
                field: "depth_units_per_metre",
                value: scale,
                allowed: "1 for DEPTH_F32 (metres)",
            }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FrameName;

    fn header() -> Header {
        Header::new(1, 10, FrameName::new("camera_optical").unwrap())
    }

    #[test]
    fn packed_images_validate_against_their_payload() {
        let rgb = ImageHeader::packed(header(), 640, 480, Encoding::Rgb8, 5000.0);
        assert_eq!(rgb.payload_len(), 640 * 480 * 3);
        rgb.validate(640 * 480 * 3).unwrap();
        assert_eq!(rgb.depth_units_per_metre, 0.0);
        ImageHeader::packed(header(), 640, 480, Encoding::DepthU16, 5000.0).validate(640 * 480 * 2).unwrap();
        ImageHeader::packed(header(), 1, 1, Encoding::DepthF32, 0.0).validate(4).unwrap();
        let padded = ImageHeader { stride_bytes: 641 * 3, ..rgb };
        padded.validate(641 * 3 * 480).unwrap();
    }

    #[test]
    fn rejects_a_payload_of_the_wrong_length() {
        let rgb = ImageHeader::packed(header(), 640, 480, Encoding::Rgb8, 0.0);
        let err = rgb.validate(640 * 480 * 3 - 1).unwrap_err();
        assert!(matches!(err, WireError::BadImageGeometry { reason: "stride * height is not the payload length", .. }));
        assert!(err.to_string().contains("payload 921599 B"), "{err}");
    }

    #[test]
    fn rejects_absurd_sizes_strides_and_codes() {
        let rgb = ImageHeader::packed(header(), 640, 480, Encoding::Rgb8, 0.0);
        let huge = ImageHeader::packed(header(), 8193, 1, Encoding::Rgb8, 0.0);
        assert!(matches!(huge.validate(8193 * 3), Err(WireError::BadImageGeometry { .. })));
        let empty = ImageHeader { width: 0, stride_bytes: 0, ..rgb };
        assert!(matches!(empty.validate(0), Err(WireError::BadImageGeometry { .. })));
        let short_stride = ImageHeader { stride_bytes: 640 * 3 - 1, ..rgb };
        assert!(matches!(short_stride.validate((640 * 3 - 1) * 480), Err(WireError::BadImageGeometry { .. })));
        let unknown = ImageHeader { encoding: 0, ..rgb };
        assert_eq!(unknown.validate(640 * 480 * 3), Err(WireError::UnknownCode { field: "encoding", code: 0 }));
        assert!(ImageHeader::default().validate(0).is_err());
    }

    #[test]
    fn rejects_bad_depth_scales() {
        let depth = ImageHeader::packed(header(), 2, 2, Encoding::DepthU16, 1000.0);
        for bad in [0.0, -1.0, f64::INFINITY] {
            let err = ImageHeader { depth_units_per_metre: bad, ..depth }.validate(8).unwrap_err();
            assert!(matches!(err, WireError::OutOfRange { .. } | WireError::NonFinite { .. }), "{bad}: {err}");
        }
        let nan = ImageHeader { depth_units_per_metre: f64::NAN, ..depth }.validate(8).unwrap_err();
        assert!(matches!(nan, WireError::NonFinite { field: "depth_units_per_metre", .. }));
        let f32_scaled = ImageHeader::packed(header(), 2, 2, Encoding::DepthF32, 0.0);
        let err = ImageHeader { depth_units_per_metre: 1000.0, ..f32_scaled }.validate(16).unwrap_err();
        assert!(matches!(err, WireError::OutOfRange { field: "depth_units_per_metre", .. }));
    }
}
