//! [`calibrate`]: run a method and diagnose its answer.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Isometry3, Vector6};

use crate::baseline::{self, Motion};
use crate::convex::{self, HUBER_M, TranslationPrior};
use crate::diagnostics::{self, Diagnostics};
use crate::model::{Obs, consensus_z, residual};
use crate::refine::{self, Noise};
use crate::robust::{self, CHI2_6_999};

use crate::{HandEyeError, PosePair, Progress, Setup, bundle, linear};

/// How to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Tsai-Lenz closed form on motions (a baseline).
    Tsai,
    /// Park-Martin closed form on motions (a baseline).
    Park,
    /// Daniilidis dual quaternions on motions (a baseline).
    Daniilidis,
    /// The linear Kronecker solve of X and Z together (faer SVD + QR), no refinement.
    Linear,
    /// Huber-robust sequential convex refinement (clarabel) from the linear solve, all pairs.
    Huber,
    /// The default: least-median-of-squares start, chi-square outlier rejection,
    /// noise-weighted Levenberg-Marquardt on SE(3) (faer), then the same with
    /// every pair's robot pose free (the likelihood of the measurement model),
    /// or clarabel instead when a translation prior is given.
    Reachline,
}

impl Method {
    /// Every method, baselines first.
    pub const ALL: [Method; 6] =
        [Method::Tsai, Method::Park, Method::Daniilidis, Method::Linear, Method::Huber, Method::Reachline];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tsai => "tsai",
            Self::Park => "park",
            Self::Daniilidis => "daniilidis",
            Self::Linear => "linear",
            Self::Huber => "huber",
            Self::Reachline => "reachline",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown method '{s}' (accepted: {})", Self::ALL.map(Method::name).join(", ")))
    }
}

/// Options of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The method.
    pub method: Method,
    /// A hard bound on X's translation, from the mechanical drawing.
    pub prior: Option<TranslationPrior>,
    /// Seed of the robust sampling (results are reproducible for a seed).
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self { method: Method::Reachline, prior: None, seed: 1 }
    }
}

/// One pair's residual against the solution.
#[derive(Debug, Clone, PartialEq)]
pub struct PairResidual {
    /// The pair's id.
    pub id: String,
    /// Rotation by which the pair's predicted target pose misses the consensus, degrees.
    pub rotation_deg: f64,
    /// Distance by which the pair's predicted target position misses the consensus, metres.
    pub translation_m: f64,
    /// True when the pair fails the chi-square test.
    pub outlier: bool,
    /// True when the method used the pair (the default method drops outliers).
    pub used: bool,
    /// The rule that flagged it, with the numbers.
    pub rule: Option<String>,
}

/// The uncertainty of X: its 6 parameters are the rotation vector of a right
/// perturbation (radians, X's child frame) and the translation (metres, X's parent frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Standard deviation of the rotation about each axis, degrees.
    pub rotation_std_deg: [f64; 3],
    /// Standard deviation of each translation component, metres.
    pub translation_std_m: [f64; 3],
    /// The 6x6 covariance `[ω (rad); t (m)]`.
    pub covariance: [[f64; 6]; 6],
}

/// A calibration: the transform, how well the data agree with it, and how far to trust it.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The setup solved.
    pub setup: Setup,
    /// The method used.
    pub method: Method,
    /// The extrinsic: `X_GC` (eye-in-hand) or `X_BC` (eye-to-hand).
    pub X: Isometry3<f64>,
    /// The target's pose: `X_BT` (eye-in-hand) or `X_GT` (eye-to-hand).
    pub Z: Isometry3<f64>,
    /// Per-pair residuals, in input order.
    pub residuals: Vec<PairResidual>,
    /// RMS rotation residual over the used pairs, degrees.
    pub rotation_rms_deg: f64,
    /// RMS translation residual over the used pairs, metres.
    pub translation_rms_m: f64,
    /// X's uncertainty, `None` when the data leave a direction undetermined.
    pub uncertainty: Option<Uncertainty>,
    /// Things a user should know before trusting the result.
    pub warnings: Vec<String>,
    /// What more data would help.
    pub hints: Vec<String>,
    /// The numbers behind the warnings.
    pub diagnostics: Diagnostics,
}

