//! The measurement model every method is scored with.
//!
//! Both setups reduce to one equation per pair: `Z = A_i X B_i`, with X the
//! extrinsic and Z the target's pose in the frame the robot does not move:
//!
//! | setup | A_i | X | B_i | Z |
//! |---|---|---|---|---|
//! | eye-in-hand | `X_BG_i` | `X_GC` | `X_CT_i` | `X_BT` |
//! | eye-to-hand | `X_GB_i = X_BG_i⁻¹` | `X_BC` | `X_CT_i` | `X_GT` |
//!
//! The residual of pair i is `Z⁻¹ A_i X B_i`: the rotation vector (radians)
//! and translation (metres) by which pair i's prediction of the target pose
//! misses the consensus Z. Its spread is the consistency check calibration
//! users trust most.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// One pair's known poses around the unknowns: `Z = a X b`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Obs {
    pub a: Isometry3<f64>,
    pub b: Isometry3<f64>,
    /// True when the robot's noise multiplies A on the right (eye-in-hand,
    /// `A = X_BG`), false when on the left (eye-to-hand, `A = X_BG⁻¹`).
    pub robot_noise_right: bool,
}

/// `[rotation vector; translation]` of `Z⁻¹ a X b`.
pub(crate) fn residual(o: &Obs, x: &Isometry3<f64>, z: &Isometry3<f64>) -> Vector6<f64> {
    vec6(&(z.inverse() * o.a * x * o.b))
}

/// `[rotation vector (radians); translation (metres)]` of a pose: how residuals are written.
pub(crate) fn vec6(p: &Isometry3<f64>) -> Vector6<f64> {
    let w = p.rotation.scaled_axis();
    let t = p.translation.vector;
    Vector6::new(w.x, w.y, w.z, t.x, t.y, t.z)
}

/// Applies a perturbation `[ω; δt]` on the right of the rotation and additively to the translation.
pub(crate) fn perturb(p: &Isometry3<f64>, d: &[f64]) -> Isometry3<f64> {
    let r = p.rotation * UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]));
    let t = p.translation.vector + Vector3::new(d[3], d[4], d[5]);
    Isometry3::from_parts(Translation3::from(t), r)
}

/// The pose predicted by pair i: `a X b`.
pub(crate) fn predict(o: &Obs, x: &Isometry3<f64>) -> Isometry3<f64> {
    o.a * x * o.b
}

/// The consensus Z for a given X: chordal mean of the predicted rotations and
/// mean of the predicted translations (the least-squares Z for fixed X).
pub(crate) fn consensus_z(obs: &[Obs], x: &Isometry3<f64>) -> Isometry3<f64> {
    let mut m = nalgebra::Matrix3::zeros();
    let mut t = Vector3::zeros();
    for o in obs {
        let p = predict(o, x);
        m += p.rotation.to_rotation_matrix().matrix();
        t += p.translation.vector;
    }
    let r = crate::rotation::project_to_so3(&m);
    Isometry3::from_parts(Translation3::from(t / obs.len() as f64), r)
}
