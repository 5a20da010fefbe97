//! Frame tree files (TOML): static mounts and time-stamped samples.
//!
//! ```toml
//! time_tolerance_s = 0.01          # optional: how far outside a dynamic edge's samples a lookup may hold
//!
//! [[static]]
//! parent = "base_link"             # X_parent_child maps child coordinates into the parent
//! child = "camera_link"
//! translation_m = [0.30, 0.0, 0.80] # or translation_mm
//! rpy_deg = [0.0, 0.0, 0.0]        # or rpy_rad, quaternion_xyzw, rotation_matrix (3 rows)
//! source = "CAD drawing rev B"     # optional
//!
//! [[dynamic]]
//! parent = "world"
//! child = "base_link"
//! capacity = 100                   # optional, default 1000 samples
//! samples = [
//!   { t_s = 0.0, translation_m = [0.0, 0.0, 0.0], rpy_deg = [0.0, 0.0, 0.0] },
//!   { t_s = 1.0, translation_m = [1.0, 0.0, 0.0], rpy_deg = [0.0, 0.0, 30.0] },
//! ]
//! ```
//!
//! Unknown keys are refused, exactly one rotation key must be given, and a
//! rotation matrix or quaternion that is not a rotation is an error naming
//! the file, the entry and the key; nothing is re-orthonormalised.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use thiserror::Error;

use super::{AngleUnit, FrameTree, LengthUnit, Provenance, TreeError};
use crate::Stamp;
use crate::rotation::{self, DEFAULT_TOLERANCE};

/// Default number of samples kept per dynamic edge.
pub const DEFAULT_CAPACITY: usize = 1000;

