//! Refinement with clarabel, where a convex model is the right tool.
//!
//! Each step linearises the whitened residuals at the current X and Z and
//! solves a convex program for the step (sequential convex programming):
//!
//! - **Huber loss** (robust to gross outliers): per residual component,
//!   `huber(r) = min ½u² + M|r - u|`, written with slacks `w >= |r + Jδ - u|`
//!   as linear inequalities; M = 1.345 in whitened units (95% efficiency on
//!   Gaussian noise).
//! - **A hard bound on the translation** (the mechanical drawing says the
//!   camera sits within ρ of its nominal mount): `|t_X + δ_t - t_nominal| <= ρ`,
//!   a second-order cone. A faint pull toward the nominal mount settles
//!   directions the data cannot see, so a weak data set lands at the
//!   drawing, not at an arbitrary point of a flat valley.
//!
//! A Levenberg-Marquardt style damping term keeps each step where the
//! linearisation holds; it shrinks when steps succeed.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
    SupportedConeT::SecondOrderConeT,
};
use nalgebra::{Isometry3, Vector3};

use crate::Progress;
use crate::model::Obs;
use crate::refine::{Noise, apply, jacobian, normal_equations, whitened};

/// Huber's constant for 95% efficiency under Gaussian noise.
pub const HUBER_M: f64 = 1.345;

/// A translation prior with a hard bound: X's translation lies within `radius_m` of `nominal_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TranslationPrior {
    /// The nominal translation of X, metres.
    pub nominal_m: [f64; 3],
    /// The bound, metres.
    pub radius_m: f64,
}

/// Why a convex step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("clarabel could not solve the refinement step: {0}")]
pub struct ConvexError(pub String);

fn huber(r: &[f64], m: Option<f64>) -> f64 {
    match m {
        None => r.iter().map(|v| 0.5 * v * v).sum(),
        Some(m) => r.iter().map(|v| if v.abs() <= m { 0.5 * v * v } else { m * (v.abs() - 0.5 * m) }).sum(),
    }
}

/// One convex subproblem: the step δ (12) for the linearised objective.
///
/// Columns are scaled to unit norm first (δ = c ⊙ y): whitened Jacobians
/// can span many orders of magnitude (metres against radians, and noise
/// scales near zero for exact data), which interior-point methods dislike.
fn step(
    j: &[f64],
    r: &[f64],
    h: &[f64],
    damping: f64,
    loss: Option<f64>,
    prior: Option<(&TranslationPrior, Vector3<f64>)>,
) -> Result<Vec<f64>, ConvexError> {
    let m = r.len();
    // Huber: scale columns to unit norm (δ = c ⊙ y), since the whitened
    // residual rows must stay in whitened units. Least squares: keep δ in
    // metres and radians (so the cone reads in metres) and scale the
    // objective instead.
    let c: Vec<f64> = match loss {
        Some(_) => (0..12).map(|a| 1.0 / h[a * 12 + a].max(1e-300).sqrt()).collect(),
        None => vec![1.0; 12],
    };
    let hmax = (0..12).map(|a| h[a * 12 + a]).fold(1e-300, f64::max);
    let js = |k: usize, a: usize| j[k * 12 + a] * c[a];
    // Variables: y (12), then for Huber u (m) and w (m).
    let nvar = if loss.is_some() { 12 + 2 * m } else { 12 };
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut q = vec![0.0; nvar];
    // A faint pull toward the nominal mount, ½κ|y_t + (t_X - t_nom)/c_t|², whose
    // minimum is t = t_nom; κ is tiny against the unit-scaled curvature of the
    // data, so it only settles directions the data cannot see.
    const KAPPA: f64 = 1e-9;
    let mut diag_extra = [0.0; 12];
    if let Some((p, t_x)) = prior {
        // In least squares the objective is divided by hmax below: pre-scale so the pull stays κ.
        let k = if loss.is_some() { KAPPA } else { KAPPA * hmax };
        for a in 0..3 {
            diag_extra[3 + a] = k;
            q[3 + a] += k * (t_x[a] - p.nominal_m[a]) / c[3 + a];
        }
    }
    match loss {
        None => {
            // ½ yᵀ(JᵀJ + μI)y + (Jᵀr)ᵀy, in scaled variables.
            for a in 0..12 {
                q[a] = (q[a] + (0..m).map(|k| j[k * 12 + a] * r[k]).sum::<f64>()) / hmax;
                for b in a..12 {
                    let mut v = h[a * 12 + b] / hmax;
                    if a == b {
                        v += (damping * h[a * 12 + a] + diag_extra[a]) / hmax;
                    }
                    if v != 0.0 {
                        pi.push(a);
                        pj.push(b);
                        pv.push(v);
                    }
                }
            }
        }
        Some(mh) => {
            for (a, extra) in diag_extra.iter().enumerate() {
                pi.push(a);
                pj.push(a);
                pv.push(damping + extra);
            }
            for k in 0..m {
                pi.push(12 + k);
                pj.push(12 + k);
                pv.push(1.0);
                q[12 + m + k] = mh;
            }
        }
    }
    let pmat = CscMatrix::new_from_triplets(nvar, nvar, pi, pj, pv);

    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut cones = Vec::new();
    let mut row = 0;
    if loss.is_some() {
        // r + J'y - u <= w   ->   J'y - u - w <= -r
        // -(r + J'y - u) <= w  -> -J'y + u - w <= r
        for sign in [1.0, -1.0] {
            for (k, rk) in r.iter().enumerate() {
                for a in 0..12 {
                    let v = js(k, a);
                    if v != 0.0 {
                        ai.push(row);
                        aj.push(a);
                        av.push(sign * v);
                    }
                }
                ai.extend([row, row]);
                aj.extend([12 + k, 12 + m + k]);
                av.extend([-sign, -1.0]);
                b.push(-sign * rk);
                row += 1;
            }
        }
        cones.push(NonnegativeConeT(2 * m));
    }
    if let Some((p, t_x)) = prior {
        // s = (ρ, t_X - t_nom + c ⊙ y_t) ∈ SOC:  s = b - A y with A = [0; -diag(c_t)], b = [ρ; t_X - t_nom]
        b.push(p.radius_m);
        row += 1;
        for a in 0..3 {
            ai.push(row);
            aj.push(3 + a);
            av.push(-c[3 + a]);
            b.push(t_x[a] - p.nominal_m[a]);
            row += 1;
        }
        cones.push(SecondOrderConeT(4));
    }
    let amat = CscMatrix::new_from_triplets(row, nvar, ai, aj, av);
    let settings = DefaultSettingsBuilder::default().verbose(false).build().map_err(|e| ConvexError(e.to_string()))?;
    let mut solver =
        DefaultSolver::new(&pmat, &q, &amat, &b, &cones, settings).map_err(|e| ConvexError(e.to_string()))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok((0..12).map(|a| c[a] * solver.solution.x[a]).collect()),
        other => Err(ConvexError(format!("status {other:?}"))),
    }
}

