//! The report's pictures: a latency CDF per part of the trail, the end-to-end timeline with the
//! budget and its violations marked, and (with ground truth) the world error over the run.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::{Fate, Report, ReportError};

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 520;

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn png(
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), ReportError>,
) -> Result<Vec<u8>, ReportError> {
    reachline_plot::register_font()?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(reachline_plot::draw_error)?;
        draw(&root)?;
        root.present().map_err(reachline_plot::draw_error)?;
    }
    Ok(reachline_plot::encode_png(WIDTH, HEIGHT, &rgb)?)
}

/// A chart of some quantity over the run: seconds since the first capture across, 0 to `y_max`
/// in `y_unit` up, with its mesh drawn.
type TimeChart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn time_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: String,
    t_max: f64,
    y_max: f64,
    y_unit: &str,
) -> Result<TimeChart<'a, 'b>, ReportError> {
    let mut chart = ChartBuilder::on(root)
        .margin(14)
        .caption(caption, ("sans-serif", 18))
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..t_max * 1.02, 0f64..y_max)
        .map_err(reachline_plot::draw_error)?;
    chart
        .configure_mesh()
        .x_desc("s since the first capture")
        .y_desc(y_unit)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(reachline_plot::draw_error)?;
    Ok(chart)
}

/// The CDF of every transit ("into …") and of capture to publish, on a log time axis.
pub fn cdf(report: &Report) -> Result<Vec<u8>, ReportError> {
    let mut series: Vec<(String, Vec<f64>)> =
        report.raw.iter().filter(|(n, _)| n.starts_with("into ")).map(|(n, v)| (n.clone(), v.clone())).collect();
    let e2e: Vec<f64> = report.timeline.iter().filter(|p| p.2 == Fate::Published).map(|(_, ms, _)| ms * 1e3).collect();
    series.push(("capture to publish (published)".into(), e2e));
    let lo = series.iter().flat_map(|(_, v)| v).copied().filter(|v| *v > 0.0).fold(f64::MAX, f64::min).max(1.0);
    let hi = series.iter().flat_map(|(_, v)| v).copied().fold(lo * 10.0, f64::max);
    png(|root| {
        let mut chart = ChartBuilder::on(root)
            .margin(14)
            .caption(
                "latency per hop (transport and wake-up into each stage), and capture to publish",
                ("sans-serif", 18),
            )
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d((lo * 0.9..hi * 1.1).log_scale(), 0f64..1f64)
            .map_err(reachline_plot::draw_error)?;
        chart
            .configure_mesh()
            .x_desc("µs (log)")
            .y_desc("fraction of verdicts (of targets: capture to publish)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(reachline_plot::draw_error)?;
        for (k, (name, values)) in series.iter().enumerate() {
            let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).map(|x| x.max(lo)).collect();
            v.sort_by(f64::total_cmp);
            let n = v.len().max(1) as f64;
            let colour = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    v.iter().enumerate().map(|(i, x)| (*x, (i + 1) as f64 / n)).collect::<Vec<_>>(),
                    colour.stroke_width(2),
                )))
                .map_err(reachline_plot::draw_error)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
        }
        reachline_plot::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    })
}

/// Capture to the gate's send of every verdict over the run, the budget as a line: published
/// targets in blue (orange over the budget), verdicts rejected as stale in red, the rest grey.
pub fn timeline(report: &Report) -> Result<Vec<u8>, ReportError> {
    let t_max = report.timeline.iter().map(|p| p.0).fold(1e-3, f64::max);
    let budget = report.budget_ms;
    let y_max = report.timeline.iter().map(|p| p.1).fold(budget.unwrap_or(0.0), f64::max).max(1e-3) * 1.1;
    png(|root| {
        let caption = match budget {
            Some(b) => format!(
                "capture to publish per verdict; red: rejected stale ({}), orange: published over the {b} ms budget",
                report.stale
            ),
            None => "capture to publish per verdict".to_string(),
        };
        let mut chart = time_chart(root, caption, t_max, y_max, "ms")?;
        let over = |ms: f64| budget.is_some_and(|b| ms > b);
        // Rejected first, so the published and the stale are drawn over them.
        let mut points: Vec<&(f64, f64, Fate)> = report.timeline.iter().collect();
        points.sort_by_key(|p| p.2 != Fate::Rejected);
        chart
            .draw_series(points.into_iter().map(|&(t, ms, fate)| {
                let colour = match fate {
                    Fate::Stale => RGBColor(214, 39, 40),
                    Fate::Published if over(ms) => RGBColor(255, 127, 14),
                    Fate::Published => RGBColor(31, 119, 180),
                    Fate::Rejected => RGBColor(170, 170, 170),
                };
                Circle::new((t, ms), 2, colour.filled())
            }))
            .map_err(reachline_plot::draw_error)?;
        if let Some(b) = budget {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, b), (t_max * 1.02, b)],
                    BLACK.stroke_width(2),
                )))
                .map_err(reachline_plot::draw_error)?;
        }
        Ok(())
    })
}

/// The world error of every placed point over the run, one colour per extrinsic version.
pub fn accuracy(acc: &crate::Accuracy) -> Result<Vec<u8>, ReportError> {
    let t_max = acc.timeline.iter().map(|p| p.0).fold(1e-3, f64::max);
    let y_max = acc.world_error_mm.p99.max(acc.world_error_mm.p50 * 2.0).max(1e-3) * 1.3;
    png(|root| {
        let caption = format!(
            "world error of each placed point vs ground truth (p99 {:.2} mm; {} points above the plot)",
            acc.world_error_mm.p99,
            acc.timeline.iter().filter(|p| p.1 > y_max).count()
        );
        let mut chart = time_chart(root, caption, t_max, y_max, "mm")?;
        for (k, (version, p)) in acc.by_extrinsic.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(
                    acc.timeline
                        .iter()
                        .filter(|q| q.2 == *version && q.1 <= y_max)
                        .map(|q| Circle::new((q.0, q.1), 2, colour.filled())),
                )
                .map_err(reachline_plot::draw_error)?
                .label(format!("extrinsic v{version}: p50 {:.2} mm (n {})", p.p50, p.n))
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, colour.filled()));
        }
        reachline_plot::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}
