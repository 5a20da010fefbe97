//! The `--json` document.

use reachline_frames::rotation::to_quaternion_xyzw;
use reachline_handeye::io::BadRow;
use reachline_handeye::{Calibration, Setup};
use serde_json::{Value, json};

pub(super) fn transform(parent: &str, child: &str, iso: &nalgebra::Isometry3<f64>) -> Value {
    let t = iso.translation.vector;
    json!({
        "parent": parent,
        "child": child,
        "translation": [t.x, t.y, t.z],
        "quaternion_xyzw": to_quaternion_xyzw(&iso.rotation),
    })
}

/// X's uncertainty, with what its parameters are.
pub(super) fn uncertainty(u: &reachline_handeye::Uncertainty) -> Value {
    json!({
        "rotation_std_deg": u.rotation_std_deg,
        "translation_std_m": u.translation_std_m,
        "covariance": u.covariance,
        "parameters": "rotation vector of a right perturbation (rad, in the camera frame), then translation (m, in the parent frame)",
    })
}

/// The document: the transform (for eye-in-hand the camera in the gripper,
/// OpenCV's `cam2gripper`; for eye-to-hand the camera in the base), the
/// target's pose as `transform_z`, residuals, RMS, uncertainty, warnings.
pub fn document(cal: &Calibration, skipped: &[BadRow]) -> Value {
    let (z_parent, z_child) = match cal.setup {
        Setup::EyeInHand => ("base", "target"),
        Setup::EyeToHand => ("gripper", "target"),
    };
    let d = &cal.diagnostics;
    json!({
        "setup": cal.setup.to_string(),
        "method": cal.method.name(),
        "transform": transform(cal.setup.parent(), "camera", &cal.X),
        "transform_z": transform(z_parent, z_child, &cal.Z),
        "residuals": cal.residuals.iter().map(|r| json!({
            "pair": r.id,
            "rotation_deg": r.rotation_deg,
            "translation_m": r.translation_m,
            "outlier": r.outlier,
            "used": r.used,
            "rule": r.rule,
        })).collect::<Vec<_>>(),
        "rotation_rms_deg": cal.rotation_rms_deg,
        "translation_rms_m": cal.translation_rms_m,
        "uncertainty": cal.uncertainty.as_ref().map(uncertainty),
        "warnings": cal.warnings,
        "hints": cal.hints,
        "skipped_rows": skipped.iter().map(|b| json!({"at": b.at, "message": b.message})).collect::<Vec<_>>(),
        "diagnostics": {
            "pairs": d.pairs,
            "used": d.used,
            "outliers": d.outliers,
            "motions": d.motions,
            "median_motion_deg": d.median_motion_deg,
            "max_motion_deg": d.max_motion_deg,
            "axis_singular_values": d.axis_singular_values,
            "noise_robot_rotation_deg": d.noise_robot_rotation_deg,
            "noise_detector_rotation_deg": d.noise_detector_rotation_deg,
            "noise_translation_m": d.noise_translation_m,
        },
    })
}
