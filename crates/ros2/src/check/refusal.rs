//! [`Refusal`]: why a decoded message is not used.

use reachline_camera::CameraError;

use crate::cdr::CdrError;
use crate::msg::TimeError;

/// Why a message was refused. [`Refusal::label`] is its stable counter name, the Display names
/// the field and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The bytes are not the message they claim to be.
    #[error("malformed CDR: {0}")]
    MalformedCdr(#[from] CdrError),
    /// A header stamp whose nanoseconds are a second or more.
    #[error("header.{0}")]
    BadStamp(#[from] TimeError),
    /// An image encoding this path does not take.
    #[error("encoding `{encoding}` is not supported for {role} images (accepted: {accepted})")]
    UnsupportedEncoding {
        /// `colour` or `depth`.
        role: &'static str,
        /// The message's encoding.
        encoding: String,
        /// What would be taken.
        accepted: &'static str,
    },
    /// The image is not the size the camera is calibrated for.
    #[error("image is {width}x{height}, the camera is {expected_width}x{expected_height}")]
    SizeMismatch {
        /// The message's width.
        width: u32,
        /// The message's height.
        height: u32,
        /// The expected width.
        expected_width: u32,
        /// The expected height.
        expected_height: u32,
    },
    /// A row's bytes (`step`) cannot hold `width` pixels.
    #[error("step = {step} B is shorter than a row of {width} pixels of {bytes_per_pixel} B ({min} B)")]
    StepTooShort {
        /// The message's step.
        step: u32,
        /// The message's width.
        width: u32,
        /// Bytes per pixel of its encoding.
        bytes_per_pixel: u32,
        /// `width * bytes_per_pixel`.
        min: u64,
    },
    /// `data` holds fewer than `step * height` bytes.
    #[error("data has {len} B, fewer than step * height = {step} * {height} = {need} B")]
    DataTooShort {
        /// The data's length.
        len: usize,
        /// The message's step.
        step: u32,
        /// The message's height.
        height: u32,
        /// `step * height`.
        need: u64,
    },
    /// `data` holds more than `step * height` bytes, which `sensor_msgs/msg/Image` says it is:
    /// `width`, `height` or `step` do not describe the data.
    #[error("data has {len} B, more than step * height = {step} * {height} = {need} B")]
    DataTooLong {
        /// The data's length.
        len: usize,
        /// The message's step.
        step: u32,
        /// The message's height.
        height: u32,
        /// `step * height`.
        need: u64,
    },
    /// The caller's output buffer is not the image's size (a caller bug, not the message's).
    #[error("output buffer has {len} elements, the {width}x{height} image needs {need}")]
    OutputSize {
        /// The buffer's length.
        len: usize,
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
        /// What it needs.
        need: u64,
    },
    /// A depth scale of 0 units per metre (a caller bug).
    #[error("depth units per metre must be positive, got {units_per_m}")]
    BadDepthUnits {
        /// The scale asked for.
        units_per_m: u16,
    },
    /// A NaN or infinity in `k`, `d`, `r` or `p`.
    #[error("camera_info.{field}[{index}] = {value} must be finite")]
    NonFiniteCameraInfo {
        /// `k`, `d`, `r` or `p`.
        field: &'static str,
        /// The element.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `k` is not a pinhole matrix with positive focal lengths, or the camera cannot be built
    /// from it.
    #[error("camera_info: {reason}")]
    BadIntrinsics {
        /// What is wrong, with the values.
        reason: String,
    },
    /// A `distortion_model` that is not one of ROS's three.
    #[error(
        "camera_info.distortion_model `{model}` is not supported (accepted: plumb_bob, rational_polynomial, \
         equidistant, or empty with no nonzero coefficient)"
    )]
    UnknownDistortionModel {
        /// The message's model.
        model: String,
    },
    /// `d` does not have the model's number of coefficients.
    #[error("camera_info.d has {len} coefficients, {model} has {expected}")]
    DistortionLength {
        /// The model.
        model: String,
        /// `d.len()`.
        len: usize,
        /// The model's count.
        expected: usize,
    },
    /// Binning other than 0 or 1: the intrinsics would have to be rescaled.
    #[error("camera_info binning {binning_x}x{binning_y} is not supported (only 0 or 1)")]
    UnsupportedBinning {
        /// `binning_x`.
        binning_x: u32,
        /// `binning_y`.
        binning_y: u32,
    },
    /// A region of interest smaller than the image: the images would be crops the intrinsics do
    /// not describe.
    #[error(
        "camera_info.roi {width}x{height} at ({x_offset}, {y_offset}) is not the full {image_width}x{image_height} \
         image (cropped images are not supported)"
    )]
    UnsupportedRoi {
        /// `roi.x_offset`.
        x_offset: u32,
        /// `roi.y_offset`.
        y_offset: u32,
        /// `roi.width`.
        width: u32,
        /// `roi.height`.
        height: u32,
        /// The calibrated width.
        image_width: u32,
        /// The calibrated height.
        image_height: u32,
    },
    /// A NaN or infinity in a transform.
    #[error("transform {parent} -> {child}: {field} = {value} must be finite")]
    NonFiniteTransform {
        /// `header.frame_id`.
        parent: String,
        /// `child_frame_id`.
        child: String,
        /// `translation.x`, `rotation.w`, ...
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A rotation whose norm is not 1: refused, not renormalised, as it usually means the
    /// components are not what they claim (a wrong order, degrees, a zero quaternion).
    #[error(
        "transform {parent} -> {child}: rotation [{x}, {y}, {z}, {w}] (x, y, z, w) has norm {norm}, not 1 \
         within {}",
        super::QUATERNION_NORM_TOLERANCE
    )]
    NonUnitQuaternion {
        /// `header.frame_id`.
        parent: String,
        /// `child_frame_id`.
        child: String,
        /// `rotation.x`.
        x: f64,
        /// `rotation.y`.
        y: f64,
        /// `rotation.z`.
        z: f64,
        /// `rotation.w`.
        w: f64,
        /// Its norm.
        norm: f64,
    },
    /// A transform with an empty parent or child frame id (tf2 refuses these too).
    #[error("transform {parent:?} -> {child:?}: the {which} frame id is empty")]
    EmptyFrameId {
        /// `header.frame_id`.
        parent: String,
        /// `child_frame_id`.
        child: String,
        /// `parent` or `child`.
        which: &'static str,
    },
    /// A transform of a frame in itself (tf2 refuses these too).
    #[error("transform {frame} -> {frame}: a frame cannot be its own parent")]
    SelfTransform {
        /// The frame.
        frame: String,
    },
}

