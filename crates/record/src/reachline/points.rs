//! `reachline.Points`: one frame's back-projected detections.

use super::{PoseRecord, json_message};

/// The points back-projection placed for one frame (`reachline-wire`'s `Points`), in the
/// camera's optical frame, with the body pose `X_WB` at capture time.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsRecord {
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns.
    pub capture_ns: i64,
    /// The frame the points are in (`camera_optical`).
    pub frame: String,
    /// The body's pose in the world at capture time.
    pub X_WB: PoseRecord,
    /// The extrinsic version used.
    pub extrinsic_version: u32,
    /// One per detection, in detection order.
    pub points: Vec<PointRecord>,
}

/// One back-projected detection.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRecord {
    /// Position, m (meaningless unless `status` is `ok`).
    pub p: [f64; 3],
    /// Covariance of `p`, row-major 3x3, m^2.
    pub covariance: [f64; 9],
    /// `ok`, `invalid_depth`, `outside_image`, `no_convergence`, `behind_camera`,
    /// `outside_fov` or `unresolved_transform`.
    pub status: String,
    /// Which detection this is.
    pub detection_index: u32,
    /// The detection's score, 0 to 1.
    pub score: f64,
    /// The detection's class id.
    pub class: u16,
}

json_message!(PointsRecord, "reachline.Points", "Points.json");
