//! OpenCV `FileStorage` YAML, as OpenCV's calibration samples write it.
//!
//! Its first line, `%YAML:1.0`, is not a valid YAML directive (YAML wants
//! `%YAML 1.0`), so strict parsers reject the file; it is blanked before
//! parsing, keeping line numbers. Matrices carry the `!!opencv-matrix` tag
//! over the same `{rows, cols, data}` mapping ROS uses, plus `dt`.

use std::path::Path;

use super::node::Doc;
use super::{CameraFile, CameraFileError, FileFormat, camera_error, read_k, resolve_model};
use crate::{Camera, ModelName};

pub(super) fn is_file_storage(text: &str) -> bool {
    text.trim_start().starts_with("%YAML:") || text.contains("!!opencv-matrix")
}

pub(super) fn parse(text: &str, path: &Path, model: Option<ModelName>) -> Result<CameraFile, CameraFileError> {
    let fixed: String =
        text.lines().map(|l| if l.trim_start().starts_with("%YAML:") { "" } else { l }).collect::<Vec<_>>().join("\n");
    let docs = Doc::parse(&fixed, path)?;
    let root = docs
        .first()
        .ok_or_else(|| CameraFileError::Yaml { path: path.to_owned(), message: "the file is empty".into() })?;
    let doc = Doc { path, root };
    if !root.is_hash() {
        return Err(doc.wrong("(top level)", "a mapping", root));
    }
    let mut notes = Vec::new();
    let width = doc.dimension("image_width")?;
    let height = doc.dimension("image_height")?;
    let k = read_k(&doc, "camera_matrix")?;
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
    let distortion = resolve_model(&doc, key, from_file, model, &coefficients, &mut notes)?;
    let camera = Camera::new(width, height, k, distortion).map_err(|e| camera_error(path, "camera_matrix", key, e))?;
    Ok(CameraFile { camera, name: None, format: FileFormat::OpenCvFileStorage, notes })
}