/// Why a frame tree file could not be loaded.
#[derive(Debug, Error)]
pub enum FrameFileError {
    /// Reading, parsing, or a value: the failures every config file shares.
    #[error(transparent)]
    Config(#[from] reachline_config::ConfigError),
    /// The edges do not form a tree.
    #[error("{path}: {entry}: {source}")]
    Tree {
        /// The file.
        path: PathBuf,
        /// Which entry.
        entry: String,
        /// The tree's refusal.
        source: TreeError,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDoc {
    time_tolerance_s: Option<f64>,
    #[serde(default, rename = "static")]
    statics: Vec<StaticEntry>,
    #[serde(default)]
    dynamic: Vec<DynamicEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StaticEntry {
    parent: String,
    child: String,
    source: Option<String>,
    t_s: Option<f64>,
    #[serde(flatten)]
    pose: PoseKeys,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicEntry {
    parent: String,
    child: String,
    source: Option<String>,
    capacity: Option<usize>,
    samples: Vec<SampleEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SampleEntry {
    t_s: f64,
    #[serde(flatten)]
    pose: PoseKeys,
}

// Flattened into each entry. It must not deny unknown fields itself (it
// sees the entry's other keys); the entry's `deny_unknown_fields` still
// refuses keys that neither takes (the `yaw` case in the tests below).
// Which rotation key was given is checked in `resolve`.
#[derive(Deserialize, Default)]
struct PoseKeys {
    translation_m: Option<[f64; 3]>,
    translation_mm: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
    rpy_rad: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
    rotation_matrix: Option<[[f64; 3]; 3]>,
}

impl PoseKeys {
    /// The pose in metres and radians, and the units the file used.
    fn resolve(&self) -> Result<(Isometry3<f64>, LengthUnit, AngleUnit), (&'static str, String)> {
        let (t, length) = match (self.translation_m, self.translation_mm) {
            (Some(t), None) => (Vector3::from(t), LengthUnit::Metre),
            (None, Some(t)) => (Vector3::from(t) * 1e-3, LengthUnit::Millimetre),
            (None, None) => return Err(("translation_m", "missing: give translation_m or translation_mm".into())),
            (Some(_), Some(_)) => {
                return Err(("translation_mm", "give translation_m or translation_mm, not both".into()));
            }
        };
        if !t.iter().all(|x| x.is_finite()) {
            return Err(("translation_m", format!("non-finite value {:?}", t.as_slice())));
        }
        let given = [
            self.rpy_deg.is_some(),
            self.rpy_rad.is_some(),
            self.quaternion_xyzw.is_some(),
            self.rotation_matrix.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(("rotation", "give exactly one of rpy_deg, rpy_rad, quaternion_xyzw, rotation_matrix".into()));
        }
        let (q, angle, key): (Result<UnitQuaternion<f64>, _>, _, _) = if let Some(r) = self.rpy_deg {
            (rotation::from_rpy(r[0].to_radians(), r[1].to_radians(), r[2].to_radians()), AngleUnit::Degree, "rpy_deg")
        } else if let Some(r) = self.rpy_rad {
            (rotation::from_rpy(r[0], r[1], r[2]), AngleUnit::Radian, "rpy_rad")
        } else if let Some(q) = self.quaternion_xyzw {
            (rotation::from_quaternion_xyzw(q, DEFAULT_TOLERANCE), AngleUnit::Unitless, "quaternion_xyzw")
        } else {
            let m = self.rotation_matrix.expect("one rotation key is present");
            let m = Matrix3::from_fn(|r, c| m[r][c]);
            (rotation::from_matrix(&m, DEFAULT_TOLERANCE), AngleUnit::Unitless, "rotation_matrix")
        };
        let q = q.map_err(|e| (key, e.to_string()))?;
        Ok((Isometry3::from_parts(Translation3::from(t), q), length, angle))
    }
}

fn stamp(secs: f64) -> Result<Stamp, (&'static str, String)> {
    Stamp::from_secs_f64(secs).ok_or(("t_s", format!("{secs} is not a representable time")))
}

/// Reads a frame tree file.
pub fn load(path: &Path) -> Result<FrameTree, FrameFileError> {
    let text = reachline_config::read(path)?;
    parse(&text, path)
}

/// Parses frame tree TOML; `path` only names the file in errors.
pub fn parse(text: &str, path: &Path) -> Result<FrameTree, FrameFileError> {
    let doc: FileDoc = reachline_config::from_toml(text, path)?;
    let value_err = |entry: &str, (key, message): (&'static str, String)| -> FrameFileError {
        reachline_config::ConfigError::value(path, entry, key, message).into()
    };
    let tolerance_s = doc.time_tolerance_s.unwrap_or(0.0);
    if !(tolerance_s.is_finite() && tolerance_s >= 0.0) {
        return Err(value_err(
            "top level",
            ("time_tolerance_s", format!("{tolerance_s} must be a finite number >= 0")),
        ));
    }
    let mut tree = FrameTree::new(Stamp::from_secs_f64(tolerance_s).map_or(0, Stamp::nanos));
    let file_name = path.display().to_string();
    for (i, e) in doc.statics.iter().enumerate() {
        let entry = format!("static[{i}] ({} -> {})", e.parent, e.child);
        let (pose, length, angle) = e.pose.resolve().map_err(|err| value_err(&entry, err))?;
        let at = e.t_s.map(stamp).transpose().map_err(|err| value_err(&entry, err))?;
        let source = e.source.clone().unwrap_or_else(|| format!("{file_name} {entry}"));
        tree.set_static(&e.parent, &e.child, pose, at, Provenance { source, length, angle })
            .map_err(|source| FrameFileError::Tree { path: path.to_owned(), entry: entry.clone(), source })?;
    }
    for (i, e) in doc.dynamic.iter().enumerate() {
        let entry = format!("dynamic[{i}] ({} -> {})", e.parent, e.child);
        if e.samples.is_empty() {
            return Err(value_err(&entry, ("samples", "a dynamic edge in a file needs at least one sample".into())));
        }
        let capacity = e.capacity.unwrap_or(DEFAULT_CAPACITY.max(e.samples.len()));
        if capacity < e.samples.len() {
            return Err(value_err(
                &entry,
                ("capacity", format!("{capacity} is smaller than the {} samples given", e.samples.len())),
            ));
        }
        let mut units = None;
        let mut poses = Vec::with_capacity(e.samples.len());
        for (j, s) in e.samples.iter().enumerate() {
            let sample_entry = format!("{entry} samples[{j}]");
            let (pose, length, angle) = s.pose.resolve().map_err(|err| value_err(&sample_entry, err))?;
            // One edge, one set of units: provenance records them once.
            if *units.get_or_insert((length, angle)) != (length, angle) {
                return Err(value_err(
                    &sample_entry,
                    (
                        "samples",
                        "uses other units than samples[0]; give every sample of an edge in the same units".into(),
                    ),
                ));
            }
            poses.push((stamp(s.t_s).map_err(|err| value_err(&sample_entry, err))?, pose));
        }
        let (length, angle) = units.expect("at least one sample");
        let source = e.source.clone().unwrap_or_else(|| format!("{file_name} {entry}"));
        let tree_err = |source| FrameFileError::Tree { path: path.to_owned(), entry: entry.clone(), source };
        tree.add_dynamic(&e.parent, &e.child, capacity, Provenance { source, length, angle }).map_err(tree_err)?;
        for (t, pose) in poses {
            tree.push_sample(&e.parent, &e.child, t, pose).map_err(tree_err)?;
        }
    }
    Ok(tree)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<FrameTree, FrameFileError> {
        parse(s, Path::new("test.toml"))
    }

    #[test]
    fn parses_static_and_dynamic_edges() {
        let tree = parse_str(
            r#"
            time_tolerance_s = 0.5
            [[static]]
            parent = "base_link"
            child = "imu"
            translation_mm = [50.0, 0.0, 100.0]
            rpy_deg = [0.0, 0.0, 90.0]
            [[dynamic]]
            parent = "world"
            child = "base_link"
            samples = [
              { t_s = 0.0, translation_m = [2.0, 1.0, 0.0], rpy_deg = [0.0, 0.0, 30.0] },
            ]
            "#,
        )
        .unwrap();
        let l = tree.lookup("world", "imu", Stamp::from_secs_f64(0.4).unwrap()).unwrap();
        let p = l.pose * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p.coords - Vector3::new(1.543, 1.891, 0.1)).norm() < 1e-3, "{p}");
        assert_eq!(l.chain[0].provenance.length, LengthUnit::Millimetre);
    }

    #[test]
    fn rejects_bad_files_naming_the_key() {
        let not_orthonormal = r#"
            [[static]]
            parent = "a"
            child = "b"
            translation_m = [0.0, 0.0, 0.0]
            rotation_matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 1.0]]
        "#;
        let msg = parse_str(not_orthonormal).err().unwrap().to_string();
        assert!(
            msg.contains("rotation_matrix") && msg.contains("not orthonormal") && msg.contains("test.toml"),
            "{msg}"
        );

        let unknown = "[[static]]\nparent = \"a\"\nchild = \"b\"\ntranslation_m = [0.0,0.0,0.0]\nrpy_deg = [0.0,0.0,0.0]\nyaw = 3\n";
        let msg = parse_str(unknown).err().unwrap().to_string();
        assert!(msg.contains("yaw"), "{msg}");

        let two_rotations = "[[static]]\nparent = \"a\"\nchild = \"b\"\ntranslation_m = [0.0,0.0,0.0]\nrpy_deg = [0.0,0.0,0.0]\nrpy_rad = [0.0,0.0,0.0]\n";
        assert!(parse_str(two_rotations).err().unwrap().to_string().contains("exactly one"));

        let cycle = "[[static]]\nparent = \"a\"\nchild = \"b\"\ntranslation_m = [0.0,0.0,0.0]\nrpy_deg = [0.0,0.0,0.0]\n\
                     [[static]]\nparent = \"b\"\nchild = \"a\"\ntranslation_m = [0.0,0.0,0.0]\nrpy_deg = [0.0,0.0,0.0]\n";
        assert!(parse_str(cycle).err().unwrap().to_string().contains("cycle"));

        let mixed = "[[dynamic]]\nparent = \"w\"\nchild = \"b\"\nsamples = [\n\
                     { t_s = 0.0, translation_m = [0.0,0.0,0.0], rpy_deg = [0.0,0.0,0.0] },\n\
                     { t_s = 1.0, translation_mm = [0.0,0.0,0.0], rpy_deg = [0.0,0.0,0.0] },\n]\n";
        let msg = parse_str(mixed).err().unwrap().to_string();
        assert!(msg.contains("samples[1]") && msg.contains("same units"), "{msg}");

        let quaternion = "[[static]]\nparent = \"a\"\nchild = \"b\"\ntranslation_m = [0.0,0.0,0.0]\nquaternion_xyzw = [0.0,0.0,0.0,2.0]\n";
        assert!(parse_str(quaternion).err().unwrap().to_string().contains("quaternion norm"));
    }
}
