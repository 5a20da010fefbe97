//! `Pose`: a rigid transform on the wire (translation and unit quaternion), and the check every
//! pose read from shared memory goes through.

use iceoryx2::prelude::ZeroCopySend;

use crate::WireError;
use crate::error::finite;

/// `X_PC`: frame C's pose in frame P. Translation in metres; rotation a unit quaternion
/// `[x, y, z, w]` (Hamilton, ROS order).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.Pose.v3")]
#[repr(C)]
pub struct Pose {
    /// Translation `p_PC`, m.
    pub p: [f64; 3],
    /// Rotation `q_PC`, unit quaternion `[x, y, z, w]`.
    pub q: [f64; 4],
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose { p: [0.0; 3], q: [0.0, 0.0, 0.0, 1.0] };

    /// Checks that the translation is finite and the quaternion of unit norm to 1e-6, so a
    /// rotation built from it is orthonormal.
    pub fn validate(&self, field: &'static str) -> Result<(), WireError> {
        for value in self.p {
            finite(field, value)?;
        }
        unit_quaternion(field, &self.q)
    }
}

impl Default for Pose {
    fn default() -> Pose {
        Pose::IDENTITY
    }
}

/// Checks a quaternion `[x, y, z, w]`: finite and of norm 1 to within 1e-6.
pub(crate) fn unit_quaternion(field: &'static str, q: &[f64; 4]) -> Result<(), WireError> {
    for &value in q {
        finite(field, value)?;
    }
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-6 {
        return Err(WireError::OutOfRange { field, value: norm, allowed: "norm 1 to within 1e-6" });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_non_unit_and_non_finite_poses() {
        Pose::IDENTITY.validate("x").unwrap();
        let scaled = Pose { q: [0.0, 0.0, 0.0, 1.1], ..Pose::IDENTITY };
        assert!(matches!(scaled.validate("x"), Err(WireError::OutOfRange { field: "x", .. })));
        let nan = Pose { p: [0.0, f64::NAN, 0.0], ..Pose::IDENTITY };
        assert!(matches!(nan.validate("x"), Err(WireError::NonFinite { .. })));
        let zero = Pose { q: [0.0; 4], ..Pose::IDENTITY };
        assert!(zero.validate("x").is_err());
    }
}
