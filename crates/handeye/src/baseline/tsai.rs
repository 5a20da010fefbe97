//! Tsai and Lenz (1989), in the form OpenCV's `CALIB_HAND_EYE_TSAI` uses.
//!
//! With the modified Rodrigues vectors `P = 2 sin(θ/2) n` of each motion,
//! `[P_A + P_B]× P' = P_B - P_A` is linear in `P'`; then
//! `P_X = 2 P' / sqrt(1 + |P'|²)`.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::{Motion, with_translation};
use crate::linalg::{Rows, lstsq};
use crate::rotation::skew;

fn modified_rodrigues(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    // 2 sin(θ/2) n is twice the quaternion's vector part (with w >= 0).
    let v = q.quaternion().vector();
    if q.w < 0.0 { -2.0 * v } else { 2.0 * v }
}

pub(crate) fn tsai(motions: &[Motion]) -> Isometry3<f64> {
    let mut a = Rows::new(3);
    let mut b = Vec::with_capacity(3 * motions.len());
    for m in motions {
        let pa = modified_rodrigues(&m.a.rotation);
        let pb = modified_rodrigues(&m.b.rotation);
        let s = skew(&(pa + pb));
        let rhs = pb - pa;
        for r in 0..3 {
            a.push(&[s[(r, 0)], s[(r, 1)], s[(r, 2)]]);
            b.push(rhs[r]);
        }
    }
    let p_prime = Vector3::from_column_slice(&lstsq(&a, &b));
    let p = 2.0 * p_prime / (1.0 + p_prime.norm_squared()).sqrt();
    let n2 = p.norm_squared();
    let r = (1.0 - n2 / 2.0) * Matrix3::identity() + 0.5 * (p * p.transpose() + (4.0 - n2).max(0.0).sqrt() * skew(&p));
    let r_x = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    with_translation(motions, r_x)
}
