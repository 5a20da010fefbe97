//! Nonlinear refinement on SE(3) x SE(3): Levenberg-Marquardt with faer,
//! weighted by a noise model estimated from the data.
//!
//! Pair i's residual is `E_i = Z⁻¹ A_i X B_i`. To first order, noise on the
//! robot side (`A_i`) and on the detector side (`B_i`) reach it as
//! `e_i = Ad · n_A + n_B`, where Ad is the adjoint of the pose between where
//! the robot's noise enters and the target (the gripper seen from the
//! target for eye-in-hand; the target in the gripper for eye-to-hand). A
//! robot rotation error therefore shows up as a target *position* error
//! scaled by the lever arm, and the residual's covariance is
//!
//! `Σ_i = θ_rA G_rA,i + θ_rB diag(I, 0) + θ_t diag(0, I)`,
//! `G_rA,i = [[I, -[p_i]×], [[p_i]×, -[p_i]×²]]`,
//!
//! with three variances: robot rotation, detector rotation, and translation
//! (isotropic translation noise from either side is indistinguishable in the
//! residual, so it is one component). The cost is `Σ eᵢᵀ Σᵢ⁻¹ eᵢ`, and the
//! variances are re-estimated from the residuals between solves (iterated
//! variance-component estimation with approximate redundancies): rotation
//! and translation count by their noise, not by a constant.

use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3, Vector6};

use crate::linalg::{inverse_spd, solve_spd, symmetric_eigen};
use crate::model::{Obs, perturb, residual};
use crate::rotation::skew;

/// Per-axis noise scales of a residual: radians, metres (the isotropic start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scales {
    pub rot: f64,
    pub trans: f64,
}

/// Noise floors, far below any real robot or detector (0.2 arc seconds,
/// 0.1 µm), that keep exact data well-posed: without them, rounding in a
/// noise-free data set would count as many sigma.
pub(crate) const MIN_ROT_SIGMA: f64 = 1e-6;
pub(crate) const MIN_TRANS_SIGMA: f64 = 1e-7;
const MIN_ROT_VAR: f64 = MIN_ROT_SIGMA * MIN_ROT_SIGMA;
const MIN_TRANS_VAR: f64 = MIN_TRANS_SIGMA * MIN_TRANS_SIGMA;

/// The three noise variances of the residual model (rad², rad², m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Noise {
    pub rot_robot: f64,
    pub rot_detector: f64,
    pub trans: f64,
}

/// Per-pair whitening matrices `U_i` with `U_iᵀ U_i = Σ_i⁻¹`.
pub(crate) struct Weights(Vec<Matrix6<f64>>);

impl Noise {
    /// Splits isotropic scales evenly between the robot and the detector.
    pub fn isotropic(s: &Scales) -> Self {
        Self {
            rot_robot: (0.5 * s.rot * s.rot).max(MIN_ROT_VAR),
            rot_detector: (0.5 * s.rot * s.rot).max(MIN_ROT_VAR),
            trans: (s.trans * s.trans).max(MIN_TRANS_VAR),
        }
    }

