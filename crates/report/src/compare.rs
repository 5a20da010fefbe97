//! `reachline compare A B`: two runs side by side, from their evidence records: what was
//! published and rejected, every latency metric per hop and end to end, and the accuracy, each
//! with B / A; and first, whether the two runs were given the same inputs.

use crate::evidence::{Evidence, Metric, metric_order};

fn cell(v: Option<f64>, scale: f64, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{:.*}", decimals, x * scale))
}

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if a > 0.0 => format!("{:.2}", b / a),
        _ => "-".into(),
    }
}

/// The readable name of a metric (`latency.into.detect` → `into detect`).
fn label(name: &str) -> String {
    match name {
        "latency.capture_to_publish" => "capture to publish".into(),
        "latency.ingest_to_publish" => "ingest to publish".into(),
        "accuracy.world_error" => "world error".into(),
        _ => name
            .strip_prefix("latency.")
            .map(|r| r.replace('.', " "))
            .or_else(|| name.strip_prefix("accuracy.world_error.").map(|v| format!("world error with {v}")))
            .unwrap_or_else(|| name.to_string()),
    }
}

/// What differs between the inputs of A and B, one line each (empty when the same).
pub fn input_note(a: &Evidence, b: &Evidence) -> String {
    let diff = a.input_differences(b);
    if diff.is_empty() {
        return format!(
            "Same inputs: the pipeline, {} config files and seed {} are identical.\n",
            a.inputs.configs.len(),
            a.inputs.seed
        );
    }
    let mut s = String::from("The inputs differ:\n");
    for d in diff {
        s += &format!("- {d}\n");
    }
    s
}

/// The side-by-side table, in markdown: each row A, B and B / A.
pub fn compare(a: &Evidence, b: &Evidence, name_a: &str, name_b: &str) -> String {
    let mut s = format!("| | {name_a} | {name_b} | B / A |\n|---|---|---|---|\n");
    let mut row = |label: &str, va: Option<f64>, vb: Option<f64>, scale: f64, decimals: usize| {
        s += &format!(
            "| {label} | {} | {} | {} |\n",
            cell(va, scale, decimals),
            cell(vb, scale, decimals),
            ratio(va, vb)
        );
    };
    let counts = |e: &Evidence| {
        let o = &e.outputs;
        [o.frames_captured, o.frames_processed, o.detections, o.targets_published]
    };
    let names = ["frames_captured", "frames_processed", "detections", "targets_published"];
    for (k, name) in names.iter().enumerate() {
        row(name, Some(counts(a)[k] as f64), Some(counts(b)[k] as f64), 1.0, 0);
    }
    let mut metrics: Vec<&String> =
        a.metrics.keys().chain(b.metrics.keys().filter(|k| !a.metrics.contains_key(*k))).collect();
    metrics.sort_by_key(|n| metric_order(n));
    for name in metrics {
        let (ma, mb): (Option<&Metric>, Option<&Metric>) = (a.metrics.get(name), b.metrics.get(name));
        let unit = ma.or(mb).map_or("", |m| m.unit.as_str());
        let (scale, unit, quantiles): (f64, &str, &[&str]) = match unit {
            "m" => (1e3, "mm", &["p50", "p95", "max"]),
            u => (1.0, u, &["p50", "p99"]),
        };
        for q in quantiles {
            let get = |m: Option<&Metric>| {
                m.and_then(|m| match *q {
                    "p50" => m.p50,
                    "p95" => m.p95,
                    "p99" => m.p99,
                    _ => m.max,
                })
            };
            row(&format!("{} {q}, {unit}", label(name)), get(ma), get(mb), scale, 1);
        }
    }
    let mut labels: Vec<&String> =
        a.failure_labels.keys().chain(b.failure_labels.keys().filter(|k| !a.failure_labels.contains_key(*k))).collect();
    labels.retain(|l| *l != "reachable");
    for l in labels {
        let get = |e: &Evidence| Some(e.failure_labels.get(l).map_or(0.0, |f| f.count as f64));
        row(&format!("rejected {l}"), get(a), get(b), 1.0, 0);
    }
    s
}
