//! The counters and samples a stage returns when it stops, as JSON for the run summary.
//!
//! Samples (latencies, errors) go into an HDR histogram per series, not a list: a stage on a
//! robot runs for days, and a histogram holds a fixed few hundred kilobytes however many
//! values it has seen, with every percentile to three significant digits (the exact per-target
//! values are in the recording, where `reachline report` computes exact percentiles). Its bins
//! are written too, so that a benchmark can pool runs.

use std::collections::BTreeMap;

use hdrhistogram::Histogram;
use serde_json::{Map, Value, json};

use crate::distribution::Distribution;
use crate::metric::{Counter, Group, SeriesId};

/// Values are stored as integers in millionths of their unit (ps for µs, µm for m).
const SCALE: f64 = 1e6;

/// One series of samples: an HDR histogram (3 significant digits) and the exact extremes.
#[derive(Debug, Clone)]
pub struct Series {
    histogram: Histogram<u64>,
    /// Exact smallest and largest value.
    min: f64,
    max: f64,
    /// Values left out: NaN, infinite, negative or beyond the histogram's range.
    rejected: u64,
}

impl Default for Series {
    fn default() -> Self {
        let histogram = Histogram::new(3).expect("3 significant digits is within 0..=5");
        Series { histogram, min: f64::INFINITY, max: f64::NEG_INFINITY, rejected: 0 }
    }
}

impl Series {
    /// Records one value (>= 0; anything else is counted as rejected).
    pub fn record(&mut self, value: f64) {
        let scaled = value * SCALE;
        if !(0.0..1e18).contains(&scaled) || self.histogram.record(scaled.round() as u64).is_err() {
            self.rejected += 1;
            return;
        }
        self.min = self.min.min(value);
        self.max = self.max.max(value);
    }

    /// How many values were recorded.
    pub fn len(&self) -> u64 {
        self.histogram.len()
    }

    /// True when no value was recorded.
    pub fn is_empty(&self) -> bool {
        self.histogram.is_empty()
    }

    /// The value below which `q` of the values lie (nearest rank, to the histogram's precision:
    /// the top of the value's bucket, capped at the exact maximum).
    pub fn quantile(&self, q: f64) -> f64 {
        (self.histogram.value_at_quantile(q) as f64 / SCALE).min(self.max)
    }

    /// The histogram's non-empty bins, each at the value [`Series::quantile`] would give for it,
    /// so that runs can be pooled ([`Distribution::merge`]).
    pub fn distribution(&self) -> Distribution {
        Distribution::from_bins(
            self.histogram
                .iter_recorded()
                .map(|v| ((v.value_iterated_to() as f64 / SCALE).min(self.max), v.count_at_value())),
        )
    }

    /// Count, p50, p90, p95, p99, p99.9 and max (exact), and how many values were rejected;
    /// `null` fields when empty.
    pub fn summary(&self) -> Value {
        if self.is_empty() {
            return json!({ "n": 0, "p50": null, "p90": null, "p95": null, "p99": null, "p999": null, "max": null, "rejected": self.rejected });
        }
        json!({
            "n": self.len(),
            "p50": self.quantile(0.50),
            "p90": self.quantile(0.90),
            "p95": self.quantile(0.95),
            "p99": self.quantile(0.99),
            "p999": self.quantile(0.999),
            "max": self.max,
            "rejected": self.rejected,
        })
    }
}

/// A stage's report: counters, per-label counts and latency or error samples, each named by
/// an enum of [`crate::metric`].
#[derive(Debug, Default, Clone)]
pub struct Stats {
    /// Plain counters.
    pub counters: BTreeMap<Counter, u64>,
    /// Counts per label (`rejected` per reason, ...), grouped.
    pub labelled: BTreeMap<Group, BTreeMap<String, u64>>,
    /// Samples summarised as percentiles.
    pub samples: BTreeMap<SeriesId, Series>,
    /// Anything else, verbatim.
    pub extra: Map<String, Value>,
}

impl Stats {
    /// Adds `n` to a counter.
    pub fn count(&mut self, counter: Counter, n: u64) {
        *self.counters.entry(counter).or_default() += n;
    }

    /// Adds `n` to `group`'s `label`.
    pub fn add(&mut self, group: Group, label: &str, n: u64) {
        let labels = self.labelled.entry(group).or_default();
        // Stages count on their hot path: allocate the label only the first time.
        match labels.get_mut(label) {
            Some(c) => *c += n,
            None => _ = labels.insert(label.to_string(), n),
        }
    }

    /// Adds one to `group`'s `label`.
    pub fn label(&mut self, group: Group, label: &str) {
        self.add(group, label, 1);
    }

    /// Records one sample of `series`.
    pub fn sample(&mut self, series: impl Into<SeriesId>, value: f64) {
        self.samples.entry(series.into()).or_default().record(value);
    }

