//! The target's pose in one image from its points: planar PnP.
//!
//! The pixels are undistorted through the camera model to normalised image coordinates; a
//! normalised DLT homography from the board plane gives the start (Zhang's decomposition), and
//! Levenberg-Marquardt on the pixel reprojection error finishes it. This is the pose the
//! pose-pair methods start from; the image-based solve only uses it to initialise.

use nalgebra::{DMatrix, Isometry3, Matrix3, Point3, Translation3, Vector3};
use reachline_camera::{Camera, Pixel};
use reachline_frames::{CameraOptical, Point};

use crate::model::perturb;
use crate::rotation::project_to_so3;

/// Projects `p_T` through `X_CT` and the camera: the pixel, `None` behind the camera or out of
/// the lens model's field of view.
pub(crate) fn project(camera: &Camera, X_CT: &Isometry3<f64>, p_T: &Point3<f64>) -> Option<Pixel> {
    let p_C = X_CT * p_T;
    camera.project(&Point::<CameraOptical>::from_nalgebra(p_C)).ok()
}

/// Normalised DLT homography `H` with `[x y 1]ᵀ ~ H [X Y 1]ᵀ`, from at least 4 correspondences.
fn homography(board: &[(f64, f64)], image: &[(f64, f64)]) -> Option<Matrix3<f64>> {
    // Hartley normalisation: centroid at 0, mean distance √2, on both sides.
    let norm = |pts: &[(f64, f64)]| {
        let n = pts.len() as f64;
        let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
        let d = pts.iter().map(|p| ((p.0 - mx).powi(2) + (p.1 - my).powi(2)).sqrt()).sum::<f64>() / n;
        let s = if d > 0.0 { std::f64::consts::SQRT_2 / d } else { 1.0 };
        Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
    };
    let (tb, ti) = (norm(board), norm(image));
    let mut a = DMatrix::<f64>::zeros(2 * board.len(), 9);
    for (k, (b, i)) in board.iter().zip(image).enumerate() {
        let pb = tb * Vector3::new(b.0, b.1, 1.0);
        let pi = ti * Vector3::new(i.0, i.1, 1.0);
        let (x, y) = (pi.x, pi.y);
        for c in 0..3 {
            a[(2 * k, c)] = pb[c];
            a[(2 * k, 6 + c)] = -x * pb[c];
            a[(2 * k + 1, 3 + c)] = pb[c];
            a[(2 * k + 1, 6 + c)] = -y * pb[c];
        }
    }
    // The null vector: the right singular vector of the smallest singular value (of AᵀA, 9 x 9).
    let ata = a.transpose() * &a;
    let eig = ata.symmetric_eigen();
    let k = eig.eigenvalues.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?.0;
    let h = eig.eigenvectors.column(k);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let h = ti.try_inverse()? * hn * tb;
    h.iter().all(|v| v.is_finite()).then_some(h)
}

/// `X_CT` from a board-plane homography in normalised coordinates (Zhang).
fn decompose(h: &Matrix3<f64>) -> Option<Isometry3<f64>> {
    let (h1, h2, h3) = (h.column(0), h.column(1), h.column(2));
    let scale = 2.0 / (h1.norm() + h2.norm());
    // The board is in front of the camera: t_z > 0.
    let scale = if h3.z < 0.0 { -scale } else { scale };
    let (r1, r2, t) = (h1 * scale, h2 * scale, h3 * scale);
    let r3 = r1.cross(&r2);
    let m = Matrix3::from_columns(&[r1, r2, r3]);
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(Isometry3::from_parts(Translation3::from(t), project_to_so3(&m)))
}

/// Sum of squared pixel residuals of `X_CT`, or `None` when a point leaves the lens model.
fn cost(camera: &Camera, X_CT: &Isometry3<f64>, board: &[Point3<f64>], px: &[Pixel]) -> Option<f64> {
    board.iter().zip(px).try_fold(0.0, |acc, (p, m)| {
        let q = project(camera, X_CT, p)?;
        Some(acc + (q.u - m.u).powi(2) + (q.v - m.v).powi(2))
    })
}

