//! A picture of a workspace: a top view and a side view of the envelope,
//! the obstacles and the keep-out zones, over a grid of points coloured by
//! their verdict, so a person can see at a glance what a file describes.
//!
//! - The grid and the envelope boundary are a *slice*: the top view at one
//!   height (default: the shoulder's), the side view at one y (default: the
//!   shoulder's). Each grid cell is coloured by [`Workspace::query`] at its
//!   centre, so the picture shows exactly what a query answers.
//! - Obstacles and keep-out zones are drawn as the outline of their whole
//!   *projection* onto the view plane (convex primitives by the hull of
//!   their outline, meshes by their sharp edges), so an obstacle above or
//!   below the slice is still visible.
//! - Input points, if given, are drawn projected, as circles coloured by
//!   their own verdict.
//!
//! Text uses the DejaVu Sans font that `reachline-plot` embeds, so no
//! system font is needed.

mod flat;

use std::collections::HashMap;

use nalgebra::Point3;
use plotters::coord::Shift;
use plotters::prelude::*;
use reachline_frames::{Frame, Point};
use thiserror::Error;

use crate::envelope::Part;
use crate::solid::{Geometry, Solid};
use crate::verdict::ReasonCode;
use crate::workspace::Workspace;
use flat::{P2, Rect};

const WIDTH: u32 = 1600;
const HEIGHT: u32 = 900;
const TITLE_H: u32 = 50;
const LEGEND_H: u32 = 100;

/// Why a plot could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Registering the font, drawing or encoding failed.
    #[error(transparent)]
    Plot(#[from] reachline_plot::PlotError),
    /// An option was out of range.
    #[error("{0}")]
    Option(String),
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Plot(reachline_plot::draw_error(e))
}

/// What to draw besides the workspace itself.
#[derive(Debug, Clone)]
pub struct PlotOptions {
    /// The title line (e.g. the file name).
    pub title: String,
    /// Height of the top view's slice, metres (default: the first shell's centre, else the envelope's middle).
    pub slice_z_m: Option<f64>,
    /// y of the side view's slice, metres (default: as for `slice_z_m`).
    pub slice_y_m: Option<f64>,
    /// Grid cells along the longer side of each view (default 90).
    pub grid: usize,
    /// Extra points to draw (projected) with their verdicts: `None` is reachable.
    pub points: Vec<([f64; 3], Option<ReasonCode>)>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions { title: String::new(), slice_z_m: None, slice_y_m: None, grid: 90, points: Vec::new() }
    }
}

/// The colour of a verdict.
fn verdict_color(code: Option<ReasonCode>) -> RGBColor {
    match code {
        None => RGBColor(96, 190, 110),
        Some(ReasonCode::OutsideEnvelope) => RGBColor(226, 226, 226),
        Some(ReasonCode::InCollision) => RGBColor(110, 110, 110),
        Some(ReasonCode::KeepOut) => RGBColor(236, 112, 112),
        Some(ReasonCode::ApproachBlocked) => RGBColor(248, 178, 70),
        Some(ReasonCode::InvalidInput) => RGBColor(150, 90, 200),
        Some(ReasonCode::NoIkSolution) => RGBColor(200, 200, 215),
        Some(ReasonCode::JointLimit) => RGBColor(120, 170, 230),
        Some(ReasonCode::SelfCollision) => RGBColor(190, 140, 90),
        Some(ReasonCode::ArmCollision) => RGBColor(150, 100, 60),
    }
}

const ENVELOPE: RGBColor = RGBColor(30, 80, 200);
const OBSTACLE: RGBColor = RGBColor(20, 20, 20);
const ZONE: RGBColor = RGBColor(190, 20, 20);
const SLICE: RGBColor = RGBColor(30, 80, 200);
const MAP: RGBColor = RGBColor(20, 40, 110);

#[derive(Clone, Copy, PartialEq)]
enum Axis {
    /// Top view: (x, y) at height `slice`.
    Top,
    /// Side view: (x, z) at y = `slice`.
    Side,
}

struct View {
    axis: Axis,
    rect: Rect,
    slice: f64,
    /// The other view's slice, drawn as a thin line.
    other_slice: f64,
}

