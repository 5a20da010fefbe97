//! Maximum likelihood over every pose: X, Z and each pair's true robot pose.
//!
//! [`crate::refine`] scores pair i by one residual, `Z⁻¹ A_i X B_i`, with the
//! covariance the two sides' noise give it to first order. That estimate is
//! biased at second order when both sides rotate noisily: the residual's
//! Jacobian is taken at the measured poses, so it is correlated with the
//! noise in the residual itself, and the bias does not shrink with more
//! pairs (at 1° and 5 mm per side, 60 pairs: 2.3 mm along the camera axis,
//! half the standard deviation; 200 pairs: 2.1 mm).
//!
//! Here the robot's true pose of every pair is an unknown too (6 more per
//! pair), as in bundle adjustment. The robot's noise is then
//! `log(A_i*⁻¹ A_i)` and the detector's is what is left of pair i's
//! equation, `Z⁻¹ A_i* X B_i = B_i*⁻¹ B_i`: two independent residuals, each
//! whitened by its own side's noise, which is the likelihood of the
//! measurement model itself rather than of a linearisation of it.
//!
//! The normal equations are sparse: each pair's 6 unknowns meet only X and
//! Z. Each Levenberg-Marquardt step eliminates them per pair (the Schur
//! complement), solves the 12 x 12 system for X and Z, and back-substitutes,
//! so a step costs O(n), not O(n³).

use nalgebra::{Isometry3, SMatrix, SVector, Vector6};

use crate::model::{Obs, perturb, vec6};
use crate::refine::Noise;

type M12 = SMatrix<f64, 12, 12>;
type M6 = SMatrix<f64, 6, 6>;
type M6x12 = SMatrix<f64, 6, 12>;
type R12 = SVector<f64, 12>;

/// Per-component standard deviations of the two sides, `[robot; detector]`.
/// Translation noise from either side reaches the data the same way to
/// first order, so the estimated total is split evenly between them.
fn sigmas(noise: &Noise) -> [f64; 12] {
    let (ra, rb, t) = (noise.rot_robot.sqrt(), noise.rot_detector.sqrt(), (0.5 * noise.trans).sqrt());
    [ra, ra, ra, t, t, t, rb, rb, rb, t, t, t]
}

/// Pair i's whitened 12-vector `[robot; detector]` at the true robot pose `a`.
fn residual(o: &Obs, a: &Isometry3<f64>, x: &Isometry3<f64>, z: &Isometry3<f64>, s: &[f64; 12]) -> R12 {
    // The robot measured A = A* N (eye-in-hand) or A = N A* (eye-to-hand, A = X_BG⁻¹).
    let robot = if o.robot_noise_right { a.inverse() * o.a } else { o.a * a.inverse() };
    let detector = z.inverse() * a * x * o.b;
    let (r, d) = (vec6(&robot), vec6(&detector));
    R12::from_fn(|k, _| if k < 6 { r[k] } else { d[k - 6] } / s[k])
}

fn cost(obs: &[Obs], a: &[Isometry3<f64>], x: &Isometry3<f64>, z: &Isometry3<f64>, s: &[f64; 12]) -> f64 {
    obs.iter().zip(a).map(|(o, a)| residual(o, a, x, z, s).norm_squared()).sum()
}

/// One pair's blocks of the normal equations: `JₐᵀJₐ`, `JₐᵀJ_c`, `J_cᵀJ_c`, `Jₐᵀr`, `J_cᵀr`.
struct Blocks {
    aa: M6,
    ac: M6x12,
    cc: M12,
    ga: Vector6<f64>,
    gc: R12,
}

/// Forward differences, as in [`crate::refine::jacobian`].
fn blocks(o: &Obs, a: &Isometry3<f64>, x: &Isometry3<f64>, z: &Isometry3<f64>, s: &[f64; 12]) -> Blocks {
    const H: f64 = 1e-7;
    let r0 = residual(o, a, x, z, s);
    let mut ja = SMatrix::<f64, 12, 6>::zeros();
    let mut jc = SMatrix::<f64, 12, 12>::zeros();
    let mut d = [0.0; 6];
    for p in 0..6 {
        d[p] = H;
        ja.set_column(p, &((residual(o, &perturb(a, &d), x, z, s) - r0) / H));
        jc.set_column(p, &((residual(o, a, &perturb(x, &d), z, s) - r0) / H));
        jc.set_column(6 + p, &((residual(o, a, x, &perturb(z, &d), s) - r0) / H));
        d[p] = 0.0;
    }
    Blocks {
        aa: ja.transpose() * ja,
        ac: ja.transpose() * jc,
        cc: jc.transpose() * jc,
        ga: ja.transpose() * r0,
        gc: jc.transpose() * r0,
    }
}

fn damp<const N: usize>(m: &SMatrix<f64, N, N>, lambda: f64) -> SMatrix<f64, N, N> {
    let mut out = *m;
    for k in 0..N {
        out[(k, k)] += lambda * m[(k, k)].max(1e-9);
    }
    out
}

