//! [`copy_depth`]: millimetres or metres to the pipeline's integer depth units.

use crate::check::{DepthEncoding, Layout, Refusal, layout};
use crate::msg::Image;

/// What [`copy_depth`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DepthCopy {
    /// Pixels with depth (nonzero output).
    pub valid: u64,
    /// Pixels that had a depth the output units cannot hold (beyond `u16::MAX` units, or a
    /// positive depth that rounds to 0), written as 0 (no depth).
    pub out_of_range: u64,
}

/// Copies `image` into `out` (`width * height` values) at `units_per_m`, rounding to the nearest
/// unit.
///
/// `16UC1` is millimetres: at 1000 units per metre a straight copy, otherwise scaled in integer
/// arithmetic. `32FC1` is metres; NaN, ±inf (REP 118: too far or too near to measure) and
/// depths ≤ 0 are no depth (0). The product of an `f32` and a `u16` is exact in `f64`, so the
/// rounding is exact too. Big-endian pixels (`is_bigendian`) are swapped.
pub fn copy_depth(
    image: &Image<'_>,
    encoding: DepthEncoding,
    units_per_m: u16,
    out: &mut [u16],
) -> Result<DepthCopy, Refusal> {
    if units_per_m == 0 {
        return Err(Refusal::BadDepthUnits { units_per_m });
    }
    let l = layout(image, encoding.bytes_per_pixel())?;
    super::output(image, 1, out.len())?;
    if out.is_empty() {
        return Ok(DepthCopy::default());
    }
    let big = image.is_bigendian;
    let mut count = DepthCopy::default();
    for (row, out_row) in rows(image.data, l, out) {
        let c = match encoding {
            DepthEncoding::Mm16 if units_per_m == 1000 => copy_mm(row, out_row, big),
            DepthEncoding::Mm16 => scale_mm(row, out_row, big, u32::from(units_per_m)),
            DepthEncoding::M32F => scale_m(row, out_row, big, f64::from(units_per_m)),
        };
        count.valid += c.valid;
        count.out_of_range += c.out_of_range;
    }
    Ok(count)
}

fn rows<'d, 'o>(data: &'d [u8], l: Layout, out: &'o mut [u16]) -> impl Iterator<Item = (&'d [u8], &'o mut [u16])> {
    data.chunks_exact(l.step).map(move |row| &row[..l.row_bytes]).zip(out.chunks_exact_mut(l.width))
}

fn u16_at(b: &[u8], big: bool) -> u16 {
    let b = [b[0], b[1]];
    if big { u16::from_be_bytes(b) } else { u16::from_le_bytes(b) }
}

// The byte order is tested per pixel rather than per row (two copies of each loop): the branch
// is loop-invariant, which the compiler hoists.
fn copy_mm(row: &[u8], out: &mut [u16], big: bool) -> DepthCopy {
    let mut valid = 0;
    for (o, b) in out.iter_mut().zip(row.chunks_exact(2)) {
        *o = u16_at(b, big);
        valid += u64::from(*o != 0);
    }
    DepthCopy { valid, out_of_range: 0 }
}

fn scale_mm(row: &[u8], out: &mut [u16], big: bool, units_per_m: u32) -> DepthCopy {
    let (mut valid, mut out_of_range) = (0, 0);
    for (o, b) in out.iter_mut().zip(row.chunks_exact(2)) {
        let mm = u32::from(u16_at(b, big));
        // mm * units / 1000, to the nearest unit; 65535 * 65535 + 500 fits in u32.
        let v = (mm * units_per_m + 500) / 1000;
        *o = if v > u32::from(u16::MAX) { 0 } else { v as u16 };
        valid += u64::from(*o != 0);
        out_of_range += u64::from(mm != 0 && *o == 0);
    }
    DepthCopy { valid, out_of_range }
}

fn scale_m(row: &[u8], out: &mut [u16], big: bool, units_per_m: f64) -> DepthCopy {
    let (mut valid, mut out_of_range) = (0, 0);
    for (o, b) in out.iter_mut().zip(row.chunks_exact(4)) {
        let b = [b[0], b[1], b[2], b[3]];
        let m = f64::from(f32::from_bits(if big { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) }));
        let has_depth = m.is_finite() && m > 0.0;
        // `as` saturates (and takes NaN to 0); has_depth rules out the rest.
        let v = (m * units_per_m + 0.5) as u32;
        *o = if has_depth && v <= u32::from(u16::MAX) { v as u16 } else { 0 };
        valid += u64::from(*o != 0);
        out_of_range += u64::from(has_depth && *o == 0);
    }
    DepthCopy { valid, out_of_range }
}