impl View {
    fn project(&self, p: &Point3<f64>) -> P2 {
        match self.axis {
            Axis::Top => (p.x, p.y),
            Axis::Side => (p.x, p.z),
        }
    }
    fn lift(&self, (h, v): P2) -> Point3<f64> {
        match self.axis {
            Axis::Top => Point3::new(h, v, self.slice),
            Axis::Side => Point3::new(h, self.slice, v),
        }
    }
}

/// The envelope's bounding box.
fn envelope_bounds<F: Frame>(ws: &Workspace<F>) -> (Point3<f64>, Point3<f64>) {
    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut hi = -lo;
    for part in &ws.envelope.parts {
        let (a, b) = match &part.part {
            Part::Shell(s) => {
                let r = s.outer_radius_m;
                let mut a = s.center - nalgebra::Vector3::repeat(r);
                let mut b = s.center + nalgebra::Vector3::repeat(r);
                if let Some(z) = s.z_min_m {
                    a.z = a.z.max(z);
                }
                if let Some(z) = s.z_max_m {
                    b.z = b.z.min(z);
                }
                (a, b)
            }
            Part::Mesh(solid) => solid.bounds(),
        };
        lo = lo.inf(&a);
        hi = hi.sup(&b);
    }
    (lo, hi)
}

/// The view rectangle: the envelope's extent padded, widened so one metre
/// is the same number of pixels across and up (`aspect` = width / height in pixels).
fn fit(h: (f64, f64), v: (f64, f64), aspect: f64) -> Rect {
    let pad = 0.12 * (h.1 - h.0).max(v.1 - v.0);
    let (mut h0, mut h1, mut v0, mut v1) = (h.0 - pad, h.1 + pad, v.0 - pad, v.1 + pad);
    let (w, hgt) = (h1 - h0, v1 - v0);
    if w / hgt < aspect {
        let extra = (hgt * aspect - w) / 2.0;
        h0 -= extra;
        h1 += extra;
    } else {
        let extra = (w / aspect - hgt) / 2.0;
        v0 -= extra;
        v1 += extra;
    }
    Rect { h0, h1, v0, v1 }
}

/// Draws `ws` and returns the PNG bytes.
pub fn render<F: Frame>(ws: &Workspace<F>, options: &PlotOptions) -> Result<Vec<u8>, PlotError> {
    reachline_plot::register_font()?;
    if !(10..=400).contains(&options.grid) {
        return Err(PlotError::Option(format!("grid {} must be between 10 and 400 cells", options.grid)));
    }
    let (lo, hi) = envelope_bounds(ws);
    let shoulder = ws.envelope.parts.iter().find_map(|p| match &p.part {
        Part::Shell(s) => Some(s.center),
        Part::Mesh(_) => None,
    });
    let mid = nalgebra::center(&lo, &hi);
    let slice_z = options.slice_z_m.unwrap_or(shoulder.map_or(mid.z, |c| c.z));
    let slice_y = options.slice_y_m.unwrap_or(shoulder.map_or(mid.y, |c| c.y));
    for (name, v) in [("slice z", slice_z), ("slice y", slice_y)] {
        if !v.is_finite() {
            return Err(PlotError::Option(format!("{name} {v} is not finite")));
        }
    }
    // Plotting area in pixels inside each panel (panel minus margins and label areas).
    let aspect = (WIDTH as f64 / 2.0 - 24.0 - 65.0) / ((HEIGHT - TITLE_H - LEGEND_H) as f64 - 24.0 - 30.0 - 45.0);
    let top =
        View { axis: Axis::Top, rect: fit((lo.x, hi.x), (lo.y, hi.y), aspect), slice: slice_z, other_slice: slice_y };
    let side =
        View { axis: Axis::Side, rect: fit((lo.x, hi.x), (lo.z, hi.z), aspect), slice: slice_y, other_slice: slice_z };

    let mut buf = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (title, rest) = root.split_vertically(TITLE_H);
        let (panels, legend) = rest.split_vertically(HEIGHT - TITLE_H - LEGEND_H);
        let (left, right) = panels.split_horizontally(WIDTH / 2);
        let frame_note = format!("frame {}, metres", F::NAME);
        title
            .draw(&Text::new(format!("{}   ({frame_note})", options.title), (16, 14), ("sans-serif", 22).into_font()))
            .map_err(draw_err)?;
        let mut counts = HashMap::new();
        draw_view(ws, &left, &top, options, &mut counts)?;
        draw_view(ws, &right, &side, options, &mut counts)?;
        draw_legend(&legend, &counts, ws.arm().is_some())?;
        root.present().map_err(draw_err)?;
    }
    Ok(reachline_plot::encode_png(WIDTH, HEIGHT, &buf)?)
}

