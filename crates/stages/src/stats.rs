//! The counters and samples a stage returns when it stops, as JSON for the run summary.

use std::collections::BTreeMap;

use serde_json::{Map, Value, json};

/// A stage's report: named counters, per-label counts and latency or error samples.
#[derive(Debug, Default, Clone)]
pub struct Stats {
    /// Plain counters (`frames`, `detections`, ...).
    pub counters: BTreeMap<String, u64>,
    /// Counts per label (`rejected.stale`, ...), grouped by the map's key.
    pub labelled: BTreeMap<String, BTreeMap<String, u64>>,
    /// Samples to summarise as percentiles (`e2e_us`, `world_error_m`, ...).
    pub samples: BTreeMap<String, Vec<f64>>,
    /// Anything else, verbatim.
    pub extra: Map<String, Value>,
}

impl Stats {
    /// Adds `n` to a counter.
    pub fn count(&mut self, name: &str, n: u64) {
        *self.counters.entry(name.to_string()).or_default() += n;
    }

    /// Adds one to `group`'s `label`.
    pub fn label(&mut self, group: &str, label: &str) {
        *self.labelled.entry(group.to_string()).or_default().entry(label.to_string()).or_default() += 1;
    }

    /// Records one sample of `name`.
    pub fn sample(&mut self, name: &str, value: f64) {
        self.samples.entry(name.to_string()).or_default().push(value);
    }

    /// The JSON a stage writes when it stops: counters, labelled counts, and for each sample set
    /// its count, p50, p90, p95, p99 and max (the raw values too, so the launcher can merge).
    pub fn to_json(&self) -> Value {
        let samples: Map<String, Value> =
            self.samples.iter().map(|(k, v)| (k.clone(), json!({ "summary": summarize(v), "values": v }))).collect();
        json!({
            "counters": self.counters,
            "labelled": self.labelled,
            "samples": samples,
            "extra": self.extra,
        })
    }
}

/// The value below which `q` of the sorted samples lie (nearest rank).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// Count, p50, p90, p95, p99 and max of `values` (NaNs are left out); `null` fields when empty.
pub fn summarize(values: &[f64]) -> Value {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    sorted.sort_by(f64::total_cmp);
    if sorted.is_empty() {
        return json!({ "n": 0, "p50": null, "p90": null, "p95": null, "p99": null, "max": null });
    }
    json!({
        "n": sorted.len(),
        "p50": percentile(&sorted, 0.50),
        "p90": percentile(&sorted, 0.90),
        "p95": percentile(&sorted, 0.95),
        "p99": percentile(&sorted, 0.99),
        "max": sorted[sorted.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_use_the_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&v, 1.0), 100.0);
        assert_eq!(percentile(&[3.0], 0.5), 3.0);
        let s = summarize(&[2.0, f64::NAN, 1.0]);
        assert_eq!(s["n"], 2);
        assert_eq!(s["max"], 2.0);
        assert!(summarize(&[])["p50"].is_null());
    }
}
