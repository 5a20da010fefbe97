//! Camera files: ROS `camera_info` YAML and OpenCV `FileStorage` YAML.
//!
//! Real files are not always honest: the image_pipeline fisheye sample says
//! `plumb_bob` over four equidistant coefficients. The loader takes the
//! model the user states ([`ModelName`]) over the file's, refuses a
//! coefficient count that does not fit the model (suggesting the model it
//! does fit), and lists every assumption it made in [`CameraFile::notes`].

mod node;
mod opencv;
mod ros;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::{Camera, CameraError, ModelName};

/// Which dialect a file was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// ROS `sensor_msgs/CameraInfo` YAML as written by `camera_calibration`.
    RosCameraInfo,
    /// OpenCV `FileStorage` YAML (`%YAML:1.0`, `!!opencv-matrix`).
    OpenCvFileStorage,
}

/// A loaded camera and what the loader assumed.
#[derive(Debug, Clone)]
pub struct CameraFile {
    /// The validated camera.
    pub camera: Camera,
    /// `camera_name`, when the file has one.
    pub name: Option<String>,
    /// The dialect detected.
    pub format: FileFormat,
    /// Assumptions and oddities worth telling the user (one sentence each).
    pub notes: Vec<String>,
}

/// Why a camera file was refused. Every variant names the file; most name the key.
#[derive(Debug, Error)]
pub enum CameraFileError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The YAML did not parse.
    #[error("{path}: not valid YAML: {message}")]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A required key is missing.
    #[error("{path}: missing key `{key}`")]
    MissingKey {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
    },
    /// A key holds the wrong kind of value.
    #[error("{path}: key `{key}`: expected {expected}, found {found}")]
    WrongType {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
        /// What was expected.
        expected: &'static str,
        /// What was found.
        found: String,
    },
    /// A value is invalid.
    #[error("{path}: key `{key}` = {value}: {reason}")]
    InvalidValue {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
        /// The offending value, as written.
        value: String,
        /// Why, and what would be accepted.
        reason: String,
    },
}

/// Reads a camera file, detecting its dialect. `model` overrides the file's
/// distortion model (required where the file cannot say, as for an OpenCV
/// fisheye calibration, or where it says the wrong thing).
pub fn load(path: &Path, model: Option<ModelName>) -> Result<CameraFile, CameraFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| CameraFileError::Io { path: path.to_owned(), source })?;
    parse(&text, path, model)
}

/// Parses camera file text; `path` only names the file in errors.
pub fn parse(text: &str, path: &Path, model: Option<ModelName>) -> Result<CameraFile, CameraFileError> {
    let format = if opencv::is_file_storage(text) { FileFormat::OpenCvFileStorage } else { FileFormat::RosCameraInfo };
    let text = match format {
        FileFormat::OpenCvFileStorage => std::borrow::Cow::Owned(opencv::fix_directive(text)),
        FileFormat::RosCameraInfo => std::borrow::Cow::Borrowed(text),
    };
    let docs = node::Doc::parse(&text, path)?;
    let root = docs
        .first()
        .ok_or_else(|| CameraFileError::Yaml { path: path.to_owned(), message: "the file is empty".into() })?;
    let doc = node::Doc { path, root };
    if !root.is_hash() {
        return Err(doc.wrong("(top level)", "a mapping of camera keys", root));
    }
    // Both dialects share image size and K; they differ in how the model is named.
    let width = doc.dimension("image_width")?;
    let height = doc.dimension("image_height")?;
    let k = read_k(&doc, "camera_matrix")?;
    let mut notes = Vec::new();
    let (distortion, name) = match format {
        FileFormat::RosCameraInfo => {
            (ros::distortion(&doc, &k, model, &mut notes)?, doc.string("camera_name")?.map(str::to_owned))
        }
        FileFormat::OpenCvFileStorage => (opencv::distortion(&doc, model, &mut notes)?, None),
    };
    let camera = Camera::new(width, height, k, distortion)
        .map_err(|e| camera_error(path, "camera_matrix", "distortion_coefficients", e))?;
    Ok(CameraFile { camera, name, format, notes })
}

/// The distortion model for a coefficient count, as a hint in errors.
fn model_for_count(n: usize) -> Option<ModelName> {
    [ModelName::PlumbBob, ModelName::RationalPolynomial, ModelName::Equidistant]
        .into_iter()
        .find(|m| m.coefficient_count() == n)
}

/// Turns a [`CameraError`] into a file error naming the key it came from.
fn camera_error(path: &Path, matrix_key: &str, coefficients_key: &str, e: CameraError) -> CameraFileError {
    let (key, value) = match &e {
        CameraError::ImageSize { width, height } => ("image_width".to_owned(), format!("{width}x{height}")),
        CameraError::FocalLength { name, value } | CameraError::PrincipalPoint { name, value } => {
            (format!("{matrix_key} ({name})"), value.to_string())
        }
        CameraError::Coefficient { name, value } => (format!("{coefficients_key} ({name})"), value.to_string()),
    };
    CameraFileError::InvalidValue { path: path.to_owned(), key, value, reason: e.to_string() }
}

#[cfg(test)]
mod tests;

/// Reads K from a 3x3 `{rows, cols, data}` matrix: zero skew, last row `0 0 1`.
fn read_k(doc: &node::Doc<'_>, key: &str) -> Result<crate::Intrinsics, CameraFileError> {
    let (rows, cols, k) = doc.matrix(key)?;
    if (rows, cols) != (3, 3) {
        return Err(doc.invalid(key, format!("{rows}x{cols}"), "a camera matrix is 3x3"));
    }
    for (i, expected) in [(1, 0.0), (3, 0.0), (6, 0.0), (7, 0.0), (8, 1.0)] {
        if k[i] != expected {
            let what = if i == 1 {
                "skew (K[0][1]) must be 0: reachline's models, like OpenCV's, have none"
            } else {
                "K must be [fx 0 cx; 0 fy cy; 0 0 1]"
            };
            return Err(doc.invalid(&format!("{key}.data[{i}]"), k[i], what));
        }
    }
    Ok(crate::Intrinsics::new(k[0], k[4], k[2], k[5]))
}

/// Decides the distortion model: the user's override, else the file's, and
/// checks the coefficient count against it.
fn resolve_model(
    doc: &node::Doc<'_>,
    key: &str,
    from_file: Option<ModelName>,
    user: Option<ModelName>,
    coefficients: &[f64],
    notes: &mut Vec<String>,
) -> Result<crate::Distortion, CameraFileError> {
    let model = match (user, from_file) {
        (Some(u), Some(f)) if u != f => {
            notes.push(format!("the file says distortion model {f}; using {u} as asked"));
            u
        }
        (Some(u), _) => u,
        (None, Some(f)) => f,
        (None, None) => unreachable!("callers always pass a model from the file or the user"),
    };
    // Trailing zeros beyond the model (OpenCV writes 5 coefficients for
    // 4-parameter calibrations, some drivers pad to 8) carry no information.
    let n = model.coefficient_count();
    let used = if coefficients.len() > n && coefficients[n..].iter().all(|c| *c == 0.0) {
        notes.push(format!("ignored {} trailing zero coefficients beyond {model}'s {n}", coefficients.len() - n));
        &coefficients[..n]
    } else {
        coefficients
    };
    model.with_coefficients(used).ok_or_else(|| {
        let hint = match model_for_count(used.len()) {
            Some(m) if user.is_none() => format!("; if these are {m} coefficients, state the model (--model {m})"),
            _ => String::new(),
        };
        doc.invalid(key, format!("{} coefficients", used.len()), format!("{model} takes {n} coefficients{hint}"))
    })
}