/// The outline of a solid's projection: closed loops for convex primitives
/// (the hull of a tessellation), sharp edges for meshes.
fn outline(solid: &Solid, view: &View) -> (Vec<P2>, Vec<(P2, P2)>) {
    let (vertices, triangles) = solid.tessellate();
    let projected: Vec<P2> = vertices.iter().map(|p| view.project(p)).collect();
    if !matches!(solid.geometry, Geometry::Mesh(_)) {
        return (flat::hull(projected), Vec::new());
    }
    // Sharp edges: the two faces meet at more than 30 degrees.
    let normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        (b - a).cross(&(c - a)).normalize()
    };
    let mut faces: HashMap<(u32, u32), Vec<nalgebra::Vector3<f64>>> = HashMap::new();
    for t in &triangles {
        let n = normal(t);
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            faces.entry((a.min(b), a.max(b))).or_default().push(n);
        }
    }
    let cos_sharp = 30f64.to_radians().cos();
    let edges = faces
        .into_iter()
        .filter(|(_, n)| n.len() != 2 || n[0].dot(&n[1]) < cos_sharp)
        .map(|((a, b), _)| (projected[a as usize], projected[b as usize]))
        .collect();
    (Vec::new(), edges)
}

fn draw_view<F: Frame>(
    ws: &Workspace<F>,
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    view: &View,
    options: &PlotOptions,
    counts: &mut HashMap<Option<ReasonCode>, usize>,
) -> Result<(), PlotError> {
    let r = view.rect;
    let (caption, v_desc, slice_desc) = match view.axis {
        Axis::Top => ("top view, looking down", "y (m)", format!("grid and envelope at z = {:.3} m", view.slice)),
        Axis::Side => ("side view, from -y", "z (m)", format!("grid and envelope at y = {:.3} m", view.slice)),
    };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(format!("{caption}: {slice_desc}"), ("sans-serif", 18))
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(r.h0..r.h1, r.v0..r.v1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc(v_desc)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .bold_line_style(BLACK.mix(0.10))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(draw_err)?;

    // The grid of verdicts, square cells.
    let cell = ((r.h1 - r.h0).max(r.v1 - r.v0)) / options.grid as f64;
    let (n_h, n_v) = (((r.h1 - r.h0) / cell).ceil() as usize, ((r.v1 - r.v0) / cell).ceil() as usize);
    let mut cells = Vec::with_capacity(n_h * n_v);
    for j in 0..n_v {
        for i in 0..n_h {
            let (h, v) = (r.h0 + (i as f64 + 0.5) * cell, r.v0 + (j as f64 + 0.5) * cell);
            let code = ws.query(&Point::<F>::from_nalgebra(view.lift((h, v)))).code();
            *counts.entry(code).or_default() += 1;
            let (h1, v1) = ((h + cell / 2.0).min(r.h1), (v + cell / 2.0).min(r.v1));
            cells.push(Rectangle::new([(h - cell / 2.0, v - cell / 2.0), (h1, v1)], verdict_color(code).filled()));
        }
    }
    chart.draw_series(cells).map_err(draw_err)?;

    // The other view's slice, as a thin line.
    let (a, b) = ((r.h0, view.other_slice), (r.h1, view.other_slice));
    let other = match view.axis {
        Axis::Top => format!("side view at y = {:.3}", view.other_slice),
        Axis::Side => format!("top view at z = {:.3}", view.other_slice),
    };
    if (r.v0..=r.v1).contains(&view.other_slice) {
        chart.draw_series([PathElement::new(vec![a, b], SLICE.mix(0.6).stroke_width(1))]).map_err(draw_err)?;
        let style = ("sans-serif", 13).into_font().color(&SLICE);
        chart
            .draw_series([EmptyElement::at((r.h0, view.other_slice)) + Text::new(other, (4, -16), style)])
            .map_err(draw_err)?;
    }

    // The envelope boundary in the slice.
    let fine = (options.grid * 3).min(600);
    let segments = flat::zero_contour(
        |p| ws.margin_m(&Point::<F>::from_nalgebra(view.lift(p))),
        &r,
        fine,
        (fine as f64 * (r.v1 - r.v0) / (r.h1 - r.h0)).ceil() as usize,
    );
    chart
        .draw_series(segments.into_iter().map(|(a, b)| PathElement::new(vec![a, b], ENVELOPE.stroke_width(3))))
        .map_err(draw_err)?;

    // Obstacles and keep-out zones: outlines of their projections, with names.
    let solids = ws
        .obstacles
        .iter()
        .map(|o| (o.name.as_str(), &o.solid, OBSTACLE))
        .chain(ws.zones.iter().map(|z| (z.name.as_str(), &z.solid, ZONE)));
    for (name, solid, color) in solids {
        let (loop_, edges) = outline(solid, view);
        let mut label_at: Vec<P2> = Vec::new();
        if loop_.len() >= 3 {
            let clipped = flat::clip_polygon(&loop_, &r);
            if clipped.len() >= 3 {
                chart.draw_series([Polygon::new(clipped.clone(), color.mix(0.08))]).map_err(draw_err)?;
                let mut closed = clipped.clone();
                closed.push(clipped[0]);
                chart.draw_series([PathElement::new(closed, color.stroke_width(2))]).map_err(draw_err)?;
                label_at = clipped;
            }
        }
        let clipped: Vec<_> = edges.into_iter().filter_map(|(a, b)| flat::clip_segment(a, b, &r)).collect();
        label_at.extend(clipped.iter().flat_map(|(a, b)| [*a, *b]));
        chart
            .draw_series(clipped.into_iter().map(|(a, b)| PathElement::new(vec![a, b], color.stroke_width(2))))
            .map_err(draw_err)?;
        if !label_at.is_empty() {
            // Label at the top of the visible outline, centred.
            let top = label_at.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) =
                label_at.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
            let style = ("sans-serif", 14).into_font().color(&color);
            let w = 7 * name.len() as i32 / 2;
            let label = EmptyElement::at(((lo + hi) / 2.0, top)) + Text::new(name.to_owned(), (-w, 4), style);
            chart.draw_series([label]).map_err(draw_err)?;
        }
    }

    // The capability map's layer at the slice (top view): a dot per voxel, its area the fraction
    // of approach directions with a solution. The map is in the base frame: a base standing
    // upright only shifts it, which the lift below assumes.
    if view.axis == Axis::Top
        && let Some(arm) = ws.arm()
        && let Some(map) = arm.map()
    {
        let X_FB = arm.X_FB();
        let z_B = (X_FB.inverse() * Point3::new(0.0, 0.0, view.slice)).z;
        if let Some(slice) = map.slice_z(z_B) {
            let full = (4.0 * map.grid().voxel_m / (r.h1 - r.h0) * options.grid as f64).clamp(2.0, 9.0);
            let mut dots = Vec::new();
            for (j, y) in slice.y_m.iter().enumerate() {
                for (i, x) in slice.x_m.iter().enumerate() {
                    let f = slice.fraction[j * slice.x_m.len() + i];
                    if f > 0.0 {
                        let c = view.project(&(X_FB * Point3::new(*x, *y, slice.z_m)));
                        if r.h0 <= c.0 && c.0 <= r.h1 && r.v0 <= c.1 && c.1 <= r.v1 {
                            dots.push(Circle::new(c, (full * f.sqrt()).max(1.0) as i32, MAP.mix(0.8).filled()));
                        }
                    }
                }
            }
            chart.draw_series(dots).map_err(draw_err)?;
            let note =
                format!("capability map at z = {:.2} m: dot area = share of approach directions solved", slice.z_m);
            let style = ("sans-serif", 13).into_font().color(&MAP);
            chart.draw_series([EmptyElement::at((r.h0, r.v0)) + Text::new(note, (4, -18), style)]).map_err(draw_err)?;
        }
    }

    // The shoulder.
    for part in &ws.envelope.parts {
        if let Part::Shell(s) = &part.part {
            let c = view.project(&s.center);
            chart.draw_series([Cross::new(c, 6, ENVELOPE.stroke_width(2))]).map_err(draw_err)?;
        }
    }

    // Input points, projected.
    for (p, code) in &options.points {
        let c = view.project(&Point3::from(*p));
        if r.h0 <= c.0 && c.0 <= r.h1 && r.v0 <= c.1 && c.1 <= r.v1 {
            chart.draw_series([Circle::new(c, 6, verdict_color(*code).filled())]).map_err(draw_err)?;
            chart.draw_series([Circle::new(c, 6, BLACK.stroke_width(2))]).map_err(draw_err)?;
        }
    }
    Ok(())
}

