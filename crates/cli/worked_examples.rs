//! The reference chapter's worked examples, computed with typed frames.
//!
//! `reachline demo` prints them and `tests/worked_examples.rs` checks them,
//! so the numbers in `docs/conventions.md` and the chapter stay tied to the code.

use std::io::Write;

use anyhow::Result;
use nalgebra::{Matrix3, Vector3};
use reachline_camera::{Camera, Distortion, Intrinsics, Pixel};
use reachline_frames::rotation::DEFAULT_TOLERANCE;
use reachline_frames::{Body, CameraLink, CameraOptical, Imu, Point, Transform, Vector, World};

use crate::csv_rows::num;

/// Example 1: one detected pixel taken to the body frame.
#[derive(Debug, Clone, Copy)]
pub struct PixelToBody {
    /// The back-projected point in the optical frame.
    pub p_C: Point<CameraOptical>,
    /// The chapter's shortcut: camera origin plus `p_C`, which treats the
    /// optical axes as if they were the body axes.
    pub shortcut_B: [f64; 3],
    /// The point in the body frame with the optical-to-body rotation explicit.
    pub p_B: Point<Body>,
    /// `X_BC`: the optical frame in the body frame.
    pub X_BC: Transform<Body, CameraOptical>,
}

/// The camera link's offset on the body (the chapter's `camera_origin_in_body`).
pub const CAMERA_ORIGIN_IN_BODY: [f64; 3] = [0.30, 0.00, 0.80];

/// `R_CL_C`: optical axes in the camera link (REP 103): x_C = -y_CL, y_C = -z_CL, z_C = x_CL.
/// It equals roll = -90°, pitch = 0, yaw = -90°, the rotation ROS drivers publish.
pub fn R_link_optical() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

/// Computes example 1.
pub fn pixel_to_body() -> Result<PixelToBody> {
    let camera = Camera::new(640, 480, Intrinsics::new(600.0, 600.0, 320.0, 240.0), Distortion::None)?;
    let p_C: Point<CameraOptical> = camera.unproject_depth(Pixel::new(380.0, 210.0), 2.0)?;
    // What the chapter's code does: add coordinates of two different frames.
    // With typed frames this line cannot be written (`p_C + offset_B` does not
    // compile), so the shortcut goes through raw arrays to show the number.
    let c = p_C.to_array();
    let shortcut_B = [0, 1, 2].map(|i| CAMERA_ORIGIN_IN_BODY[i] + c[i]);
    let X_B_CL: Transform<Body, CameraLink> =
        Transform::from_parts(Vector3::from(CAMERA_ORIGIN_IN_BODY), nalgebra::UnitQuaternion::identity());
    let X_CL_C: Transform<CameraLink, CameraOptical> =
        Transform::try_from_matrix(Vector3::zeros(), &R_link_optical(), DEFAULT_TOLERANCE)?;
    let X_BC = X_B_CL * X_CL_C;
    Ok(PixelToBody { p_C, shortcut_B, p_B: X_BC * p_C, X_BC })
}

/// Example 2: an IMU measurement through body to world.
#[derive(Debug, Clone, Copy)]
pub struct ImuChain {
    /// The point 1 m along the IMU's x axis, in the body frame.
    pub p_B: Point<Body>,
    /// The same point in the world frame.
    pub p_W: Point<World>,
    /// The IMU's x axis (a direction: rotated, not translated) in the world.
    pub x_imu_W: Vector<World>,
}

/// Computes example 2.
pub fn imu_chain() -> Result<ImuChain> {
    let X_BI: Transform<Body, Imu> =
        Transform::try_from_rpy(Vector3::new(0.05, 0.0, 0.10), [0.0, 0.0, 90f64.to_radians()])?;
    let X_WB: Transform<World, Body> =
        Transform::try_from_rpy(Vector3::new(2.0, 1.0, 0.0), [0.0, 0.0, 30f64.to_radians()])?;
    let X_WI = X_WB * X_BI;
    let p_I = Point::<Imu>::new(1.0, 0.0, 0.0);
    Ok(ImuChain { p_B: X_BI * p_I, p_W: X_WI * p_I, x_imu_W: X_WI * Vector::<Imu>::new(1.0, 0.0, 0.0) })
}

fn triple(a: [f64; 3]) -> String {
    // Rounded for reading; the tests check full precision.
    let r = |x: f64| {
        let s = format!("{:.6}", x);
        let s = s.trim_end_matches('0').trim_end_matches('.').to_owned();
        if s == "-0" { "0".to_owned() } else { s }
    };
    format!("({}, {}, {})", r(a[0]), r(a[1]), r(a[2]))
}

/// Prints both examples and why the two body-frame answers differ.
pub fn print(mut out: impl Write) -> Result<()> {
    let e = pixel_to_body()?;
    let i = imu_chain()?;
    writeln!(out, "reachline demo: the reference chapter's worked examples, with typed frames\n")?;
    writeln!(out, "1. A detected pixel to the body frame")?;
    writeln!(out, "   camera: fx = fy = 600, cx = 320, cy = 240, no distortion; pixel (380, 210), depth 2.0 m")?;
    writeln!(out, "   p_C, camera optical frame (x right, y down, z forward):  {}", triple(e.p_C.to_array()))?;
    writeln!(out, "   chapter's shortcut, camera origin + p_C:                 {}", triple(e.shortcut_B))?;
    writeln!(out, "   p_B = X_BC * p_C, optical rotation explicit:             {}", triple(e.p_B.to_array()))?;
    writeln!(out, "   (body frame, REP 103: x forward, y left, z up)")?;
    writeln!(out, "   Why they differ: the shortcut adds optical-frame coordinates to a body-frame")?;
    writeln!(out, "   offset, so the 2 m of depth along the optical axis lands on the body's z (up)")?;
    writeln!(out, "   axis and 'down' in the image becomes 'left'. X_BC = X_B_CL * X_CL_C rotates first:")?;
    writeln!(out, "   depth becomes forward (x = 0.3 + 2.0), image right becomes body -y, image down")?;
    writeln!(out, "   becomes body -z. With typed frames `p_C + offset_B` does not compile; see the")?;
    writeln!(out, "   compile_fail examples in the reachline-frames docs.")?;
    let m = R_link_optical();
    writeln!(
        out,
        "   R_CL_C (optical in camera link, rpy = -90, 0, -90 deg): [{}, {}, {}; {}, {}, {}; {}, {}, {}]",
        num(m[(0, 0)]),
        num(m[(0, 1)]),
        num(m[(0, 2)]),
        num(m[(1, 0)]),
        num(m[(1, 1)]),
        num(m[(1, 2)]),
        num(m[(2, 0)]),
        num(m[(2, 1)]),
        num(m[(2, 2)])
    )?;
    writeln!(out)?;
    writeln!(out, "2. An IMU point through body to world: X_WI = X_WB * X_BI")?;
    writeln!(out, "   X_BI: rpy = (0, 0, 90 deg), t = (0.05, 0, 0.10);  X_WB: rpy = (0, 0, 30 deg), t = (2, 1, 0)")?;
    writeln!(out, "   p_I = (1, 0, 0)")?;
    writeln!(out, "   p_B = X_BI * p_I:   {}", triple(i.p_B.to_array()))?;
    writeln!(out, "   p_W = X_WI * p_I:   {}", triple(i.p_W.to_array()))?;
    writeln!(
        out,
        "   the IMU x axis as a direction in the world (rotated, not translated): {}",
        triple(i.x_imu_W.to_array())
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "The same chain from a frame file: reachline tf --frames config/frames/worked_example.toml world imu --at 0"
    )?;
    Ok(())
}
