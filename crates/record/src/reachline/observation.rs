//! `reachline.Observation`: a calibration target seen by the camera, a hand-eye refinement's input.

use super::{PoseRecord, json_message};

/// A calibration target T's pose `X_CT` in the camera's optical frame C at the frame's capture
/// time (`reachline-wire`'s `Observation`); refinement pairs it with `X_WB` at the same time.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationRecord {
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns.
    pub capture_ns: i64,
    /// The camera's optical frame C (`camera_optical`).
    pub frame: String,
    /// The target's frame T (`calibration_target`).
    pub target: String,
    /// The target's pose in the camera's optical frame (p in m).
    pub X_CT: PoseRecord,
}

json_message!(ObservationRecord, "reachline.Observation", "Observation.json");
