//! The linear least-squares solve (faer): X and Z together from `Z = A X B`.
//!
//! Rotation: `R_A R_X R_B = R_Z` is linear in `(vec R_X, vec R_Z)`:
//! written as `R_A R_X = R_Z R_Bᵀ`,
//! `vec(R_A R_X) = (I ⊗ R_A) vec R_X` and `vec(R_Z R_Bᵀ) = (R_B ⊗ I) vec R_Z`
//! (column-major vec), nine homogeneous equations per pair in 18 unknowns
//! (the Kronecker form of Shah 2013), plus three translation equations per
//! pair with a homogeneous coordinate (see [`solve`]). The SVD null vector,
//! scaled to det = +1 and projected onto SO(3), gives both rotations; then
//! `R_A t_X - t_Z = -R_A R_X t_B - t_A` gives the translations by minimum-norm
//! least squares.
//!
//! Unlike the closed forms on motions, this uses each measurement once and
//! needs no pairing of poses.

use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};

use crate::linalg::{Rows, lstsq, null_vector};
use crate::model::Obs;
use crate::rotation::project_to_so3;

/// X and Z, or `None` if the SVD fails.
///
/// The homogeneous system also carries the translation equations, with the
/// homogeneous coordinate s: `R_A t_X + ((R_Bᵀ t_B)ᵀ ⊗ I) vec R_Z - t_Z + s t_A = 0`.
/// With them the rotation is found even when the rotation equations alone
/// leave it free (all rotations about one axis: planar motion), as in
/// Li, Wang and Wu (2010).
pub(crate) fn solve(obs: &[Obs]) -> Option<(Isometry3<f64>, Isometry3<f64>)> {
    // Unknowns: vec R_X (9), vec R_Z (9), t_X (3), t_Z (3), s (1).
    let mut k = Rows::new(25);
    // Metres against unitless rotation entries: scale the translation rows to the data.
    let scale =
        1.0 / obs.iter().map(|o| o.a.translation.vector.norm() + o.b.translation.vector.norm()).fold(1e-9, f64::max);
    for o in obs {
        let ra = o.a.rotation.to_rotation_matrix().into_inner();
        let rb = o.b.rotation.to_rotation_matrix().into_inner();
        for c in 0..3 {
            for r in 0..3 {
                let mut row = [0.0; 25];
                // (R_A R_X)[r, c] = Σ_k R_A[r, k] R_X[k, c]      -> vec R_X index c*3 + k
                // (R_Z R_Bᵀ)[r, c] = Σ_k R_Z[r, k] R_B[c, k]     -> vec R_Z index k*3 + r
                for kk in 0..3 {
                    row[c * 3 + kk] += ra[(r, kk)];
                    row[9 + kk * 3 + r] -= rb[(c, kk)];
                }
                k.push(&row);
            }
        }
        // t(A X B) = R_A R_X t_B + R_A t_X + t_A = t_Z, and R_A R_X = R_Z R_Bᵀ,
        // so R_Z (R_Bᵀ t_B) + R_A t_X - t_Z + s t_A = 0.
        let (ta, tb) = (o.a.translation.vector, rb.transpose() * o.b.translation.vector);
        for r in 0..3 {
            let mut row = [0.0; 25];
            for kk in 0..3 {
                row[18 + kk] = ra[(r, kk)] * scale; // R_A t_X
                row[9 + kk * 3 + r] = tb[kk] * scale; // (R_Z R_Bᵀ t_B)[r]
            }
            row[21 + r] = -scale; // -t_Z
            row[24] = ta[r] * scale; // s t_A
            k.push(&row);
        }
    }
    let (v, _) = null_vector(&k)?;
    let unvec = |off: usize| Matrix3::from_fn(|r, c| v[off + c * 3 + r]);
    let (mx, mz) = (unvec(0), unvec(9));
    // The null vector has arbitrary scale and sign: make det(R_X) = +1.
    let det = mx.determinant();
    if !det.is_finite() || det.abs() < 1e-300 {
        return None;
    }
    let s = det.signum() * det.abs().cbrt();
    let (rx, rz) = (project_to_so3(&(mx / s)), project_to_so3(&(mz / s)));
    // Translations again by least squares, given the (now exact) rotations.
    let mut a = Rows::new(6);
    let mut b = Vec::with_capacity(3 * obs.len());
    for o in obs {
        let ra = o.a.rotation.to_rotation_matrix().into_inner();
        let rhs = -(ra * (rx * o.b.translation.vector)) - o.a.translation.vector;
        for r in 0..3 {
            let mut row = [0.0; 6];
            row[..3].copy_from_slice(&[ra[(r, 0)], ra[(r, 1)], ra[(r, 2)]]);
            row[3 + r] = -1.0;
            a.push(&row);
            b.push(rhs[r]);
        }
    }
    let t = lstsq(&a, &b);
    let tx = Vector3::new(t[0], t[1], t[2]);
    let tz = Vector3::new(t[3], t[4], t[5]);
    Some((Isometry3::from_parts(Translation3::from(tx), rx), Isometry3::from_parts(Translation3::from(tz), rz)))
}
