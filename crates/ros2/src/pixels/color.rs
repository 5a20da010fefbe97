//! [`copy_color`]: any accepted colour encoding to packed RGB.

use crate::check::{ColorEncoding, Refusal, layout};
use crate::msg::Image;

/// Copies `image` into `out` as `width * height * 3` RGB bytes: `rgb8` as is, `bgr8` with red
/// and blue swapped, `mono8` with the grey in all three channels.
pub fn copy_color(image: &Image<'_>, encoding: ColorEncoding, out: &mut [u8]) -> Result<(), Refusal> {
    let l = layout(image, encoding.bytes_per_pixel())?;
    super::output(image, 3, out.len())?;
    if out.is_empty() {
        return Ok(());
    }
    let rows = image.data.chunks_exact(l.step).zip(out.chunks_exact_mut(l.width * 3));
    for (row, out_row) in rows {
        let row = &row[..l.row_bytes];
        match encoding {
            ColorEncoding::Rgb8 => out_row.copy_from_slice(row),
            ColorEncoding::Bgr8 => {
                for (o, i) in out_row.chunks_exact_mut(3).zip(row.chunks_exact(3)) {
                    o[0] = i[2];
                    o[1] = i[1];
                    o[2] = i[0];
                }
            }
            ColorEncoding::Mono8 => {
                for (o, &g) in out_row.chunks_exact_mut(3).zip(row) {
                    o.fill(g);
                }
            }
        }
    }
    Ok(())
}