    /// The three component matrices of pair i's covariance.
    fn components(o: &Obs, x: &Isometry3<f64>, z: &Isometry3<f64>) -> [Matrix6<f64>; 3] {
        let lever: Vector3<f64> = if o.robot_noise_right {
            // e = Ad_{(XB)⁻¹} n_A + n_B
            (x * o.b).inverse().translation.vector
        } else {
            // e = -Ad_{Z⁻¹} n_A + n_B
            z.inverse().translation.vector
        };
        let px = skew(&lever);
        let mut ga = Matrix6::zeros();
        ga.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        ga.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-px));
        ga.fixed_view_mut::<3, 3>(3, 0).copy_from(&px);
        ga.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-(px * px)));
        let mut gb = Matrix6::zeros();
        gb.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        let mut gt = Matrix6::zeros();
        gt.fixed_view_mut::<3, 3>(3, 3).copy_from(&Matrix3::identity());
        [ga, gb, gt]
    }

    fn theta(&self) -> [f64; 3] {
        [self.rot_robot, self.rot_detector, self.trans]
    }

    /// Pair i's residual covariance.
    pub fn covariance(&self, o: &Obs, x: &Isometry3<f64>, z: &Isometry3<f64>) -> Matrix6<f64> {
        let g = Self::components(o, x, z);
        let t = self.theta();
        g[0] * t[0] + g[1] * t[1] + g[2] * t[2]
    }

    /// The whitening matrices at (x, z).
    pub fn weights(&self, obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>) -> Weights {
        Weights(
            obs.iter()
                .map(|o| {
                    let info = self.covariance(o, x, z).try_inverse().unwrap_or_else(Matrix6::identity);
                    // Symmetrise before Cholesky: inversion leaves rounding asymmetry.
                    let info = 0.5 * (info + info.transpose());
                    info.cholesky().map_or_else(Matrix6::identity, |c| c.l().transpose())
                })
                .collect(),
        )
    }

    /// `eᵀ Σ⁻¹ e` of one pair: its squared Mahalanobis distance.
    pub fn distance2(&self, o: &Obs, x: &Isometry3<f64>, z: &Isometry3<f64>) -> f64 {
        let r = residual(o, x, z);
        let info = self.covariance(o, x, z).try_inverse().unwrap_or_else(Matrix6::identity);
        (r.transpose() * info * r)[0]
    }

    /// One round of variance-component estimation from the residuals at (x, z).
    /// `tied` estimates one rotation variance for both sides.
    pub fn reestimate(&self, obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>, tied: bool) -> Self {
        let theta = self.theta();
        let n = obs.len() as f64;
        let redundancy = ((6.0 * n - 12.0) / (6.0 * n)).max(1e-3);
        let (mut q, mut red) = ([0.0; 3], [0.0; 3]);
        for o in obs {
            let g = Self::components(o, x, z);
            let sigma = g[0] * theta[0] + g[1] * theta[1] + g[2] * theta[2];
            let Some(w) = sigma.try_inverse() else { continue };
            let r: Vector6<f64> = residual(o, x, z);
            let wr = w * r;
            for k in 0..3 {
                q[k] += theta[k] * (wr.transpose() * g[k] * wr)[0];
                red[k] += theta[k] * (w * g[k]).trace() * redundancy;
            }
        }
        let next = |k: usize, floor: f64| if red[k] > 1e-12 { (theta[k] * q[k] / red[k]).max(floor) } else { theta[k] };
        let trans = next(2, MIN_TRANS_VAR);
        if tied {
            // θ_rA = θ_rB = θ: the two components act as one with G_rA + G_rB.
            let (num, den) = (q[0] + q[1], red[0] + red[1]);
            let rot = if den > 1e-12 { (theta[0] * num / den).max(MIN_ROT_VAR) } else { theta[0] };
            return Self { rot_robot: rot, rot_detector: rot, trans };
        }
        Self { rot_robot: next(0, MIN_ROT_VAR), rot_detector: next(1, MIN_ROT_VAR), trans }
    }

    /// The Gaussian log-likelihood of the residuals at (x, z), up to a constant.
    pub fn log_likelihood(&self, obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>) -> f64 {
        obs.iter()
            .map(|o| {
                let sigma = self.covariance(o, x, z);
                let r = residual(o, x, z);
                match (sigma.try_inverse(), sigma.determinant()) {
                    (Some(w), det) if det > 0.0 => -0.5 * ((r.transpose() * w * r)[0] + det.ln()),
                    _ => f64::NEG_INFINITY,
                }
            })
            .sum()
    }
}

