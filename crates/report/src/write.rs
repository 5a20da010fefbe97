//! The report on disk (`report.md`, `report.json`, two PNGs and, with ground truth, a third) and the table `reachline report`
//! prints.

use std::path::{Path, PathBuf};

use crate::{Report, ReportError, plot};

/// Violations listed in `report.md` (all of them are in `report.json`).
const MAX_ROWS: usize = 50;

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Write { path: path.display().to_string(), source }
}

/// The per-part table, in markdown.
pub fn table(report: &Report) -> String {
    let mut s = String::from(
        "| part | n | p50 µs | p90 | p99 | p99.9 | max | share of p50 |\n|---|---|---|---|---|---|---|---|\n",
    );
    let row = |name: &str, p: &crate::Percentiles, share: Option<f64>| {
        format!(
            "| {name} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} |\n",
            p.n,
            p.p50,
            p.p90,
            p.p99,
            p.p999,
            p.max,
            share.map_or(String::new(), |x| format!("{:.0} %", x * 100.0))
        )
    };
    for c in &report.components {
        s += &row(&c.name, &c.latency_us, Some(c.share_of_p50));
    }
    s += &row("**capture to publish**", &report.e2e_us, None);
    s += &row("ingest's send to publish's send", &report.pipeline_us, None);
    s
}

/// Writes `report.md`, `report.json`, `latency_cdf.png`, `e2e_timeline.png` and, with ground
/// truth, `accuracy_timeline.png` into `dir`; returns the markdown file.
pub fn write(report: &Report, dir: &Path) -> Result<PathBuf, ReportError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let put = |name: &str, bytes: &[u8]| -> Result<(), ReportError> {
        let path = dir.join(name);
        std::fs::write(&path, bytes).map_err(io(&path))
    };
    put("latency_cdf.png", &plot::cdf(report)?)?;
    put("e2e_timeline.png", &plot::timeline(report)?)?;
    let json = serde_json::to_string_pretty(report).map_err(|e| ReportError::Write {
        path: dir.join("report.json").display().to_string(),
        source: std::io::Error::other(e),
    })?;
    put("report.json", json.as_bytes())?;

    let mut md = format!("# Latency budget: {}\n\n", report.file);
    if report.truncated {
        md += &format!(
            "**The recording was cut off** ({} unreadable bytes at the end): this report covers its whole chunks.\n\n",
            report.unreadable_bytes
        );
    }
    md += &format!(
        "{} verdicts reached the gate, {} were published as targets, {} rejected as stale. Capture to publish of \
         the targets: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs.\n\n",
        report.verdicts, report.targets, report.stale, report.e2e_us.p50, report.e2e_us.p99, report.e2e_us.max
    );
    md += &format!(
        "Each verdict's latency trail (`{}`), split into the transit into each stage (the previous stage's send \
         to its receive: transport and wake-up; into ingest, the camera's capture to delivery) and each stage's \
         work (receive to send). The parts are over every verdict, the two totals over the published targets. \
         Percentiles are exact, over the raw records.\n\n",
        report.source
    );
    md += &table(report);
    md += "\n![latency CDF per hop](latency_cdf.png)\n\n";
    match report.budget_ms {
        Some(b) => {
            let stale = report.violations.iter().filter(|v| v.verdict == "stale").count();
            let late = report.violations.iter().filter(|v| v.verdict == "reachable").count();
            md += &format!(
                "## Budget: {b} ms capture to publish\n\n{} of {} verdicts over budget: {stale} rejected as stale, \
                 {late} published (late by less than the gate's own hop), {} rejected by reach.\n\n",
                report.violations.len(),
                report.verdicts,
                report.violations.len() - stale - late,
            );
            if !report.violations.is_empty() {
                md += "| seq | detection | verdict | capture to publish µs | longest part | its µs | trail µs |\n\
                       |---|---|---|---|---|---|---|\n";
                for v in report.violations.iter().take(MAX_ROWS) {
                    let trail: Vec<String> = v.parts.iter().map(|(n, us)| format!("{n} {us:.0}")).collect();
                    md += &format!(
                        "| {} | {} | {} | {:.1} | {} | {:.1} | {} |\n",
                        v.seq,
                        v.detection_index,
                        v.verdict,
                        v.e2e_us,
                        v.worst,
                        v.worst_us,
                        trail.join(", ")
                    );
                }
                if report.violations.len() > MAX_ROWS {
                    md += &format!("\nThe first {MAX_ROWS}; every one is in `report.json`.\n");
                }
                md += "\n";
            }
        }
        None => md += "## Budget\n\nThe recording does not name its pipeline's budget.\n\n",
    }
    md += "![capture to publish over the run](e2e_timeline.png)\n";
    md += &slowest_section(report);
    if !report.minutes.is_empty() {
        md += "\n## Minute by minute\n\nCapture to publish of the targets captured in each minute of the run.\n\n| minute | targets | p50 µs | p99 | max |\n|---|---|---|---|---|\n";
        for w in &report.minutes {
            let p = &w.e2e_us;
            md += &format!("| {} | {} | {:.1} | {:.1} | {:.1} |\n", w.minute, p.n, p.p50, p.p99, p.max);
        }
    }
    if !report.stage_budgets.is_empty() {
        md += "\n## Stage budgets\n\nEach stage's work (receive to send) on the trail of each verdict, against its `budget_ms` in the pipeline file.\n\n| stage | budget µs | verdicts over | of | worst µs (frame) |\n|---|---|---|---|---|\n";
        for b in &report.stage_budgets {
            let worst = b.violations.iter().fold(None, |w: Option<(u64, f64)>, v| match w {
                Some(w) if w.1 >= v.1 => Some(w),
                _ => Some(*v),
            });
            let worst = worst.map_or("-".to_string(), |(seq, us)| format!("{us:.1} ({seq})"));
            md += &format!("| {} | {:.1} | {} | {} | {worst} |\n", b.stage, b.budget_us, b.over, b.of);
        }
        md += "\nEvery violation is in `report.json`.\n";
    }
    if let Some(acc) = &report.accuracy {
        put("accuracy_timeline.png", &plot::accuracy(acc)?)?;
        md += &accuracy_section(acc);
    }
    put("report.md", md.as_bytes())?;
    Ok(dir.join("report.md"))
}

