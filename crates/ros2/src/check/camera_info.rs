//! [`camera_info`]: a `CameraInfo` to a [`Camera`].

use std::str::FromStr;

use reachline_camera::{Camera, Distortion, Intrinsics, ModelName};

use crate::check::Refusal;
use crate::msg::CameraInfo;

/// The camera a `CameraInfo` describes: the raw image's size, `K` and `D`.
///
/// Refused unless every number is finite, `k` is a pinhole matrix
/// `[fx, 0, cx, 0, fy, cy, 0, 0, 1]` with `fx, fy > 0` (no skew: reachline's model has none),
/// the model is `plumb_bob` (5), `rational_polynomial` (8) or `equidistant` (4) with that many
/// coefficients, or empty with none nonzero (no distortion, what an uncalibrated simulator
/// sends), binning is 0 or 1 and the region of interest is the whole image. `r` and `p`
/// describe the rectified image, which the pipeline does not use: they are only checked finite.
pub fn camera_info(info: &CameraInfo) -> Result<Camera, Refusal> {
    let (binning_x, binning_y) = (info.binning_x, info.binning_y);
    if binning_x > 1 || binning_y > 1 {
        return Err(Refusal::UnsupportedBinning { binning_x, binning_y });
    }
    let roi = info.roi;
    let whole = (roi.x_offset, roi.y_offset) == (0, 0)
        && ((roi.width, roi.height) == (0, 0) || (roi.width, roi.height) == (info.width, info.height));
    if !whole {
        return Err(Refusal::UnsupportedRoi {
            x_offset: roi.x_offset,
            y_offset: roi.y_offset,
            width: roi.width,
            height: roi.height,
            image_width: info.width,
            image_height: info.height,
        });
    }
    for (field, values) in [("k", &info.k[..]), ("d", &info.d[..]), ("r", &info.r[..]), ("p", &info.p[..])] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Refusal::NonFiniteCameraInfo { field, index, value });
        }
    }
    let k = &info.k;
    if k.iter().all(|&v| v == 0.0) {
        return Err(Refusal::BadIntrinsics { reason: "k is all zeros: the camera is not calibrated".into() });
    }
    if k[1] != 0.0 {
        return Err(Refusal::BadIntrinsics { reason: format!("k[1] (skew) = {} must be 0", k[1]) });
    }
    if [k[3], k[6], k[7]] != [0.0; 3] || k[8] != 1.0 {
        return Err(Refusal::BadIntrinsics {
            reason: format!("k = {k:?} is not a pinhole matrix [fx, 0, cx, 0, fy, cy, 0, 0, 1]"),
        });
    }
    let distortion = distortion(&info.distortion_model, &info.d)?;
    Ok(Camera::new(info.width, info.height, Intrinsics::new(k[0], k[4], k[2], k[5]), distortion)?)
}

fn distortion(model: &str, d: &[f64]) -> Result<Distortion, Refusal> {
    let name = match model {
        "" if d.iter().all(|&c| c == 0.0) => return Ok(Distortion::None),
        // ROS's names only: ModelName also takes aliases no ROS driver sends.
        "plumb_bob" | "rational_polynomial" | "equidistant" => {
            ModelName::from_str(model).expect("the camera crate takes ROS's distortion model names")
        }
        _ => return Err(Refusal::UnknownDistortionModel { model: model.to_owned() }),
    };
    name.with_coefficients(d).ok_or_else(|| Refusal::DistortionLength {
        model: model.to_owned(),
        len: d.len(),
        expected: name.coefficient_count(),
    })
}
