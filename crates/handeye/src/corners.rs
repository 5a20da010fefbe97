//! Reading views: detected corners and robot poses, as two CSV files any detector can write.
//!
//! - **Corners**, header exactly `pose,point,u,v`: one row per detected point, `point` the
//!   target point's id ([`crate::Board`]), `u, v` its sub-pixel position (the centre of the
//!   top-left pixel is (0, 0), as OpenCV).
//! - **Poses**, header exactly `pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw`: `X_BG` per
//!   pose, as in the pairs file ([`crate::io`]).
//!
//! A row that cannot be read is skipped and reported with its line; a pose with corners but no
//! robot pose (or the reverse) is reported too, so nothing is dropped silently.

use std::collections::BTreeMap;
use std::path::Path;

use reachline_camera::Pixel;
use reachline_frames::Transform;
use reachline_frames::rotation::{self, DEFAULT_TOLERANCE};

use crate::io::{BadRow, PairsError};
use crate::{Corner, View};

/// The corners file's header.
pub const CORNERS_HEADER: &str = "pose,point,u,v";
/// The poses file's header.
pub const POSES_HEADER: &str = "pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw";

/// Views read, and what was skipped.
#[derive(Debug, Clone)]
pub struct Views {
    /// Views in the poses file's order.
    pub views: Vec<View>,
    /// Rows and poses skipped, with why (`at` is `corners line 7`, `poses line 3` or `pose 12`).
    pub skipped: Vec<BadRow>,
}

fn records<'a>(
    text: &'a str,
    path: &Path,
    header: &str,
) -> Result<impl Iterator<Item = (u64, Result<csv::StringRecord, String>)> + 'a, PairsError> {
    let format = |message: String| PairsError::Format { path: path.to_owned(), message };
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(text.as_bytes());
    let got: Vec<String> = reader
        .headers()
        .map_err(|e| format(format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_owned)
        .collect();
    if got.join(",") != header {
        return Err(format(format!("header must be exactly `{header}` (found `{}`)", got.join(","))));
    }
    Ok(reader.into_records().map(|r| match r {
        Err(e) => (e.position().map_or(0, |p| p.line()), Err(e.to_string())),
        Ok(r) => (r.position().map_or(0, |p| p.line()), Ok(r)),
    }))
}

fn numbers<const N: usize>(r: &csv::StringRecord, header: &str) -> Result<[f64; N], String> {
    if r.len() != N + 1 {
        return Err(format!("{} fields, expected {}", r.len(), N + 1));
    }
    let mut v = [0.0; N];
    for (k, slot) in v.iter_mut().enumerate() {
        let cell = &r[k + 1];
        let name = header.split(',').nth(k + 1).unwrap_or("?");
        let x: f64 = cell.parse().map_err(|_| format!("column `{name}` = '{cell}' is not a number"))?;
        *slot = x;
        if !x.is_finite() {
            return Err(format!("column `{name}` = '{cell}' is not finite"));
        }
    }
    Ok(v)
}

/// Parses a corners and a poses file's text; the paths name them in messages.
pub fn parse(corners: &str, corners_path: &Path, poses: &str, poses_path: &Path) -> Result<Views, PairsError> {
    let mut skipped = Vec::new();
    let mut seen: BTreeMap<String, Vec<Corner>> = BTreeMap::new();
    for (line, r) in records(corners, corners_path, CORNERS_HEADER)? {
        let row = r.and_then(|r| {
            if r.len() != 4 {
                return Err(format!("{} fields, expected 4", r.len()));
            }
            let point: u32 = r[1].parse().map_err(|_| format!("column `point` = '{}' is not a point id", &r[1]))?;
            let [_, u, v] = numbers::<3>(&r, "pose,point,u,v")?;
            Ok((r[0].to_owned(), Corner { point, px: Pixel::new(u, v) }))
        });
        match row {
            Ok((pose, c)) => seen.entry(pose).or_default().push(c),
            Err(message) => skipped.push(BadRow { at: format!("corners line {line}"), message }),
        }
    }
    with_poses(seen, skipped, poses, poses_path)
}

