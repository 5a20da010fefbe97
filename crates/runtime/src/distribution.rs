//! A sample series' distribution as a stage writes it when it stops (its histogram's non-empty
//! bins), so that runs can be pooled.
//!
//! A 10 s run at 30 Hz places about 400 targets, and its p99 is its fifth worst: which frames a
//! VM hiccup hit decides it, and it moves by tens of per cent from run to run. The median of a
//! few runs' p99s is hardly steadier. Pooling the runs' bins gives the percentile of all their
//! values together, and its rank interval says how far that one can be trusted.

use serde_json::{Value, json};
use thiserror::Error;

/// Why a JSON value is not a distribution.
#[derive(Debug, Error, PartialEq)]
pub enum DistributionError {
    /// The value is not an array of bins.
    #[error("a distribution is an array of [value, count] bins, not {0}")]
    NotAnArray(String),
    /// A bin is not `[value, count]` with a finite value >= 0 and a whole count >= 1.
    #[error("bin {index} of the distribution is {bin}: a bin is [value >= 0, count >= 1]")]
    BadBin {
        /// Its position in the array.
        index: usize,
        /// The bin as written.
        bin: String,
    },
}

/// Values with how often each occurred, sorted by value (each value the top of its histogram bin).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Distribution {
    bins: Vec<(f64, u64)>,
}

impl Distribution {
    /// From `(value, count)` pairs in any order; equal values are merged, empty bins dropped.
    pub fn from_bins(bins: impl IntoIterator<Item = (f64, u64)>) -> Self {
        let mut d = Distribution { bins: bins.into_iter().filter(|&(_, n)| n > 0).collect() };
        d.normalise();
        d
    }

    fn normalise(&mut self) {
        self.bins.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.bins.dedup_by(|later, kept| {
            let same = later.0 == kept.0;
            if same {
                kept.1 += later.1;
            }
            same
        });
    }

    /// Reads what [`Distribution::to_json`] wrote, checking every bin.
    pub fn from_json(value: &Value) -> Result<Self, DistributionError> {
        let bins = value.as_array().ok_or_else(|| DistributionError::NotAnArray(value.to_string()))?;
        let mut out = Vec::with_capacity(bins.len());
        for (index, bin) in bins.iter().enumerate() {
            let pair = bin.as_array().filter(|p| p.len() == 2);
            let parsed = pair.and_then(|p| Some((p[0].as_f64()?, p[1].as_u64()?)));
            match parsed {
                Some((v, n)) if v.is_finite() && v >= 0.0 && n >= 1 => out.push((v, n)),
                _ => return Err(DistributionError::BadBin { index, bin: bin.to_string() }),
            }
        }
        Ok(Self::from_bins(out))
    }

    /// `[[value, count], ...]`, by value.
    pub fn to_json(&self) -> Value {
        Value::Array(self.bins.iter().map(|&(v, n)| json!([v, n])).collect())
    }

    /// Adds every value of `other`.
    pub fn merge(&mut self, other: &Distribution) {
        self.bins.extend_from_slice(&other.bins);
        self.normalise();
    }

    /// How many values it holds.
    pub fn len(&self) -> u64 {
        self.bins.iter().map(|b| b.1).sum()
    }

    /// True when it holds no value.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// The `rank`-th smallest value (1-based, clamped to the values held).
    fn at_rank(&self, rank: u64) -> f64 {
        let mut seen = 0;
        for &(v, n) in &self.bins {
            seen += n;
            if seen >= rank {
                return v;
            }
        }
        self.bins.last().map_or(f64::NAN, |b| b.0)
    }

    /// The value below which `q` of the values lie (nearest rank, as [`crate::stats::percentile`]);
    /// `None` when empty.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        let n = self.len();
        (n > 0).then(|| self.at_rank(((q * n as f64).ceil() as u64).clamp(1, n)))
    }

    /// A 95 % interval for the `q` quantile of what the values were drawn from: the values at the
    /// ranks `n q ∓ 1.96 sqrt(n q (1 - q))` (the binomial count of values below the true
    /// quantile, in its normal approximation). It assumes independent values; values from runs
    /// that a slow minute hit together spread wider than this says.
    pub fn quantile_interval(&self, q: f64) -> Option<(f64, f64)> {
        let n = self.len();
        if n == 0 {
            return None;
        }
        let (mean, sd) = (n as f64 * q, (n as f64 * q * (1.0 - q)).sqrt());
        let lo = ((mean - 1.96 * sd).floor() as u64).clamp(1, n);
        let hi = ((mean + 1.96 * sd).ceil() as u64 + 1).clamp(1, n);
        Some((self.at_rank(lo), self.at_rank(hi)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::{Series, percentile};

    #[test]
    fn pooled_runs_give_the_percentiles_of_all_their_values() {
        let (mut a, mut b) = (Series::default(), Series::default());
        let mut all = Vec::new();
        for k in 0..1000 {
            let v = f64::from(k) * 0.37 + 10.0;
            if k % 3 == 0 {
                a.record(v)
            } else {
                b.record(v)
            }
            all.push(v);
        }
        let mut pooled = Distribution::from_json(&a.distribution().to_json()).unwrap();
        pooled.merge(&b.distribution());
        assert_eq!(pooled.len(), 1000);
        all.sort_by(f64::total_cmp);
        for q in [0.5, 0.9, 0.99] {
            let (got, want) = (pooled.quantile(q).unwrap(), percentile(&all, q));
            assert!((got - want).abs() <= want * 1e-3, "q {q}: {got} vs {want}");
        }
        let (lo, hi) = pooled.quantile_interval(0.99).unwrap();
        assert!(lo < pooled.quantile(0.99).unwrap() && pooled.quantile(0.99).unwrap() < hi, "{lo} {hi}");
        assert!(Distribution::default().quantile(0.5).is_none());
    }

    #[test]
    fn equal_values_merge_and_ranks_are_nearest() {
        let d = Distribution::from_bins([(2.0, 1), (1.0, 2), (2.0, 1), (5.0, 0)]);
        assert_eq!(d.to_json(), json!([[1.0, 2], [2.0, 2]]));
        assert_eq!((d.quantile(0.5), d.quantile(0.51), d.quantile(1.0)), (Some(1.0), Some(2.0), Some(2.0)));
    }

    #[test]
    fn bad_bins_are_named() {
        assert!(matches!(Distribution::from_json(&json!({"a": 1})), Err(DistributionError::NotAnArray(_))));
        for (bad, index) in [(json!([[1.0, 1], [-1.0, 1]]), 1), (json!([[1.0, 0]]), 0), (json!([[1.0]]), 0)] {
            assert_eq!(
                Distribution::from_json(&bad).unwrap_err(),
                DistributionError::BadBin { index, bin: bad[index].to_string() }
            );
        }
    }
}
