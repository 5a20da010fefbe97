//! The crate boundary: nalgebra `f64` in the public API, parry's glam `f64`
//! types inside. Both are `f64`, so these conversions copy and never round.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose, Vector};

/// A nalgebra point as a parry vector.
#[inline]
pub(crate) fn point(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// A nalgebra vector as a parry vector.
#[inline]
pub(crate) fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A parry vector as a nalgebra point.
#[inline]
pub(crate) fn to_point(v: Vector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry as a parry pose (the arm's bodies use the same conversion).
pub(crate) fn pose(iso: &Isometry3<f64>) -> Pose {
    reachline_arm::body::pose(iso)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn poses_map_points_the_same_way() {
        let iso =
            Isometry3::from_parts(Translation3::new(0.3, -1.2, 2.5), UnitQuaternion::from_euler_angles(0.3, -0.7, 2.1));
        let p = Point3::new(0.1, 0.2, -0.4);
        let a = iso * p;
        let b = to_point(pose(&iso) * point(&p));
        assert!((a - b).norm() < 1e-15, "{a} vs {b}");
    }
}
