//! OpenCV `FileStorage` YAML, as OpenCV's calibration samples write it.
//!
//! Its first line, `%YAML:1.0`, is not a valid YAML directive (YAML wants
//! `%YAML 1.0`), so strict parsers reject the file; it is blanked before
//! parsing, keeping line numbers. Matrices carry the `!!opencv-matrix` tag
//! over the same `{rows, cols, data}` mapping ROS uses, plus `dt`.

use super::node::Doc;
use super::{CameraFileError, resolve_model};
use crate::{Distortion, ModelName};

pub(super) fn is_file_storage(text: &str) -> bool {
    text.trim_start().starts_with("%YAML:") || text.contains("!!opencv-matrix")
}

/// Blanks the non-YAML `%YAML:1.0` line, keeping line numbers for errors.
pub(super) fn fix_directive(text: &str) -> String {
    text.lines().map(|l| if l.trim_start().starts_with("%YAML:") { "" } else { l }).collect::<Vec<_>>().join("\n")
}

/// The distortion of a FileStorage file, whose model follows from the coefficient count.
pub(super) fn distortion(
    doc: &Doc<'_>,
    model: Option<ModelName>,
    notes: &mut Vec<String>,
) -> Result<Distortion, CameraFileError> {
    let key = "distortion_coefficients";
    let (rows, cols, coefficients) = doc.matrix(key)?;
    if rows != 1 && cols != 1 {
        return Err(doc.invalid(key, format!("{rows}x{cols}"), "distortion coefficients are a 1xN or Nx1 vector"));
    }
    // OpenCV names no model: it follows from the count (4 and 5 are plumb_bob
    // with k3 = 0 or given, 8 is rational). 12 and 14 add thin-prism and tilt
    // terms that reachline does not model.
    let from_count = match coefficients.len() {
        4 | 5 => ModelName::PlumbBob,
        8 => ModelName::RationalPolynomial,
        n if model.is_none() => {
            return Err(doc.invalid(
                key,
                format!("{n} coefficients"),
                "OpenCV files with 4, 5 or 8 coefficients are supported (12 and 14 add thin-prism and tilt terms reachline does not model); for a fisheye calibration state --model equidistant",
            ));
        }
        _ => ModelName::PlumbBob,
    };
    let mut coefficients = coefficients;
    let chosen = model.unwrap_or(from_count);
    if chosen == ModelName::PlumbBob && coefficients.len() == 4 {
        coefficients.push(0.0);
        notes.push("4 coefficients read as plumb_bob k1, k2, p1, p2 with k3 = 0 (OpenCV's convention)".into());
    }
    if model.is_none() {
        notes.push(format!("OpenCV files do not name the model; {} coefficients read as {chosen}", coefficients.len()));
    }
    let from_file = if model.is_some() { None } else { Some(from_count) };
    let distortion = resolve_model(doc, key, from_file, model, &coefficients, notes)?;
    Ok(distortion)
}