fn draw_legend(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    counts: &HashMap<Option<ReasonCode>, usize>,
    with_arm: bool,
) -> Result<(), PlotError> {
    let font = ("sans-serif", 16).into_font();
    let mut x = 20;
    let y = 14;
    // An arm's workspace has nine reasons: only those the grid shows fit on the line.
    let verdicts: Vec<Option<ReasonCode>> = if with_arm {
        std::iter::once(None)
            .chain(ReasonCode::ALL.into_iter().map(Some).filter(|c| counts.get(c).is_some_and(|n| *n > 0)))
            .collect()
    } else {
        vec![
            None,
            Some(ReasonCode::OutsideEnvelope),
            Some(ReasonCode::InCollision),
            Some(ReasonCode::KeepOut),
            Some(ReasonCode::ApproachBlocked),
        ]
    };
    let (font, per_char) = if verdicts.len() > 5 { (("sans-serif", 14).into_font(), 7) } else { (font, 9) };
    area.draw(&Text::new("grid cells:", (x, y + 2), font.clone())).map_err(draw_err)?;
    x += 95;
    for code in verdicts {
        let label =
            format!("{} ({})", code.map_or("reachable", ReasonCode::as_str), counts.get(&code).copied().unwrap_or(0));
        area.draw(&Rectangle::new([(x, y), (x + 22, y + 22)], verdict_color(code).filled())).map_err(draw_err)?;
        area.draw(&Rectangle::new([(x, y), (x + 22, y + 22)], BLACK.stroke_width(1))).map_err(draw_err)?;
        area.draw(&Text::new(label.clone(), (x + 30, y + 3), font.clone())).map_err(draw_err)?;
        x += 30 + per_char * label.len() as i32 + 24;
    }
    let y = 56;
    let mut x = 20;
    let lines = [
        (ENVELOPE, 3, "envelope boundary in the slice (+ shoulder)"),
        (OBSTACLE, 2, "obstacle: outline of its projection"),
        (ZONE, 2, "keep-out zone: outline of its projection"),
    ];
    for (color, w, label) in lines {
        area.draw(&PathElement::new(vec![(x, y + 11), (x + 34, y + 11)], color.stroke_width(w))).map_err(draw_err)?;
        area.draw(&Text::new(label, (x + 42, y + 3), font.clone())).map_err(draw_err)?;
        x += 42 + 9 * label.len() as i32 + 30;
    }
    area.draw(&Circle::new((x + 8, y + 11), 6, BLACK.stroke_width(2))).map_err(draw_err)?;
    area.draw(&Text::new("input point (projected)", (x + 22, y + 3), font)).map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::file;
    use reachline_frames::Base;
    use std::path::Path;

    #[test]
    fn renders_a_png_with_every_verdict_colour() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces/table_top_arm.toml");
        let ws = file::load::<Base>(&path).unwrap();
        let opts = PlotOptions { title: "table_top_arm.toml".into(), grid: 40, ..PlotOptions::default() };
        let bytes = render(&ws, &opts).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut img = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut img).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        for code in [None, Some(ReasonCode::OutsideEnvelope), Some(ReasonCode::InCollision), Some(ReasonCode::KeepOut)]
        {
            let RGBColor(r, g, b) = verdict_color(code);
            // Within a few levels: the outlines' translucent fills tint the cells under them.
            let near = |p: &[u8]| p.iter().zip([r, g, b]).all(|(a, b)| a.abs_diff(b) <= 12);
            let n = img.chunks_exact(3).filter(|p| near(p)).count();
            assert!(n > 1000, "{code:?}: only {n} pixels");
        }
    }
}