/// The target's pose in the camera and its RMS reprojection error (pixels), or why not.
pub(crate) fn solve(camera: &Camera, board: &[Point3<f64>], px: &[Pixel]) -> Result<(Isometry3<f64>, f64), String> {
    let mut norm = Vec::with_capacity(px.len());
    for p in px {
        let ray = camera
            .unproject_ray::<CameraOptical>(*p)
            .map_err(|e| format!("pixel ({:.1}, {:.1}) cannot be undistorted: {e}", p.u, p.v))?
            .coords();
        if ray.z <= 1e-9 {
            return Err(format!("pixel ({:.1}, {:.1}) looks 90° or more off the optical axis", p.u, p.v));
        }
        norm.push((ray.x / ray.z, ray.y / ray.z));
    }
    let plane: Vec<(f64, f64)> = board.iter().map(|p| (p.x, p.y)).collect();
    let h = homography(&plane, &norm).ok_or("no homography fits the points")?;
    let mut x = decompose(&h).ok_or("the homography does not decompose into a pose")?;
    let mut c = cost(camera, &x, board, px).ok_or("the first pose puts points outside the lens model")?;
    let mut lambda = 1e-3;
    for _ in 0..100 {
        // Forward-difference Jacobian of the 2n residuals in the 6 pose parameters.
        const H: f64 = 1e-7;
        let r0: Vec<f64> = residuals(camera, &x, board, px).ok_or("a point left the lens model")?;
        let mut j = DMatrix::<f64>::zeros(r0.len(), 6);
        for k in 0..6 {
            let mut d = [0.0; 6];
            d[k] = H;
            let r = residuals(camera, &perturb(&x, &d), board, px).ok_or("a point left the lens model")?;
            for (row, (a, b)) in r.iter().zip(&r0).enumerate() {
                j[(row, k)] = (a - b) / H;
            }
        }
        let jt = j.transpose();
        let g = &jt * DMatrix::from_column_slice(r0.len(), 1, &r0);
        let jtj = &jt * &j;
        let mut stepped = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for k in 0..6 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|ch| -ch.solve(&g)) else {
                lambda *= 10.0;
                continue;
            };
            let xn = perturb(&x, step.as_slice());
            match cost(camera, &xn, board, px) {
                Some(cn) if cn < c => {
                    let done = (c - cn) <= 1e-14 * c.max(1e-30) || step.norm() < 1e-12;
                    (x, c) = (xn, cn);
                    lambda = (lambda / 10.0).max(1e-12);
                    stepped = !done;
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !stepped {
            break;
        }
    }
    Ok((x, (c / px.len() as f64).sqrt()))
}

/// `[du, dv]` per point, pixels.
pub(crate) fn residuals(
    camera: &Camera,
    X_CT: &Isometry3<f64>,
    board: &[Point3<f64>],
    px: &[Pixel],
) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(2 * px.len());
    for (p, m) in board.iter().zip(px) {
        let q = project(camera, X_CT, p)?;
        out.push(q.u - m.u);
        out.push(q.v - m.v);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;
    use reachline_camera::Intrinsics;

    use super::*;
    use crate::board::{Board, Layout};

    fn camera() -> Camera {
        let k = Intrinsics { fx: 610.0, fy: 608.0, cx: 321.0, cy: 238.5 };
        let d = reachline_camera::ModelName::PlumbBob.with_coefficients(&[-0.12, 0.08, 0.0007, -0.0004, 0.0]).unwrap();
        Camera::new(640, 480, k, d).unwrap()
    }

    #[test]
    fn recovers_the_pose_of_exact_points_through_distortion() {
        let cam = camera();
        let board = Board::new(Layout::AprilGrid { rows: 4, cols: 5, size_m: 0.04, spacing: 0.3 }).unwrap();
        let X_CT = Isometry3::from_parts(
            Translation3::new(-0.12, -0.07, 0.55),
            UnitQuaternion::from_euler_angles(0.35, -0.25, 0.6),
        );
        let px: Vec<Pixel> = board.points().iter().map(|p| project(&cam, &X_CT, p).unwrap()).collect();
        let (x, rms) = solve(&cam, board.points(), &px).unwrap();
        let (r, t) = crate::pose_error(&x, &X_CT);
        assert!(r < 1e-7 && t < 1e-9 && rms < 1e-6, "{r} deg {t} m {rms} px");
    }
}
