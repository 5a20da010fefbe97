//! [`calibrate_images`]: hand-eye from detected target points, initialised by a pose-pair solve.

use nalgebra::Isometry3;
use reachline_camera::Camera;
use reachline_frames::Transform;

use crate::board::Board;
use crate::reprojection::{self, CHI2_2_999, PixelNoise, ViewObs};
use crate::views::{self, Prepared, SkippedView, View};
use crate::{Calibration, HandEyeError, Options, PosePair, Progress, Setup, Uncertainty, calibrate};

/// The robot's pose noise, per axis, when its poses are freed in the solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotNoise {
    /// Rotation, degrees.
    pub rotation_deg: f64,
    /// Translation, metres.
    pub translation_m: f64,
}

/// How the solve treats the robot's measured poses.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RobotPoses {
    /// Every view's robot pose is an unknown too, held near its measurement by the robot's
    /// noise, estimated from the data (Helmert's variance components, from the pose-pair solve's
    /// noise). The default: robot noise is in every real dataset.
    #[default]
    FreeEstimated,
    /// As [`FreeEstimated`](Self::FreeEstimated), with the noise given (from the arm's accuracy).
    Free(RobotNoise),
    /// Held as measured: right only when the robot's error is far below the pixels'. Its error
    /// then shows as coherent pixel error per view, so views are not chi-square tested, only
    /// their points.
    AsMeasured,
}

/// Options of an image-based calibration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImageOptions {
    /// The pose-pair solve that initialises it (on the PnP poses).
    pub pairs: Options,
    /// How the robot's poses enter the solve.
    pub robot: RobotPoses,
}

/// One point's reprojection error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResidual {
    /// The point's id on the board.
    pub point: u32,
    /// Where it was detected, pixels.
    pub u: f64,
    /// Where it was detected, pixels.
    pub v: f64,
    /// Projected minus detected, pixels.
    pub du: f64,
    /// Projected minus detected, pixels.
    pub dv: f64,
    /// True when the point failed the chi-square test (and was left out).
    pub outlier: bool,
}

/// One view's reprojection errors against the solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewResidual {
    /// The view's id.
    pub id: String,
    /// RMS over its points (inliers), pixels.
    pub rms_px: f64,
    /// Largest point error, pixels.
    pub max_px: f64,
    /// `X_CT` from PnP on this view alone (what a pose-pair method sees).
    pub pnp_X_CT: Isometry3<f64>,
    /// PnP's RMS reprojection error, pixels.
    pub pnp_rms_px: f64,
    /// Every point.
    pub points: Vec<PointResidual>,
    /// True when the view failed the chi-square test (and was left out).
    pub outlier: bool,
    /// True when the solve used it.
    pub used: bool,
    /// The rule that flagged it, with the numbers.
    pub rule: Option<String>,
}

/// An image-based calibration.
#[derive(Debug, Clone)]
pub struct ImageCalibration {
    /// The setup solved.
    pub setup: Setup,
    /// The extrinsic: `X_GC` (eye-in-hand) or `X_BC` (eye-to-hand).
    pub X: Isometry3<f64>,
    /// The target's pose: `X_BT` (eye-in-hand) or `X_GT` (eye-to-hand).
    pub Z: Isometry3<f64>,
    /// The pixel noise estimated from the residuals (per axis), pixels.
    pub pixel_sigma_px: f64,
    /// The robot's noise the solve used (estimated, or as given), `None` with its poses held.
    pub robot_noise: Option<RobotNoise>,
    /// Rounds of re-estimating the noise and the outliers the solve took.
    pub rounds: usize,
    /// RMS reprojection error over the used views' inlying points, pixels.
    pub rms_px: f64,
    /// Per view, in input order (skipped views are not here).
    pub views: Vec<ViewResidual>,
    /// Views left out before the solve, with why.
    pub skipped: Vec<SkippedView>,
    /// X's uncertainty under the estimated pixel noise (and the robot's, when freed).
    pub uncertainty: Option<Uncertainty>,
    /// The pose-pair solve on the PnP poses it started from, with its diagnostics.
    pub initial: Calibration,
    /// Things a user should know before trusting the result (the initial solve's, and this one's).
    pub warnings: Vec<String>,
    /// What more data would help.
    pub hints: Vec<String>,
}

