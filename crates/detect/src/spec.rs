//! [`ColourBlobsSpec`]: what the detector is told to look for, and the
//! checks every value passes before a detector is built from it.

use crate::DetectError;

/// The most classes a detector takes: each sampled pixel that passes the
/// chroma floor is compared with every class in turn.
pub const MAX_CLASSES: usize = 64;

/// The most detections per frame: what one wire `Detections` message holds.
pub const MAX_DETECTIONS: usize = 128;

/// The detections kept when a detector file does not say: the largest 32 blobs.
pub const DEFAULT_MAX_DETECTIONS: usize = 32;

/// One colour class.
#[derive(Debug, Clone, PartialEq)]
pub struct Class {
    /// A unique, non-empty name (e.g. the world object's name).
    pub name: String,
    /// The id reported in [`Blob::class`](crate::Blob::class): unique and
    /// non-zero, so a zeroed wire `Detection` never reads as a real class.
    pub id: u16,
    /// The reference colour. Only its chromaticity is used, so any shade of
    /// it works; its chroma (`max - min` channel) must reach the detector's
    /// `min_chroma`, or no pixel of it could ever pass the floor.
    pub rgb: [u8; 3],
}

/// Which neighbours join a component on the sampled grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    /// Left, right, up, down.
    Four,
    /// Also the diagonals: a thin slanted edge, sampled, stays in one piece.
    Eight,
}

/// Everything the detector needs, validated by [`ColourBlobsSpec::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBlobsSpec {
    /// The classes, at least one, at most [`MAX_CLASSES`]. When a pixel is
    /// within tolerance of two, the nearer wins (the earlier on a tie).
    pub classes: Vec<Class>,
    /// Sample every `stride`-th pixel of every `stride`-th row, from (0, 0); >= 1.
    /// Unused when `samples_across` is set.
    pub stride: u32,
    /// When set, the stride follows the frame: `max(1, width / samples_across)`,
    /// so every camera is sampled on a grid about this many samples wide and
    /// the detector's work per frame does not grow with the resolution, as a
    /// network with a fixed input size does not. `min_pixels` stays in
    /// samples, so a blob's threshold is the same share of the view. >= 1.
    pub samples_across: Option<u32>,
    /// A component needs at least this many samples to be reported; >= 1.
    pub min_pixels: u32,
    /// Largest Euclidean distance between a pixel's chromaticity
    /// `(r, g, b) / (r + g + b)` and a class's that still matches, in (0, 0.5].
    /// 8-bit rounding of a colour shaded down to 45 % moves it by < 0.005.
    pub tolerance: f64,
    /// Pixels with `max(r, g, b) - min(r, g, b)` below this are rejected
    /// before any division; >= 1. Unlike HSV saturation it is not divided
    /// by brightness, so dark pixels, whose chromaticity is noise, fail too.
    pub min_chroma: u8,
    /// Keep at most this many blobs, the largest; 1 to [`MAX_DETECTIONS`].
    pub max_detections: usize,
    /// Which neighbours join a component.
    pub connectivity: Connectivity,
}

/// A value that fails validation: entry, key, message.
pub(crate) struct Invalid {
    pub entry: String,
    pub key: &'static str,
    pub message: String,
}

impl From<Invalid> for DetectError {
    fn from(e: Invalid) -> Self {
        DetectError::Spec { entry: e.entry, key: e.key, message: e.message }
    }
}

impl ColourBlobsSpec {
    /// The stride for a frame `width` pixels wide.
    pub fn stride_for(&self, width: u32) -> u32 {
        match self.samples_across {
            Some(n) => (width / n.max(1)).max(1),
            None => self.stride,
        }
    }

    /// Checks every value; the error names the entry (`top level` or
    /// `class[i] (name)`) and the key.
    pub fn validate(&self) -> Result<(), DetectError> {
        self.check().map_err(DetectError::from)
    }

    pub(crate) fn check(&self) -> Result<(), Invalid> {
        let top = |key: &'static str, message: String| Invalid { entry: "top level".into(), key, message };
        if self.classes.is_empty() {
            return Err(top("class", "no classes: give at least one [[class]]".into()));
        }
        if self.classes.len() > MAX_CLASSES {
            return Err(top("class", format!("{} classes; at most {MAX_CLASSES} are supported", self.classes.len())));
        }
        if self.stride == 0 {
            return Err(top("stride", "0: must be at least 1 (1 = every pixel)".into()));
        }
        if self.samples_across == Some(0) {
            return Err(top("samples_across", "0: must be at least 1".into()));
        }
        if self.min_pixels == 0 {
            return Err(top("min_pixels", "0: must be at least 1".into()));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance <= 0.5) {
            return Err(top("tolerance", format!("{}: must be in (0, 0.5]", self.tolerance)));
        }
        if self.min_chroma == 0 {
            return Err(top(
                "min_chroma",
                "0: must be in 1..=255 (0 would let black through, whose chromaticity is undefined)".into(),
            ));
        }
        if !(1..=MAX_DETECTIONS).contains(&self.max_detections) {
            return Err(top("max_detections", format!("{}: must be in 1..={MAX_DETECTIONS}", self.max_detections)));
        }
        for (i, c) in self.classes.iter().enumerate() {
            let at = |key: &'static str, message: String| Invalid {
                entry: format!("class[{i}] ({})", c.name),
                key,
                message,
            };
            if c.name.is_empty() {
                return Err(at("name", "must not be empty".into()));
            }
            let earlier = &self.classes[..i];
            if earlier.iter().any(|p| p.name == c.name) {
                return Err(at("name", format!("'{}' is used by an earlier class; names must be unique", c.name)));
            }
            if c.id == 0 {
                return Err(at("id", "0 is reserved (a zeroed wire detection); use 1..=65535".into()));
            }
            if let Some(p) = earlier.iter().find(|p| p.id == c.id) {
                return Err(at("id", format!("{} is used by '{}'; ids must be unique", c.id, p.name)));
            }
            let chroma = c.rgb.iter().max().unwrap_or(&0) - c.rgb.iter().min().unwrap_or(&0);
            if chroma < self.min_chroma {
                return Err(at(
                    "rgb",
                    format!(
                        "{:?} has chroma (max - min) {chroma}, below min_chroma {}: no pixel of this colour could match",
                        c.rgb, self.min_chroma
                    ),
                ));
            }
        }
        Ok(())
    }
}
