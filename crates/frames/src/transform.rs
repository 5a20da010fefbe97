//! `Transform<A, B>`: the pose `X_AB` of frame B in frame A.

use std::fmt;
use std::marker::PhantomData;
use std::ops::Mul;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::rotation::{self, RotationError};
use crate::{Frame, Point, Vector};

/// The pose of frame `B` measured and expressed in frame `A` (Drake's `X_AB`).
///
/// It maps B coordinates into A: `p_A = X_AB * p_B = R_AB p_B + p_AoBo_A`.
/// Composition compiles only when the inner frames cancel
/// (`X_AB * X_BC -> X_AC`) and [`inverse`](Self::inverse) swaps them.
pub struct Transform<A: Frame, B: Frame> {
    iso: Isometry3<f64>,
    frames: PhantomData<(A, B)>,
}

impl<A: Frame, B: Frame> Transform<A, B> {
    /// The identity: frames A and B coincide.
    pub fn identity() -> Self {
        Self::from_isometry(Isometry3::identity())
    }

    /// `X_AB` from the origin of B expressed in A (metres) and the rotation `R_AB`.
    pub fn from_parts(translation: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Self {
        Self::from_isometry(Isometry3::from_parts(Translation3::from(translation), rotation))
    }

    /// `X_AB` from a translation and a rotation matrix, refused unless the
    /// matrix is orthonormal with det = +1 within `tolerance`.
    pub fn try_from_matrix(
        translation: Vector3<f64>,
        rotation: &Matrix3<f64>,
        tolerance: f64,
    ) -> Result<Self, RotationError> {
        Ok(Self::from_parts(translation, rotation::from_matrix(rotation, tolerance)?))
    }

    /// `X_AB` from a translation and roll, pitch, yaw (radians, fixed axes x-y-z).
    pub fn try_from_rpy(translation: Vector3<f64>, rpy: [f64; 3]) -> Result<Self, RotationError> {
        Ok(Self::from_parts(translation, rotation::from_rpy(rpy[0], rpy[1], rpy[2])?))
    }

    /// Asserts that a raw isometry is `X_AB`. The frames are the caller's claim.
    pub fn from_isometry(iso: Isometry3<f64>) -> Self {
        Self { iso, frames: PhantomData }
    }

    /// The raw isometry, leaving the type system.
    pub fn isometry(&self) -> &Isometry3<f64> {
        &self.iso
    }

    /// `p_AoBo_A`: the origin of B expressed in A.
    pub fn translation(&self) -> Vector<A> {
        Vector::from_nalgebra(self.iso.translation.vector)
    }

    /// `R_AB` as a unit quaternion.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        self.iso.rotation
    }

    /// `X_BA`.
    pub fn inverse(&self) -> Transform<B, A> {
        Transform::from_isometry(self.iso.inverse())
    }
}

impl<A: Frame, B: Frame> Clone for Transform<A, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A: Frame, B: Frame> Copy for Transform<A, B> {}

impl<A: Frame, B: Frame> fmt::Debug for Transform<A, B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.iso.translation.vector;
        let q = rotation::to_quaternion_xyzw(&self.iso.rotation);
        write!(
            f,
            "X_{}_{} {{ t: [{}, {}, {}], q_xyzw: [{}, {}, {}, {}] }}",
            A::NAME,
            B::NAME,
            t.x,
            t.y,
            t.z,
            q[0],
            q[1],
            q[2],
            q[3]
        )
    }
}

/// `X_AB * X_BC = X_AC`.
impl<A: Frame, B: Frame, C: Frame> Mul<Transform<B, C>> for Transform<A, B> {
    type Output = Transform<A, C>;
    fn mul(self, rhs: Transform<B, C>) -> Transform<A, C> {
        Transform::from_isometry(self.iso * rhs.iso)
    }
}

/// `X_AB * p_B = p_A`.
impl<A: Frame, B: Frame> Mul<Point<B>> for Transform<A, B> {
    type Output = Point<A>;
    fn mul(self, p: Point<B>) -> Point<A> {
        Point::from_nalgebra(self.iso * p.coords())
    }
}

/// `X_AB * v_B = R_AB v_B`: vectors rotate, they do not translate.
impl<A: Frame, B: Frame> Mul<Vector<B>> for Transform<A, B> {
    type Output = Vector<A>;
    fn mul(self, v: Vector<B>) -> Vector<A> {
        Vector::from_nalgebra(self.iso.rotation * v.coords())
    }
}
