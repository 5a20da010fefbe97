//! `--report DIR`: `report.md` and `residuals.png`, for a person to look at.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;
use reachline_frames::rotation::{to_quaternion_xyzw, to_rpy};
use reachline_handeye::Calibration;

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 640;

/// Writes the report files into `dir` (created if missing).
pub fn write(cal: &Calibration, source: &Path, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("residuals.png"), residual_plot(cal)?)?;
    std::fs::write(dir.join("report.md"), markdown(cal, source))?;
    Ok(())
}

fn markdown(cal: &Calibration, source: &Path) -> String {
    let mut s = String::new();
    let parent = cal.setup.parent();
    let t = cal.X.translation.vector;
    let q = to_quaternion_xyzw(&cal.X.rotation);
    let rpy = to_rpy(&cal.X.rotation).map(f64::to_degrees);
    let d = &cal.diagnostics;
    let _ = writeln!(s, "# Hand-eye calibration\n");
    let _ =
        writeln!(s, "- input: `{}` ({} pairs, {} used, {} outliers)", source.display(), d.pairs, d.used, d.outliers);
    let _ = writeln!(s, "- setup: {}; method: {}", cal.setup, cal.method);
    let _ = writeln!(s, "\n## Result: X_{parent}_camera (the camera in the {parent} frame)\n");
    let _ = writeln!(s, "| | x | y | z | w |\n|---|---|---|---|---|");
    let _ = writeln!(s, "| translation (m) | {} | {} | {} | |", t.x, t.y, t.z);
    let _ = writeln!(s, "| quaternion | {} | {} | {} | {} |", q[0], q[1], q[2], q[3]);
    let _ = writeln!(s, "| roll, pitch, yaw (deg) | {:.4} | {:.4} | {:.4} | |", rpy[0], rpy[1], rpy[2]);
    match &cal.uncertainty {
        Some(u) => {
            let _ = writeln!(
                s,
                "| 1σ rotation (deg) | {:.3} | {:.3} | {:.3} | |\n| 1σ translation (mm) | {:.2} | {:.2} | {:.2} | |",
                u.rotation_std_deg[0],
                u.rotation_std_deg[1],
                u.rotation_std_deg[2],
                u.translation_std_m[0] * 1e3,
                u.translation_std_m[1] * 1e3,
                u.translation_std_m[2] * 1e3
            );
        }
        None => {
            let _ = writeln!(s, "\nNo uncertainty: the data leave a direction undetermined (see the warnings).");
        }
    }
    let _ = writeln!(s, "\n## Agreement\n");
    let _ = writeln!(
        s,
        "Each pair predicts the target's pose; the residual is how far that prediction misses the consensus. \
         RMS over used pairs: **{:.3}°** and **{:.2} mm**. Estimated noise per axis: robot {:.3}°, detector {:.3}°, \
         translation {:.2} mm. Motions between poses: median {:.1}°, largest {:.1}°; axis spread (singular values) \
         {:.2}, {:.2}, {:.2} (0.58 each for axes spread over all directions).",
        cal.rotation_rms_deg,
        cal.translation_rms_m * 1e3,
        d.noise_robot_rotation_deg,
        d.noise_detector_rotation_deg,
        d.noise_translation_m * 1e3,
        d.median_motion_deg,
        d.max_motion_deg,
        d.axis_singular_values[0],
        d.axis_singular_values[1],
        d.axis_singular_values[2]
    );
    let _ = writeln!(s, "\n![residuals per pair](residuals.png)");
    if !cal.warnings.is_empty() {
        let _ = writeln!(s, "\n## Warnings\n");
        for w in &cal.warnings {
            let _ = writeln!(s, "- {w}");
        }
    }
    if !cal.hints.is_empty() {
        let _ = writeln!(s, "\n## What would help\n");
        for h in &cal.hints {
            let _ = writeln!(s, "- {h}");
        }
    }
    let _ = writeln!(
        s,
        "\n## Pairs\n\n| pair | rotation (deg) | translation (mm) | used | outlier rule |\n|---|---|---|---|---|"
    );
    for r in &cal.residuals {
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.2} | {} | {} |",
            r.id,
            r.rotation_deg,
            r.translation_m * 1e3,
            if r.used { "yes" } else { "no" },
            r.rule.as_deref().unwrap_or("")
        );
    }
    s
}

fn residual_plot(cal: &Calibration) -> Result<Vec<u8>> {
    reachline_plot::register_font()?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(reachline_plot::draw_error)?;
        let (top, bottom) = root.split_vertically(HEIGHT / 2);
        let rotation: Vec<f64> = cal.residuals.iter().map(|r| r.rotation_deg).collect();
        let translation: Vec<f64> = cal.residuals.iter().map(|r| r.translation_m * 1e3).collect();
        panel(&top, cal, "rotation residual (deg)", &rotation, cal.rotation_rms_deg)?;
        panel(&bottom, cal, "translation residual (mm)", &translation, cal.translation_rms_m * 1e3)?;
        root.present().map_err(reachline_plot::draw_error)?;
    }
    Ok(reachline_plot::encode_png(WIDTH, HEIGHT, &rgb)?)
}

/// One bar chart: a bar per pair (red when not used), and the RMS of the used pairs as a line.
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    cal: &Calibration,
    label: &str,
    values: &[f64],
    rms: f64,
) -> Result<()> {
    let n = values.len();
    let max = values.iter().copied().fold(rms, f64::max).max(1e-9) * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(format!("{label}: blue used, red outlier, line = RMS of used"), ("sans-serif", 18))
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..max)
        .map_err(reachline_plot::draw_error)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("pair")
        .x_labels(n.min(30))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                cal.residuals.get(i as usize).map_or(String::new(), |r| r.id.clone())
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(reachline_plot::draw_error)?;
    chart
        .draw_series(cal.residuals.iter().zip(values).enumerate().map(|(i, (r, v))| {
            let colour = if r.used { RGBColor(70, 120, 190) } else { RGBColor(215, 50, 40) };
            Rectangle::new([(i as f64 - 0.35, 0.0), (i as f64 + 0.35, *v)], colour.filled())
        }))
        .map_err(reachline_plot::draw_error)?;
    chart
        .draw_series(std::iter::once(PathElement::new(vec![(-0.5, rms), (n as f64 - 0.5, rms)], BLACK.stroke_width(2))))
        .map_err(reachline_plot::draw_error)?;
    Ok(())
}
