//! `reachline calibrate --corners`: hand-eye from image points, and its JSON and report.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use reachline_camera::Camera;
use reachline_handeye::corners::Views;
use reachline_handeye::{Board, ImageCalibration, ImageOptions, Setup, ViewResidual, calibrate_images};
use serde_json::{Value, json};

use super::{Outputs, TerminalProgress, json::transform};
use crate::csv_rows::num;

/// What a solve from image points reads.
pub struct Inputs<'a> {
    /// The views, from `--corners` (or `--images`) and `--poses`.
    pub views: &'a Views,
    /// `--corners` or `--images`, to name in messages.
    pub source: &'a Path,
    /// `--target`.
    pub board: &'a Board,
    /// `--camera`.
    pub camera: &'a Camera,
}

/// Solves from the views, prints a summary to `out`, and writes the requested files.
pub fn run(
    inputs: &Inputs<'_>,
    setup: Setup,
    options: &ImageOptions,
    outputs: &Outputs<'_>,
    mut out: impl Write,
    diag: &mut impl Write,
) -> Result<ImageCalibration> {
    let Inputs { views, source, board, camera } = *inputs;
    for bad in &views.skipped {
        writeln!(diag, "{}: {}: skipped: {}", source.display(), bad.at, bad.message)?;
    }
    let mut progress = TerminalProgress::default();
    let cal = calibrate_images(&views.views, board, camera, setup, options, &mut progress).with_context(|| {
        format!("{}: {} calibration from image points ({} views)", source.display(), setup, views.views.len())
    })?;
    for s in &cal.skipped {
        writeln!(diag, "{}: view {}: skipped: {}", source.display(), s.id, s.reason)?;
    }
    summary(&cal, &mut out)?;
    if let Some(path) = outputs.json {
        let text = serde_json::to_string_pretty(&document(&cal, views))?;
        std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(dir) = outputs.report {
        write_report(&cal, source, camera, dir)
            .with_context(|| format!("cannot write the report in {}", dir.display()))?;
    }
    Ok(cal)
}

fn summary(cal: &ImageCalibration, out: &mut impl Write) -> Result<()> {
    let t = cal.X.translation.vector;
    let [qx, qy, qz, qw] = reachline_frames::rotation::to_quaternion_xyzw(&cal.X.rotation);
    let parent = cal.setup.parent();
    writeln!(out, "{} calibration from image points: X_{parent}_camera (the camera in the {parent} frame)", cal.setup)?;
    writeln!(out, "  translation (m):         [{}, {}, {}]", num(t.x), num(t.y), num(t.z))?;
    writeln!(out, "  quaternion (x, y, z, w): [{}, {}, {}, {}]", num(qx), num(qy), num(qz), num(qw))?;
    if let Some(u) = &cal.uncertainty {
        let [rx, ry, rz] = u.rotation_std_deg;
        let [tx, ty, tz] = u.translation_std_m.map(|v| v * 1e3);
        writeln!(
            out,
            "  1-sigma: rotation [{rx:.4}, {ry:.4}, {rz:.4}] deg, translation [{tx:.3}, {ty:.3}, {tz:.3}] mm"
        )?;
    }
    let used = cal.views.iter().filter(|v| v.used).count();
    writeln!(
        out,
        "  reprojection over {used} of {} views: RMS {:.3} px, pixel noise {:.3} px per axis; {} outlier view(s), {} skipped",
        cal.views.len(),
        cal.rms_px,
        cal.pixel_sigma_px,
        cal.views.iter().filter(|v| v.outlier).count(),
        cal.skipped.len()
    )?;
    if let Some(r) = &cal.robot_noise {
        writeln!(
            out,
            "  robot noise per axis: {:.4} deg, {:.3} mm (poses free in the solve)",
            r.rotation_deg,
            r.translation_m * 1e3
        )?;
    }
    let (dr, dt) = reachline_handeye::pose_error(&cal.X, &cal.initial.X);
    writeln!(out, "  moved from the pose-pair start by {dr:.4} deg, {:.3} mm", dt * 1e3)?;
    for w in &cal.warnings {
        writeln!(out, "  warning: {w}")?;
    }
    for h in &cal.hints {
        writeln!(out, "  hint: {h}")?;
    }
    Ok(())
}

fn view_json(v: &ViewResidual) -> Value {
    json!({
        "view": v.id,
        "rms_px": v.rms_px,
        "max_px": v.max_px,
        "pnp_rms_px": v.pnp_rms_px,
        "pnp_transform": transform("camera", "target", &v.pnp_X_CT),
        "used": v.used,
        "outlier": v.outlier,
        "rule": v.rule,
        "points": v.points.iter().map(|p| json!({"point": p.point, "du": p.du, "dv": p.dv, "outlier": p.outlier})).collect::<Vec<_>>(),
    })
}

/// The `--json` document: as the pose-pair one, with per view and per point reprojection errors,
/// and the pose-pair start's whole document under `initial`.
fn document(cal: &ImageCalibration, views: &Views) -> Value {
    let z_parent = match cal.setup {
        Setup::EyeInHand => "base",
        Setup::EyeToHand => "gripper",
    };
    json!({
        "setup": cal.setup.to_string(),
        "method": "reprojection",
        "transform": transform(cal.setup.parent(), "camera", &cal.X),
        "transform_z": transform(z_parent, "target", &cal.Z),
        "pixel_sigma_px": cal.pixel_sigma_px,
        "rms_px": cal.rms_px,
        "robot_noise": cal.robot_noise.map(|r| json!({"rotation_deg": r.rotation_deg, "translation_m": r.translation_m})),
        "rounds": cal.rounds,
        "views": cal.views.iter().map(view_json).collect::<Vec<_>>(),
        "uncertainty": cal.uncertainty.as_ref().map(super::json::uncertainty),
        "warnings": cal.warnings,
        "hints": cal.hints,
        "skipped_views": cal.skipped.iter().map(|s| json!({"view": s.id, "reason": s.reason})).collect::<Vec<_>>(),
        "skipped_rows": views.skipped.iter().map(|b| json!({"at": b.at, "message": b.message})).collect::<Vec<_>>(),
        "initial": super::json::document(&cal.initial, &[]),
    })
}

/// `report.md`, `reprojection.png` (RMS per view) and `views/<id>.png` (each view's points and
/// their reprojection errors, magnified, on the image).
fn write_report(cal: &ImageCalibration, source: &Path, camera: &Camera, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir.join("views"))?;
    std::fs::write(dir.join("reprojection.png"), rms_plot(cal)?)?;
    let mut names = Vec::with_capacity(cal.views.len());
    for v in &cal.views {
        let name = format!("views/{}.png", file_name(&v.id));
        std::fs::write(dir.join(&name), view_plot(v, camera)?)?;
        names.push(name);
    }
    std::fs::write(dir.join("report.md"), markdown(cal, source, &names))?;
    Ok(())
}

