//! `reachline unproject`: pixels (and depths) to rays and optical-frame points.

use std::io::{Read, Write};

use anyhow::Result;
use reachline_camera::{Camera, DepthRange, Pixel};
use reachline_frames::{CameraOptical, Point, Vector};

use super::Summary;
use crate::csv_rows::{self, Column, num};

/// The output header.
pub const HEADER: &str = "u,v,depth,x,y,z,rx,ry,rz,status";

/// How to read the depth column.
#[derive(Debug, Clone, Copy)]
pub struct DepthInput {
    /// Raw units per metre (1 when the column is already metres).
    pub units_per_metre: f64,
    /// Valid range, metres.
    pub range: DepthRange,
}

/// Back-projects every row of `input` (header `u,v,depth`; depth may be
/// empty or absent for a ray only) and writes [`HEADER`] rows to `out`.
pub fn run(
    camera: &Camera,
    depth: DepthInput,
    input: impl Read,
    input_name: &str,
    mut out: impl Write,
    diag: &mut impl Write,
) -> Result<Summary> {
    let columns = [
        Column { name: "u", required: true, allow_non_finite: false },
        Column { name: "v", required: true, allow_non_finite: false },
        Column { name: "depth", required: false, allow_non_finite: true },
    ];
    let rows = csv_rows::read(input, input_name, &columns, diag)?;
    writeln!(out, "{HEADER}")?;
    let mut summary = Summary { skipped: rows.skipped, ..Summary::default() };
    for row in rows.rows {
        let (u, v, d) = (row.values[0].expect("required"), row.values[1].expect("required"), row.values[2]);
        let px = Pixel::new(u, v);
        let ray = camera.unproject_ray::<CameraOptical>(px);
        let point = d.map(|d| camera.unproject_depth_in::<CameraOptical>(px, d / depth.units_per_metre, &depth.range));
        let status = match (&ray, &point) {
            (Err(e), _) | (Ok(_), Some(Err(e))) => e.status(),
            _ => "ok",
        };
        let cells = |p: Option<[f64; 3]>| p.map_or([String::new(), String::new(), String::new()], |a| a.map(num));
        let [x, y, z] = cells(point.and_then(Result::ok).as_ref().map(Point::to_array));
        let [rx, ry, rz] = cells(ray.as_ref().ok().map(Vector::to_array));
        let d = d.map(num).unwrap_or_default();
        writeln!(out, "{},{},{d},{x},{y},{z},{rx},{ry},{rz},{status}", num(u), num(v))?;
        summary.written += 1;
        summary.ok += (status == "ok") as usize;
    }
    out.flush()?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use reachline_camera::{Distortion, Intrinsics};

    fn run_str(input: &str) -> (String, String, Summary) {
        let cam = Camera::new(640, 480, Intrinsics::new(600.0, 600.0, 320.0, 240.0), Distortion::None).unwrap();
        let (mut out, mut diag) = (Vec::new(), Vec::new());
        let depth = DepthInput { units_per_metre: 1.0, range: DepthRange::ANY };
        let s = run(&cam, depth, input.as_bytes(), "px.csv", &mut out, &mut diag).unwrap();
        (String::from_utf8(out).unwrap(), String::from_utf8(diag).unwrap(), s)
    }

    #[test]
    fn statuses_and_bad_rows() {
        let (out, diag, s) =
            run_str("u,v,depth\n380,210,2.0\n380,210,\n380,210,0\n700,10,1\nabc,1,1\n320,240,-1\n1,2\n");
        let lines: Vec<_> = out.lines().collect();
        assert_eq!(lines[0], HEADER);
        assert!(lines[1].starts_with("380,210,2,0.2,-0.1,2,"), "{}", lines[1]);
        assert!(lines[1].ends_with(",ok"));
        assert!(lines[2].starts_with("380,210,,,,,") && lines[2].ends_with(",ok"), "{}", lines[2]);
        assert!(lines[3].ends_with("invalid_depth"));
        assert_eq!(lines[4], "700,10,1,,,,,,,outside_image");
        assert!(lines[5].ends_with("invalid_depth"));
        assert_eq!(s.skipped, vec![6, 8]);
        assert!(diag.contains("px.csv:6: skipped: column `u` = 'abc' is not a number"), "{diag}");
        assert!(diag.contains("px.csv:8: skipped: 2 fields"), "{diag}");
        assert_eq!((s.written, s.ok), (5, 2));
    }
}