impl Refusal {
    /// Every label [`Refusal::label`] returns, for registering counters up front.
    pub const LABELS: &[&str] = &[
        "malformed_cdr",
        "bad_stamp",
        "unsupported_encoding",
        "size_mismatch",
        "step_too_short",
        "data_too_short",
        "data_too_long",
        "output_size",
        "bad_depth_units",
        "non_finite_camera_info",
        "bad_intrinsics",
        "unknown_distortion_model",
        "distortion_length",
        "unsupported_binning",
        "unsupported_roi",
        "non_finite_transform",
        "non_unit_quaternion",
        "empty_frame_id",
        "self_transform",
    ];

    /// The stable snake_case name to count this refusal under (one of [`Self::LABELS`]).
    pub fn label(&self) -> &'static str {
        match self {
            Self::MalformedCdr(_) => "malformed_cdr",
            Self::BadStamp(_) => "bad_stamp",
            Self::UnsupportedEncoding { .. } => "unsupported_encoding",
            Self::SizeMismatch { .. } => "size_mismatch",
            Self::StepTooShort { .. } => "step_too_short",
            Self::DataTooShort { .. } => "data_too_short",
            Self::DataTooLong { .. } => "data_too_long",
            Self::OutputSize { .. } => "output_size",
            Self::BadDepthUnits { .. } => "bad_depth_units",
            Self::NonFiniteCameraInfo { .. } => "non_finite_camera_info",
            Self::BadIntrinsics { .. } => "bad_intrinsics",
            Self::UnknownDistortionModel { .. } => "unknown_distortion_model",
            Self::DistortionLength { .. } => "distortion_length",
            Self::UnsupportedBinning { .. } => "unsupported_binning",
            Self::UnsupportedRoi { .. } => "unsupported_roi",
            Self::NonFiniteTransform { .. } => "non_finite_transform",
            Self::NonUnitQuaternion { .. } => "non_unit_quaternion",
            Self::EmptyFrameId { .. } => "empty_frame_id",
            Self::SelfTransform { .. } => "self_transform",
        }
    }
}

impl From<CameraError> for Refusal {
    fn from(e: CameraError) -> Self {
        Refusal::BadIntrinsics { reason: e.to_string() }
    }
}
