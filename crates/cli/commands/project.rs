//! `reachline project`: optical-frame points to pixels.

use std::io::{Read, Write};

use anyhow::Result;
use reachline_camera::Camera;
use reachline_frames::{CameraOptical, Point};

use super::Summary;
use crate::csv_rows::{self, Column, num};

/// The output header.
pub const HEADER: &str = "x,y,z,u,v,status";

/// Projects every row of `input` (header `x,y,z`, metres, optical frame).
/// A pixel outside the image is still printed, with status `outside_image`.
pub fn run(
    camera: &Camera,
    input: impl Read,
    input_name: &str,
    mut out: impl Write,
    diag: &mut impl Write,
) -> Result<Summary> {
    let columns = ["x", "y", "z"].map(|name| Column { name, required: true, allow_non_finite: false });
    let rows = csv_rows::read(input, input_name, &columns, diag)?;
    writeln!(out, "{HEADER}")?;
    let mut summary = Summary { skipped: rows.skipped, ..Summary::default() };
    for row in rows.rows {
        let [x, y, z] = [0, 1, 2].map(|i| row.values[i].expect("required"));
        let (u, v, status) = match camera.project(&Point::<CameraOptical>::new(x, y, z)) {
            Ok(px) if camera.contains(px) => (num(px.u), num(px.v), "ok"),
            Ok(px) => (num(px.u), num(px.v), "outside_image"),
            Err(e) => (String::new(), String::new(), e.status()),
        };
        writeln!(out, "{},{},{},{u},{v},{status}", num(x), num(y), num(z))?;
        summary.written += 1;
        summary.ok += (status == "ok") as usize;
    }
    out.flush()?;
    Ok(summary)
}
