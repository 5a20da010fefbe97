//! `reachline compare A B`: two runs side by side, from their `summary.json` files: the
//! latency per hop and end to end, the accuracy, and what was published and rejected.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::ReportError;

/// A run's summary, read from a run directory or a `summary.json` file.
pub fn read_summary(run: &Path) -> Result<(PathBuf, Value), ReportError> {
    let path = if run.is_dir() { run.join("summary.json") } else { run.to_path_buf() };
    let text = std::fs::read_to_string(&path)
        .map_err(|source| ReportError::Write { path: path.display().to_string(), source })?;
    let value: Value = serde_json::from_str(&text)
        .map_err(|e| ReportError::BadSummary { file: path.display().to_string(), message: e.to_string() })?;
    if !value["latency_us"].is_object() {
        return Err(ReportError::BadSummary {
            file: path.display().to_string(),
            message: "no `latency_us`: not a summary.json written by `reachline run`".into(),
        });
    }
    Ok((path, value))
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn cell(v: Option<f64>, scale: f64) -> String {
    match v.map(|x| x * scale) {
        Some(x) if scale == 1.0 && x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.0}"),
        Some(x) => format!("{x:.1}"),
        None => "-".into(),
    }
}

/// Stages in the order the data flows through them; others after, by name.
const FLOW: [&str; 6] = ["ingest", "detect", "backproject", "refine", "reach", "publish"];

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if a > 0.0 => format!("{:.2}", b / a),
        _ => "-".into(),
    }
}

/// The side-by-side table, in markdown: each row A, B and B / A.
pub fn compare(a: &Value, b: &Value, name_a: &str, name_b: &str) -> String {
    let mut s = format!("| | {name_a} | {name_b} | B / A |\n|---|---|---|---|\n");
    let mut row = |label: &str, va: Option<f64>, vb: Option<f64>, scale: f64| {
        s += &format!("| {label} | {} | {} | {} |\n", cell(va, scale), cell(vb, scale), ratio(va, vb));
    };
    for key in ["frames_captured", "frames_processed", "detections", "targets_published"] {
        row(key, num(&a[key]), num(&b[key]), 1.0);
    }
    for (label, path) in [("capture to publish", "e2e"), ("ingest to publish", "pipeline")] {
        for q in ["p50", "p99"] {
            row(&format!("{label} {q}, µs"), num(&a["latency_us"][path][q]), num(&b["latency_us"][path][q]), 1.0);
        }
    }
    let mut stages: Vec<String> = Vec::new();
    for v in [a, b] {
        for group in ["hops", "stages"] {
            for k in v["latency_us"][group].as_object().into_iter().flatten().map(|(k, _)| k) {
                let name = format!("{group}/{k}");
                if !stages.contains(&name) {
                    stages.push(name);
                }
            }
        }
    }
    let order = |name: &String| {
        let (group, stage) = name.split_once('/').unwrap_or(("", name));
        (group != "hops", FLOW.iter().position(|f| *f == stage).unwrap_or(FLOW.len()), stage.to_string())
    };
    stages.sort_by_key(order);
    for name in &stages {
        let (group, stage) = name.split_once('/').unwrap_or(("", name));
        let label = if group == "hops" { format!("into {stage}") } else { format!("work {stage}") };
        for q in ["p50", "p99"] {
            row(
                &format!("{label} {q}, µs"),
                num(&a["latency_us"][group][stage][q]),
                num(&b["latency_us"][group][stage][q]),
                1.0,
            );
        }
    }
    for q in ["p50", "p95", "max"] {
        row(
            &format!("world error {q}, mm"),
            num(&a["accuracy"]["world_error_m"][q]),
            num(&b["accuracy"]["world_error_m"][q]),
            1e3,
        );
    }
    let mut labels: Vec<String> = Vec::new();
    for v in [a, b] {
        for k in v["rejected"].as_object().into_iter().flatten().map(|(k, _)| k.clone()) {
            if !labels.contains(&k) {
                labels.push(k);
            }
        }
    }
    for l in labels {
        let get = |v: &Value| Some(num(&v["rejected"][&l]).unwrap_or(0.0));
        row(&format!("rejected {l}"), get(a), get(b), 1.0);
    }
    s
}
