//! The benchmark panel: every method on synthetic data with known answers.
//!
//! Each cell is a [`Scenario`] solved for `trials` seeds; the cell reports
//! each method's median rotation and translation error against the truth
//! (a failed solve counts as an infinite error).
//!
//! Near the limit of what the data allow, good estimators differ by a few
//! per cent, which a median over tens of seeds cannot resolve. [`margin`]
//! therefore says how sure an ordering is: the ratio of the default
//! method's median to the best baseline's, with a paired bootstrap interval
//! over the seeds (every method solved the same data sets).

use crate::rng::SplitMix64;
use crate::synthetic::{Scenario, generate};
use crate::{Method, NoProgress, Options, Setup, calibrate, pose_error};

/// One method's medians over a cell's trials.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodError {
    /// The method.
    pub method: Method,
    /// Median rotation error, degrees.
    pub rotation_deg: f64,
    /// Median translation error, metres.
    pub translation_m: f64,
    /// Trials whose solve was refused or failed.
    pub failures: usize,
    /// Each trial's rotation error, degrees, in seed order (infinite for a failure).
    pub rotation_by_trial: Vec<f64>,
    /// Each trial's translation error, metres, in seed order (infinite for a failure).
    pub translation_by_trial: Vec<f64>,
}

/// One cell of the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// What was generated.
    pub scenario: Scenario,
    /// Per method, in [`Method::ALL`] order.
    pub errors: Vec<MethodError>,
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Runs every method on `trials` datasets of `scenario`, seeds `seed..seed + trials`.
pub fn run_cell(scenario: &Scenario, trials: u64, seed: u64) -> Cell {
    let data: Vec<_> = (seed..seed + trials).map(|s| generate(scenario, s)).collect();
    let errors = Method::ALL
        .into_iter()
        .map(|method| {
            let (mut rot, mut trans, mut failures) = (Vec::new(), Vec::new(), 0);
            for d in &data {
                let options = Options { method, ..Options::default() };
                match calibrate(&d.pairs, Setup::EyeInHand, &options, &mut NoProgress) {
                    Ok(c) => {
                        let (r, t) = pose_error(&c.X, &d.X_true);
                        rot.push(r);
                        trans.push(t);
                    }
                    Err(_) => {
                        failures += 1;
                        rot.push(f64::INFINITY);
                        trans.push(f64::INFINITY);
                    }
                }
            }
            MethodError {
                method,
                rotation_deg: median(&rot),
                translation_m: median(&trans),
                failures,
                rotation_by_trial: rot,
                translation_by_trial: trans,
            }
        })
        .collect();
    Cell { scenario: *scenario, errors }
}

/// Which error a [`margin`] compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Rotation error.
    Rotation,
    /// Translation error.
    Translation,
}

/// The default method's median error over the best baseline's, with a 95 %
/// paired bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// The closed-form baseline with the lowest median.
    pub best_baseline: Method,
    /// `median(reachline) / median(best baseline)`: below 1 is better.
    pub ratio: f64,
    /// The 2.5 % point of the ratio over resampled seeds.
    pub low: f64,
    /// The 97.5 % point.
    pub high: f64,
}

