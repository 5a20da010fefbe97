//! Diagnostics a user can act on: degeneracy, noise, outliers, and what to add.

use nalgebra::{Vector3, Vector6};

use crate::baseline::Motion;
use crate::linalg::{Rows, singular_values, smallest_right_vectors};
use crate::refine::{MIN_ROT_SIGMA, MIN_TRANS_SIGMA, Scales};
use crate::{PairResidual, Setup, Uncertainty};

/// Motions smaller than this carry no usable axis.
const MIN_AXIS_ANGLE_DEG: f64 = 1.0;
/// Normalised axis singular value below which the axes count as nearly parallel.
const PARALLEL_AXES: f64 = 0.1;
/// A direction counts as undetermined when its standard deviation is this
/// many times the best-determined one's (noise alone scales all alike)...
const UNOBSERVABLE_RATIO: f64 = 100.0;
/// ...and large in absolute terms.
const UNOBSERVABLE_TRANSLATION_M: f64 = 0.01;
const UNOBSERVABLE_ROTATION_DEG: f64 = 1.0;
/// Uncertainty worth a warning even when well conditioned.
const LARGE_TRANSLATION_M: f64 = 0.005;
const LARGE_ROTATION_DEG: f64 = 0.5;

/// The numbers behind the warnings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    /// Pairs given.
    pub pairs: usize,
    /// Pairs the method used.
    pub used: usize,
    /// Pairs flagged as outliers.
    pub outliers: usize,
    /// Relative motions considered (every two pairs).
    pub motions: usize,
    /// Median rotation angle of the motions, degrees.
    pub median_motion_deg: f64,
    /// Largest rotation angle of the motions, degrees.
    pub max_motion_deg: f64,
    /// Singular values of the matrix of unit motion axes, over sqrt(count):
    /// 1/sqrt(3) each for axes spread over the sphere, the smallest near 0
    /// when the axes are (nearly) parallel or coplanar.
    pub axis_singular_values: [f64; 3],
    /// The estimated robot-side rotation noise per axis, degrees.
    pub noise_robot_rotation_deg: f64,
    /// The estimated detector-side rotation noise per axis, degrees.
    pub noise_detector_rotation_deg: f64,
    /// The estimated translation noise per axis, metres.
    pub noise_translation_m: f64,
}

