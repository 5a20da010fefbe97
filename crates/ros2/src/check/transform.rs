//! [`transform`]: a `TransformStamped` to an isometry.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::check::Refusal;
use crate::msg::TransformStamped;

/// How far from 1 a rotation's norm may be: the rounding of a quaternion written with about
/// seven significant digits, far below a wrong one.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// `X_PC`, the pose of `child_frame_id` (C) in `header.frame_id` (P).
///
/// Refused if a frame id is empty or both are the same, a number is not finite, or the
/// rotation's norm is off 1 by more than [`QUATERNION_NORM_TOLERANCE`]; within it, the
/// rotation is normalised (the rounding of its decimal digits, not a repair).
pub fn transform(t: &TransformStamped) -> Result<Isometry3<f64>, Refusal> {
    let (parent, child) = (&t.header.frame_id, &t.child_frame_id);
    for (which, id) in [("parent", parent), ("child", child)] {
        if id.is_empty() {
            return Err(Refusal::EmptyFrameId { parent: parent.clone(), child: child.clone(), which });
        }
    }
    if parent == child {
        return Err(Refusal::SelfTransform { frame: parent.clone() });
    }
    let [tx, ty, tz] = t.translation;
    let [x, y, z, w] = t.rotation_xyzw;
    let fields = [
        ("translation.x", tx),
        ("translation.y", ty),
        ("translation.z", tz),
        ("rotation.x", x),
        ("rotation.y", y),
        ("rotation.z", z),
        ("rotation.w", w),
    ];
    if let Some(&(field, value)) = fields.iter().find(|(_, v)| !v.is_finite()) {
        return Err(Refusal::NonFiniteTransform { parent: parent.clone(), child: child.clone(), field, value });
    }
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(Refusal::NonUnitQuaternion { parent: parent.clone(), child: child.clone(), x, y, z, w, norm });
    }
    Ok(Isometry3::from_parts(Translation3::new(tx, ty, tz), UnitQuaternion::from_quaternion(q)))
}
