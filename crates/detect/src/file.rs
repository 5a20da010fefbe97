//! Colour blob detector files (TOML). The format is documented in
//! `config/detectors/README.md`; in short:
//!
//! ```toml
//! stride = 2            # optional, default 2: every 2nd pixel of every 2nd row
//! # samples_across = 320 # optional, instead of stride: stride = max(1, width / 320) per frame
//! min_pixels = 8        # samples a blob needs
//! tolerance = 0.05      # chromaticity distance, (0, 0.5]
//! min_chroma = 40       # max(r, g, b) - min(r, g, b) floor, 1..=255
//! max_detections = 32   # optional, default 32; 1..=128
//! connectivity = 8      # optional, default 8; or 4
//!
//! [[class]]
//! name = "red_ball"
//! id = 1                # non-zero, unique
//! rgb = [220, 30, 30]
//! ```
//!
//! Unknown keys are refused, and every invalid value is an error naming
//! the file, the entry (`top level`, `class[2] (blue_box)`), the key and the value.

use std::path::Path;

use reachline_config::ConfigError;
use serde::Deserialize;

use crate::DetectError;
use crate::spec::{Class, ColourBlobsSpec, Connectivity, DEFAULT_MAX_DETECTIONS};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    stride: Option<u32>,
    samples_across: Option<u32>,
    min_pixels: u32,
    tolerance: f64,
    min_chroma: u32,
    max_detections: Option<u32>,
    connectivity: Option<u32>,
    #[serde(default)]
    class: Vec<ClassDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClassDoc {
    name: String,
    id: u16,
    rgb: [u8; 3],
}

/// Reads and validates a detector file.
pub fn load(path: &Path) -> Result<ColourBlobsSpec, DetectError> {
    let text = reachline_config::read(path)?;
    parse(&text, path)
}

/// Parses and validates detector TOML; `path` names the file in errors.
pub fn parse(text: &str, path: &Path) -> Result<ColourBlobsSpec, DetectError> {
    let doc: Doc = reachline_config::from_toml(text, path)?;
    let top = |key: &'static str, message: String| -> DetectError {
        ConfigError::value(path, "top level", key, message).into()
    };
    let min_chroma = u8::try_from(doc.min_chroma)
        .map_err(|_| top("min_chroma", format!("{}: must be in 1..=255", doc.min_chroma)))?;
    let connectivity = match doc.connectivity.unwrap_or(8) {
        4 => Connectivity::Four,
        8 => Connectivity::Eight,
        other => return Err(top("connectivity", format!("{other}: accepted are 4 and 8"))),
    };
    if doc.stride.is_some() && doc.samples_across.is_some() {
        return Err(top(
            "samples_across",
            "given together with stride: give one (stride fixes the step, samples_across derives it from the frame width)"
                .into(),
        ));
    }
    let spec = ColourBlobsSpec {
        classes: doc.class.into_iter().map(|c| Class { name: c.name, id: c.id, rgb: c.rgb }).collect(),
        stride: doc.stride.unwrap_or(2),
        samples_across: doc.samples_across,
        min_pixels: doc.min_pixels,
        tolerance: doc.tolerance,
        min_chroma,
        max_detections: doc.max_detections.unwrap_or(DEFAULT_MAX_DETECTIONS as u32) as usize,
        connectivity,
    };
    spec.check().map_err(|e| ConfigError::value(path, e.entry, e.key, e.message))?;
    Ok(spec)
}
