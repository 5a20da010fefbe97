//! `sensor_msgs/msg/CameraInfo` and its `RegionOfInterest`.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::Header;

/// `sensor_msgs/msg/RegionOfInterest`: the sub-window of the sensor the images hold; all zeros
/// means the full image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegionOfInterest {
    /// Leftmost column.
    pub x_offset: u32,
    /// Topmost row.
    pub y_offset: u32,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Whether a rectified image should be computed for the window.
    pub do_rectify: bool,
}

impl RegionOfInterest {
    /// The ROS name.
    pub const TYPE: &str = "sensor_msgs/msg/RegionOfInterest";

    /// Reads the layout.
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self { x_offset: r.u32()?, y_offset: r.u32()?, height: r.u32()?, width: r.u32()?, do_rectify: r.bool()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.u32(self.x_offset);
        w.u32(self.y_offset);
        w.u32(self.height);
        w.u32(self.width);
        w.bool(self.do_rectify);
    }
}

/// `sensor_msgs/msg/CameraInfo`: the calibration of the images published beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// Capture time and the optical frame.
    pub header: Header,
    /// Calibrated image rows.
    pub height: u32,
    /// Calibrated image columns.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, `equidistant` (`sensor_msgs/distortion_models.hpp`).
    pub distortion_model: String,
    /// Distortion coefficients, as many as the model has.
    pub d: Vec<f64>,
    /// Intrinsic matrix, row-major: `[fx, 0, cx, 0, fy, cy, 0, 0, 1]`.
    pub k: [f64; 9],
    /// Rectification rotation (stereo), row-major.
    pub r: [f64; 9],
    /// Projection matrix of the rectified image, row-major 3x4.
    pub p: [f64; 12],
    /// Horizontal binning (0 and 1 both mean none).
    pub binning_x: u32,
    /// Vertical binning (0 and 1 both mean none).
    pub binning_y: u32,
    /// The sensor window the images hold.
    pub roi: RegionOfInterest,
}

impl CameraInfo {
    /// The ROS name.
    pub const TYPE: &str = "sensor_msgs/msg/CameraInfo";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let info = Self::read(&mut r)?;
        r.finish()?;
        Ok(info)
    }

    /// Reads the layout.
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(CameraInfo {
            header: Header::read(r)?,
            height: r.u32()?,
            width: r.u32()?,
            distortion_model: r.string()?.to_owned(),
            d: r.f64_seq()?,
            k: r.f64_array()?,
            r: r.f64_array()?,
            p: r.f64_array()?,
            binning_x: r.u32()?,
            binning_y: r.u32()?,
            roi: RegionOfInterest::read(r)?,
        })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(400);
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.distortion_model);
        w.f64_seq(&self.d);
        w.f64_array(&self.k);
        w.f64_array(&self.r);
        w.f64_array(&self.p);
        w.u32(self.binning_x);
        w.u32(self.binning_y);
        self.roi.write(w);
    }
}