/// Resamples the cell's seeds with replacement `resamples` times (the same
/// seeds for both methods, from a fixed generator seed) and returns the
/// ratio of medians with its 95 % interval.
pub fn margin(cell: &Cell, quantity: Quantity, resamples: usize) -> Margin {
    let by_trial = |m: Method| {
        let e = cell.errors.iter().find(|e| e.method == m).expect("every method is in a cell");
        match quantity {
            Quantity::Rotation => &e.rotation_by_trial,
            Quantity::Translation => &e.translation_by_trial,
        }
    };
    let best_baseline = [Method::Tsai, Method::Park, Method::Daniilidis]
        .into_iter()
        .min_by(|a, b| median(by_trial(*a)).total_cmp(&median(by_trial(*b))))
        .expect("three baselines");
    let (ours, theirs) = (by_trial(Method::Reachline), by_trial(best_baseline));
    let n = ours.len();
    let mut rng = SplitMix64::new(0x5EED);
    let mut ratios: Vec<f64> = (0..resamples)
        .map(|_| {
            let idx: Vec<usize> = (0..n).map(|_| rng.below(n)).collect();
            let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<_>>();
            median(&pick(ours)) / median(&pick(theirs))
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let at = |q: f64| ratios[((q * resamples as f64) as usize).min(resamples - 1)];
    Margin { best_baseline, ratio: median(ours) / median(theirs), low: at(0.025), high: at(0.975) }
}

/// The margins of the clean cells as a markdown table.
pub fn margin_markdown(cells: &[Cell], resamples: usize) -> String {
    let mut s = String::from(
        "| poses | noise (deg, mm) | rotation: best baseline, ratio [95 % interval] | translation: best baseline, ratio [95 % interval] |\n|---|---|---|---|\n",
    );
    for c in cells.iter().filter(|c| c.scenario.outlier_fraction == 0.0) {
        let sc = &c.scenario;
        s.push_str(&format!("| {} | {}, {} |", sc.pairs, sc.rot_noise_deg, sc.trans_noise_m * 1e3));
        for q in [Quantity::Rotation, Quantity::Translation] {
            let m = margin(c, q, resamples);
            s.push_str(&format!(" {}, {:.2} [{:.2}, {:.2}] |", m.best_baseline, m.ratio, m.low, m.high));
        }
        s.push('\n');
    }
    s
}

/// The panel of `docs/calibration.md`: 10 to 60 poses, noise 0.05° / 0.5 mm to 1° / 5 mm on
/// both sides, and 10 to 30 % gross outliers.
pub fn standard_scenarios() -> Vec<Scenario> {
    let mut out = Vec::new();
    for (rot, trans) in [(0.05, 0.0005), (0.2, 0.002), (1.0, 0.005)] {
        for pairs in [10, 30, 60] {
            out.push(Scenario { pairs, rot_noise_deg: rot, trans_noise_m: trans, outlier_fraction: 0.0 });
        }
    }
    for outliers in [0.1, 0.2, 0.3] {
        for pairs in [30, 60] {
            out.push(Scenario { pairs, rot_noise_deg: 0.2, trans_noise_m: 0.002, outlier_fraction: outliers });
        }
    }
    out
}

/// The panel as a markdown table: median rotation error (deg) / translation error (mm).
pub fn markdown(cells: &[Cell]) -> String {
    let mut s = String::from("| poses | noise (deg, mm) | outliers |");
    for m in Method::ALL {
        s.push_str(&format!(" {m} |"));
    }
    s.push_str("\n|---|---|---|");
    for _ in Method::ALL {
        s.push_str("---|");
    }
    s.push('\n');
    for c in cells {
        let sc = &c.scenario;
        s.push_str(&format!(
            "| {} | {}, {} | {:.0}% |",
            sc.pairs,
            sc.rot_noise_deg,
            sc.trans_noise_m * 1e3,
            sc.outlier_fraction * 100.0
        ));
        for e in &c.errors {
            s.push_str(&format!(" {} / {} |", fmt(e.rotation_deg, 1.0), fmt(e.translation_m, 1e3)));
        }
        s.push('\n');
    }
    s
}

fn fmt(v: f64, scale: f64) -> String {
    if v.is_finite() { format!("{:.3}", v * scale) } else { "fail".into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(outlier_fraction: f64, errors: impl Fn(Method) -> Vec<f64>) -> Cell {
        let errors = Method::ALL
            .into_iter()
            .map(|method| {
                let e = errors(method);
                MethodError {
                    method,
                    rotation_deg: median(&e),
                    translation_m: median(&e),
                    failures: 0,
                    rotation_by_trial: e.clone(),
                    translation_by_trial: e,
                }
            })
            .collect();
        Cell { scenario: Scenario { outlier_fraction, ..Scenario::default() }, errors }
    }

    #[test]
    fn margin_is_the_ratio_to_the_best_closed_form_with_a_paired_interval() {
        let park: Vec<f64> = (1..=50).map(f64::from).collect();
        let scaled = |k: f64| park.iter().map(|v| v * k).collect::<Vec<_>>();
        // Ours is 0.8 of Park-Martin's on every seed: every resample gives 0.8.
        let proportional = cell(0.0, |m| match m {
            Method::Tsai => scaled(3.0),
            Method::Daniilidis => scaled(2.0),
            Method::Reachline => scaled(0.8),
            _ => park.clone(),
        });
        let m = margin(&proportional, Quantity::Translation, 500);
        assert_eq!(m.best_baseline, Method::Park);
        assert!((m.ratio - 0.8).abs() < 1e-12 && (m.low - 0.8).abs() < 1e-12 && (m.high - 0.8).abs() < 1e-12, "{m:?}");
        // The same errors on other seeds: the medians agree, the resamples do not.
        let shuffled =
            cell(0.0, |m| if m == Method::Reachline { park.iter().rev().copied().collect() } else { park.clone() });
        let m = margin(&shuffled, Quantity::Rotation, 500);
        assert!((m.ratio - 1.0).abs() < 1e-12 && m.low < 0.9 && m.high > 1.1, "{m:?}");
        // Only clean cells get a row.
        let table = margin_markdown(&[proportional, cell(0.2, |_| park.clone())], 100);
        assert_eq!(table.lines().count(), 3, "{table}");
    }
}
