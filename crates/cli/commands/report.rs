//! `reachline report` (the latency-budget report of a recorded run) and `reachline compare`
//! (two runs side by side), over `reachline-report`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};

/// Reports on `run` (a run directory or an `.mcap` file) into `out` (default: beside it).
pub fn run(run: &Path, out: Option<PathBuf>, stdout: &mut impl Write) -> Result<ExitCode> {
    let file = if run.is_dir() { run.join("recording.mcap") } else { run.to_path_buf() };
    if !file.is_file() {
        anyhow::bail!(
            "{}: no such recording (expected a run directory with recording.mcap, or an .mcap file)",
            file.display()
        );
    }
    let recording = reachline_record::read(&file)?;
    let report = reachline_report::analyze(&recording)?;
    let dir = out.unwrap_or_else(|| file.parent().unwrap_or(Path::new(".")).to_path_buf());
    let md =
        reachline_report::write(&report, &dir).with_context(|| format!("writing the report into {}", dir.display()))?;
    if report.truncated {
        writeln!(
            stdout,
            "note: {} was cut off ({} bytes unreadable); reporting on its whole chunks",
            file.display(),
            report.unreadable_bytes
        )?;
    }
    write!(stdout, "{}", reachline_report::table(&report))?;
    if let Some(b) = report.budget_ms {
        let stale = report.violations.iter().filter(|v| v.verdict == "stale").count();
        writeln!(
            stdout,
            "{} of {} verdicts over the {b} ms budget ({stale} rejected as stale); {} published",
            report.violations.len(),
            report.verdicts,
            report.targets
        )?;
    }
    for b in &report.stage_budgets {
        writeln!(stdout, "{}: {} of {} verdicts' hops over its {:.0} µs budget", b.stage, b.over, b.of, b.budget_us)?;
    }
    if let Some(acc) = &report.accuracy {
        let p = &acc.world_error_mm;
        writeln!(
            stdout,
            "world error vs ground truth: p50 {:.2} mm, p99 {:.2} mm, max {:.2} mm over {} placed points",
            p.p50, p.p99, p.max, p.n
        )?;
    }
    writeln!(stdout, "report: {}", md.display())?;
    Ok(ExitCode::SUCCESS)
}

/// Prints runs `a` and `b` side by side, from their evidence records.
pub fn compare(a: &Path, b: &Path, stdout: &mut impl Write) -> Result<ExitCode> {
    let (path_a, ea) = reachline_report::read_evidence(a)?;
    let (path_b, eb) = reachline_report::read_evidence(b)?;
    writeln!(stdout, "A: {}\nB: {}\n", path_a.display(), path_b.display())?;
    writeln!(stdout, "{}", reachline_report::input_note(&ea, &eb))?;
    write!(stdout, "{}", reachline_report::compare(&ea, &eb, "A", "B"))?;
    Ok(ExitCode::SUCCESS)
}