/// Refines X and Z from `(x, z)` at fixed noise, with every pair's robot pose free.
///
/// Returns the refined X, Z and every pair's robot pose.
pub(crate) fn refine(
    obs: &[Obs],
    mut x: Isometry3<f64>,
    mut z: Isometry3<f64>,
    noise: &Noise,
) -> (Isometry3<f64>, Isometry3<f64>, Vec<Isometry3<f64>>) {
    let s = sigmas(noise);
    let mut a: Vec<Isometry3<f64>> = obs.iter().map(|o| o.a).collect();
    let mut c = cost(obs, &a, &x, &z, &s);
    let mut lambda = 1e-4;
    for _ in 0..50 {
        let b: Vec<Blocks> = obs.iter().zip(&a).map(|(o, a)| blocks(o, a, &x, &z, &s)).collect();
        let mut improved = false;
        for _ in 0..20 {
            // Eliminate each pair's pose: S = H_cc - Σ H_ca H_aa⁻¹ H_ac.
            let mut schur = M12::zeros();
            let mut g = R12::zeros();
            let mut inv = Vec::with_capacity(b.len());
            let mut ok = true;
            for bl in &b {
                schur += bl.cc;
                g += bl.gc;
                let Some(aa_inv) = damp(&bl.aa, lambda).try_inverse() else {
                    ok = false;
                    break;
                };
                schur -= bl.ac.transpose() * aa_inv * bl.ac;
                g -= bl.ac.transpose() * aa_inv * bl.ga;
                inv.push(aa_inv);
            }
            let step = if ok { damp(&schur, lambda).cholesky().map(|ch| -ch.solve(&g)) } else { None };
            let Some(dc) = step else {
                lambda *= 10.0;
                continue;
            };
            let xn = perturb(&x, &dc.as_slice()[..6]);
            let zn = perturb(&z, &dc.as_slice()[6..]);
            let an: Vec<Isometry3<f64>> = a
                .iter()
                .zip(&b)
                .zip(&inv)
                .map(|((a, bl), aa_inv)| {
                    let da = -(aa_inv * (bl.ga + bl.ac * dc));
                    perturb(a, da.as_slice())
                })
                .collect();
            let cn = cost(obs, &an, &xn, &zn, &s);
            if cn < c {
                let rel = (c - cn) / c.max(1e-300);
                (x, z, a, c) = (xn, zn, an, cn);
                lambda = (lambda / 10.0).max(1e-12);
                improved = true;
                if rel < 1e-12 || dc.norm_squared() < 1e-24 {
                    return (x, z, a);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (x, z, a)
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use reachline_frames::Transform;

    use super::*;
    use crate::refine::{covariance as residual_covariance, levenberg_marquardt};
    use crate::rng::SplitMix64;
    use crate::synthetic::{Scenario, generate};
    use crate::{PosePair, Setup};

    /// `S⁻¹` at `(a, x, z)`: the covariance of `[ξ_X; ξ_Z]` with the robot poses marginalised out
    /// (the inverse Schur complement), or `None` when it is singular. The reported uncertainty uses
    /// the single-residual model's, equal to first order; this one checks that.
    fn covariance(
        obs: &[Obs],
        a: &[Isometry3<f64>],
        x: &Isometry3<f64>,
        z: &Isometry3<f64>,
        noise: &Noise,
    ) -> Option<M12> {
        let s = &sigmas(noise);
        let mut schur = M12::zeros();
        for (o, a) in obs.iter().zip(a) {
            let bl = blocks(o, a, x, z, s);
            schur += bl.cc - bl.ac.transpose() * bl.aa.try_inverse()? * bl.ac;
        }
        let schur = 0.5 * (schur + schur.transpose());
        schur.cholesky().map(|ch| ch.inverse())
    }

    fn pose(rng: &mut SplitMix64, t: f64, r: f64) -> Isometry3<f64> {
        let mut v = || Vector3::new(rng.normal(), rng.normal(), rng.normal());
        Isometry3::from_parts(Translation3::from(v() * t), UnitQuaternion::from_scaled_axis(v() * r))
    }

    fn true_noise(rot_deg: f64, trans_m: f64) -> Noise {
        let r = rot_deg.to_radians();
        Noise { rot_robot: r * r, rot_detector: r * r, trans: 2.0 * trans_m * trans_m }
    }

    fn error_in_child_frame(x: &Isometry3<f64>, truth: &Isometry3<f64>) -> Vector3<f64> {
        truth.rotation.inverse() * (x.translation.vector - truth.translation.vector)
    }

    #[test]
    fn exact_data_of_both_setups_converge_to_the_truth() {
        let mut rng = SplitMix64::new(3);
        // Eye-to-hand: the camera fixed in the base, the target on the gripper.
        let X_BC = pose(&mut rng, 0.8, 1.0);
        let X_GT = pose(&mut rng, 0.1, 0.5);
        let pairs: Vec<PosePair> = (0..12)
            .map(|i| {
                let X_BG = pose(&mut rng, 0.4, 0.8);
                let X_CT = X_BC.inverse() * X_BG * X_GT;
                PosePair {
                    id: i.to_string(),
                    X_BG: Transform::from_isometry(X_BG),
                    X_CT: Transform::from_isometry(X_CT),
                }
            })
            .collect();
        let eye_in_hand =
            generate(&Scenario { pairs: 12, rot_noise_deg: 0.0, trans_noise_m: 0.0, ..Scenario::default() }, 5);
        let noise = Noise { rot_robot: 1e-8, rot_detector: 1e-8, trans: 1e-10 };
        for (setup, pairs, x_true, z_true) in [
            (Setup::EyeToHand, &pairs, X_BC, X_GT),
            (Setup::EyeInHand, &eye_in_hand.pairs, eye_in_hand.X_true, eye_in_hand.Z_true),
        ] {
            let obs: Vec<Obs> = pairs.iter().map(|p| setup.obs(p)).collect();
            let start = |p: &Isometry3<f64>| perturb(p, &[0.01, -0.02, 0.015, 0.01, -0.01, 0.02]);
            let (x, z, a) = refine(&obs, start(&x_true), start(&z_true), &noise);
            let (r, t) = crate::pose_error(&x, &x_true);
            assert!(r < 1e-7 && t < 1e-9, "{setup}: {r} deg {t} m");
            assert!(crate::pose_error(&z, &z_true).1 < 1e-9, "{setup}");
            // Exact data: the robot poses stay where they were measured.
            assert!(obs.iter().zip(&a).all(|(o, a)| crate::pose_error(&o.a, a).1 < 1e-9), "{setup}");
            assert!(covariance(&obs, &a, &x, &z, &noise).is_some(), "{setup}");
        }
    }

    /// At 1° and 5 mm on both sides, the single-residual model's estimate of
    /// X is biased along the camera axis by about half its standard deviation;
    /// with the robot poses free the bias mostly goes.
    #[test]
    fn freeing_the_robot_poses_removes_most_of_the_second_order_bias() {
        let scenario = Scenario { pairs: 60, rot_noise_deg: 1.0, trans_noise_m: 0.005, ..Scenario::default() };
        let noise = true_noise(scenario.rot_noise_deg, scenario.trans_noise_m);
        let (mut single, mut bundled) = (Vector3::zeros(), Vector3::zeros());
        let seeds = 1000..1100u64;
        let n = seeds.end - seeds.start;
        for seed in seeds {
            let d = generate(&scenario, seed);
            let obs: Vec<Obs> = d.pairs.iter().map(|p| Setup::EyeInHand.obs(p)).collect();
            let (mut x, mut z) = (d.X_true, d.Z_true);
            for _ in 0..2 {
                (x, z) = levenberg_marquardt(&obs, x, z, &noise.weights(&obs, &x, &z));
            }
            single += error_in_child_frame(&x, &d.X_true);
            let (xb, _, _) = refine(&obs, x, z, &noise);
            bundled += error_in_child_frame(&xb, &d.X_true);
        }
        let (single, bundled) = (single / n as f64, bundled / n as f64);
        println!(
            "mean error of X's translation (mm): single residual {:.3?}, robot poses free {:.3?}",
            single * 1e3,
            bundled * 1e3
        );
        // Over these 100 seeds the standard error of a mean is about 0.5 mm along z.
        assert!(single.z < -1.5e-3, "the single-residual bias this test is about did not show: {single:?}");
        assert!(bundled.z.abs() < 0.4 * single.z.abs(), "{bundled:?} against {single:?}");
    }

    /// To first order both models are the same, so at small noise the
    /// marginal covariance of X agrees with the single-residual one.
    #[test]
    fn marginal_covariance_matches_the_single_residual_model_at_small_noise() {
        let scenario = Scenario { pairs: 60, rot_noise_deg: 0.05, trans_noise_m: 0.0005, ..Scenario::default() };
        let noise = true_noise(scenario.rot_noise_deg, scenario.trans_noise_m);
        let d = generate(&scenario, 11);
        let obs: Vec<Obs> = d.pairs.iter().map(|p| Setup::EyeInHand.obs(p)).collect();
        let (x, z, a) = refine(&obs, d.X_true, d.Z_true, &noise);
        let cov = covariance(&obs, &a, &x, &z, &noise).expect("well-posed");
        let single = residual_covariance(&obs, &x, &z, &noise).expect("well-posed");
        for k in 0..12 {
            let (a, b) = (cov[(k, k)].sqrt(), single[k * 12 + k].sqrt());
            assert!((a / b - 1.0).abs() < 0.05, "parameter {k}: {a:e} against {b:e}");
        }
    }
}
