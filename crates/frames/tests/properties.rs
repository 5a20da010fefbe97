//! Property tests for the transform algebra and every rotation conversion path.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use reachline_frames::rotation::{self, DEFAULT_TOLERANCE};
use reachline_frames::{Body, CameraOptical, Point, Transform, World};

fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

fn quaternion() -> impl Strategy<Value = UnitQuaternion<f64>> {
    // Uniform-ish over SO(3): normalise a 4-vector drawn away from zero.
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("away from zero", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-3)
        .prop_map(|v| UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[3], v[0], v[1], v[2])))
}

fn translation() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-10.0f64..10.0).prop_map(Vector3::from)
}

fn transform<A: reachline_frames::Frame, B: reachline_frames::Frame>() -> impl Strategy<Value = Transform<A, B>> {
    (translation(), quaternion()).prop_map(|(t, q)| Transform::from_parts(t, q))
}

fn assert_rotation_matrix(m: &Matrix3<f64>) {
    let dev = (m.transpose() * m - Matrix3::identity()).abs().max();
    assert!(dev < 1e-12, "not orthonormal: {dev:e}");
    assert!((m.determinant() - 1.0).abs() < 1e-12, "det {}", m.determinant());
}

fn close<A: reachline_frames::Frame, B: reachline_frames::Frame>(a: &Transform<A, B>, b: &Transform<A, B>) -> bool {
    (a.translation() - b.translation()).norm() < 1e-9 && a.rotation().angle_to(&b.rotation()) < 1e-9
}

proptest! {
    #[test]
    fn identity_is_neutral(X_WB in transform::<World, Body>()) {
        prop_assert!(close(&(X_WB * Transform::<Body, Body>::identity()), &X_WB));
        prop_assert!(close(&(Transform::<World, World>::identity() * X_WB), &X_WB));
    }

    #[test]
    fn inverse_cancels(X_WB in transform::<World, Body>(), p in translation()) {
        prop_assert!(close(&(X_WB * X_WB.inverse()), &Transform::<World, World>::identity()));
        prop_assert!(close(&(X_WB.inverse() * X_WB), &Transform::<Body, Body>::identity()));
        let p_B = Point::<Body>::from_nalgebra(p.into());
        let back = X_WB.inverse() * (X_WB * p_B);
        prop_assert!((back - p_B).norm() < 1e-9);
    }

    #[test]
    fn composition_is_associative(
        X_WB in transform::<World, Body>(),
        X_BC in transform::<Body, CameraOptical>(),
        X_CW in transform::<CameraOptical, World>(),
        p in translation(),
    ) {
        prop_assert!(close(&((X_WB * X_BC) * X_CW), &(X_WB * (X_BC * X_CW))));
        // Applying the composite equals applying each in turn.
        let p_C = Point::<CameraOptical>::from_nalgebra(p.into());
        prop_assert!(((X_WB * X_BC) * p_C - X_WB * (X_BC * p_C)).norm() < 1e-9);
    }

    #[test]
    fn quaternion_matrix_round_trip(q in quaternion()) {
        let m = rotation::to_matrix(&q);
        assert_rotation_matrix(&m);
        let back = rotation::from_matrix(&m, DEFAULT_TOLERANCE).unwrap();
        prop_assert!(back.angle_to(&q) < 1e-9);
        let xyzw = rotation::to_quaternion_xyzw(&q);
        prop_assert!(xyzw[3] >= 0.0);
        let again = rotation::from_quaternion_xyzw(xyzw, DEFAULT_TOLERANCE).unwrap();
        prop_assert!(again.angle_to(&q) < 1e-9);
        assert_rotation_matrix(&rotation::to_matrix(&again));
    }

    #[test]
    fn rpy_round_trip(roll in angle(), pitch in -1.55f64..1.55, yaw in angle()) {
        let q = rotation::from_rpy(roll, pitch, yaw).unwrap();
        assert_rotation_matrix(&rotation::to_matrix(&q));
        let [r, p, y] = rotation::to_rpy(&q);
        prop_assert!((r - roll).abs() < 1e-9 && (p - pitch).abs() < 1e-9 && (y - yaw).abs() < 1e-9,
            "({roll}, {pitch}, {yaw}) -> ({r}, {p}, {y})");
        // And the explicit product Rz(yaw) Ry(pitch) Rx(roll).
        let explicit = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
            * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
            * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        prop_assert!((explicit.matrix() - rotation::to_matrix(&q)).abs().max() < 1e-12);
    }

    #[test]
    fn rpy_round_trip_any_rotation(q in quaternion()) {
        // Even at gimbal lock, the returned triple reproduces the rotation.
        let [r, p, y] = rotation::to_rpy(&q);
        let back = rotation::from_rpy(r, p, y).unwrap();
        prop_assert!(back.angle_to(&q) < 1e-7);
    }

    #[test]
    fn perturbed_matrices_are_refused(q in quaternion(), i in 0usize..9, eps in 1e-4f64..0.5) {
        let mut m = rotation::to_matrix(&q);
        m[i] += eps;
        prop_assert!(rotation::from_matrix(&m, DEFAULT_TOLERANCE).is_err());
    }

    #[test]
    fn reflections_are_refused(q in quaternion()) {
        let m = -rotation::to_matrix(&q);
        prop_assert!(rotation::from_matrix(&m, DEFAULT_TOLERANCE).is_err());
    }
}