/// What a method produced: X, Z, which pairs it used, and its noise model if it has one.
struct Solved {
    x: Isometry3<f64>,
    z: Isometry3<f64>,
    used: Vec<bool>,
    noise: Option<Noise>,
}

fn solve_method(
    obs: &[Obs],
    motions: &[Motion],
    options: &Options,
    progress: &mut dyn Progress,
) -> Result<Solved, HandEyeError> {
    let all = vec![true; obs.len()];
    let linear = || linear::solve(obs).ok_or(HandEyeError::SolverFailed("linear", "SVD did not converge".into()));
    let closed = |x: Isometry3<f64>| Solved { x, z: consensus_z(obs, &x), used: all.clone(), noise: None };
    Ok(match options.method {
        Method::Tsai => closed(baseline::tsai(motions)),
        Method::Park => closed(baseline::park(motions)),
        Method::Daniilidis => closed(
            baseline::daniilidis(motions)
                .ok_or(HandEyeError::SolverFailed("daniilidis", "no unit dual quaternion in the null space".into()))?,
        ),
        Method::Linear => {
            let (x, z) = linear()?;
            Solved { x, z, used: all.clone(), noise: None }
        }
        Method::Huber => {
            let (x, z) = linear()?;
            let noise = Noise::isotropic(&diagnostics::robust_scales(&residuals(obs, &x, &z)));
            let (x, z) = convex::refine(obs, x, z, &noise, Some(HUBER_M), options.prior.as_ref(), progress)
                .map_err(|e| HandEyeError::SolverFailed("convex", e.0))?;
            Solved { x, z, used: all.clone(), noise: Some(noise) }
        }
        Method::Reachline => {
            let (mut x, mut z, scales) = robust::least_median(obs, options.seed, progress)
                .ok_or(HandEyeError::SolverFailed("linear", "SVD did not converge".into()))?;
            let mut noise = Noise::isotropic(&scales);
            let inlying = |noise: &Noise, x: &Isometry3<f64>, z: &Isometry3<f64>| -> Vec<bool> {
                obs.iter().map(|o| noise.distance2(o, x, z) <= CHI2_6_999).collect()
            };
            let mut used = inlying(&noise, &x, &z);
            for _ in 0..4 {
                let inliers = select(obs, &used);
                if inliers.len() < 3 {
                    return Err(HandEyeError::Degenerate(format!(
                        "only {} of {} pairs agree with each other; check that the poses and detections belong together",
                        inliers.len(),
                        obs.len()
                    )));
                }
                (x, z, noise) = refine::refine(&inliers, x, z, noise);
                let next = inlying(&noise, &x, &z);
                if next == used {
                    break;
                }
                used = next;
            }
            if let Some(p) = &options.prior {
                (x, z) = convex::refine(&select(obs, &used), x, z, &noise, None, Some(p), progress)
                    .map_err(|e| HandEyeError::SolverFailed("convex", e.0))?;
            } else {
                (x, z, _) = bundle::refine(&select(obs, &used), x, z, &noise);
            }
            Solved { x, z, used, noise: Some(noise) }
        }
    })
}

fn select(obs: &[Obs], used: &[bool]) -> Vec<Obs> {
    obs.iter().zip(used).filter(|(_, u)| **u).map(|(o, _)| *o).collect()
}

fn residuals(obs: &[Obs], x: &Isometry3<f64>, z: &Isometry3<f64>) -> Vec<Vector6<f64>> {
    obs.iter().map(|o| residual(o, x, z)).collect()
}

