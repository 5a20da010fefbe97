//! Reading pose pairs: the project's CSV and handeye_calib_camodocal's YAML.
//!
//! CSV header, exactly:
//! `pair,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw,ct_tx,ct_ty,ct_tz,ct_qx,ct_qy,ct_qz,ct_qw`,
//! where `bg` is `X_BG` (the gripper in the base: p_B = R p_G + t) and `ct`
//! is `X_CT` (the target in the camera); metres; Hamilton quaternions x, y, z, w,
//! which must be of unit norm (to 1e-6): a wrong one is refused, not normalised.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};
use reachline_frames::Transform;
use reachline_frames::rotation::{self, DEFAULT_TOLERANCE};
use thiserror::Error;
use yaml_rust2::Yaml;

use crate::PosePair;

/// The CSV header.
pub const HEADER: &str = "pair,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw,ct_tx,ct_ty,ct_tz,ct_qx,ct_qy,ct_qz,ct_qw";

/// Why a pairs file could not be read.
#[derive(Debug, Error)]
pub enum PairsError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file's structure is wrong (header, YAML syntax, missing keys).
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A row that could not be used, with its line (CSV) or key (YAML).
#[derive(Debug, Clone, PartialEq)]
pub struct BadRow {
    /// Where: `line 7` or `T1_3`.
    pub at: String,
    /// What was wrong.
    pub message: String,
}

/// Pairs read, and the rows skipped.
#[derive(Debug, Clone)]
pub struct Pairs {
    /// Usable pairs, in file order.
    pub pairs: Vec<PosePair>,
    /// Rows skipped, with why.
    pub skipped: Vec<BadRow>,
}

/// Reads a pairs file: `.yml`/`.yaml` as camodocal YAML, anything else as CSV.
pub fn load(path: &Path) -> Result<Pairs, PairsError> {
    let text = std::fs::read_to_string(path).map_err(|source| PairsError::Io { path: path.to_owned(), source })?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("yml" | "yaml") => parse_camodocal(&text, path),
        _ => parse_csv(&text, path),
    }
}

fn pose(t: [f64; 3], q: [f64; 4], what: &str) -> Result<Isometry3<f64>, String> {
    if !t.iter().all(|v| v.is_finite()) {
        return Err(format!("{what} translation is not finite"));
    }
    let r = rotation::from_quaternion_xyzw(q, DEFAULT_TOLERANCE).map_err(|e| format!("{what}: {e}"))?;
    Ok(Isometry3::from_parts(Translation3::from(Vector3::from(t)), r))
}

/// Parses pairs CSV; `path` names the file in messages.
pub fn parse_csv(text: &str, path: &Path) -> Result<Pairs, PairsError> {
    let format = |message: String| PairsError::Format { path: path.to_owned(), message };
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| format(format!("cannot read the header: {e}")))?;
    let got: Vec<&str> = header.iter().collect();
    if got.join(",") != HEADER {
        return Err(format(format!("header must be exactly `{HEADER}` (found `{}`)", got.join(","))));
    }
    let mut pairs = Vec::new();
    let mut skipped = Vec::new();
    for record in reader.records() {
        let (line, result) = match record {
            Err(e) => (e.position().map_or(0, |p| p.line()), Err(e.to_string())),
            Ok(r) => {
                let line = r.position().map_or(0, |p| p.line());
                (line, row(&r))
            }
        };
        match result {
            Ok(p) => pairs.push(p),
            Err(message) => skipped.push(BadRow { at: format!("line {line}"), message }),
        }
    }
    Ok(Pairs { pairs, skipped })
}

fn row(r: &csv::StringRecord) -> Result<PosePair, String> {
    if r.len() != 15 {
        return Err(format!("{} fields, expected 15", r.len()));
    }
    let mut v = [0.0; 14];
    for (k, slot) in v.iter_mut().enumerate() {
        let cell = &r[k + 1];
        *slot = cell.parse().map_err(|_| {
            format!("column `{}` = '{cell}' is not a number", HEADER.split(',').nth(k + 1).unwrap_or("?"))
        })?;
    }
    let bg = pose([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]], "bg (X_BG)")?;
    let ct = pose([v[7], v[8], v[9]], [v[10], v[11], v[12], v[13]], "ct (X_CT)")?;
    Ok(PosePair { id: r[0].to_owned(), X_BG: Transform::from_isometry(bg), X_CT: Transform::from_isometry(ct) })
}

fn matrix4(doc: &Yaml, key: &str) -> Result<Isometry3<f64>, String> {
    let node = &doc[key];
    if node.is_badvalue() {
        return Err("missing".into());
    }
    let (rows, cols) = (node["rows"].as_i64(), node["cols"].as_i64());
    if (rows, cols) != (Some(4), Some(4)) {
        return Err("must be a 4x4 !!opencv-matrix".into());
    }
    let data: Vec<f64> = node["data"]
        .as_vec()
        .ok_or("has no data list")?
        .iter()
        .map(|y| match y {
            Yaml::Integer(i) => Some(*i as f64),
            other => other.as_f64(),
        })
        .collect::<Option<Vec<f64>>>()
        .ok_or("data holds a value that is not a number")?;
    if data.len() != 16 || !data.iter().all(|v| v.is_finite()) {
        return Err("data must be 16 finite numbers".into());
    }
    if data[12..] != [0.0, 0.0, 0.0, 1.0] {
        return Err(format!("bottom row is {:?}, not [0, 0, 0, 1]", &data[12..]));
    }
    let m = Matrix3::new(data[0], data[1], data[2], data[4], data[5], data[6], data[8], data[9], data[10]);
    let r = rotation::from_matrix(&m, DEFAULT_TOLERANCE).map_err(|e| e.to_string())?;
    Ok(Isometry3::from_parts(Translation3::new(data[3], data[7], data[11]), r))
}

/// Parses handeye_calib_camodocal's `TransformPairsOutput.yml`: `frameCount`,
/// then `T1_i` (end effector in base, `X_BG`) and `T2_i` (marker in camera, `X_CT`).
pub fn parse_camodocal(text: &str, path: &Path) -> Result<Pairs, PairsError> {
    let format = |message: String| PairsError::Format { path: path.to_owned(), message };
    // OpenCV's `%YAML:1.0` first line is not valid YAML.
    let fixed: String =
        text.lines().map(|l| if l.starts_with("%YAML:") { "" } else { l }).collect::<Vec<_>>().join("\n");
    let docs = yaml_rust2::YamlLoader::load_from_str(&fixed).map_err(|e| format(format!("not valid YAML: {e}")))?;
    let doc = docs.first().ok_or_else(|| format("the file is empty".into()))?;
    let count = doc["frameCount"]
        .as_i64()
        .filter(|c| *c >= 0)
        .ok_or_else(|| format("missing key `frameCount` (a non-negative integer)".into()))?;
    let mut pairs = Vec::new();
    let mut skipped = Vec::new();
    for i in 0..count {
        let (k1, k2) = (format!("T1_{i}"), format!("T2_{i}"));
        match (matrix4(doc, &k1), matrix4(doc, &k2)) {
            (Ok(bg), Ok(ct)) => pairs.push(PosePair {
                id: i.to_string(),
                X_BG: Transform::from_isometry(bg),
                X_CT: Transform::from_isometry(ct),
            }),
            (Err(e), _) => skipped.push(BadRow { at: k1, message: e }),
            (_, Err(e)) => skipped.push(BadRow { at: k2, message: e }),
        }
    }
    Ok(Pairs { pairs, skipped })
}
