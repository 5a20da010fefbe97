//! [`DetectError`]: why a detector could not be built or a frame not searched.

use reachline_config::ConfigError;
use thiserror::Error;

/// Why a detector could not be built, or a frame could not be searched.
///
/// Config failures carry the file, entry and key; frame failures say which
/// of the caller's numbers is inconsistent. None of them is transient:
/// retrying the same call gives the same error.
#[derive(Debug, Error)]
pub enum DetectError {
    /// Reading, parsing, or a value of a config file (names the file, entry and key).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A value of a [`ColourBlobsSpec`](crate::ColourBlobsSpec) built in code is invalid.
    #[error("colour blob spec: {entry} key `{key}`: {message}")]
    Spec {
        /// Which entry, e.g. `top level` or `class[2] (blue_box)`.
        entry: String,
        /// The offending key.
        key: &'static str,
        /// The value, what is wrong with it, and what would be accepted.
        message: String,
    },
    /// The image has no pixels.
    #[error("image is {width}x{height}: width and height must be non-zero")]
    EmptyImage {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// The row stride cannot hold a row of packed RGB8.
    #[error("row stride {stride_bytes} bytes is less than a row of {width} px x 3 = {row_bytes} bytes")]
    RowStride {
        /// Bytes from one row to the next, as given.
        stride_bytes: u32,
        /// Width, px.
        width: u32,
        /// `width * 3`.
        row_bytes: u64,
    },
    /// The buffer ends before the last row does.
    #[error(
        "image buffer holds {len} bytes; {width}x{height} with rows {stride_bytes} bytes apart needs {needed} \
         ((height - 1) * stride + width * 3)"
    )]
    BufferTooShort {
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        needed: u64,
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
        /// Row stride, bytes.
        stride_bytes: u32,
    },
    /// The sampled grid has more than `u32::MAX` samples (component indices are `u32`).
    #[error("{width}x{height} at stride {stride} is {samples} samples; at most {} are supported", u32::MAX)]
    TooLarge {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
        /// The detector's sampling stride.
        stride: u32,
        /// Samples on the grid.
        samples: u64,
    },
}
