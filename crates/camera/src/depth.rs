//! Depth in the RGB-D convention: z along the optical axis, metres.
//!
//! Raw sensor depth is `u16` with a scale (units per metre: 1000 for
//! millimetres, 5000 for the TUM RGB-D benchmark) or `f32` metres. Zero
//! means "no return" on every sensor; zero, NaN, negative and out-of-range
//! depths are invalid and never back-projected.

use thiserror::Error;

/// Why a depth value is invalid.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum DepthError {
    /// Zero: the sensor had no return.
    #[error("depth is zero (no return)")]
    Zero,
    /// NaN or infinite.
    #[error("depth is not finite")]
    NonFinite,
    /// Negative.
    #[error("depth {0} m is negative")]
    Negative(f64),
    /// Outside the sensor's valid range.
    #[error("depth {depth_m} m is outside the valid range [{min_m}, {max_m}] m")]
    OutOfRange {
        /// The depth.
        depth_m: f64,
        /// The range's lower end.
        min_m: f64,
        /// The range's upper end.
        max_m: f64,
    },
    /// No valid depth in a sampling window.
    #[error("no valid depth among the {total} pixels of the window")]
    NoValidSample {
        /// Pixels inspected.
        total: usize,
    },
    /// A depth scale that is not a positive finite number.
    #[error("depth scale {0} must be a positive finite number of units per metre")]
    Scale(f64),
    /// A range with min > max or non-finite / negative ends.
    #[error("depth range [{0}, {1}] m is not a valid range")]
    Range(f64, f64),
    /// The pixel buffer's length does not match width x height.
    #[error("depth buffer holds {len} values, expected {width}x{height}")]
    BufferSize {
        /// Values in the buffer.
        len: usize,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
}

/// The valid depth range of a sensor, metres (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthRange {
    min_m: f64,
    max_m: f64,
}

impl DepthRange {
    /// Any positive finite depth.
    pub const ANY: Self = Self { min_m: 0.0, max_m: f64::MAX };

    /// A range `[min_m, max_m]`, refused unless `0 <= min_m <= max_m` and both are finite.
    pub fn new(min_m: f64, max_m: f64) -> Result<Self, DepthError> {
        if min_m.is_finite() && max_m.is_finite() && min_m >= 0.0 && min_m <= max_m {
            Ok(Self { min_m, max_m })
        } else {
            Err(DepthError::Range(min_m, max_m))
        }
    }

    /// Lower end, metres.
    pub fn min_m(&self) -> f64 {
        self.min_m
    }

    /// Upper end, metres.
    pub fn max_m(&self) -> f64 {
        self.max_m
    }
}

/// Raw units per metre of a `u16` depth image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthScale(f64);

impl DepthScale {
    /// Millimetres (RealSense, Azure Kinect, ROS `16UC1`).
    pub const MILLIMETRES: Self = Self(1000.0);
    /// The TUM RGB-D benchmark's 5000 units per metre.
    pub const TUM: Self = Self(5000.0);

    /// A scale, refused unless positive and finite.
    pub fn new(units_per_metre: f64) -> Result<Self, DepthError> {
        if units_per_metre.is_finite() && units_per_metre > 0.0 {
            Ok(Self(units_per_metre))
        } else {
            Err(DepthError::Scale(units_per_metre))
        }
    }

    /// Units per metre.
    pub fn units_per_metre(&self) -> f64 {
        self.0
    }

    /// A raw value in metres (0 stays 0, i.e. invalid).
    pub fn to_metres(&self, raw: u16) -> f64 {
        raw as f64 / self.0
    }
}

/// Checks one depth value, returning it when valid.
pub fn validate_depth(depth_m: f64, range: &DepthRange) -> Result<f64, DepthError> {
    if !depth_m.is_finite() {
        Err(DepthError::NonFinite)
    } else if depth_m == 0.0 {
        Err(DepthError::Zero)
    } else if depth_m < 0.0 {
        Err(DepthError::Negative(depth_m))
    } else if depth_m < range.min_m || depth_m > range.max_m {
        Err(DepthError::OutOfRange { depth_m, min_m: range.min_m, max_m: range.max_m })
    } else {
        Ok(depth_m)
    }
}

/// The pixels of a depth image, borrowed (from shared memory, later).
#[derive(Debug, Clone, Copy)]
pub enum DepthPixels<'a> {
    /// Raw `u16` with its scale.
    U16(&'a [u16], DepthScale),
    /// Metres as `f32` (NaN for no return, as ROS `32FC1`).
    F32(&'a [f32]),
}

/// A row-major depth image.
#[derive(Debug, Clone, Copy)]
pub struct DepthImage<'a> {
    width: u32,
    height: u32,
    pixels: DepthPixels<'a>,
}

/// A robust depth for a detection: the median of the valid depths in a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustDepth {
    /// The median valid depth, metres.
    pub depth_m: f64,
    /// The window actually sampled (clipped to the image): `[u0, u1] x [v0, v1]`, inclusive.
    pub window: [u32; 4],
    /// Valid depths found in the window.
    pub valid: usize,
    /// Pixels in the window.
    pub total: usize,
}

