//! The calibration target's geometry: numbered points on a plane, in Kalibr's target YAML.
//!
//! Two layouts, with the point numbering the detectors report:
//!
//! - **AprilGrid** (Kalibr's): `tagRows` x `tagCols` tags of side `tagSize`, `tagSpacing` x
//!   `tagSize` apart. Its points are the tags' corners on a `2·tagRows` x `2·tagCols` grid,
//!   numbered row by row from tag 0's bottom-left corner: x along a row of tags, y up the
//!   columns, z out of the board (towards the camera that reads it). Tag `t`'s corners are, in
//!   the order bottom-left, bottom-right, top-right, top-left (the order the AprilTag library
//!   reports them in the tag's own frame), points `b`, `b+1`, `b+1+2·cols`, `b+2·cols` with
//!   `b = 2·(t / cols)·2·cols + 2·(t % cols)`.
//! - **Checkerboard**: `targetRows` x `targetCols` inner corners; point `r·cols + c` lies at
//!   `(c·colSpacingMeters, r·rowSpacingMeters, 0)`, OpenCV's object-point order.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use thiserror::Error;
use yaml_rust2::{Yaml, YamlLoader};

/// Why a target file was refused.
#[derive(Debug, Error)]
pub enum BoardError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a target this crate knows, or a value is out of range.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The layout of a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// Kalibr's AprilGrid.
    AprilGrid {
        /// Tags per column.
        rows: u32,
        /// Tags per row.
        cols: u32,
        /// A tag's side (its black border's outer edge), metres.
        size_m: f64,
        /// The gap between tags over the tag's side.
        spacing: f64,
    },
    /// A checkerboard's inner corners.
    Checkerboard {
        /// Corners per column.
        rows: u32,
        /// Corners per row.
        cols: u32,
        /// Distance between rows, metres.
        row_spacing_m: f64,
        /// Distance between columns, metres.
        col_spacing_m: f64,
    },
}

/// A planar target: its layout and every point's position in the target frame T.
#[derive(Debug, Clone, PartialEq)]
pub struct Board {
    layout: Layout,
    points: Vec<Point3<f64>>,
}

/// More points than any printed target has; refuses a typo such as `tagRows: 60000`.
const MAX_POINTS: u64 = 1 << 16;

