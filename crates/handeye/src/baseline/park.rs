//! Park and Martin (1994): rotation from the motions' rotation vectors.
//!
//! `A X = X B` gives `α = R_X β` for the rotation vectors α = log R_A,
//! β = log R_B. Park and Martin's `R_X = (MᵀM)^(-1/2) Mᵀ` with `M = Σ β αᵀ`
//! is the polar factor of Mᵀ; it is computed here by SVD, which gives the
//! same rotation and cannot return a reflection.

use nalgebra::{Isometry3, Matrix3};

use super::{Motion, with_translation};
use crate::rotation::project_to_so3;

pub(crate) fn park(motions: &[Motion]) -> Isometry3<f64> {
    let mut m = Matrix3::zeros();
    for mo in motions {
        let alpha = mo.a.rotation.scaled_axis();
        let beta = mo.b.rotation.scaled_axis();
        m += alpha * beta.transpose();
    }
    with_translation(motions, project_to_so3(&m))
}
