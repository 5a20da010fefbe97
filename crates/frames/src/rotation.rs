//! Checked construction of rotations from the forms files use.
//!
//! Every path into a rotation checks its input instead of repairing it: a
//! rotation matrix that is not orthonormal with determinant +1, or a
//! quaternion that is not of unit norm, is an error naming how far off it
//! is. Re-orthonormalising silently would hide a corrupt or mis-typed
//! calibration, which is exactly the failure that looks like a weak detector.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};
use thiserror::Error;

/// Default tolerance on `max |RᵀR - I|` and `| |q| - 1 |`.
///
/// Files print rotations with 6 to 9 decimals; 1e-6 accepts those and
/// rejects anything built by hand with a typo.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Why a rotation was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RotationError {
    /// An element was NaN or infinite.
    #[error("rotation has a non-finite element")]
    NonFinite,
    /// `RᵀR` differs from the identity by more than the tolerance.
    #[error("rotation matrix is not orthonormal: max |R^T R - I| = {deviation:.3e} > {tolerance:.1e}")]
    NotOrthonormal {
        /// The largest element of `|RᵀR - I|`.
        deviation: f64,
        /// The tolerance it was checked against.
        tolerance: f64,
    },
    /// The matrix is orthonormal but a reflection (determinant -1).
    #[error("rotation matrix has determinant {det:.6}, not +1 (a reflection, not a rotation)")]
    Reflection {
        /// The determinant.
        det: f64,
    },
    /// The quaternion is not of unit norm.
    #[error("quaternion norm is {norm:.9}, not 1 (tolerance {tolerance:.1e})")]
    NotUnitQuaternion {
        /// The quaternion's norm.
        norm: f64,
        /// The tolerance it was checked against.
        tolerance: f64,
    },
}

/// Checks that `m` is a rotation matrix (orthonormal, det = +1) within `tolerance`.
pub fn check_matrix(m: &Matrix3<f64>, tolerance: f64) -> Result<(), RotationError> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err(RotationError::NonFinite);
    }
    let deviation = (m.transpose() * m - Matrix3::identity()).abs().max();
    if deviation > tolerance {
        return Err(RotationError::NotOrthonormal { deviation, tolerance });
    }
    let det = m.determinant();
    if det < 0.0 {
        return Err(RotationError::Reflection { det });
    }
    Ok(())
}

/// A rotation from a matrix (row-major rows), refused unless it is a rotation within `tolerance`.
///
/// The accepted matrix is converted to a unit quaternion; within the
/// tolerance that conversion is exact to the tolerance, it is not a repair
/// of a bad input.
pub fn from_matrix(m: &Matrix3<f64>, tolerance: f64) -> Result<UnitQuaternion<f64>, RotationError> {
    check_matrix(m, tolerance)?;
    Ok(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m)))
}

/// A rotation from a Hamilton quaternion given as `[x, y, z, w]` (ROS order).
pub fn from_quaternion_xyzw(q: [f64; 4], tolerance: f64) -> Result<UnitQuaternion<f64>, RotationError> {
    if !q.iter().all(|x| x.is_finite()) {
        return Err(RotationError::NonFinite);
    }
    let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
    let norm = quat.norm();
    if (norm - 1.0).abs() > tolerance {
        return Err(RotationError::NotUnitQuaternion { norm, tolerance });
    }
    Ok(UnitQuaternion::from_quaternion(quat))
}

/// A rotation from roll, pitch, yaw in radians: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
///
/// This is the ROS / REP 103 convention (fixed axes x, then y, then z), the
/// same as SciPy's `Rotation.from_euler("xyz", ...)`.
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Result<UnitQuaternion<f64>, RotationError> {
    if !(roll.is_finite() && pitch.is_finite() && yaw.is_finite()) {
        return Err(RotationError::NonFinite);
    }
    Ok(UnitQuaternion::from_euler_angles(roll, pitch, yaw))
}

/// Roll, pitch, yaw in radians of a rotation, the inverse of [`from_rpy`].
///
/// At pitch = ±90° roll and yaw are not separable; the returned triple
/// still reproduces the rotation.
pub fn to_rpy(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (r, p, y) = q.euler_angles();
    [r, p, y]
}

/// The quaternion as `[x, y, z, w]`, with `w >= 0` so that printed values are unique.
pub fn to_quaternion_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.coords; // nalgebra stores [i, j, k, w]
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

/// The rotation matrix of a unit quaternion.
pub fn to_matrix(q: &UnitQuaternion<f64>) -> Matrix3<f64> {
    *q.to_rotation_matrix().matrix()
}

/// Spherical linear interpolation along the shorter arc, `alpha` in [0, 1].
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, alpha: f64) -> UnitQuaternion<f64> {
    // q and -q are the same rotation: take the short way round.
    let b = if a.coords.dot(&b.coords) < 0.0 { UnitQuaternion::new_unchecked(-b.into_inner()) } else { *b };
    // `try_slerp` declines only when a and b are (numerically) equal here; then
    // normalised linear interpolation is exact to rounding.
    a.try_slerp(&b, alpha, 1e-12).unwrap_or_else(|| a.nlerp(&b, alpha))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_scaled_and_reflected_matrices() {
        let scaled = Matrix3::identity() * 1.01;
        assert!(matches!(from_matrix(&scaled, DEFAULT_TOLERANCE), Err(RotationError::NotOrthonormal { .. })));
        let reflection = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, -1.0));
        assert!(matches!(from_matrix(&reflection, DEFAULT_TOLERANCE), Err(RotationError::Reflection { .. })));
        let mut nan = Matrix3::identity();
        nan[(1, 2)] = f64::NAN;
        assert_eq!(from_matrix(&nan, DEFAULT_TOLERANCE), Err(RotationError::NonFinite));
    }

    #[test]
    fn rejects_non_unit_quaternions() {
        let err = from_quaternion_xyzw([0.0, 0.0, 0.0, 1.1], DEFAULT_TOLERANCE).unwrap_err();
        assert!(matches!(err, RotationError::NotUnitQuaternion { norm, .. } if (norm - 1.1).abs() < 1e-12));
        assert!(from_quaternion_xyzw([0.0, 0.0, 0.0, 0.0], DEFAULT_TOLERANCE).is_err());
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        // yaw 90 deg maps x onto y.
        let q = from_rpy(0.0, 0.0, std::f64::consts::FRAC_PI_2).unwrap();
        let v = q * nalgebra::Vector3::x();
        assert!((v - nalgebra::Vector3::y()).norm() < 1e-15);
        // roll then pitch: R = Ry(p) Rx(r), so z -> Rx(90) z = -y -> Ry(90)(-y) = -y.
        let q = from_rpy(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2, 0.0).unwrap();
        let v = q * nalgebra::Vector3::z();
        assert!((v + nalgebra::Vector3::y()).norm() < 1e-15, "{v}");
    }

    #[test]
    fn slerp_takes_the_short_way_and_hits_the_ends() {
        let a = from_rpy(0.0, 0.0, 0.1).unwrap();
        let b = UnitQuaternion::new_unchecked(-from_rpy(0.0, 0.0, 0.3).unwrap().into_inner());
        let mid = slerp(&a, &b, 0.5);
        assert!((mid.angle_to(&from_rpy(0.0, 0.0, 0.2).unwrap())).abs() < 1e-12);
        assert!(slerp(&a, &b, 0.0).angle_to(&a) < 1e-12);
        assert!(slerp(&a, &a, 0.3).angle_to(&a) < 1e-12);
    }
}