/// A view id as a file name: anything but `[A-Za-z0-9._-]` becomes `_`.
fn file_name(id: &str) -> String {
    id.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
}

fn markdown(cal: &ImageCalibration, source: &Path, plots: &[String]) -> String {
    let mut s = String::new();
    let parent = cal.setup.parent();
    let t = cal.X.translation.vector;
    let q = reachline_frames::rotation::to_quaternion_xyzw(&cal.X.rotation);
    let _ = writeln!(s, "# Hand-eye calibration from image points\n");
    let _ = writeln!(
        s,
        "- input: `{}` ({} views, {} used, {} skipped)",
        source.display(),
        cal.views.len(),
        cal.views.iter().filter(|v| v.used).count(),
        cal.skipped.len()
    );
    let _ = writeln!(s, "- setup: {}; solve: reprojection bundle adjustment from the pose-pair start", cal.setup);
    let _ = writeln!(s, "\n## Result: X_{parent}_camera\n");
    let _ = writeln!(s, "| | x | y | z | w |\n|---|---|---|---|---|");
    let _ = writeln!(s, "| translation (m) | {} | {} | {} | |", t.x, t.y, t.z);
    let _ = writeln!(s, "| quaternion | {} | {} | {} | {} |", q[0], q[1], q[2], q[3]);
    if let Some(u) = &cal.uncertainty {
        let [rx, ry, rz] = u.rotation_std_deg;
        let [tx, ty, tz] = u.translation_std_m.map(|v| v * 1e3);
        let _ = writeln!(
            s,
            "| 1σ rotation (deg) | {rx:.4} | {ry:.4} | {rz:.4} | |\n| 1σ translation (mm) | {tx:.3} | {ty:.3} | {tz:.3} | |"
        );
    }
    let (dr, dt) = reachline_handeye::pose_error(&cal.X, &cal.initial.X);
    let _ = writeln!(
        s,
        "\nReprojection RMS **{:.3} px** over the used views (pixel noise {:.3} px per axis). The pose-pair start \
         ({} on the PnP poses) was {dr:.4}° and {:.3} mm away.",
        cal.rms_px,
        cal.pixel_sigma_px,
        cal.initial.method,
        dt * 1e3
    );
    let _ = writeln!(s, "\n![RMS reprojection error per view](reprojection.png)");
    for (title, items) in [("Warnings", &cal.warnings), ("What would help", &cal.hints)] {
        if !items.is_empty() {
            let _ = writeln!(s, "\n## {title}\n");
            for w in items {
                let _ = writeln!(s, "- {w}");
            }
        }
    }
    let _ = writeln!(
        s,
        "\n## Views\n\n| view | points | RMS (px) | max (px) | PnP RMS (px) | used | outlier rule |\n|---|---|---|---|---|---|---|"
    );
    for (v, plot) in cal.views.iter().zip(plots) {
        let _ = writeln!(
            s,
            "| [{}]({plot}) | {} | {:.3} | {:.3} | {:.3} | {} | {} |",
            v.id,
            v.points.len(),
            v.rms_px,
            v.max_px,
            v.pnp_rms_px,
            if v.used { "yes" } else { "no" },
            v.rule.as_deref().unwrap_or("")
        );
    }
    for sk in &cal.skipped {
        let _ = writeln!(s, "| {} | | | | | skipped | {} |", sk.id, sk.reason);
    }
    s
}

