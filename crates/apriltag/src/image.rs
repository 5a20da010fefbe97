//! An 8-bit grey image borrowed from its owner.

/// The buffer does not hold `stride * (height - 1) + width` bytes, or the sizes are out of range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("image of {width} x {height}, stride {stride}: {len} bytes, expected at least {expected}")]
pub struct ImageError {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Bytes a row.
    pub stride: u32,
    /// Bytes given.
    pub len: usize,
    /// Bytes needed.
    pub expected: usize,
}

/// An 8-bit grey image borrowed from its owner (a loaned frame, a decoded file).
#[derive(Debug, Clone, Copy)]
pub struct Gray<'a> {
    width: u32,
    height: u32,
    stride: u32,
    data: &'a [u8],
}

impl<'a> Gray<'a> {
    /// Checks that `data` holds `height` rows of `stride >= width` bytes.
    pub fn new(width: u32, height: u32, stride: u32, data: &'a [u8]) -> Result<Self, ImageError> {
        let expected = (stride as usize) * (height.saturating_sub(1) as usize) + width as usize;
        let fits = i32::try_from(width).is_ok() && i32::try_from(height).is_ok() && i32::try_from(stride).is_ok();
        if !fits || stride < width || width == 0 || height == 0 || data.len() < expected {
            return Err(ImageError { width, height, stride, len: data.len(), expected });
        }
        Ok(Self { width, height, stride, data })
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }
}

impl Gray<'_> {
    /// Bytes a row.
    pub fn stride(&self) -> u32 {
        self.stride
    }

    /// The rows, `stride` bytes apart.
    pub fn data(&self) -> &[u8] {
        self.data
    }

    /// The pixel at (`x`, `y`), which must be inside the image.
    pub(crate) fn at(&self, x: u32, y: u32) -> f64 {
        f64::from(self.data[y as usize * self.stride as usize + x as usize])
    }

    /// Bilinear intensity at (`u`, `v`) (pixel centres at integers), `None` outside the pixel
    /// centres' hull.
    pub fn sample(&self, u: f64, v: f64) -> Option<f64> {
        if !(u >= 0.0 && v >= 0.0 && u <= f64::from(self.width - 1) && v <= f64::from(self.height - 1)) {
            return None;
        }
        let (x, y) = ((u as u32).min(self.width.saturating_sub(2)), (v as u32).min(self.height.saturating_sub(2)));
        let (a, b) = (u - f64::from(x), v - f64::from(y));
        let (x1, y1) = ((x + 1).min(self.width - 1), (y + 1).min(self.height - 1));
        Some(
            (1.0 - a) * (1.0 - b) * self.at(x, y)
                + a * (1.0 - b) * self.at(x1, y)
                + (1.0 - a) * b * self.at(x, y1)
                + a * b * self.at(x1, y1),
        )
    }
}

/// Rec. 601 luma of an RGB pixel, as a camera's grey output would be.
#[inline(always)]
pub fn luma(p: &[u8]) -> u8 {
    ((299 * u32::from(p[0]) + 587 * u32::from(p[1]) + 114 * u32::from(p[2]) + 500) / 1000) as u8
}
