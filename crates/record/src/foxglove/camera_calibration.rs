//! `foxglove.CameraCalibration`: the intrinsics Foxglove needs to overlay 3D on an image.

use super::{finite, foxglove_schema, schema};
use crate::proto::Proto;
use crate::{Encode, RecordError, Schema};

/// `foxglove.CameraCalibration`, ROS `sensor_msgs/CameraInfo` conventions: row-major `K`
/// (3x3 intrinsics), `R` (3x3 rectification), `P` (3x4 projection), distortion `D` in the
/// order `distortion_model` defines (`plumb_bob`: k1 k2 p1 p2 k3; `kannala_brandt`: k1..k4;
/// `rational_polynomial`: k1 k2 p1 p2 k3 k4 k5 k6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraCalibration<'a> {
    /// Time the calibration applies from, ns.
    pub timestamp_ns: u64,
    /// The camera's optical frame; images with this `frame_id` use this calibration.
    pub frame_id: &'a str,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// `plumb_bob`, `kannala_brandt` or `rational_polynomial` (empty: no distortion).
    pub distortion_model: &'a str,
    /// Distortion coefficients.
    pub d: &'a [f64],
    /// Intrinsic matrix `[fx 0 cx; 0 fy cy; 0 0 1]`, row-major.
    pub k: [f64; 9],
    /// Rectification rotation, row-major (identity for a monocular camera).
    pub r: [f64; 9],
    /// Projection matrix `[fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]`, row-major.
    pub p: [f64; 12],
}

foxglove_schema!(CameraCalibration<'_>, "foxglove.CameraCalibration", "CameraCalibration.bin");

impl CameraCalibration<'_> {
    /// The identity rotation for `r`.
    pub const IDENTITY_R: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

    /// A pinhole camera: `K` from `fx, fy, cx, cy`, `R` identity, `P = [K | 0]`, no distortion
    /// model; set `distortion_model` and `d` for a distorted lens.
    pub fn pinhole(
        timestamp_ns: u64,
        frame_id: &str,
        width: u32,
        height: u32,
        [fx, fy, cx, cy]: [f64; 4],
    ) -> CameraCalibration<'_> {
        CameraCalibration {
            timestamp_ns,
            frame_id,
            width,
            height,
            distortion_model: "",
            d: &[],
            k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            r: Self::IDENTITY_R,
            p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        }
    }
}

impl Encode for CameraCalibration<'_> {
    const SCHEMA_NAME: &'static str = CameraCalibration::SCHEMA_NAME;

    fn schema() -> Schema<'static> {
        schema(CameraCalibration::SCHEMA_NAME, CameraCalibration::DESCRIPTOR)
    }

    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError> {
        let name = Self::SCHEMA_NAME;
        finite(name, "D", self.d)?;
        finite(name, "K", &self.k)?;
        finite(name, "R", &self.r)?;
        finite(name, "P", &self.p)?;
        let mut m = Proto::new(buf);
        m.time(1, self.timestamp_ns);
        m.fixed32(2, self.width);
        m.fixed32(3, self.height);
        m.string(4, self.distortion_model);
        m.packed_doubles(5, self.d);
        m.packed_doubles(6, &self.k);
        m.packed_doubles(7, &self.r);
        m.packed_doubles(8, &self.p);
        m.string(9, self.frame_id);
        Ok(())
    }
}
