//! The `detect` stage's baseline detector: coloured blobs in a packed RGB8
//! image, found by chromaticity and connected components on a sampled grid.
//!
//! It exists so the pipeline has a real, fast, deterministic detector to
//! run end to end against the synthetic world (`reachline-world`), whose
//! objects are flat-coloured and Lambert-shaded: chromaticity
//! `(r, g, b) / (r + g + b)` does not change with shading, so one reference
//! colour per class suffices, and a chroma floor (`max - min` channel)
//! rejects the grey floor and the dark background in a few instructions.
//!
//! Per frame it allocates nothing once its scratch has grown, and it is
//! exact: the SIMD prefilter over grey rows and the colour table behind
//! the per-sample test are shortcuts proven (and tested, on all 2^24
//! colours) to give the answer of the plain per-pixel definition.
//!
//! ```
//! use reachline_detect::{Blob, ColourBlobs};
//! use std::path::Path;
//!
//! let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/detectors/colour_blobs.toml");
//! let mut detector = ColourBlobs::load(&path)?;
//! let (width, height) = (64u32, 48u32);
//! let mut rgb = vec![96u8; (width * height * 3) as usize]; // grey floor
//! for v in 10..20 {
//!     for u in 20..30 {
//!         let i = ((v * width + u) * 3) as usize;
//!         rgb[i..i + 3].copy_from_slice(&[110, 15, 15]); // red_ball, half lit
//!     }
//! }
//! let mut blobs: Vec<Blob> = Vec::new();
//! detector.detect(&rgb, width, height, width * 3, &mut blobs)?;
//! assert_eq!(blobs.len(), 1);
//! // 64 px across is under the file's samples_across = 320: stride 1, every pixel of 20..=29.
//! assert_eq!((blobs[0].class, blobs[0].u, blobs[0].v), (1, 24.5, 14.5));
//! # Ok::<(), reachline_detect::DetectError>(())
//! ```
//!
//! The config format is documented in `config/detectors/README.md` and in [`file`](mod@file).

mod blob;
mod detector;
mod error;
pub mod file;
mod label;
mod spec;

pub use blob::Blob;
pub use detector::ColourBlobs;
pub use error::DetectError;
pub use spec::{Class, ColourBlobsSpec, Connectivity, DEFAULT_MAX_DETECTIONS, MAX_CLASSES, MAX_DETECTIONS};
