//! `std_msgs/msg/ColorRGBA`.

use crate::cdr::{CdrError, Reader, Writer};

/// `std_msgs/msg/ColorRGBA`: a colour, each channel in `[0, 1]`. The default is transparent
/// black (alpha 0), which RViz draws as nothing: set `a`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ColorRgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha: 1 opaque, 0 invisible.
    pub a: f32,
}

impl ColorRgba {
    /// The ROS name.
    pub const TYPE: &str = "std_msgs/msg/ColorRGBA";
    /// Bytes on the wire, padding before it aside: the bound on a lying element count.
    pub(crate) const CDR_BYTES: usize = 4 * 4;

    /// Reads the layout (`float32 r, g, b, a`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(ColorRgba { r: r.f32()?, g: r.f32()?, b: r.f32()?, a: r.f32()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        for c in [self.r, self.g, self.b, self.a] {
            w.f32(c);
        }
    }
}