/// The slowest verdicts, one row each, every part of the trail a column: the tail, hop by hop.
pub fn slowest_section(report: &Report) -> String {
    let Some(first) = report.slowest.first() else { return String::new() };
    // The first hop is ingest's: the camera's latency and ingest's work, before its send.
    let names: Vec<&str> = first.parts.iter().skip(2).map(|(n, _)| n.as_str()).collect();
    let mut md = format!(
        "\n## The slowest verdicts\n\nThe {} slowest verdicts by ingest's send to publish's send, and where their time went, µs (medians in the last row).\n\n| seq | verdict | s since the first capture | ingest's send to publish's send | {} |\n|---|---|---|---|{}\n",
        report.slowest.len(),
        names.join(" | "),
        "---|".repeat(names.len())
    );
    for s in &report.slowest {
        // A trail through other stages than the slowest's (another pipeline) gets its own names.
        let parts = s.parts.iter().skip(2);
        let same = parts.clone().map(|(n, _)| n.as_str()).eq(names.iter().copied());
        let cells: Vec<String> =
            parts.map(|(n, us)| if same { format!("{us:.1}") } else { format!("{n} {us:.1}") }).collect();
        md +=
            &format!("| {} | {} | {:.2} | {:.1} | {} |\n", s.seq, s.verdict, s.at_s, s.pipeline_us, cells.join(" | "));
    }
    let median = |name: &str| {
        report.components.iter().find(|c| c.name == name).map_or(String::new(), |c| format!("{:.1}", c.latency_us.p50))
    };
    let medians: Vec<String> = names.iter().map(|n| median(n)).collect();
    md += &format!("| median | | | {:.1} | {} |\n", report.pipeline_us.p50, medians.join(" | "));
    md
}

/// The accuracy section of `report.md`.
fn accuracy_section(acc: &crate::Accuracy) -> String {
    let p = &acc.world_error_mm;
    let mut md = format!(
        "\n## Accuracy against ground truth\n\nEach placed point (every verdict with a point, published or not) against \
         the true surface point behind its pixel, in the world frame: {} points, p50 {:.2} mm, p99 {:.2} mm, max {:.2} mm.\n\n",
        p.n, p.p50, p.p99, p.max
    );
    if acc.unscored > 0 {
        md += &format!("{} points had no ground truth in the recording and are not scored.\n\n", acc.unscored);
    }
    md += "| extrinsic | n | p50 mm | p90 | p99 | max |\n|---|---|---|---|---|---|\n";
    for (v, q) in &acc.by_extrinsic {
        md += &format!("| v{v} | {} | {:.2} | {:.2} | {:.2} | {:.2} |\n", q.n, q.p50, q.p90, q.p99, q.max);
    }
    md + "\n![world error over the run](accuracy_timeline.png)\n"
}
