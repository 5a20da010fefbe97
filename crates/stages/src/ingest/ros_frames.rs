//! What the two ROS 2 sources (`rosbag`, `ros2`) share: the body's pose out of `/tf` or
//! odometry, the camera info against the camera file, and a colour and depth image copied once
//! into the loaned frames.
#![allow(non_snake_case)] // monogram names (X_WB) are the point

use nalgebra::Isometry3;
use reachline_camera::Camera;
use reachline_ros2::check::{self, ColorEncoding, DepthEncoding, Refusal};
use reachline_ros2::msg::{Image, Odometry, TfMessage, TransformStamped};
use reachline_ros2::pixels;
use reachline_wire::Header;

use super::{Frame, Io};
use crate::StageError;

/// Depth units of every frame the ROS sources deliver: millimetres, as 16UC1 carries them (a
/// 32FC1 frame in metres is converted to them).
pub(crate) const DEPTH_UNITS_PER_M: u16 = 1000;

/// The body's poses in a `/tf` message: each `world` → `body` edge, stamped (ns since the Unix
/// epoch) and checked as tf2 would, or refused.
pub(crate) fn tf_poses(tf: &TfMessage, world: &str, body: &str) -> Vec<Result<(i64, Isometry3<f64>), Refusal>> {
    tf.transforms.iter().filter(|t| t.header.frame_id == world && t.child_frame_id == body).map(stamped).collect()
}

/// The body's pose in an odometry message, checked as the transform it is; `None` when its
/// frames are not `world` → `body`.
pub(crate) fn odometry_pose(o: Odometry, world: &str, body: &str) -> Option<Result<(i64, Isometry3<f64>), Refusal>> {
    if o.header.frame_id != world || o.child_frame_id != body {
        return None;
    }
    let (p, q) = (&o.pose.pose.position, &o.pose.pose.orientation);
    let edge = TransformStamped {
        translation: [p.x, p.y, p.z],
        rotation_xyzw: [q.x, q.y, q.z, q.w],
        header: o.header,
        child_frame_id: o.child_frame_id,
    };
    Some(stamped(&edge))
}

fn stamped(t: &TransformStamped) -> Result<(i64, Isometry3<f64>), Refusal> {
    let X_WB = check::transform(t)?;
    Ok((t.header.stamp.to_nanos()?, X_WB))
}

/// Whether a camera info's camera is the camera file's: the size exactly, the intrinsics and
/// the distortion to 1e-6 (a YAML file rounds what a driver publishes). The error names the
/// first value that differs.
pub(crate) fn same_camera(ros: &Camera, file: &Camera) -> Result<(), String> {
    if (ros.width(), ros.height()) != (file.width(), file.height()) {
        return Err(format!(
            "{}x{} images, the file says {}x{}",
            ros.width(),
            ros.height(),
            file.width(),
            file.height()
        ));
    }
    let (kr, kf) = (ros.intrinsics(), file.intrinsics());
    for (name, r, f) in [("fx", kr.fx, kf.fx), ("fy", kr.fy, kf.fy), ("cx", kr.cx, kf.cx), ("cy", kr.cy, kf.cy)] {
        if (r - f).abs() > 1e-6 * f.abs().max(1.0) {
            return Err(format!("{name} {r}, the file says {f}"));
        }
    }
    let (dr, df) = (ros.distortion(), file.distortion());
    if dr.name() != df.name() {
        return Err(format!("distortion {}, the file says {}", dr.name(), df.name()));
    }
    for ((name, r), (_, f)) in dr.coefficients().into_iter().zip(df.coefficients()) {
        if (r - f).abs() > 1e-6 {
            return Err(format!("distortion {name} {r}, the file says {f}"));
        }
    }
    Ok(())
}

/// A colour and a depth image decoded and checked against the frame size, or the refusal.
pub(crate) fn decode_pair<'a>(
    color: &'a [u8],
    depth: &'a [u8],
    width: u32,
    height: u32,
) -> Result<(Image<'a>, ColorEncoding, Image<'a>, DepthEncoding), Refusal> {
    let color = Image::decode(color)?;
    let color_encoding = check::color(&color, width, height)?;
    let depth = Image::decode(depth)?;
    let depth_encoding = check::depth(&depth, width, height)?;
    Ok((color, color_encoding, depth, depth_encoding))
}

/// Loans the frames and copies a checked pair into them: one `memcpy` each when the images
/// are packed `rgb8` and little-endian `16UC1` (the loan's layout), a conversion otherwise.
/// Returns the frames and the number of pixels with depth.
pub(crate) fn copy_pair<'io>(
    io: &'io Io,
    header: Header,
    (color, color_encoding): (&Image<'_>, ColorEncoding),
    (depth, depth_encoding): (&Image<'_>, DepthEncoding),
) -> Result<(Frame<'io>, Frame<'io>, u64), StageError> {
    let units = f64::from(DEPTH_UNITS_PER_M);
    if let Some((rgb, mm)) = packed_rgb(color, color_encoding).zip(packed_mm(depth, depth_encoding)) {
        let (rgb_loan, depth_loan) = io.camera.loan_copied(header, units, rgb, mm)?;
        let valid = mm.chunks_exact(2).filter(|d| d != &[0, 0]).count() as u64;
        return Ok((rgb_loan, depth_loan, valid));
    }
    let (mut rgb_loan, mut depth_loan) = io.camera.loan(header, units)?;
    pixels::copy_color(color, color_encoding, rgb_loan.payload_mut())?;
    let px: &mut [u16] =
        bytemuck::try_cast_slice_mut(depth_loan.payload_mut()).map_err(|cast| StageError::DepthNotAligned { cast })?;
    let valid = pixels::copy_depth(depth, depth_encoding, DEPTH_UNITS_PER_M, px)?.valid;
    Ok((rgb_loan, depth_loan, valid))
}

/// An rgb8 image's pixels when its rows are packed: the loan's layout.
fn packed_rgb<'a>(image: &Image<'a>, encoding: ColorEncoding) -> Option<&'a [u8]> {
    let len = image.width as usize * image.height as usize * 3;
    (encoding == ColorEncoding::Rgb8 && image.step as usize == image.width as usize * 3).then(|| &image.data[..len])
}

/// A 16UC1 image's pixels when its rows are packed little-endian millimetres: the loan's layout.
fn packed_mm<'a>(image: &Image<'a>, encoding: DepthEncoding) -> Option<&'a [u8]> {
    let len = image.width as usize * image.height as usize * 2;
    (encoding == DepthEncoding::Mm16 && !image.is_bigendian && image.step as usize == image.width as usize * 2)
        .then(|| &image.data[..len])
}