/// Calibrates from pose pairs.
pub fn calibrate(
    pairs: &[PosePair],
    setup: Setup,
    options: &Options,
    progress: &mut dyn Progress,
) -> Result<Calibration, HandEyeError> {
    if pairs.len() < 3 {
        return Err(HandEyeError::TooFewPairs(pairs.len()));
    }
    let obs: Vec<Obs> = pairs.iter().map(|p| setup.obs(p)).collect();
    let motions = baseline::motions(&obs);
    let Solved { x, z, used, noise: scales } = solve_method(&obs, &motions, options, progress)?;
    if !(x.translation.vector.iter().chain(x.rotation.coords.iter()).all(|v| v.is_finite())) {
        return Err(HandEyeError::SolverFailed(options.method.name(), "non-finite result".into()));
    }
    let res = residuals(&obs, &x, &z);
    // The noise for the outlier test: the method's own where it has one, else
    // re-estimated from robust scales at its answer.
    let noise = scales.unwrap_or_else(|| {
        let mut n = Noise::isotropic(&diagnostics::robust_scales(&res));
        for _ in 0..5 {
            n = n.reestimate(&obs, &x, &z, false);
        }
        n
    });
    let residuals: Vec<PairResidual> = pairs
        .iter()
        .zip(obs.iter().zip(&res))
        .zip(&used)
        .map(|((p, (o, r)), &used)| {
            let d2 = noise.distance2(o, &x, &z);
            let outlier = d2 > CHI2_6_999;
            PairResidual {
                id: p.id.clone(),
                rotation_deg: r.fixed_rows::<3>(0).norm().to_degrees(),
                translation_m: r.fixed_rows::<3>(3).norm(),
                outlier,
                used,
                rule: outlier.then(|| {
                    format!(
                        "Mahalanobis distance² {d2:.1} > {CHI2_6_999} (χ² 6 dof, 99.9%) under the estimated noise (robot {:.3}°, detector {:.3}°, {:.2} mm per axis)",
                        noise.rot_robot.sqrt().to_degrees(),
                        noise.rot_detector.sqrt().to_degrees(),
                        noise.trans.sqrt() * 1e3
                    )
                }),
            }
        })
        .collect();
    let used_res: Vec<&PairResidual> = residuals.iter().filter(|r| r.used).collect();
    let k = used_res.len().max(1) as f64;
    let rotation_rms_deg = (used_res.iter().map(|r| r.rotation_deg.powi(2)).sum::<f64>() / k).sqrt();
    let translation_rms_m = (used_res.iter().map(|r| r.translation_m.powi(2)).sum::<f64>() / k).sqrt();

    let covariance = refine::covariance(&select(&obs, &used), &x, &z, &noise);
    let uncertainty = covariance.as_ref().ok().map(|c| {
        let mut cov = [[0.0; 6]; 6];
        for (a, row) in cov.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = c[a * 12 + b];
            }
        }
        let sd = |i: usize| cov[i][i].max(0.0).sqrt();
        Uncertainty {
            rotation_std_deg: [sd(0).to_degrees(), sd(1).to_degrees(), sd(2).to_degrees()],
            translation_std_m: [sd(3), sd(4), sd(5)],
            covariance: cov,
        }
    });
    let free = covariance.err();
    let mut report =
        diagnostics::assess(setup, &motions, &residuals, uncertainty.as_ref(), free.as_ref(), options.prior.is_some());
    report.diagnostics.noise_robot_rotation_deg = noise.rot_robot.sqrt().to_degrees();
    report.diagnostics.noise_detector_rotation_deg = noise.rot_detector.sqrt().to_degrees();
    report.diagnostics.noise_translation_m = noise.trans.sqrt();
    if let Some(refusal) = report.refusal {
        return Err(HandEyeError::Degenerate(refusal));
    }
    Ok(Calibration {
        setup,
        method: options.method,
        X: x,
        Z: z,
        residuals,
        rotation_rms_deg,
        translation_rms_m,
        uncertainty,
        warnings: report.warnings,
        hints: report.hints,
        diagnostics: report.diagnostics,
    })
}

/// Angle between two rotations, degrees, and distance between translations, metres.
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (a.rotation.angle_to(&b.rotation).to_degrees(), (a.translation.vector - b.translation.vector).norm())
}