fn rms_plot(cal: &ImageCalibration) -> Result<Vec<u8>> {
    const W: u32 = 1000;
    const H: u32 = 360;
    reachline_plot::register_font()?;
    let mut rgb = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(reachline_plot::draw_error)?;
        let n = cal.views.len();
        let max = cal.views.iter().map(|v| v.rms_px).fold(cal.rms_px, f64::max).max(1e-9) * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .caption(
                "RMS reprojection error per view (px): blue used, red outlier, line = RMS of used",
                ("sans-serif", 18),
            )
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..max)
            .map_err(reachline_plot::draw_error)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("view")
            .x_labels(n.min(30))
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    cal.views.get(i as usize).map_or(String::new(), |v| v.id.clone())
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(reachline_plot::draw_error)?;
        chart
            .draw_series(cal.views.iter().enumerate().map(|(i, v)| {
                let colour = if v.used { RGBColor(70, 120, 190) } else { RGBColor(215, 50, 40) };
                Rectangle::new([(i as f64 - 0.35, 0.0), (i as f64 + 0.35, v.rms_px)], colour.filled())
            }))
            .map_err(reachline_plot::draw_error)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-0.5, cal.rms_px), (n as f64 - 0.5, cal.rms_px)],
                BLACK.stroke_width(2),
            )))
            .map_err(reachline_plot::draw_error)?;
        root.present().map_err(reachline_plot::draw_error)?;
    }
    Ok(reachline_plot::encode_png(W, H, &rgb)?)
}

/// The error vectors are drawn this many times longer than they are, so a 0.3 px error shows.
const MAGNIFY: f64 = 50.0;

fn view_plot(v: &ViewResidual, camera: &Camera) -> Result<Vec<u8>> {
    let (w, h) = (camera.width().clamp(160, 1280), camera.height().clamp(120, 960));
    let (cw, ch) = (f64::from(camera.width()), f64::from(camera.height()));
    reachline_plot::register_font()?;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(reachline_plot::draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(8)
            .caption(
                format!(
                    "view {}: RMS {:.3} px, max {:.3} px; errors x{MAGNIFY}, red = left out",
                    v.id, v.rms_px, v.max_px
                ),
                ("sans-serif", 15),
            )
            .build_cartesian_2d(0f64..cw, ch..0f64)
            .map_err(reachline_plot::draw_error)?;
        chart.configure_mesh().disable_mesh().draw().map_err(reachline_plot::draw_error)?;
        chart
            .draw_series(std::iter::once(Rectangle::new([(0.0, 0.0), (cw, ch)], BLACK.stroke_width(1))))
            .map_err(reachline_plot::draw_error)?;
        // The detected point is at (u, v), its projection at (u + du, v + dv).
        let colour = |p: &reachline_handeye::PointResidual| {
            if p.outlier { RGBColor(215, 50, 40) } else { RGBColor(70, 120, 190) }
        };
        chart
            .draw_series(v.points.iter().map(|p| Circle::new((p.u, p.v), 2, colour(p).filled())))
            .map_err(reachline_plot::draw_error)?;
        chart
            .draw_series(v.points.iter().map(|p| {
                PathElement::new(
                    vec![(p.u, p.v), (p.u + MAGNIFY * p.du, p.v + MAGNIFY * p.dv)],
                    colour(p).stroke_width(1),
                )
            }))
            .map_err(reachline_plot::draw_error)?;
        root.present().map_err(reachline_plot::draw_error)?;
    }
    Ok(reachline_plot::encode_png(w, h, &rgb)?)
}
