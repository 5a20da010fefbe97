//! `reachline calibrate`: hand-eye calibration from pose pairs, with diagnostics.

pub mod detect;
pub mod images;
mod json;
mod progress;
mod report;

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use reachline_handeye::io::Pairs;
use reachline_handeye::{Calibration, Options, Setup, calibrate};

use crate::csv_rows::num;
pub use progress::TerminalProgress;

/// What to write besides the summary.
pub struct Outputs<'a> {
    /// `--json OUT.json`.
    pub json: Option<&'a Path>,
    /// `--report DIR`.
    pub report: Option<&'a Path>,
}

/// Solves, prints a summary to `out`, and writes the requested files.
pub fn run(
    pairs: &Pairs,
    source: &Path,
    setup: Setup,
    options: &Options,
    outputs: &Outputs<'_>,
    mut out: impl Write,
    diag: &mut impl Write,
) -> Result<Calibration> {
    for bad in &pairs.skipped {
        writeln!(diag, "{}: {}: skipped: {}", source.display(), bad.at, bad.message)?;
    }
    let mut progress = TerminalProgress::default();
    let cal = calibrate(&pairs.pairs, setup, options, &mut progress)
        .with_context(|| format!("{}: {} calibration ({} pairs)", source.display(), setup, pairs.pairs.len()))?;
    summary(&cal, &mut out)?;
    if let Some(path) = outputs.json {
        let text = serde_json::to_string_pretty(&json::document(&cal, &pairs.skipped))?;
        std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(dir) = outputs.report {
        report::write(&cal, source, dir).with_context(|| format!("cannot write the report in {}", dir.display()))?;
    }
    Ok(cal)
}

fn summary(cal: &Calibration, out: &mut impl Write) -> Result<()> {
    let t = cal.X.translation.vector;
    let [qx, qy, qz, qw] = reachline_frames::rotation::to_quaternion_xyzw(&cal.X.rotation);
    let (parent, child) = (cal.setup.parent(), "camera");
    writeln!(
        out,
        "{} calibration, method {}: X_{parent}_{child} (the camera in the {parent} frame)",
        cal.setup, cal.method
    )?;
    writeln!(out, "  translation (m):         [{}, {}, {}]", num(t.x), num(t.y), num(t.z))?;
    writeln!(out, "  quaternion (x, y, z, w): [{}, {}, {}, {}]", num(qx), num(qy), num(qz), num(qw))?;
    if let Some(u) = &cal.uncertainty {
        let [rx, ry, rz] = u.rotation_std_deg;
        let [tx, ty, tz] = u.translation_std_m.map(|v| v * 1e3);
        writeln!(
            out,
            "  1-sigma: rotation [{rx:.3}, {ry:.3}, {rz:.3}] deg, translation [{tx:.2}, {ty:.2}, {tz:.2}] mm"
        )?;
    }
    let d = &cal.diagnostics;
    writeln!(
        out,
        "  residuals over {} used pairs: rotation RMS {:.3} deg, translation RMS {:.2} mm; {} outlier(s)",
        d.used,
        cal.rotation_rms_deg,
        cal.translation_rms_m * 1e3,
        d.outliers
    )?;
    writeln!(
        out,
        "  estimated noise per axis: robot {:.3} deg, detector {:.3} deg, translation {:.2} mm",
        d.noise_robot_rotation_deg,
        d.noise_detector_rotation_deg,
        d.noise_translation_m * 1e3
    )?;
    for w in &cal.warnings {
        writeln!(out, "  warning: {w}")?;
    }
    for h in &cal.hints {
        writeln!(out, "  hint: {h}")?;
    }
    Ok(())
}
