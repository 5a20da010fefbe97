//! [`Blob`]: one detection, laid out like the wire's `Detection` so the
//! stage copies it field by field.

/// One connected component of one class.
///
/// Coordinates are full-resolution pixels with OpenCV's convention (pixel
/// centres at integer coordinates). Only sampled pixels are seen, so at
/// stride `s` the box spans the outermost *sampled* pixel centres and may
/// fall short of the true extent by up to `s - 1` px on each side; the
/// centroid is the mean of the sampled centres, an unbiased estimate of the
/// region's centroid (no half-pixel shift is added).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// The class id from the config.
    pub class: u16,
    /// Centroid column, px.
    pub u: f64,
    /// Centroid row, px.
    pub v: f64,
    /// Smallest column of the box, px.
    pub box_min_u: f64,
    /// Smallest row of the box, px.
    pub box_min_v: f64,
    /// Largest column of the box, px (>= `box_min_u`).
    pub box_max_u: f64,
    /// Largest row of the box, px (>= `box_min_v`).
    pub box_max_v: f64,
    /// How close the blob's mean colour is to the class's, in [0, 1]:
    /// `1 - d / tolerance`, `d` the chromaticity distance of the samples'
    /// summed colour to the reference. 1 is the reference hue exactly (at
    /// any brightness), 0 the edge of the tolerance. Taken from the sum,
    /// not per sample, so a frame costs three additions a sample for it.
    pub score: f32,
    /// Pixels on the sampled grid (multiply by `stride²` for an area in px).
    pub pixels: u32,
}