impl Board {
    /// A target of `layout`, refused when a count is zero, a size is not a positive finite
    /// number, or the layout has more than 65536 points.
    pub fn new(layout: Layout) -> Result<Self, String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("{name} = {v}: must be a positive number")) }
        };
        let (rows, cols) = match layout {
            Layout::AprilGrid { rows, cols, size_m, spacing } => {
                positive("tagSize", size_m)?;
                if !(spacing.is_finite() && spacing >= 0.0) {
                    return Err(format!("tagSpacing = {spacing}: must be a ratio of 0 or more"));
                }
                (2 * u64::from(rows), 2 * u64::from(cols))
            }
            Layout::Checkerboard { rows, cols, row_spacing_m, col_spacing_m } => {
                positive("rowSpacingMeters", row_spacing_m)?;
                positive("colSpacingMeters", col_spacing_m)?;
                (u64::from(rows), u64::from(cols))
            }
        };
        if rows == 0 || cols == 0 {
            return Err("the target has no rows or no columns".into());
        }
        if rows * cols > MAX_POINTS {
            return Err(format!("{} points: more than {MAX_POINTS}; check the row and column counts", rows * cols));
        }
        let points = (0..rows * cols)
            .map(|i| {
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                match layout {
                    Layout::AprilGrid { size_m, spacing, .. } => {
                        let at = |k: f64| (k / 2.0).floor() * (1.0 + spacing) * size_m + (k % 2.0) * size_m;
                        Point3::new(at(c), at(r), 0.0)
                    }
                    Layout::Checkerboard { row_spacing_m, col_spacing_m, .. } => {
                        Point3::new(c * col_spacing_m, r * row_spacing_m, 0.0)
                    }
                }
            })
            .collect();
        Ok(Self { layout, points })
    }

    /// Reads a Kalibr target YAML (`target_type: aprilgrid` or `checkerboard`).
    pub fn load(path: &Path) -> Result<Self, BoardError> {
        let text = std::fs::read_to_string(path).map_err(|source| BoardError::Io { path: path.to_owned(), source })?;
        Self::parse(&text).map_err(|message| BoardError::Invalid { path: path.to_owned(), message })
    }

    /// Parses Kalibr target YAML text.
    pub fn parse(text: &str) -> Result<Self, String> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| format!("not YAML: {e}"))?;
        let doc = docs.first().ok_or("empty file: expected Kalibr target keys (target_type, ...)")?;
        let key = |k: &str| -> Result<&Yaml, String> {
            let v = &doc[k];
            if v.is_badvalue() { Err(format!("missing key `{k}`")) } else { Ok(v) }
        };
        let number = |k: &str| -> Result<f64, String> {
            match key(k)? {
                Yaml::Real(s) => s.parse().map_err(|_| format!("`{k}: {s}` is not a number")),
                Yaml::Integer(i) => Ok(*i as f64),
                other => Err(format!("`{k}` must be a number, found {other:?}")),
            }
        };
        let count = |k: &str| -> Result<u32, String> {
            match key(k)? {
                Yaml::Integer(i) if (1..=i64::from(u16::MAX)).contains(i) => Ok(*i as u32),
                other => Err(format!("`{k}` must be a whole number from 1 to 65535, found {other:?}")),
            }
        };
        let layout = match key("target_type")?.as_str() {
            Some("aprilgrid") => Layout::AprilGrid {
                rows: count("tagRows")?,
                cols: count("tagCols")?,
                size_m: number("tagSize")?,
                spacing: number("tagSpacing")?,
            },
            Some("checkerboard") => Layout::Checkerboard {
                rows: count("targetRows")?,
                cols: count("targetCols")?,
                row_spacing_m: number("rowSpacingMeters")?,
                col_spacing_m: number("colSpacingMeters")?,
            },
            Some(other) => return Err(format!("target_type '{other}' (accepted: aprilgrid, checkerboard)")),
            None => return Err("target_type must be a string (aprilgrid or checkerboard)".into()),
        };
        Self::new(layout)
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Never true: a board has at least one point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Point `id` in the target frame, `None` when the board has no such point.
    pub fn point(&self, id: u32) -> Option<Point3<f64>> {
        self.points.get(id as usize).copied()
    }

    /// Every point, by id.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// The board's centre (the middle of its points' extent), in the target frame.
    pub fn centre(&self) -> Point3<f64> {
        let (lo, hi) = self
            .points
            .iter()
            .fold((Point3::new(f64::MAX, f64::MAX, 0.0), Point3::new(f64::MIN, f64::MIN, 0.0)), |(lo, hi), p| {
                (lo.inf(p), hi.sup(p))
            });
        nalgebra::center(&lo, &hi)
    }

    /// The ids of tag `tag`'s four corners (bottom-left, bottom-right, top-right, top-left), for
    /// an AprilGrid; `None` for a checkerboard or a tag the grid does not have.
    pub fn tag_corners(&self, tag: u32) -> Option<[u32; 4]> {
        let Layout::AprilGrid { rows, cols, .. } = self.layout else { return None };
        if tag >= rows * cols {
            return None;
        }
        let w = 2 * cols;
        let b = 2 * (tag / cols) * w + 2 * (tag % cols);
        Some([b, b + 1, b + 1 + w, b + w])
    }

    /// The board points of AprilTag detections `(tag id, corners in the detector's order)`,
    /// with the ids of tags the grid does not have (another board's, or a false detection).
    pub fn corners_of_tags(&self, tags: &[(u32, [[f64; 2]; 4])]) -> (Vec<crate::Corner>, Vec<u32>) {
        let (mut corners, mut unknown) = (Vec::with_capacity(4 * tags.len()), vec![]);
        for (id, px) in tags {
            match self.tag_corners(*id) {
                Some(points) => corners.extend(
                    points
                        .iter()
                        .zip(px)
                        .map(|(&point, p)| crate::Corner { point, px: reachline_camera::Pixel::new(p[0], p[1]) }),
                ),
                None => unknown.push(*id),
            }
        }
        (corners, unknown)
    }

    /// What the layout is, for messages: `aprilgrid 6x6 (144 points)`.
    pub fn describe(&self) -> String {
        match self.layout {
            Layout::AprilGrid { rows, cols, .. } => format!("aprilgrid {rows}x{cols} ({} points)", self.len()),
            Layout::Checkerboard { rows, cols, .. } => format!("checkerboard {rows}x{cols} ({} points)", self.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aprilgrid_points_follow_kalibrs_numbering() {
        let b =
            Board::parse("target_type: 'aprilgrid'\ntagCols: 2\ntagRows: 2\ntagSize: 0.1\ntagSpacing: 0.5\n").unwrap();
        assert_eq!(b.len(), 16);
        // Kalibr's diagram: 0 1 | 2 3 along the bottom row, 12 13 | 14 15 along the top.
        assert_eq!(b.point(1).unwrap(), Point3::new(0.1, 0.0, 0.0));
        assert!((b.point(2).unwrap() - Point3::new(0.15, 0.0, 0.0)).norm() < 1e-15);
        assert!((b.point(15).unwrap() - Point3::new(0.25, 0.25, 0.0)).norm() < 1e-15);
        assert_eq!(b.tag_corners(0), Some([0, 1, 5, 4]));
        assert_eq!(b.tag_corners(3), Some([10, 11, 15, 14]));
        assert_eq!(b.tag_corners(4), None);
        assert!((b.centre() - Point3::new(0.125, 0.125, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn checkerboard_points_are_opencvs_object_points() {
        let b = Board::parse(
            "target_type: checkerboard\ntargetCols: 6\ntargetRows: 7\nrowSpacingMeters: 0.06\ncolSpacingMeters: 0.05\n",
        )
        .unwrap();
        assert_eq!(b.len(), 42);
        assert_eq!(b.point(7).unwrap(), Point3::new(0.05, 0.06, 0.0));
        assert_eq!(b.tag_corners(0), None);
    }

    #[test]
    fn bad_files_are_refused_naming_the_key() {
        for (text, says) in [
            ("target_type: circlegrid\n", "circlegrid"),
            ("target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\n", "tagSpacing"),
            ("target_type: aprilgrid\ntagCols: 0\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n", "tagCols"),
            ("target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: -1.0\ntagSpacing: 0.3\n", "tagSize"),
            ("target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: .nan\ntagSpacing: 0.3\n", "tagSize"),
            ("target_type: aprilgrid\ntagCols: 600\ntagRows: 600\ntagSize: 0.01\ntagSpacing: 0.3\n", "65536"),
            ("tagCols: 6\n", "target_type"),
            ("", "empty"),
        ] {
            let e = Board::parse(text).unwrap_err();
            assert!(e.contains(says), "{text:?}: {e}");
        }
    }
}
