//! Closed-form `AX = XB` solvers, hand-built as references and starting points.
//!
//! Each works on relative motions between every two pairs i < j (as OpenCV's
//! `calibrateHandEye` does): from `Z = A_i X B_i = A_j X B_j`,
//! `(A_i⁻¹ A_j) X = X (B_i B_j⁻¹)`.

mod daniilidis;
mod park;
mod tsai;

pub(crate) use daniilidis::daniilidis;
pub(crate) use park::park;
pub(crate) use tsai::tsai;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::linalg::{Rows, lstsq};
use crate::model::Obs;

/// One relative motion: `A X = X B`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Motion {
    pub a: Isometry3<f64>,
    pub b: Isometry3<f64>,
}

/// Motions between every two observations.
pub(crate) fn motions(obs: &[Obs]) -> Vec<Motion> {
    let mut out = Vec::with_capacity(obs.len() * obs.len().saturating_sub(1) / 2);
    for i in 0..obs.len() {
        for j in i + 1..obs.len() {
            out.push(Motion { a: obs[i].a.inverse() * obs[j].a, b: obs[i].b * obs[j].b.inverse() });
        }
    }
    out
}

/// The translation given the rotation: `(R_A - I) t_X = R_X t_B - t_A`, least squares.
pub(crate) fn translation(motions: &[Motion], r_x: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut a = Rows::new(3);
    let mut b = Vec::with_capacity(3 * motions.len());
    for m in motions {
        let ra = m.a.rotation.to_rotation_matrix().into_inner() - nalgebra::Matrix3::identity();
        let rhs = r_x * m.b.translation.vector - m.a.translation.vector;
        for r in 0..3 {
            a.push(&[ra[(r, 0)], ra[(r, 1)], ra[(r, 2)]]);
            b.push(rhs[r]);
        }
    }
    Vector3::from_column_slice(&lstsq(&a, &b))
}

/// Assembles X from a rotation and the least-squares translation.
pub(crate) fn with_translation(motions: &[Motion], r_x: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(translation(motions, &r_x)), r_x)
}
