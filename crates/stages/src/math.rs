//! Conversions between wire poses and nalgebra / typed transforms.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use reachline_frames::{Frame, Transform};
use reachline_wire::Pose;

/// A wire pose as an isometry (the quaternion was checked by `validate`; normalised again here).
pub fn isometry(p: &Pose) -> Isometry3<f64> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(p.q[3], p.q[0], p.q[1], p.q[2]));
    Isometry3::from_parts(Translation3::new(p.p[0], p.p[1], p.p[2]), q)
}

/// An isometry as a wire pose.
pub fn pose(x: &Isometry3<f64>) -> Pose {
    let t = x.translation.vector;
    let q = x.rotation.coords; // [x, y, z, w]
    Pose { p: [t.x, t.y, t.z], q: [q.x, q.y, q.z, q.w] }
}

/// A typed transform as a wire pose.
pub fn pose_of<A: Frame, B: Frame>(x: &Transform<A, B>) -> Pose {
    pose(x.isometry())
}
