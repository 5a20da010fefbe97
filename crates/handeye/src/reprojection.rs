//! Hand-eye from image points: bundle adjustment of the reprojection error.
//!
//! A pose-pair method scores each view by the target pose PnP gives it, as if that pose's error
//! were the same in every direction. It is not: depth along the optical axis is far noisier than
//! the lateral position, and the rotation about the view axis better fixed than the tilt. Here
//! every detected point is a measurement of its own, `u_ij = π(X_CT_i · p_j) + ε`, with
//! `X_CT_i = (A_i X)⁻¹ Z` for both setups (`A_i = X_BG_i` eye-in-hand, `X_BG_i⁻¹` eye-to-hand),
//! so the error shape of every pose comes from the camera model itself.
//!
//! Unknowns: X and Z (12), and optionally every view's true robot pose (6 more per view, held
//! near its measurement by the robot's noise, as [`crate::bundle`] does for pose pairs). The
//! normal equations are solved per view by the Schur complement, as there. Point residuals are
//! whitened by the pixel noise (estimated robustly from the residuals themselves) and weighted by
//! a Huber loss; a point or a view that fails a chi-square test is left out and reported.

use nalgebra::{DMatrix, DVector, Isometry3, Point3, SMatrix, SVector, Vector6};
use reachline_camera::{Camera, Pixel};

use crate::model::{perturb, vec6};
use crate::pnp;
use crate::solve::Uncertainty;

type M12 = SMatrix<f64, 12, 12>;
type M6 = SMatrix<f64, 6, 6>;
type M6x12 = SMatrix<f64, 6, 12>;
type R12 = SVector<f64, 12>;

/// The Huber loss's knee, in whitened pixel-residual norm (noise standard deviations).
pub const HUBER_SIGMAS: f64 = 2.0;
/// χ²(2) at 99.9%: a point whose whitened residual exceeds it is an outlier.
pub const CHI2_2_999: f64 = 13.816;

/// One view as the solve sees it.
#[derive(Debug, Clone)]
pub(crate) struct ViewObs {
    /// The measured `A_i`.
    pub a: Isometry3<f64>,
    /// As [`crate::model::Obs::robot_noise_right`].
    pub robot_noise_right: bool,
    pub board: Vec<Point3<f64>>,
    pub px: Vec<Pixel>,
    /// Per point: the Huber weight, 0 for a point left out.
    pub weight: Vec<f64>,
}

/// The noise model: pixel noise, and the robot's when its poses are free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PixelNoise {
    pub sigma_px: f64,
    /// `(rotation rad, translation m)` per axis, `None` with the robot poses held as measured.
    pub robot: Option<(f64, f64)>,
}

/// `X_CT` of a view at true robot pose `a`.
pub(crate) fn camera_pose(a: &Isometry3<f64>, x: &Isometry3<f64>, z: &Isometry3<f64>) -> Isometry3<f64> {
    (a * x).inverse() * z
}

/// View i's whitened residual vector: `2n` point rows, then 6 robot rows when its pose is free;
/// `None` when a point leaves the lens model.
fn residual(
    camera: &Camera,
    v: &ViewObs,
    a: &Isometry3<f64>,
    x: &Isometry3<f64>,
    z: &Isometry3<f64>,
    noise: &PixelNoise,
) -> Option<DVector<f64>> {
    let n = v.board.len();
    let mut r = DVector::zeros(2 * n + if noise.robot.is_some() { 6 } else { 0 });
    let X_CT = camera_pose(a, x, z);
    for (j, (p, m)) in v.board.iter().zip(&v.px).enumerate() {
        let q = pnp::project(camera, &X_CT, p)?;
        let w = v.weight[j].sqrt() / noise.sigma_px;
        r[2 * j] = (q.u - m.u) * w;
        r[2 * j + 1] = (q.v - m.v) * w;
    }
    if let Some((sr, st)) = noise.robot {
        let d = vec6(&if v.robot_noise_right { a.inverse() * v.a } else { v.a * a.inverse() });
        for k in 0..6 {
            r[2 * n + k] = d[k] / if k < 3 { sr } else { st };
        }
    }
    Some(r)
}

fn cost(
    camera: &Camera,
    views: &[ViewObs],
    a: &[Isometry3<f64>],
    x: &Isometry3<f64>,
    z: &Isometry3<f64>,
    noise: &PixelNoise,
) -> Option<f64> {
    views.iter().zip(a).try_fold(0.0, |c, (v, a)| Some(c + residual(camera, v, a, x, z, noise)?.norm_squared()))
}

/// One view's blocks of the normal equations (the robot's only when its pose is free).
struct Blocks {
    aa: M6,
    ac: M6x12,
    cc: M12,
    ga: Vector6<f64>,
    gc: R12,
    /// The robot rows alone: their Jacobian in the robot pose, and their whitened residual.
    prior_j: M6,
    prior_r: Vector6<f64>,
}

