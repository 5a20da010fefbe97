//! The pictures of the performance section: the latency tail at each frame size, with and
//! without the recorder; where each hop's time goes; and how latency grows with detections per
//! frame and with subscribers.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use serde_json::Value;

use crate::{HOPS, PACED, floor, hop_bytes, num};

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 460;
const WAKE: RGBColor = RGBColor(31, 119, 180);
const AFTER: RGBColor = RGBColor(255, 127, 14);
const P99: RGBColor = RGBColor(214, 39, 40);

fn draw_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

fn png(
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    reachline_plot::register_font()?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    std::fs::write(path, reachline_plot::encode_png(WIDTH, HEIGHT, &rgb)?)?;
    Ok(())
}

/// The median over an e2e entry's runs of `f`.
fn over(entry: &Value, f: impl Fn(&Value) -> f64) -> f64 {
    crate::over_runs(entry, f).0
}

/// Stacked bars per hop at 640x480, 30 Hz: until the stage woke, and after; the floor (33 ms
/// apart) as a black tick.
pub fn hops(path: &Path, pipeline: &Value, transport: &Value) -> Result<()> {
    let Some(e) = pipeline["e2e"].as_array().into_iter().flatten().find(|e| {
        num(&e["setup"]["width"]) == 640.0
            && num(&e["setup"]["rate_hz"]) == 30.0
            && e["setup"]["recording"] == false
            && e["setup"]["stride_2_detector"] != true
    }) else {
        return Ok(());
    };
    let bars: Vec<(f64, f64, f64)> = HOPS
        .iter()
        .zip(hop_bytes(640.0, 480.0))
        .map(|(st, b)| {
            let wake = over(e, |r| num(&r["hops"][*st]["wake_p50"]));
            let after = over(e, |r| num(&r["hops"][*st]["after_wake_p50"]));
            (wake, after, floor(transport, PACED, b))
        })
        .collect();
    let top = bars.iter().map(|(w, a, f)| (w + a).max(*f)).fold(1.0, f64::max) * 1.15;
    png(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(14)
            .caption(
                "640x480 at 30 Hz: each hop's p50, until the stage woke and after; black: the transport floor",
                ("sans-serif", 17),
            )
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0f64..HOPS.len() as f64, 0f64..top)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(HOPS.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = (x - 0.5).round();
                if (x - 0.5 - i).abs() < 1e-6 && (0.0..HOPS.len() as f64).contains(&i) {
                    format!("into {}", HOPS[i as usize])
                } else {
                    String::new()
                }
            })
            .y_desc("µs")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(draw_err)?;
        for (i, (wake, after, fl)) in bars.iter().enumerate() {
            let x = i as f64;
            chart.draw_series([Rectangle::new([(x + 0.2, 0.0), (x + 0.8, *wake)], WAKE.filled())]).map_err(draw_err)?;
            chart
                .draw_series([Rectangle::new([(x + 0.2, *wake), (x + 0.8, wake + after)], AFTER.filled())])
                .map_err(draw_err)?;
            chart
                .draw_series([PathElement::new(vec![(x + 0.12, *fl), (x + 0.88, *fl)], BLACK.stroke_width(3))])
                .map_err(draw_err)?;
        }
        chart
            .draw_series([Rectangle::new([(0.0, 0.0), (0.0, 0.0)], WAKE.filled())])
            .map_err(draw_err)?
            .label("until the stage woke (notification, scheduler)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], WAKE.filled()));
        chart
            .draw_series([Rectangle::new([(0.0, 0.0), (0.0, 0.0)], AFTER.filled())])
            .map_err(draw_err)?
            .label("after waking, before the receive")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], AFTER.filled()));
        reachline_plot::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

