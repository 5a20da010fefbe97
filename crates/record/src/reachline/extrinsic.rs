//! `reachline.ExtrinsicUpdate`: a new camera mounting `X_BC`, configured or refined.

use super::{PoseRecord, json_message};

/// The camera extrinsic backproject uses from now on (`reachline-wire`'s `Extrinsic`): the
/// optical frame `child` (C) in the body frame `frame` (B), with its quality.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExtrinsicUpdate {
    /// Sequence number of the update.
    pub seq: u64,
    /// Time the extrinsic applies from, ns.
    pub capture_ns: i64,
    /// The body frame B.
    pub frame: String,
    /// The camera's optical frame C.
    pub child: String,
    /// The camera's pose in the body.
    pub X_BC: PoseRecord,
    /// 1 for the configured extrinsic, +1 per refinement.
    pub version: u32,
    /// `config` or `refined`.
    pub source: String,
    /// Hand-eye pairs the refinement used (0 for `config`).
    pub pairs: u32,
    /// Rotation standard deviation, degrees.
    pub std_rotation_deg: f64,
    /// Translation standard deviation, m.
    pub std_translation_m: f64,
    /// RMS rotation residual, degrees.
    pub rms_rotation_deg: f64,
    /// RMS translation residual, m.
    pub rms_translation_m: f64,
}

json_message!(ExtrinsicUpdate, "reachline.ExtrinsicUpdate", "ExtrinsicUpdate.json");