fn blocks(
    camera: &Camera,
    v: &ViewObs,
    a: &Isometry3<f64>,
    x: &Isometry3<f64>,
    z: &Isometry3<f64>,
    noise: &PixelNoise,
) -> Option<Blocks> {
    const H: f64 = 1e-7;
    let r0 = residual(camera, v, a, x, z, noise)?;
    let m = r0.len();
    let mut jc = DMatrix::<f64>::zeros(m, 12);
    let mut ja = DMatrix::<f64>::zeros(m, 6);
    let mut d = [0.0; 6];
    for p in 0..6 {
        d[p] = H;
        jc.set_column(p, &((residual(camera, v, a, &perturb(x, &d), z, noise)? - &r0) / H));
        jc.set_column(6 + p, &((residual(camera, v, a, x, &perturb(z, &d), noise)? - &r0) / H));
        if noise.robot.is_some() {
            ja.set_column(p, &((residual(camera, v, &perturb(a, &d), x, z, noise)? - &r0) / H));
        }
        d[p] = 0.0;
    }
    let (jat, jct) = (ja.transpose(), jc.transpose());
    let (mut prior_j, mut prior_r) = (M6::zeros(), Vector6::zeros());
    if noise.robot.is_some() {
        let n = m - 6;
        prior_j = M6::from_fn(|i, k| ja[(n + i, k)]);
        prior_r = Vector6::from_fn(|i, _| r0[n + i]);
    }
    Some(Blocks {
        prior_j,
        prior_r,
        aa: M6::from_iterator((&jat * &ja).iter().copied()),
        ac: M6x12::from_iterator((&jat * &jc).iter().copied()),
        cc: M12::from_iterator((&jct * &jc).iter().copied()),
        ga: Vector6::from_iterator((&jat * &r0).iter().copied()),
        gc: R12::from_iterator((&jct * &r0).iter().copied()),
    })
}

fn damp<const N: usize>(m: &SMatrix<f64, N, N>, lambda: f64) -> SMatrix<f64, N, N> {
    let mut out = *m;
    for k in 0..N {
        out[(k, k)] += lambda * m[(k, k)].max(1e-9);
    }
    out
}

/// The solved unknowns.
#[derive(Debug, Clone)]
pub(crate) struct Adjusted {
    pub x: Isometry3<f64>,
    pub z: Isometry3<f64>,
    /// Every view's robot pose (as measured when not free).
    pub a: Vec<Isometry3<f64>>,
}