/// Sequential convex refinement from `(x, z)`. `loss` is the Huber constant
/// (None for least squares); `prior` bounds X's translation.
pub(crate) fn refine(
    obs: &[Obs],
    mut x: Isometry3<f64>,
    mut z: Isometry3<f64>,
    noise: &Noise,
    loss: Option<f64>,
    prior: Option<&TranslationPrior>,
    progress: &mut dyn Progress,
) -> Result<(Isometry3<f64>, Isometry3<f64>), ConvexError> {
    const MAX_STEPS: u64 = 50;
    // Start inside the bound: project the translation onto the ball.
    if let Some(p) = prior {
        let nominal = Vector3::from(p.nominal_m);
        let off = x.translation.vector - nominal;
        if off.norm() > p.radius_m {
            x.translation.vector = nominal + off * (p.radius_m / off.norm()) * (1.0 - 1e-9);
        }
    }
    // Weights fixed at the start keep the objective the same function throughout.
    let s = &noise.weights(obs, &x, &z);
    let objective = |x: &Isometry3<f64>, z: &Isometry3<f64>| huber(&whitened(obs, x, z, s), loss);
    let mut c = objective(&x, &z);
    let mut damping = 1e-3;
    progress.start("convex refinement (clarabel)", MAX_STEPS);
    for _ in 0..MAX_STEPS {
        progress.advance(1);
        let r = whitened(obs, &x, &z, s);
        let j = jacobian(obs, &x, &z, s);
        let (h, _) = normal_equations(&j, &r);
        let mut accepted = false;
        for _ in 0..12 {
            let d = step(&j, &r, &h, damping, loss, prior.map(|p| (p, x.translation.vector)))?;
            let (xn, zn) = apply(&x, &z, &d);
            let cn = objective(&xn, &zn);
            if cn <= c {
                let rel = (c - cn) / c.max(1e-300);
                (x, z, c) = (xn, zn, cn);
                damping = (damping / 10.0).max(1e-9);
                accepted = true;
                if rel < 1e-10 {
                    progress.finish();
                    return Ok((x, z));
                }
                break;
            }
            damping *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    progress.finish();
    Ok((x, z))
}