pub(crate) struct Assessment {
    pub warnings: Vec<String>,
    pub hints: Vec<String>,
    pub diagnostics: Diagnostics,
    pub refusal: Option<String>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Per-axis noise scales from the median residual norms (robust to outliers).
pub(crate) fn robust_scales(res: &[Vector6<f64>]) -> Scales {
    const MAXWELL_MEDIAN: f64 = 1.5382;
    let r = median(res.iter().map(|r| r.fixed_rows::<3>(0).norm()).collect());
    let t = median(res.iter().map(|r| r.fixed_rows::<3>(3).norm()).collect());
    Scales { rot: (r / MAXWELL_MEDIAN).max(MIN_ROT_SIGMA), trans: (t / MAXWELL_MEDIAN).max(MIN_TRANS_SIGMA) }
}

fn axis_name(v: &Vector3<f64>) -> String {
    // Show the axis with its largest component positive: ±v are the same axis.
    let v = if v[v.iamax()] < 0.0 { -*v } else { *v };
    let named = [("x", Vector3::x()), ("y", Vector3::y()), ("z", Vector3::z())]
        .into_iter()
        .find(|(_, e)| v.dot(e).abs() > 0.95)
        .map(|(n, _)| format!(" (its {n} axis)"))
        .unwrap_or_default();
    format!("({:.2}, {:.2}, {:.2}){named}", v.x, v.y, v.z)
}

pub(crate) fn assess(
    setup: Setup,
    motions: &[Motion],
    residuals: &[PairResidual],
    uncertainty: Option<&Uncertainty>,
    free: Option<&[f64; 12]>,
    has_prior: bool,
) -> Assessment {
    let mut warnings = Vec::new();
    let mut hints = Vec::new();
    let mut refusal = None;
    let frame = setup.parent();
    let n = residuals.len();
    let angles: Vec<f64> = motions.iter().map(|m| m.a.rotation.angle().to_degrees()).collect();
    let mut axes = Rows::new(3);
    for m in motions {
        if m.a.rotation.angle().to_degrees() > MIN_AXIS_ANGLE_DEG
            && let Some(axis) = m.a.rotation.axis()
        {
            axes.push(&[axis.x, axis.y, axis.z]);
        }
    }
    let count = axes.nrows();
    let mut sv = [0.0; 3];
    let mut weakest = None;
    if count > 0 {
        if let Some(s) = singular_values(&axes) {
            for (k, v) in s.iter().take(3).enumerate() {
                sv[k] = v / (count as f64).sqrt();
            }
        }
        weakest = smallest_right_vectors(&axes, 1).map(|v| Vector3::new(v[0][0], v[0][1], v[0][2]));
    }
    let outliers = residuals.iter().filter(|r| r.outlier).count();
    let used = residuals.iter().filter(|r| r.used).count();
    let diagnostics = Diagnostics {
        pairs: n,
        used,
        outliers,
        motions: motions.len(),
        median_motion_deg: median(angles.clone()),
        max_motion_deg: angles.iter().copied().fold(0.0, f64::max),
        axis_singular_values: sv,
        ..Diagnostics::default()
    };

    if n < 10 {
        warnings.push(format!("only {n} pose pairs: 10 or more give a trustworthy answer and let outliers be found"));
    }
    if diagnostics.max_motion_deg < 5.0 {
        warnings.push(format!(
            "rotations too small: the largest rotation between two poses is {:.2}°; noise dominates below about 10°",
            diagnostics.max_motion_deg
        ));
    } else if diagnostics.median_motion_deg < 10.0 {
        warnings.push(format!(
            "small rotations: the median rotation between two poses is {:.1}°; 30° or more constrains the answer much better",
            diagnostics.median_motion_deg
        ));
    }
    if sv[1] < PARALLEL_AXES {
        warnings.push(format!(
            "rotation axes nearly parallel (second axis singular value {:.3}, smallest {:.3}): planar-like motion leaves the translation along the common axis unobservable",
            sv[1], sv[2]
        ));
    }
    if outliers > 0 {
        let ids: Vec<&str> = residuals.iter().filter(|r| r.outlier).map(|r| r.id.as_str()).collect();
        warnings.push(format!("{outliers} pair(s) flagged as outliers: {}", ids.join(", ")));
    }
    match uncertainty {
        None => {
            // The free direction of [ξ_X; ξ_Z]: name X's part of it.
            let what = free.map_or_else(String::new, |f| {
                let (w, t) = (Vector3::new(f[0], f[1], f[2]), Vector3::new(f[3], f[4], f[5]));
                if t.norm() >= w.norm() {
                    format!(": translation along {} in the {frame} frame", axis_name(&t.normalize()))
                } else {
                    format!(": rotation about {}", axis_name(&w.normalize()))
                }
            });
            let msg = format!("these poses do not determine the extrinsic{what} (singular information matrix)");
            if has_prior {
                warnings.push(format!("{msg}; the translation prior bounds it"));
            } else {
                refusal = Some(format!(
                    "{msg}; add poses rotating about another axis, or give a translation prior (--prior-translation, --prior-radius)"
                ));
            }
        }
        Some(u) => {
            // Worst- and best-determined directions: eigen-decompositions of the covariance blocks.
            let block = |o: usize| nalgebra::Matrix3::from_fn(|a, b| u.covariance[o + a][o + b]).symmetric_eigen();
            let (rot, trans) = (block(0), block(3));
            let spread = |e: &nalgebra::SymmetricEigen<f64, nalgebra::U3>| {
                let (imax, max) = e
                    .eigenvalues
                    .iter()
                    .enumerate()
                    .fold((0, f64::MIN), |m, (i, v)| if *v > m.1 { (i, *v) } else { m });
                let min = e.eigenvalues.iter().copied().fold(f64::MAX, f64::min);
                (max.max(0.0).sqrt(), min.max(0.0).sqrt(), e.eigenvectors.column(imax).into_owned())
            };
            let (t_max, t_min, t_dir) = spread(&trans);
            let (r_max, r_min, r_dir) = spread(&rot);
            let (r_max, r_min) = (r_max.to_degrees(), r_min.to_degrees());
            let mut undetermined = Vec::new();
            if t_max > UNOBSERVABLE_TRANSLATION_M && t_max > UNOBSERVABLE_RATIO * t_min {
                undetermined.push(format!(
                    "translation along {} in the {frame} frame (standard deviation {:.1} mm against {:.2} mm in the best direction)",
                    axis_name(&t_dir),
                    t_max * 1e3,
                    t_min * 1e3
                ));
            }
            if r_max > UNOBSERVABLE_ROTATION_DEG && r_max > UNOBSERVABLE_RATIO * r_min {
                undetermined.push(format!(
                    "rotation about {} (standard deviation {r_max:.2}° against {r_min:.3}°)",
                    axis_name(&r_dir)
                ));
            }
            if !undetermined.is_empty() {
                let msg = format!("these poses do not determine the {}", undetermined.join(" or the "));
                if has_prior {
                    warnings.push(format!("{msg}; the translation prior bounds it"));
                } else {
                    refusal = Some(format!(
                        "{msg}; add poses rotating about another axis, or give a translation prior (--prior-translation, --prior-radius)"
                    ));
                }
            } else if t_max > LARGE_TRANSLATION_M || r_max > LARGE_ROTATION_DEG {
                warnings.push(format!(
                    "the result is uncertain: up to {:.1} mm and {r_max:.2}° (one standard deviation); more poses or less noisy detections would tighten it",
                    t_max * 1e3
                ));
            }
        }
    }
    if count == 0 {
        hints.push("add poses that rotate the gripper by 30° or more about at least two different axes".into());
    } else if let Some(w) = weakest
        && (sv[2] < 0.3 || n < 10)
    {
        let more = 10usize.saturating_sub(n).max(3);
        hints.push(format!(
            "add {more} or more poses that rotate the gripper by 30° or more about {} in the {} frame: the motions so far excite it least",
            axis_name(&w),
            match setup {
                Setup::EyeInHand => "gripper",
                Setup::EyeToHand => "base",
            }
        ));
    }
    Assessment { warnings, hints, diagnostics, refusal }
}