/// Pipeline p50 and p99 against detections per frame (left) and subscribers (right).
pub fn scaling(path: &Path, pipeline: &Value) -> Result<()> {
    let series = |key: &str, x: &dyn Fn(&Value) -> f64| -> Vec<(f64, f64, f64)> {
        pipeline[key]
            .as_array()
            .into_iter()
            .flatten()
            .map(|d| {
                let f = &d["figures"];
                if key == "detections" {
                    // No target is published there: ingest to reach's verdicts, p50 of each part summed.
                    let part = |k: &str| {
                        ["detect", "backproject", "reach"].iter().map(|st| num(&f["hops"][*st][k])).sum::<f64>()
                    };
                    (x(d), part("p50") + part("work_p50"), part("p99") + part("work_p50"))
                } else {
                    (x(d), num(&f["pipeline_us"]["p50"]), num(&f["pipeline_us"]["p99"]))
                }
            })
            .filter(|(x, a, b)| x.is_finite() && a.is_finite() && b.is_finite())
            .collect()
    };
    let detections =
        series("detections", &|d| num(&d["figures"]["detections"]) / num(&d["figures"]["processed"]).max(1.0));
    let subscribers = series("subscribers", &|d| num(&d["subscribers"]));
    png(path, |root| {
        let panels = root.split_evenly((1, 2));
        for (panel, (points, x_desc)) in
            panels.iter().zip([(&detections, "detections per frame"), (&subscribers, "subscribers on targets")])
        {
            let x_max = points.iter().map(|p| p.0).fold(1.0, f64::max) * 1.05;
            let y_max = points.iter().map(|p| p.2).fold(1.0, f64::max) * 1.15;
            let mut chart = ChartBuilder::on(panel)
                .margin(14)
                .caption(
                    if x_desc.starts_with("detections") {
                        format!("ingest → verdicts vs {x_desc}")
                    } else {
                        format!("ingest → publish vs {x_desc}")
                    },
                    ("sans-serif", 16),
                )
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(0f64..x_max, 0f64..y_max)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("µs")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(draw_err)?;
            for (pick, colour, name) in [(1usize, WAKE, "p50"), (2, P99, "p99")] {
                let line: Vec<(f64, f64)> = points.iter().map(|p| (p.0, if pick == 1 { p.1 } else { p.2 })).collect();
                chart
                    .draw_series([PathElement::new(line.clone(), colour.stroke_width(2))])
                    .map_err(draw_err)?
                    .label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
                chart.draw_series(line.iter().map(|p| Circle::new(*p, 4, colour.filled()))).map_err(draw_err)?;
            }
            reachline_plot::legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    })
}

/// The pooled tail of ingest's send to publish's send at 30 Hz: the share of targets slower than
/// each latency, both axes on a log scale, per frame size; thin with rings with the recorder on.
pub fn tail(path: &Path, pipeline: &Value) -> Result<()> {
    const SIZES: [(f64, RGBColor); 3] =
        [(320.0, RGBColor(44, 160, 44)), (640.0, WAKE), (1280.0, RGBColor(148, 103, 189))];
    let mut lines = Vec::new();
    for e in pipeline["e2e"].as_array().into_iter().flatten() {
        let s = &e["setup"];
        let Some(&(w, colour)) = SIZES.iter().find(|(w, _)| num(&s["width"]) == *w) else { continue };
        if num(&s["rate_hz"]) != 30.0 || s["stride_2_detector"] == true {
            continue;
        }
        let points: Vec<(f64, f64)> = e["pooled"]["pipeline_us"]["tail"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|p| (num(&p[1]), num(&p[0])))
            .filter(|(us, share)| us.is_finite() && *share > 0.0)
            .collect();
        if !points.is_empty() {
            let n = num(&e["pooled"]["pipeline_us"]["n"]);
            lines.push((w, s["recording"] == true, colour, n, points));
        }
    }
    if lines.is_empty() {
        return Ok(());
    }
    let x_max = lines.iter().flat_map(|l| l.4.iter().map(|p| p.0)).fold(1.0, f64::max) * 1.05;
    let x_min = lines.iter().flat_map(|l| l.4.iter().map(|p| p.0)).fold(x_max, f64::min) * 0.9;
    let y_min = lines.iter().flat_map(|l| l.4.iter().map(|p| p.1)).fold(0.5, f64::min) * 0.8;
    // 1, 1.5, 2, 3, 5, 7 in every decade the axis spans.
    let ticks: Vec<f64> = (0..6)
        .flat_map(|d| [1.0, 1.5, 2.0, 3.0, 5.0, 7.0].map(|m| m * 10f64.powi(d)))
        .filter(|t| (x_min..=x_max).contains(t))
        .collect();
    png(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(14)
            .caption(
                "30 Hz, all rounds pooled: share of targets slower than x (ingest's send to publish's send)",
                ("sans-serif", 17),
            )
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d((x_min..x_max).log_scale().with_key_points(ticks), (y_min..0.6).log_scale())
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("µs (log scale)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc("share slower")
            .y_label_formatter(&|y| {
                let percent = y * 100.0;
                let digits = if percent >= 1.0 {
                    0
                } else if percent >= 0.1 {
                    1
                } else {
                    2
                };
                format!("{percent:.digits$} %")
            })
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(draw_err)?;
        // The p99: where a line crosses this, it reads the p99 off the x axis.
        if y_min < 0.01 {
            chart
                .draw_series([PathElement::new(vec![(x_min, 0.01), (x_max, 0.01)], BLACK.mix(0.6).stroke_width(1))])
                .map_err(draw_err)?;
            chart
                .draw_series([Text::new("p99", (x_min + (x_max - x_min) * 0.005, 0.0115), ("sans-serif", 13))])
                .map_err(draw_err)?;
        }
        for (w, recording, colour, n, points) in &lines {
            let label =
                format!("{w:.0} wide, {}, {n:.0} targets", if *recording { "recording" } else { "no recorder" });
            let width = if *recording { 1 } else { 2 };
            let style = colour.stroke_width(width);
            let ring = if *recording { 3 } else { 0 };
            let legend = move |(x, y): (i32, i32)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (18, 0)], style)
                    + Circle::new((9, 0), ring, style)
            };
            chart.draw_series([PathElement::new(points.clone(), style)]).map_err(draw_err)?.label(label).legend(legend);
            if *recording {
                chart.draw_series(points.iter().map(|p| Circle::new(*p, 3, style))).map_err(draw_err)?;
            }
        }
        reachline_plot::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}