/// Views from each pose's corners (from a corners file or a detector) and the poses file: a
/// pose without corners, or corners without a pose, is a skipped row.
pub fn with_poses(
    mut seen: BTreeMap<String, Vec<Corner>>,
    mut skipped: Vec<BadRow>,
    poses: &str,
    poses_path: &Path,
) -> Result<Views, PairsError> {
    let mut views = Vec::new();
    for (line, r) in records(poses, poses_path, POSES_HEADER)? {
        let row = r.and_then(|r| {
            let v = numbers::<7>(&r, POSES_HEADER)?;
            let q = rotation::from_quaternion_xyzw([v[3], v[4], v[5], v[6]], DEFAULT_TOLERANCE)
                .map_err(|e| format!("bg (X_BG): {e}"))?;
            Ok((r[0].to_owned(), Transform::from_parts(nalgebra::Vector3::new(v[0], v[1], v[2]), q)))
        });
        match row {
            Ok((pose, X_BG)) => match seen.remove(&pose) {
                Some(corners) => views.push(View { id: pose, X_BG, corners }),
                None if views.iter().any(|v: &View| v.id == pose) => skipped
                    .push(BadRow { at: format!("poses line {line}"), message: format!("pose {pose} given twice") }),
                None => skipped.push(BadRow { at: format!("pose {pose}"), message: "no corners for this pose".into() }),
            },
            Err(message) => skipped.push(BadRow { at: format!("poses line {line}"), message }),
        }
    }
    for pose in seen.into_keys() {
        skipped.push(BadRow { at: format!("pose {pose}"), message: "corners but no usable robot pose".into() });
    }
    Ok(Views { views, skipped })
}

/// The corners and poses files' text for `views`, every number written to round-trip exactly.
pub fn to_csv(views: &[View]) -> (String, String) {
    use std::fmt::Write as _;
    let (mut corners, mut poses) = (format!("{CORNERS_HEADER}\n"), format!("{POSES_HEADER}\n"));
    for v in views {
        for c in &v.corners {
            let _ = writeln!(corners, "{},{},{:?},{:?}", v.id, c.point, c.px.u, c.px.v);
        }
        let t = v.X_BG.isometry().translation.vector;
        let q = rotation::to_quaternion_xyzw(&v.X_BG.rotation());
        let _ = writeln!(poses, "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?}", v.id, t.x, t.y, t.z, q[0], q[1], q[2], q[3]);
    }
    (corners, poses)
}

/// Reads a corners and a poses file.
pub fn load(corners: &Path, poses: &Path) -> Result<Views, PairsError> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|source| PairsError::Io { path: p.to_owned(), source });
    parse(&read(corners)?, corners, &read(poses)?, poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_to_csv_writes_parse_reads_back_exactly() {
        let board =
            crate::Board::new(crate::Layout::AprilGrid { rows: 3, cols: 3, size_m: 0.05, spacing: 0.3 }).unwrap();
        let d = ::reachline_camera::ModelName::None.with_coefficients(&[]).unwrap();
        let cam = ::reachline_camera::Camera::new(
            640,
            480,
            ::reachline_camera::Intrinsics::new(500.0, 500.0, 320.0, 240.0),
            d,
        )
        .unwrap();
        let sc =
            crate::synthetic::ViewScenario { views: 4, pixel_sigma_px: 0.3, robot_rot_deg: 0.1, robot_trans_m: 0.001 };
        let data = crate::synthetic::generate_views(&sc, &board, &cam, 1);
        let (c, p) = to_csv(&data.views);
        let back = parse(&c, Path::new("c.csv"), &p, Path::new("p.csv")).unwrap();
        assert!(back.skipped.is_empty(), "{:?}", back.skipped);
        for (a, b) in data.views.iter().zip(&back.views) {
            assert_eq!((&a.id, &a.corners), (&b.id, &b.corners));
            assert!(crate::pose_error(a.X_BG.isometry(), b.X_BG.isometry()).1 < 1e-15);
        }
    }

    #[test]
    fn reads_views_and_reports_every_row_it_could_not_use() {
        let corners = "pose,point,u,v\na,0,10.5,20.25\na,1,30,40\nb,0,1,2\nb,x,1,2\nc,3,nan,2\nd,0,1,2\n";
        let poses = "pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw\na,0.1,0.2,0.3,0,0,0,1\nb,0,0,0,0,0,0,2\nc,0,0,0,0,0,0,1\ne,0,0,0,0,0,0,1\n";
        let v = parse(corners, Path::new("c.csv"), poses, Path::new("p.csv")).unwrap();
        assert_eq!(v.views.len(), 1);
        assert_eq!(v.views[0].corners.len(), 2);
        assert_eq!(v.views[0].corners[0].px, Pixel::new(10.5, 20.25));
        let at: Vec<&str> = v.skipped.iter().map(|s| s.at.as_str()).collect();
        // b's second corner is unreadable, c's only corner is not finite, so c has none; b's
        // quaternion is not unit, so its corners have no pose; e has no corners; d has no pose.
        assert_eq!(
            at,
            ["corners line 5", "corners line 6", "poses line 3", "pose c", "pose e", "pose b", "pose d"],
            "{:?}",
            v.skipped
        );
        let e = parse("pose,u,v\n", Path::new("c.csv"), poses, Path::new("p.csv")).unwrap_err();
        assert!(e.to_string().contains("pose,point,u,v"), "{e}");
    }
}