    /// The JSON a stage writes when it stops: counters, labelled counts, and for each sample
    /// series its [`Series::summary`] and [`Series::distribution`].
    pub fn to_json(&self) -> Value {
        let samples: Map<String, Value> = self
            .samples
            .iter()
            .map(|(k, v)| (k.key(), json!({ "summary": v.summary(), "distribution": v.distribution().to_json() })))
            .collect();
        let counters: BTreeMap<&str, u64> = self.counters.iter().map(|(c, n)| (c.name(), *n)).collect();
        let labelled: BTreeMap<&str, &BTreeMap<String, u64>> =
            self.labelled.iter().map(|(g, l)| (g.name(), l)).collect();
        json!({
            "counters": counters,
            "labelled": labelled,
            "samples": samples,
            "extra": self.extra,
        })
    }
}

/// The reports of a stage's incarnations ([`Stats::to_json`], oldest first) as one: counters
/// and labelled counts added up, each series' distribution pooled and its summary taken from the
/// pool (`max` exact, `rejected` added up), `extra` from the last report that has each key.
/// Reports that are not objects are skipped.
pub fn merge_reports(reports: &[Value]) -> Value {
    let mut counters: BTreeMap<String, u64> = BTreeMap::new();
    let mut labelled: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
    let mut pooled: BTreeMap<String, (Distribution, f64, u64)> = BTreeMap::new();
    let mut extra = Map::new();
    for r in reports.iter().filter(|r| r.is_object()) {
        for (k, v) in r["counters"].as_object().into_iter().flatten() {
            *counters.entry(k.clone()).or_default() += v.as_u64().unwrap_or(0);
        }
        for (group, labels) in r["labelled"].as_object().into_iter().flatten() {
            let into = labelled.entry(group.clone()).or_default();
            for (label, n) in labels.as_object().into_iter().flatten() {
                *into.entry(label.clone()).or_default() += n.as_u64().unwrap_or(0);
            }
        }
        for (name, series) in r["samples"].as_object().into_iter().flatten() {
            let entry = pooled.entry(name.clone()).or_insert((Distribution::default(), f64::NEG_INFINITY, 0));
            if let Ok(d) = Distribution::from_json(&series["distribution"]) {
                entry.0.merge(&d);
            }
            entry.1 = entry.1.max(series["summary"]["max"].as_f64().unwrap_or(f64::NEG_INFINITY));
            entry.2 += series["summary"]["rejected"].as_u64().unwrap_or(0);
        }
        for (k, v) in r["extra"].as_object().into_iter().flatten() {
            extra.insert(k.clone(), v.clone());
        }
    }
    let samples: Map<String, Value> = pooled
        .into_iter()
        .map(|(name, (d, max, rejected))| {
            let q = |q: f64| d.quantile(q).map(|v| v.min(max));
            let summary = json!({
                "n": d.len(), "p50": q(0.50), "p90": q(0.90), "p95": q(0.95), "p99": q(0.99), "p999": q(0.999),
                "max": (!d.is_empty()).then_some(max), "rejected": rejected,
            });
            (name, json!({ "summary": summary, "distribution": d.to_json() }))
        })
        .collect();
    json!({ "counters": counters, "labelled": labelled, "samples": samples, "extra": extra })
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

    /// Two incarnations' reports add up to what one process seeing all of it would report.
    #[test]
    fn merged_reports_add_counts_and_pool_series() {
        let (mut a, mut b, mut whole) = (Stats::default(), Stats::default(), Stats::default());
        for v in 1..=300 {
            let part = if v % 3 == 0 { &mut b } else { &mut a };
            for s in [part, &mut whole] {
                s.count(Counter::Frames, 1);
                s.label(Group::Rejected, if v % 7 == 0 { "stale" } else { "unreachable" });
                s.sample(crate::metric::Measure::E2eUs, f64::from(v));
            }
        }
        b.extra.insert("file".into(), "b".into());
        let merged = merge_reports(&[a.to_json(), Value::Null, b.to_json()]);
        let whole = whole.to_json();
        assert_eq!(merged["counters"], whole["counters"]);
        assert_eq!(merged["labelled"], whole["labelled"]);
        assert_eq!(merged["samples"]["e2e_us"]["summary"], whole["samples"]["e2e_us"]["summary"]);
        assert_eq!(merged["extra"]["file"], "b");
        assert_eq!(merge_reports(&[])["counters"], json!({}));
    }

    #[test]
    fn series_percentiles_hold_three_significant_digits() {
        let mut s = Series::default();
        for v in 1..=10_000 {
            s.record(f64::from(v) * 0.1); // 0.1 .. 1000.0
        }
        s.record(f64::NAN);
        s.record(-1.0);
        let exact: Vec<f64> = (1..=10_000).map(|v| f64::from(v) * 0.1).collect();
        for q in [0.5, 0.9, 0.99, 0.999] {
            let (hdr, want) = (s.quantile(q), percentile(&exact, q));
            assert!((hdr - want).abs() <= want * 1e-3, "q {q}: {hdr} vs {want}");
        }
        let j = s.summary();
        assert_eq!((j["n"].as_u64(), j["max"].as_f64(), j["rejected"].as_u64()), (Some(10_000), Some(1000.0), Some(2)));
        assert!(Series::default().summary()["p999"].is_null());
    }
}
