//! `reachline.Detections`: what the detector found in one frame.

use super::json_message;

/// The detections in one frame, possibly none (`reachline-wire`'s `Detections`). Pixels follow
/// OpenCV: centres at integer coordinates, `u` the column and `v` the row.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectionsRecord {
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns.
    pub capture_ns: i64,
    /// The camera's optical frame the pixels are in (`camera_optical`).
    pub frame: String,
    /// The detections, in detection order (their index is `detection_index` elsewhere).
    pub detections: Vec<DetectionRecord>,
}

/// One detected object: its pixel, box, score and class.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectionRecord {
    /// The pixel to back-project (e.g. the blob's centroid), column, px.
    pub u: f64,
    /// The pixel to back-project, row, px.
    pub v: f64,
    /// The bounding box's smallest column, px.
    pub box_min_u: f64,
    /// The bounding box's smallest row, px.
    pub box_min_v: f64,
    /// The bounding box's largest column, px (>= `box_min_u`).
    pub box_max_u: f64,
    /// The bounding box's largest row, px (>= `box_min_v`).
    pub box_max_v: f64,
    /// Confidence, 0 to 1.
    pub score: f64,
    /// The detector's class id.
    pub class: u16,
}

json_message!(DetectionsRecord, "reachline.Detections", "Detections.json");
