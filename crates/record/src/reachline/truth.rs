//! `reachline.GroundTruth`: what a perfect pipeline would have reported for one frame.

use super::{PoseRecord, json_message};

/// Ground truth for one frame from a synthetic source (`reachline-wire`'s `GroundTruth`): the
/// true body and camera poses in the world W and the true point behind each detection.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthRecord {
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns.
    pub capture_ns: i64,
    /// The body's true pose in the world at capture time.
    pub X_WB: PoseRecord,
    /// The camera's (optical frame's) true pose in the world at capture time.
    pub X_WC: PoseRecord,
    /// One per detection.
    pub points: Vec<TruthPointRecord>,
}

/// The true surface point behind one detection's pixel.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthPointRecord {
    /// Which detection of the frame it belongs to.
    pub detection_index: u32,
    /// The first surface the detection pixel's ray meets, in the world frame, m (exact
    /// geometry: no depth noise, no extrinsic error; meaningless when `surface` is -2).
    pub p_W: [f64; 3],
    /// The object hit (its index in the world file, >= 0), -1 for the ground, -2 for nothing.
    pub surface: i32,
}

json_message!(TruthRecord, "reachline.GroundTruth", "GroundTruth.json");
