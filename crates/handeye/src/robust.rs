//! Robust start and outlier rejection: least median of squares over small
//! subsets, then a chi-square test on each pair's whitened residual.
//!
//! Least median of squares needs no threshold and survives up to half the
//! pairs being wrong (a swapped pose, a mis-detected target); the median
//! residual of the best hypothesis also gives the noise scale that the
//! chi-square test then uses.

use nalgebra::{Isometry3, Vector6};

use crate::Progress;
use crate::linear;
use crate::model::{Obs, residual};
use crate::refine::{MIN_ROT_SIGMA, MIN_TRANS_SIGMA, Scales};
use crate::rng::SplitMix64;

/// χ²(6) at 99.9%: a pair whose whitened residual exceeds it is an outlier.
pub const CHI2_6_999: f64 = 22.458;

/// At most this many hypotheses are tried by least median of squares...
pub const TRIALS: usize = 200;
/// ...and at least this many.
const MIN_TRIALS: usize = 20;
/// The chance of drawing at least one all-inlier subset before stopping early.
const CONFIDENCE: f64 = 0.999;

/// The median of `|ω|` of a 3D isotropic Gaussian is 1.5382 σ (Maxwell).
const MAXWELL_MEDIAN: f64 = 1.5382;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn norms(res: &[Vector6<f64>]) -> (Vec<f64>, Vec<f64>) {
    (
        res.iter().map(|r| r.fixed_rows::<3>(0).norm()).collect(),
        res.iter().map(|r| r.fixed_rows::<3>(3).norm()).collect(),
    )
}

/// The robust starting point: X, Z and per-axis noise scales from the medians.
pub(crate) fn least_median(
    obs: &[Obs],
    seed: u64,
    progress: &mut dyn Progress,
) -> Option<(Isometry3<f64>, Isometry3<f64>, Scales)> {
    let all = linear::solve(obs)?;
    let res = |x: &Isometry3<f64>, z: &Isometry3<f64>| -> Vec<Vector6<f64>> {
        obs.iter().map(|o| residual(o, x, z)).collect()
    };
    // Normalisers that make rotation and translation medians comparable.
    let (r0, t0) = norms(&res(&all.0, &all.1));
    let (nr, nt) = (median(r0).max(1e-12), median(t0).max(1e-12));
    let score = |x: &Isometry3<f64>, z: &Isometry3<f64>| {
        let (r, t) = norms(&res(x, z));
        median(r) / nr + median(t) / nt
    };
    let mut best = (score(&all.0, &all.1), all);
    let k = obs.len().min(4);
    let mut rng = SplitMix64::new(seed);
    // Adaptive stopping, as in RANSAC: once the best hypothesis explains a
    // share w of the pairs, 1 - (1 - w^k)^N >= CONFIDENCE needs N trials.
    let needed = |x: &Isometry3<f64>, z: &Isometry3<f64>| -> usize {
        let (r, t) = norms(&res(x, z));
        let (sr, st) = (
            (median(r.clone()) / MAXWELL_MEDIAN).max(MIN_ROT_SIGMA),
            (median(t.clone()) / MAXWELL_MEDIAN).max(MIN_TRANS_SIGMA),
        );
        let inliers = r.iter().zip(&t).filter(|(a, b)| (*a / sr).powi(2) + (*b / st).powi(2) <= CHI2_6_999).count();
        let w = (inliers as f64 / obs.len() as f64).powi(k as i32);
        if w >= 1.0 - 1e-12 {
            MIN_TRIALS
        } else {
            ((1.0 - CONFIDENCE).ln() / (1.0 - w).ln()).ceil().min(TRIALS as f64) as usize
        }
    };
    let mut stop = needed(&best.1.0, &best.1.1).max(MIN_TRIALS);
    progress.start("robust start (least median of squares)", TRIALS as u64);
    let mut trials = 0;
    while trials < stop.min(TRIALS) {
        trials += 1;
        let subset: Vec<Obs> = rng.sample(obs.len(), k).into_iter().map(|i| obs[i]).collect();
        if let Some((x, z)) = linear::solve(&subset) {
            let s = score(&x, &z);
            if s < best.0 {
                stop = needed(&x, &z).max(MIN_TRIALS);
                best = (s, (x, z));
            }
        }
        progress.advance(1);
    }
    progress.finish();
    let (x, z) = best.1;
    // Rousseeuw's finite-sample correction of the median scale.
    let n = obs.len() as f64;
    let correction = 1.0 + 5.0 / (n - 2.0).max(1.0);
    let (r, t) = norms(&res(&x, &z));
    let scales = Scales {
        rot: (median(r) / MAXWELL_MEDIAN * correction).max(MIN_ROT_SIGMA),
        trans: (median(t) / MAXWELL_MEDIAN * correction).max(MIN_TRANS_SIGMA),
    };
    Some((x, z, scales))
}
