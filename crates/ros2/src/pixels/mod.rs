//! The per-frame copies from an [`Image`] into the pipeline's buffers:
//! tightly packed RGB bytes and depth in integer units.
//!
//! Both check the image's layout again (`step`, the data's length: two comparisons) and the
//! output's size, so neither indexes out of bounds whatever the message says; then they go row by
//! row, skipping each row's padding, in plain loops over `chunks_exact` the compiler vectorises.

mod color;
mod depth;

pub use color::copy_color;
pub use depth::{DepthCopy, copy_depth};

use crate::check::Refusal;
use crate::msg::Image;

/// Refuses an output buffer that is not `channels` elements per pixel of `image`.
fn output(image: &Image<'_>, channels: u64, len: usize) -> Result<(), Refusal> {
    let need = u64::from(image.width) * u64::from(image.height) * channels;
    if len as u64 != need {
        return Err(Refusal::OutputSize { len, width: image.width, height: image.height, need });
    }
    Ok(())
}