/// Levenberg-Marquardt on X, Z (and the robot poses when free) at fixed noise and weights.
pub(crate) fn adjust(
    camera: &Camera,
    views: &[ViewObs],
    x: Isometry3<f64>,
    z: Isometry3<f64>,
    noise: &PixelNoise,
) -> Result<Adjusted, String> {
    let free = noise.robot.is_some();
    let mut s = Adjusted { x, z, a: views.iter().map(|v| v.a).collect() };
    let mut c = cost(camera, views, &s.a, &s.x, &s.z, noise).ok_or("the start puts target points behind the camera")?;
    let mut lambda = 1e-4;
    for _ in 0..100 {
        let b: Vec<Blocks> = views
            .iter()
            .zip(&s.a)
            .map(|(v, a)| blocks(camera, v, a, &s.x, &s.z, noise))
            .collect::<Option<_>>()
            .ok_or("a target point left the lens model")?;
        let mut improved = false;
        for _ in 0..20 {
            let mut schur = M12::zeros();
            let mut g = R12::zeros();
            let mut inv = Vec::with_capacity(b.len());
            let mut ok = true;
            for bl in &b {
                schur += bl.cc;
                g += bl.gc;
                if free {
                    let Some(aa_inv) = damp(&bl.aa, lambda).try_inverse() else {
                        ok = false;
                        break;
                    };
                    schur -= bl.ac.transpose() * aa_inv * bl.ac;
                    g -= bl.ac.transpose() * aa_inv * bl.ga;
                    inv.push(aa_inv);
                }
            }
            let step = if ok { damp(&schur, lambda).cholesky().map(|ch| -ch.solve(&g)) } else { None };
            let Some(dc) = step else {
                lambda *= 10.0;
                continue;
            };
            let xn = perturb(&s.x, &dc.as_slice()[..6]);
            let zn = perturb(&s.z, &dc.as_slice()[6..]);
            let an: Vec<Isometry3<f64>> = if free {
                s.a.iter()
                    .zip(&b)
                    .zip(&inv)
                    .map(|((a, bl), aa_inv)| perturb(a, (-(aa_inv * (bl.ga + bl.ac * dc))).as_slice()))
                    .collect()
            } else {
                s.a.clone()
            };
            match cost(camera, views, &an, &xn, &zn, noise) {
                Some(cn) if cn < c => {
                    let rel = (c - cn) / c.max(1e-300);
                    (s, c) = (Adjusted { x: xn, z: zn, a: an }, cn);
                    lambda = (lambda / 10.0).max(1e-12);
                    improved = rel >= 1e-12 && dc.norm_squared() >= 1e-24;
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !improved {
            break;
        }
    }
    Ok(s)
}

/// The covariance of X (`[ω; t]`, as [`Uncertainty`]) with Z and the robot poses marginalised
/// out, or `None` when the information matrix is singular.
pub(crate) fn uncertainty(camera: &Camera, views: &[ViewObs], s: &Adjusted, noise: &PixelNoise) -> Option<Uncertainty> {
    let mut info = M12::zeros();
    for (v, a) in views.iter().zip(&s.a) {
        let bl = blocks(camera, v, a, &s.x, &s.z, noise)?;
        info += bl.cc;
        if noise.robot.is_some() {
            info -= bl.ac.transpose() * bl.aa.try_inverse()? * bl.ac;
        }
    }
    let info = 0.5 * (info + info.transpose());
    let full = info.cholesky()?.inverse();
    let mut covariance = [[0.0; 6]; 6];
    for (i, row) in covariance.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            *c = full[(i, j)];
        }
    }
    let sd = |i: usize| covariance[i][i].max(0.0).sqrt();
    Some(Uncertainty {
        rotation_std_deg: [sd(0).to_degrees(), sd(1).to_degrees(), sd(2).to_degrees()],
        translation_std_m: [sd(3), sd(4), sd(5)],
        covariance,
    })
}

/// The robot's noise re-estimated from the solution (Helmert's variance components): each
/// group's whitened squared residual over its redundancy, the share of its rows the unknowns
/// did not absorb. Returns the new `(rotation rad, translation m)`, or `None` with the robot
/// poses held or a singular system.
pub(crate) fn robot_noise(camera: &Camera, views: &[ViewObs], s: &Adjusted, noise: &PixelNoise) -> Option<(f64, f64)> {
    let (sr, st) = noise.robot?;
    let b: Vec<Blocks> =
        views.iter().zip(&s.a).map(|(v, a)| blocks(camera, v, a, &s.x, &s.z, noise)).collect::<Option<_>>()?;
    let mut schur = M12::zeros();
    let mut inv = Vec::with_capacity(b.len());
    for bl in &b {
        let aa_inv = bl.aa.try_inverse()?;
        schur += bl.cc - bl.ac.transpose() * aa_inv * bl.ac;
        inv.push(aa_inv);
    }
    let s_inv = (0.5 * (schur + schur.transpose())).cholesky()?.inverse();
    let (mut used_r, mut used_t, mut v_r, mut v_t) = (0.0, 0.0, 0.0, 0.0);
    for (bl, aa_inv) in b.iter().zip(&inv) {
        // The robot pose's covariance with X and Z marginalised out.
        let k = aa_inv * bl.ac;
        let cov = aa_inv + k * s_inv * k.transpose();
        let rows = |lo: usize| {
            let j = bl.prior_j.fixed_rows::<3>(lo).into_owned();
            (cov * j.transpose() * j).trace()
        };
        used_r += rows(0);
        used_t += rows(3);
        v_r += bl.prior_r.fixed_rows::<3>(0).norm_squared();
        v_t += bl.prior_r.fixed_rows::<3>(3).norm_squared();
    }
    let n = 3.0 * b.len() as f64;
    // A group whose rows the unknowns absorb entirely has no redundancy left to estimate from.
    let (red_r, red_t) = ((n - used_r).max(1e-3 * n), (n - used_t).max(1e-3 * n));
    Some((sr * (v_r / red_r).sqrt(), st * (v_t / red_t).sqrt()))
}

/// Per point `[du, dv]` in pixels (unweighted) of view `v` at robot pose `a`.
pub(crate) fn point_errors(
    camera: &Camera,
    v: &ViewObs,
    a: &Isometry3<f64>,
    x: &Isometry3<f64>,
    z: &Isometry3<f64>,
) -> Option<Vec<[f64; 2]>> {
    let X_CT = camera_pose(a, x, z);
    v.board.iter().zip(&v.px).map(|(p, m)| pnp::project(camera, &X_CT, p).map(|q| [q.u - m.u, q.v - m.v])).collect()
}

/// The Huber weight of a whitened residual norm `e`.
pub(crate) fn huber(e: f64) -> f64 {
    if e <= HUBER_SIGMAS { 1.0 } else { HUBER_SIGMAS / e }
}

/// χ²(k) at 99.9%, Wilson-Hilferty (within 0.5% for k ≥ 4; exact tables below that).
pub(crate) fn chi2_999(k: usize) -> f64 {
    match k {
        0 => 0.0,
        1 => 10.828,
        2 => CHI2_2_999,
        3 => 16.266,
        _ => {
            let k = k as f64;
            let c = 2.0 / (9.0 * k);
            k * (1.0 - c + 3.0902 * c.sqrt()).powi(3)
        }
    }
}

/// The pixel noise's standard deviation from residual components: 1.4826 · median |r|.
pub(crate) fn robust_sigma(components: &mut [f64]) -> f64 {
    if components.is_empty() {
        return 1.0;
    }
    components.iter_mut().for_each(|c| *c = c.abs());
    components.sort_by(f64::total_cmp);
    let n = components.len();
    let med = if n % 2 == 1 { components[n / 2] } else { 0.5 * (components[n / 2 - 1] + components[n / 2]) };
    (1.4826 * med).max(1e-4)
}
