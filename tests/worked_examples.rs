//! The reference chapter's worked examples, to full precision.

use reachline::worked_examples::{imu_chain, pixel_to_body};
use reachline_frames::rotation;

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() < tol)
}

#[test]
fn pixel_to_body_shows_why_typed_frames_matter() {
    let e = pixel_to_body().unwrap();
    assert!(close(e.p_C.to_array(), [0.2, -0.1, 2.0], 1e-15), "{:?}", e.p_C);
    // The chapter adds the camera origin to p_C as if the optical frame were the body frame.
    assert!(close(e.shortcut_B, [0.5, -0.1, 2.8], 1e-15));
    // The optical-to-body rotation made explicit moves depth onto the body's forward axis.
    assert!(close(e.p_B.to_array(), [2.3, -0.2, 0.9], 1e-15), "{:?}", e.p_B);
    // And that rotation is the ROS optical convention, rpy = (-90, 0, -90) deg.
    let rpy = rotation::from_rpy(-90f64.to_radians(), 0.0, -90f64.to_radians()).unwrap();
    assert!(e.X_BC.rotation().angle_to(&rpy) < 1e-12);
}

#[test]
fn imu_chain_matches_the_chapter() {
    let i = imu_chain().unwrap();
    assert!(close(i.p_B.to_array(), [0.05, 1.0, 0.1], 1e-15), "{:?}", i.p_B);
    // Chapter: (1.543, 1.891, 0.1). Exactly: (2 + 0.05 cos 30 - sin 30, 1 + 0.05 sin 30 + cos 30, 0.1).
    let (s, c) = 30f64.to_radians().sin_cos();
    assert!(close(i.p_W.to_array(), [2.0 + 0.05 * c - s, 1.0 + 0.05 * s + c, 0.1], 1e-14), "{:?}", i.p_W);
    assert!(close(i.p_W.to_array(), [1.543, 1.891, 0.1], 5e-4));
    // A direction is rotated, not translated.
    assert!(close(i.x_imu_W.to_array(), [-s, c, 0.0], 1e-15));
}
