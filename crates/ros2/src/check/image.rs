//! [`color`] and [`depth`]: an image's encoding, size and row layout.

use crate::check::Refusal;
use crate::msg::Image;

/// A colour encoding the pipeline takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorEncoding {
    /// `rgb8`: red, green, blue bytes.
    Rgb8,
    /// `bgr8`: blue, green, red bytes (OpenCV's order, what many drivers publish).
    Bgr8,
    /// `mono8`: one grey byte.
    Mono8,
}

impl ColorEncoding {
    /// The encodings accepted, as a refusal lists them.
    pub const ACCEPTED: &str = "rgb8, bgr8, mono8";

    /// The encoding named `s` in `sensor_msgs/image_encodings.hpp`, if it is one of these.
    pub fn from_ros(s: &str) -> Option<Self> {
        match s {
            "rgb8" => Some(Self::Rgb8),
            "bgr8" => Some(Self::Bgr8),
            "mono8" => Some(Self::Mono8),
            _ => None,
        }
    }

    /// The ROS name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rgb8 => "rgb8",
            Self::Bgr8 => "bgr8",
            Self::Mono8 => "mono8",
        }
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> u32 {
        match self {
            Self::Rgb8 | Self::Bgr8 => 3,
            Self::Mono8 => 1,
        }
    }
}

/// A depth encoding the pipeline takes (REP 118).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthEncoding {
    /// `16UC1` (or `mono16`): millimetres, 0 = no depth.
    Mm16,
    /// `32FC1`: metres, NaN (or ±inf, or ≤ 0) = no depth.
    M32F,
}

impl DepthEncoding {
    /// The encodings accepted, as a refusal lists them.
    pub const ACCEPTED: &str = "16UC1 (mm), mono16 (mm), 32FC1 (m)";

    /// The encoding named `s`, if it is one of these.
    pub fn from_ros(s: &str) -> Option<Self> {
        match s {
            "16UC1" | "mono16" => Some(Self::Mm16),
            "32FC1" => Some(Self::M32F),
            _ => None,
        }
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> u32 {
        match self {
            Self::Mm16 => 2,
            Self::M32F => 4,
        }
    }
}

/// Where an image's rows are in its data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub(crate) width: usize,
    /// Bytes between row starts.
    pub(crate) step: usize,
    /// Bytes of pixels in a row (`width * bytes_per_pixel`, at most `step`).
    pub(crate) row_bytes: usize,
}

/// Checks `step` and the data's length for pixels of `bytes_per_pixel`.
pub(crate) fn layout(image: &Image<'_>, bytes_per_pixel: u32) -> Result<Layout, Refusal> {
    let (width, height, step) = (image.width, image.height, image.step);
    let min = u64::from(width) * u64::from(bytes_per_pixel);
    if u64::from(step) < min {
        return Err(Refusal::StepTooShort { step, width, bytes_per_pixel, min });
    }
    let need = u64::from(step) * u64::from(height);
    let len = image.data.len();
    if (len as u64) < need {
        return Err(Refusal::DataTooShort { len, step, height, need });
    }
    if (len as u64) > need {
        return Err(Refusal::DataTooLong { len, step, height, need });
    }
    // Both fit in usize: they are at most the data's length.
    Ok(Layout { width: width as usize, step: step as usize, row_bytes: min as usize })
}

fn size(image: &Image<'_>, width: u32, height: u32) -> Result<(), Refusal> {
    if (image.width, image.height) != (width, height) {
        return Err(Refusal::SizeMismatch {
            width: image.width,
            height: image.height,
            expected_width: width,
            expected_height: height,
        });
    }
    Ok(())
}

/// Checks a colour image: a [`ColorEncoding`], `width`x`height`, rows that fit `step` and
/// `data` of `step * height` bytes. `is_bigendian` does not matter to 8-bit channels.
pub fn color(image: &Image<'_>, width: u32, height: u32) -> Result<ColorEncoding, Refusal> {
    let Some(encoding) = ColorEncoding::from_ros(image.encoding) else {
        return Err(Refusal::UnsupportedEncoding {
            role: "colour",
            encoding: image.encoding.to_owned(),
            accepted: ColorEncoding::ACCEPTED,
        });
    };
    size(image, width, height)?;
    layout(image, encoding.bytes_per_pixel())?;
    Ok(encoding)
}

/// Checks a depth image like [`color`]. Big-endian pixels are taken ([`crate::pixels`] swaps
/// them).
pub fn depth(image: &Image<'_>, width: u32, height: u32) -> Result<DepthEncoding, Refusal> {
    let Some(encoding) = DepthEncoding::from_ros(image.encoding) else {
        return Err(Refusal::UnsupportedEncoding {
            role: "depth",
            encoding: image.encoding.to_owned(),
            accepted: DepthEncoding::ACCEPTED,
        });
    };
    size(image, width, height)?;
    layout(image, encoding.bytes_per_pixel())?;
    Ok(encoding)
}