/// The estimated robot noise is floored here (1 µrad, 1 µm): a prior of zero would make the
/// robot-pose blocks singular.
const MIN_ROBOT_ROT_RAD: f64 = 1e-6;
const MIN_ROBOT_TRANS_M: f64 = 1e-6;

/// Rounds of re-estimating the noise and the outliers (the pixel noise starts at 1 px)...
const ROUNDS: usize = 30;
/// ...until the outliers stay and the pixel noise moves by less than this share.
const SIGMA_SETTLED: f64 = 0.02;

/// Calibrates from the target points seen in each view.
///
/// Every view is checked ([`views::MIN_POINTS`], spread, obliquity); the ones that pass get a
/// PnP pose, the pose-pair solve ([`calibrate`] with `options.pairs`) starts the answer and
/// brings its refusals (too few views, rotations about one axis), and the reprojection bundle
/// adjustment finishes it.
pub fn calibrate_images(
    views: &[View],
    board: &Board,
    camera: &Camera,
    setup: Setup,
    options: &ImageOptions,
    progress: &mut dyn Progress,
) -> Result<ImageCalibration, HandEyeError> {
    if let RobotPoses::Free(r) = options.robot
        && !(r.rotation_deg.is_finite() && r.rotation_deg > 0.0 && r.translation_m.is_finite() && r.translation_m > 0.0)
    {
        return Err(HandEyeError::Degenerate(format!(
            "robot noise {}° / {} m: both must be positive numbers",
            r.rotation_deg, r.translation_m
        )));
    }
    let mut prepared: Vec<Prepared> = Vec::with_capacity(views.len());
    let mut skipped = Vec::new();
    for (i, v) in views.iter().enumerate() {
        match views::prepare(i, v, board, camera) {
            Ok(p) => prepared.push(p),
            Err(reason) => skipped.push(SkippedView { id: v.id.clone(), reason }),
        }
    }
    if prepared.len() < 3 {
        let why: Vec<String> = skipped.iter().take(5).map(|s| format!("{}: {}", s.id, s.reason)).collect();
        return Err(HandEyeError::Degenerate(format!(
            "{} of {} views are usable; hand-eye calibration needs at least 3 (10 or more with well spread rotations is better){}",
            prepared.len(),
            views.len(),
            if why.is_empty() { String::new() } else { format!("; left out: {}", why.join("; ")) }
        )));
    }
    let pairs: Vec<PosePair> = prepared
        .iter()
        .map(|p| PosePair {
            id: views[p.index].id.clone(),
            X_BG: views[p.index].X_BG,
            X_CT: Transform::from_isometry(p.X_CT),
        })
        .collect();
    let initial = calibrate(&pairs, setup, &options.pairs, progress)?;

    let mut obs: Vec<ViewObs> = prepared
        .iter()
        .zip(&pairs)
        .map(|(p, pair)| {
            let o = setup.obs(pair);
            ViewObs {
                a: o.a,
                robot_noise_right: o.robot_noise_right,
                board: p.board.clone(),
                px: p.px.clone(),
                weight: vec![1.0; p.px.len()],
            }
        })
        .collect();
    let robot = match options.robot {
        RobotPoses::AsMeasured => None,
        RobotPoses::Free(r) => Some((r.rotation_deg.to_radians(), r.translation_m)),
        RobotPoses::FreeEstimated => {
            // Start loose, at the pose-pair solve's larger rotation noise and its whole translation
            // noise: the estimate shrinks from above in a few rounds, but from a prior too tight
            // the robot rows have no redundancy to grow it from.
            let d = &initial.diagnostics;
            let rot = d.noise_robot_rotation_deg.max(d.noise_detector_rotation_deg).to_radians();
            Some((rot.max(MIN_ROBOT_ROT_RAD), d.noise_translation_m.max(MIN_ROBOT_TRANS_M)))
        }
    };
    let mut used: Vec<bool> = initial.residuals.iter().map(|r| r.used).collect();
    let (mut x, mut z) = (initial.X, initial.Z);
    let mut noise = PixelNoise { sigma_px: 1.0, robot };
    let mut a_all: Vec<Isometry3<f64>> = obs.iter().map(|o| o.a).collect();
    let solve_failed = |e: String| HandEyeError::SolverFailed("reprojection", e);
    progress.start("reprojection bundle adjustment", ROUNDS as u64);
    let mut rounds = 0;
    for _ in 0..ROUNDS {
        rounds += 1;
        let chosen: Vec<ViewObs> = obs.iter().zip(&used).filter(|(_, u)| **u).map(|(o, _)| o.clone()).collect();
        if chosen.len() < 3 {
            progress.finish();
            return Err(HandEyeError::Degenerate(format!(
                "only {} of {} views agree with each other; check that the poses and detections belong together",
                chosen.len(),
                obs.len()
            )));
        }
        let s = reprojection::adjust(camera, &chosen, x, z, &noise).map_err(solve_failed)?;
        (x, z) = (s.x, s.z);
        let mut k = 0;
        for (i, u) in used.iter().enumerate() {
            if *u {
                a_all[i] = s.a[k];
                k += 1;
            }
        }
        // The noise from the inlying points of the used views.
        let errors: Vec<Option<Vec<[f64; 2]>>> =
            obs.iter().zip(&a_all).map(|(o, a)| reprojection::point_errors(camera, o, a, &x, &z)).collect();
        let mut comps: Vec<f64> = Vec::new();
        for ((o, e), u) in obs.iter().zip(&errors).zip(&used) {
            if let (true, Some(e)) = (*u, e) {
                for (w, d) in o.weight.iter().zip(e) {
                    if *w > 0.0 {
                        comps.extend(d);
                    }
                }
            }
        }
        // The RMS of the inlying errors, before the robust sigma sorts them.
        let rms = (comps.iter().map(|c| c * c).sum::<f64>() / comps.len().max(1) as f64).sqrt();
        let sigma = reprojection::robust_sigma(&mut comps);
        // A view's χ² is tested against the inliers' RMS where it exceeds the robust sigma: a
        // detector's errors have heavier tails than a Gaussian's (a few corners of a small or
        // oblique tag), and against the tighter sigma good views fail one by one.
        let sigma_views = sigma.max(rms);
        let mut settled = (sigma / noise.sigma_px - 1.0).abs() < SIGMA_SETTLED;
        if matches!(options.robot, RobotPoses::FreeEstimated)
            && let Some((sr, st)) = reprojection::robot_noise(camera, &chosen, &s, &noise)
        {
            let (r0, t0) = noise.robot.unwrap_or((sr, st));
            settled &= (sr / r0 - 1.0).abs() < SIGMA_SETTLED && (st / t0 - 1.0).abs() < SIGMA_SETTLED;
            noise.robot = Some((sr.max(MIN_ROBOT_ROT_RAD), st.max(MIN_ROBOT_TRANS_M)));
        }
        noise.sigma_px = sigma;
        // Re-weigh every point and re-test every view, the ones left out too.
        let mut next = used.clone();
        for ((o, e), u) in obs.iter_mut().zip(&errors).zip(next.iter_mut()) {
            let Some(e) = e else {
                *u = false;
                continue;
            };
            let mut inlying = 0;
            let mut chi2 = 0.0;
            for (w, d) in o.weight.iter_mut().zip(e) {
                let d2 = d[0] * d[0] + d[1] * d[1];
                let e2 = d2 / (noise.sigma_px * noise.sigma_px);
                if e2 > CHI2_2_999 {
                    *w = 0.0;
                } else {
                    *w = reprojection::huber(e2.sqrt());
                    inlying += 1;
                    chi2 += d2 / (sigma_views * sigma_views);
                }
            }
            let consistent = robot.is_none() || chi2 <= reprojection::chi2_999(2 * inlying);
            *u = 2 * inlying >= o.px.len() && inlying >= views::MIN_POINTS && consistent;
        }
        progress.advance(1);
        if next == used && settled {
            break;
        }
        used = next;
    }
    progress.finish();

    let chosen: Vec<ViewObs> = obs.iter().zip(&used).filter(|(_, u)| **u).map(|(o, _)| o.clone()).collect();
    let chosen_a: Vec<Isometry3<f64>> = a_all.iter().zip(&used).filter(|(_, u)| **u).map(|(a, _)| *a).collect();
    let adjusted = reprojection::Adjusted { x, z, a: chosen_a };
    let uncertainty = reprojection::uncertainty(camera, &chosen, &adjusted, &noise);

    let mut residuals = Vec::with_capacity(obs.len());
    let (mut sum2, mut count) = (0.0, 0usize);
    for (((o, a), p), &u) in obs.iter().zip(&a_all).zip(&prepared).zip(&used) {
        let errors = reprojection::point_errors(camera, o, a, &x, &z).unwrap_or_default();
        let points: Vec<crate::images::PointResidual> = errors
            .iter()
            .zip(&p.board)
            .zip(&o.weight)
            .enumerate()
            .map(|(j, ((d, _), w))| PointResidual {
                point: views[p.index].corners[j].point,
                u: p.px[j].u,
                v: p.px[j].v,
                du: d[0],
                dv: d[1],
                outlier: *w == 0.0,
            })
            .collect();
        let inl: Vec<f64> = points.iter().filter(|q| !q.outlier).map(|q| q.du * q.du + q.dv * q.dv).collect();
        let rms_px = (inl.iter().sum::<f64>() / inl.len().max(1) as f64).sqrt();
        let max_px = points.iter().map(|q| q.du.hypot(q.dv)).fold(0.0, f64::max);
        if u {
            sum2 += inl.iter().sum::<f64>();
            count += inl.len();
        }
        let outlier = !u;
        residuals.push(ViewResidual {
            id: views[p.index].id.clone(),
            rms_px,
            max_px,
            pnp_X_CT: p.X_CT,
            pnp_rms_px: p.pnp_rms_px,
            outlier,
            used: u,
            rule: outlier.then(|| {
                format!(
                    "{} of {} points within χ²(2) 99.9% of the pixel noise ({:.3} px); a view needs half and χ² of its inliers within 99.9%",
                    points.iter().filter(|q| !q.outlier).count(),
                    points.len(),
                    noise.sigma_px
                )
            }),
            points,
        });
    }
    let rms_px = (sum2 / count.max(1) as f64).sqrt();
    let mut warnings = initial.warnings.clone();
    let hints = initial.hints.clone();
    let dropped = residuals.iter().filter(|r| r.outlier).count();
    if dropped > 0 {
        warnings.push(format!("{dropped} of {} views left out as outliers (see their rule)", residuals.len()));
    }
    if !skipped.is_empty() {
        warnings.push(format!("{} views skipped before the solve (see skipped)", skipped.len()));
    }
    if noise.sigma_px > 1.0 {
        warnings.push(format!(
            "the pixel noise is {:.2} px: more than a sub-pixel detector leaves; check the camera's intrinsics and the target file",
            noise.sigma_px
        ));
    }
    if uncertainty.is_none() {
        warnings.push("the image points leave a direction of X undetermined: no covariance".into());
    }
    Ok(ImageCalibration {
        setup,
        X: x,
        Z: z,
        pixel_sigma_px: noise.sigma_px,
        robot_noise: noise.robot.map(|(r, t)| RobotNoise { rotation_deg: r.to_degrees(), translation_m: t }),
        rounds,
        rms_px,
        views: residuals,
        skipped,
        uncertainty,
        initial,
        warnings,
        hints,
    })
}
