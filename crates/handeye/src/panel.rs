//! The benchmark panel: every method on synthetic data with known answers.
//!
//! Each cell is a [`Scenario`] solved for `trials` seeds; the cell reports
//! each method's median rotation and translation error against the truth
//! (a failed solve counts as an infinite error).

use crate::synthetic::{Scenario, generate};
use crate::{Method, NoProgress, Options, Setup, calibrate, pose_error};

/// One method's medians over a cell's trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodError {
    /// The method.
    pub method: Method,
    /// Median rotation error, degrees.
    pub rotation_deg: f64,
    /// Median translation error, metres.
    pub translation_m: f64,
    /// Trials whose solve was refused or failed.
    pub failures: usize,
}

/// One cell of the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// What was generated.
    pub scenario: Scenario,
    /// Per method, in [`Method::ALL`] order.
    pub errors: Vec<MethodError>,
}

fn median(mut v: Vec<f64>) -> f64 {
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
            MethodError { method, rotation_deg: median(rot), translation_m: median(trans), failures }
        })
        .collect();
    Cell { scenario: *scenario, errors }
}

/// The README's panel: 10 to 60 poses, noise 0.05° / 0.5 mm to 1° / 5 mm on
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
