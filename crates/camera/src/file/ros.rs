//! ROS `camera_info` YAML, as `camera_calibration` writes it.

use super::node::Doc;
use super::{CameraFileError, resolve_model};
use crate::{Distortion, Intrinsics, ModelName};

/// The distortion of a camera_info file; R and P are checked against K.
pub(super) fn distortion(
    doc: &Doc<'_>,
    k: &Intrinsics,
    model: Option<ModelName>,
    notes: &mut Vec<String>,
) -> Result<Distortion, CameraFileError> {
    let model_key = "distortion_model";
    let from_file = match doc.string(model_key)? {
        Some(name) => Some(name.parse::<ModelName>().map_err(|reason| doc.invalid(model_key, name, reason))?),
        None if model.is_some() => None,
        None => return Err(CameraFileError::MissingKey { path: doc.path.to_owned(), key: model_key.into() }),
    };
    let (_, _, coefficients) = doc.matrix("distortion_coefficients")?;
    let distortion = resolve_model(doc, "distortion_coefficients", from_file, model, &coefficients, notes)?;

    // R and P matter for rectified images; reachline back-projects raw
    // images through K and the distortion, so they are only checked.
    if doc.get("rectification_matrix").is_some() {
        let (rows, cols, r) = doc.matrix("rectification_matrix")?;
        if (rows, cols) != (3, 3) {
            return Err(doc.invalid("rectification_matrix", format!("{rows}x{cols}"), "must be 3x3"));
        }
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        if r.iter().zip(identity).any(|(a, b)| (a - b).abs() > 1e-12) {
            notes.push("rectification_matrix is not identity (a stereo pair): points are in the raw, unrectified optical frame".into());
        }
    }
    if doc.get("projection_matrix").is_some() {
        let (rows, cols, p) = doc.matrix("projection_matrix")?;
        if (rows, cols) != (3, 4) {
            return Err(doc.invalid("projection_matrix", format!("{rows}x{cols}"), "must be 3x4"));
        }
        let same = [(0, k.fx), (2, k.cx), (5, k.fy), (6, k.cy)]
            .iter()
            .all(|(i, v)| (p[*i] - v).abs() <= 1e-9 * v.abs().max(1.0));
        if !same {
            notes.push(format!(
                "projection_matrix (fx' = {}, fy' = {}) differs from camera_matrix; using camera_matrix, which describes the raw image",
                p[0], p[5]
            ));
        }
    }
    Ok(distortion)
}
