//! `groundtruth.txt`: the colour camera's pose in the world over time.

use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::{TumError, parse_time};

/// One pose of the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// When, ns since the Unix epoch.
    pub time_ns: i64,
    /// The colour camera's optical frame in the world.
    pub X_WC: Isometry3<f64>,
}

/// The camera's trajectory, sorted by time.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// The samples, strictly increasing in time.
    pub samples: Vec<PoseSample>,
}

/// How far a quaternion's norm may be from 1 before the line is refused (TUM's are rounded to
/// four decimals, so their norms are off by up to ~1e-4).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

impl Trajectory {
    /// Reads `timestamp tx ty tz qx qy qz qw` lines (metres, a unit quaternion).
    pub fn read(path: &Path) -> Result<Trajectory, TumError> {
        let text = std::fs::read_to_string(path).map_err(|e| TumError::io(path, e))?;
        let mut samples: Vec<PoseSample> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = raw.trim();
            if content.is_empty() || content.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = content.split_whitespace().collect();
            if fields.len() != 8 {
                return Err(TumError::line(
                    path,
                    line,
                    format!("{} fields: expected 8, `timestamp tx ty tz qx qy qz qw`", fields.len()),
                ));
            }
            let time_ns = parse_time(fields[0]).ok_or_else(|| {
                TumError::line(path, line, format!("{:?}: expected a timestamp in seconds", fields[0]))
            })?;
            let mut v = [0.0; 7];
            for (k, (slot, field)) in v.iter_mut().zip(&fields[1..]).enumerate() {
                *slot = field.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                    TumError::line(path, line, format!("field {}: {field:?} is not a finite number", k + 2))
                })?;
            }
            let q = Quaternion::new(v[6], v[3], v[4], v[5]);
            if (q.norm() - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                return Err(TumError::line(
                    path,
                    line,
                    format!(
                        "quaternion [{}, {}, {}, {}] has norm {:.6}: expected a unit quaternion (qx qy qz qw)",
                        v[3],
                        v[4],
                        v[5],
                        v[6],
                        q.norm()
                    ),
                ));
            }
            if let Some(prev) = samples.last()
                && time_ns <= prev.time_ns
            {
                return Err(TumError::line(path, line, format!("timestamp {} does not increase", fields[0])));
            }
            samples.push(PoseSample {
                time_ns,
                X_WC: Isometry3::from_parts(
                    Translation3::from(Vector3::new(v[0], v[1], v[2])),
                    UnitQuaternion::from_quaternion(q),
                ),
            });
        }
        Ok(Trajectory { samples })
    }

    /// The pose at `time_ns`, interpolated (linear in translation, slerp in rotation) between the
    /// samples around it; `None` outside the samples by more than `tolerance_ns` or across a gap
    /// longer than `max_gap_ns` (motion capture drops out, and a guess there is a wrong target).
    pub fn at(&self, time_ns: i64, tolerance_ns: i64, max_gap_ns: i64) -> Option<Isometry3<f64>> {
        let s = &self.samples;
        let k = s.partition_point(|p| p.time_ns <= time_ns);
        match (k.checked_sub(1).map(|i| &s[i]), s.get(k)) {
            (Some(a), _) if a.time_ns == time_ns => Some(a.X_WC),
            (Some(a), Some(b)) => {
                if b.time_ns - a.time_ns > max_gap_ns {
                    return None;
                }
                let f = (time_ns - a.time_ns) as f64 / (b.time_ns - a.time_ns) as f64;
                Some(a.X_WC.lerp_slerp(&b.X_WC, f))
            }
            (Some(a), None) => (time_ns - a.time_ns <= tolerance_ns).then_some(a.X_WC),
            (None, Some(b)) => (b.time_ns - time_ns <= tolerance_ns).then_some(b.X_WC),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Trajectory, TumError> {
        let path = std::env::temp_dir().join(format!("reachline-tum-gt-{}-{}.txt", std::process::id(), text.len()));
        std::fs::write(&path, text).unwrap();
        let r = Trajectory::read(&path);
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn interpolates_between_samples_and_refuses_to_guess_outside_them() {
        let t = read("# ground truth\n1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0.7071068 0.7071068\n").unwrap();
        let mid = t.at(1_500_000_000, 0, 2_000_000_000).unwrap();
        assert!((mid.translation.x - 0.5).abs() < 1e-12);
        assert!((mid.rotation.angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-6);
        assert!(t.at(500_000_000, 0, 2_000_000_000).is_none());
        assert!(t.at(2_010_000_000, 20_000_000, 2_000_000_000).is_some());
        assert!(t.at(1_500_000_000, 0, 500_000_000).is_none(), "a 1 s gap is longer than 0.5 s");
    }

    #[test]
    fn names_the_line_of_a_bad_pose() {
        for (text, needle) in [
            ("1.0 0 0 0 0 0 0\n", "expected 8"),
            ("1.0 0 0 nan 0 0 0 1\n", "field 4"),
            ("1.0 0 0 0 0 0 0 2\n", "unit quaternion"),
            ("2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", "does not increase"),
        ] {
            let e = read(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