impl<'a> DepthImage<'a> {
    /// A depth image, refused if the buffer is not `width * height` long.
    pub fn new(width: u32, height: u32, pixels: DepthPixels<'a>) -> Result<Self, DepthError> {
        let len = match pixels {
            DepthPixels::U16(d, _) => d.len(),
            DepthPixels::F32(d) => d.len(),
        };
        if len != width as usize * height as usize {
            return Err(DepthError::BufferSize { len, width, height });
        }
        Ok(Self { width, height, pixels })
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depth at integer pixel `(u, v)` in metres, unchecked for validity
    /// (0 or NaN means no return). `None` outside the image.
    pub fn raw_metres(&self, u: u32, v: u32) -> Option<f64> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let i = v as usize * self.width as usize + u as usize;
        Some(match self.pixels {
            DepthPixels::U16(d, s) => s.to_metres(d[i]),
            DepthPixels::F32(d) => d[i] as f64,
        })
    }

    /// The median of the valid depths in a `(2 half + 1)²` window centred on
    /// the pixel nearest `(u, v)`, clipped to the image. Edges of objects mix
    /// foreground and background; the median keeps whichever covers most of
    /// the window instead of averaging them into empty space.
    pub fn robust_depth(&self, u: f64, v: f64, half: u32, range: &DepthRange) -> Result<RobustDepth, DepthError> {
        let (uc, vc) = (u.round(), v.round());
        if !(uc >= 0.0 && vc >= 0.0 && uc < self.width as f64 && vc < self.height as f64) {
            return Err(DepthError::NoValidSample { total: 0 });
        }
        let (uc, vc) = (uc as u32, vc as u32);
        let window = [
            uc.saturating_sub(half),
            (uc + half).min(self.width - 1),
            vc.saturating_sub(half),
            (vc + half).min(self.height - 1),
        ];
        let mut valid = Vec::with_capacity(((2 * half + 1) * (2 * half + 1)) as usize);
        let mut total = 0;
        for vv in window[2]..=window[3] {
            for uu in window[0]..=window[1] {
                total += 1;
                if let Some(d) = self.raw_metres(uu, vv).and_then(|d| validate_depth(d, range).ok()) {
                    valid.push(d);
                }
            }
        }
        if valid.is_empty() {
            return Err(DepthError::NoValidSample { total });
        }
        valid.sort_by(f64::total_cmp);
        let n = valid.len();
        let depth_m = if n % 2 == 1 { valid[n / 2] } else { 0.5 * (valid[n / 2 - 1] + valid[n / 2]) };
        Ok(RobustDepth { depth_m, window, valid: n, total })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_depths_are_named() {
        let r = DepthRange::new(0.2, 10.0).unwrap();
        assert_eq!(validate_depth(0.0, &r), Err(DepthError::Zero));
        assert_eq!(validate_depth(f64::NAN, &r), Err(DepthError::NonFinite));
        assert_eq!(validate_depth(-1.0, &r), Err(DepthError::Negative(-1.0)));
        assert!(matches!(validate_depth(10.5, &r), Err(DepthError::OutOfRange { .. })));
        assert!(matches!(validate_depth(0.1, &r), Err(DepthError::OutOfRange { .. })));
        assert_eq!(validate_depth(2.0, &r), Ok(2.0));
        assert!(DepthRange::new(2.0, 1.0).is_err());
        assert!(DepthScale::new(0.0).is_err());
    }

    #[test]
    fn robust_depth_is_the_median_of_valid_samples() {
        // 5x3 image in TUM units; a hole (0) and an edge (far background).
        #[rustfmt::skip]
        let raw: [u16; 15] = [
            10000, 10000, 0,     50000, 50000,
            10000, 10000, 10000, 50000, 50000,
            10000, 0,     10000, 10000, 50000,
        ];
        let img = DepthImage::new(5, 3, DepthPixels::U16(&raw, DepthScale::TUM)).unwrap();
        let d = img.robust_depth(2.0, 1.0, 1, &DepthRange::ANY).unwrap();
        assert_eq!(d.window, [1, 3, 0, 2]);
        assert_eq!((d.valid, d.total), (7, 9));
        assert_eq!(d.depth_m, 2.0); // 5 of the 7 valid samples are at 2 m
        // Clipped at the corner.
        let d = img.robust_depth(0.0, 0.0, 1, &DepthRange::ANY).unwrap();
        assert_eq!(d.total, 4);
        // All invalid.
        let holes = [0u16; 4];
        let img = DepthImage::new(2, 2, DepthPixels::U16(&holes, DepthScale::TUM)).unwrap();
        assert_eq!(img.robust_depth(0.5, 0.5, 2, &DepthRange::ANY), Err(DepthError::NoValidSample { total: 4 }));
        assert!(DepthImage::new(3, 2, DepthPixels::U16(&holes, DepthScale::TUM)).is_err());
    }
}