/// Whitened residuals stacked, 6 per pair.
pub(crate) fn whitened(obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>, w: &Weights) -> Vec<f64> {
    let mut out = Vec::with_capacity(6 * obs.len());
    for (o, u) in obs.iter().zip(&w.0) {
        out.extend((u * residual(o, x, z)).iter());
    }
    out
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// Perturbs the 12-vector `[ξ_X; ξ_Z]`.
pub(crate) fn apply(x: &Isometry3<f64>, z: &Isometry3<f64>, d: &[f64]) -> (Isometry3<f64>, Isometry3<f64>) {
    (perturb(x, &d[..6]), perturb(z, &d[6..12]))
}

/// The Jacobian of [`whitened`] with respect to `[ξ_X; ξ_Z]`, row-major `6n x 12`.
///
/// Forward differences: exact residuals decide where the optimum is; the
/// Jacobian only sets the step and the covariance, for which differencing
/// (relative error about 1e-7 here) is plenty, and it keeps the model free
/// of hand-derived SO(3) Jacobians that would have to change with it.
pub(crate) fn jacobian(obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>, s: &Weights) -> Vec<f64> {
    const H: f64 = 1e-7;
    let m = 6 * obs.len();
    let r0 = whitened(obs, x, z, s);
    let mut j = vec![0.0; m * 12];
    let mut d = [0.0; 12];
    for p in 0..12 {
        d[p] = H;
        let (xp, zp) = apply(x, z, &d);
        d[p] = 0.0;
        let rp = whitened(obs, &xp, &zp, s);
        for i in 0..m {
            j[i * 12 + p] = (rp[i] - r0[i]) / H;
        }
    }
    j
}

/// `JᵀJ` (12 x 12, row-major) and `Jᵀr`.
pub(crate) fn normal_equations(j: &[f64], r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = r.len();
    let mut h = vec![0.0; 144];
    let mut g = vec![0.0; 12];
    for i in 0..m {
        let row = &j[i * 12..(i + 1) * 12];
        for a in 0..12 {
            g[a] += row[a] * r[i];
            for b in a..12 {
                h[a * 12 + b] += row[a] * row[b];
            }
        }
    }
    for a in 0..12 {
        for b in 0..a {
            h[a * 12 + b] = h[b * 12 + a];
        }
    }
    (h, g)
}

/// Levenberg-Marquardt from `(x, z)` at fixed weights.
pub(crate) fn levenberg_marquardt(
    obs: &[Obs],
    mut x: Isometry3<f64>,
    mut z: Isometry3<f64>,
    s: &Weights,
) -> (Isometry3<f64>, Isometry3<f64>) {
    let mut r = whitened(obs, &x, &z, s);
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let j = jacobian(obs, &x, &z, s);
        let (h, g) = normal_equations(&j, &r);
        let mut improved = false;
        for _ in 0..20 {
            let mut hd = h.clone();
            for a in 0..12 {
                hd[a * 12 + a] += lambda * h[a * 12 + a].max(1e-9);
            }
            let Some(step) = solve_spd(&hd, 12, &g) else {
                lambda *= 10.0;
                continue;
            };
            let d: Vec<f64> = step.iter().map(|v| -v).collect();
            let (xn, zn) = apply(&x, &z, &d);
            let rn = whitened(obs, &xn, &zn, s);
            let cn = cost(&rn);
            if cn < c {
                let rel = (c - cn) / c.max(1e-300);
                (x, z, r, c) = (xn, zn, rn, cn);
                lambda = (lambda / 10.0).max(1e-12);
                improved = true;
                if rel < 1e-12 || d.iter().map(|v| v * v).sum::<f64>() < 1e-24 {
                    return (x, z);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (x, z)
}

/// Alternates Levenberg-Marquardt and variance-component estimation until the noise settles.
fn refine_with(
    obs: &[Obs],
    mut x: Isometry3<f64>,
    mut z: Isometry3<f64>,
    mut noise: Noise,
    tied: bool,
) -> (Isometry3<f64>, Isometry3<f64>, Noise) {
    for _ in 0..8 {
        let w = noise.weights(obs, &x, &z);
        (x, z) = levenberg_marquardt(obs, x, z, &w);
        let mut next = noise;
        for _ in 0..5 {
            next = next.reestimate(obs, &x, &z, tied);
        }
        // 1% on a variance is 0.5% on a standard deviation: far inside what the data can tell.
        let settled = next.theta().iter().zip(noise.theta()).all(|(a, b)| (a / b - 1.0).abs() < 1e-2);
        noise = next;
        if settled {
            break;
        }
    }
    (x, z, noise)
}

/// Refines X and Z with an estimated noise model; returns X, Z and the noise.
///
/// Two models are fitted: one rotation variance shared by robot and
/// detector, and separate ones. The separate model is kept only when it
/// explains the residuals better by more than the Bayesian information
/// criterion's price of one more parameter: with few pairs, estimating a
/// variance the data cannot separate costs more accuracy than it buys.
pub(crate) fn refine(
    obs: &[Obs],
    x: Isometry3<f64>,
    z: Isometry3<f64>,
    noise: Noise,
) -> (Isometry3<f64>, Isometry3<f64>, Noise) {
    let tied = refine_with(obs, x, z, noise, true);
    let free = refine_with(obs, tied.0, tied.1, tied.2, false);
    let gain = 2.0 * (free.2.log_likelihood(obs, &free.0, &free.1) - tied.2.log_likelihood(obs, &tied.0, &tied.1));
    if gain > (6.0 * obs.len() as f64).ln() { free } else { tied }
}

/// Covariance of `[ξ_X; ξ_Z]` (12 x 12, row-major) at the optimum: `(JᵀJ)⁻¹`
/// of the whitened problem. When the information matrix is singular (the
/// data leave a direction free), the error holds that direction instead.
pub(crate) fn covariance(
    obs: &[Obs],
    x: &Isometry3<f64>,
    z: &Isometry3<f64>,
    noise: &Noise,
) -> Result<Vec<f64>, [f64; 12]> {
    let w = noise.weights(obs, x, z);
    let j = jacobian(obs, x, z, &w);
    let r = whitened(obs, x, z, &w);
    let (h, _) = normal_equations(&j, &r);
    if let Some((vals, vecs)) = symmetric_eigen(&h, 12) {
        let max = vals.iter().copied().fold(0.0, f64::max);
        if vals[0] <= 1e-12 * max {
            return Err(std::array::from_fn(|i| vecs[i * 12]));
        }
    }
    inverse_spd(&h, 12).ok_or([0.0; 12])
}
