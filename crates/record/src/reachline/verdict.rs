//! `reachline.Verdict`: one detection's target and the reach check's verdict on it.

use super::json_message;

/// One target with its verdict, as the reach stage sent it (`reachline-wire`'s `Target`).
/// Monogram names: `p_BT` is target T's position in base frame B, `q_WT` its orientation in
/// world W.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerdictRecord {
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns.
    pub capture_ns: i64,
    /// The base frame B (`base_link`).
    pub frame: String,
    /// The world frame W (`world`).
    pub world_frame: String,
    /// Which detection of the frame this is.
    pub detection_index: u32,
    /// The detection's class id.
    pub class: u16,
    /// The detection's score, 0 to 1.
    pub score: f64,
    /// `reachable`, `invalid_input`, `keep_out`, `in_collision`, `outside_envelope`,
    /// `approach_blocked`, `invalid_depth`, `unresolved_transform`, `stale`, `uncertain`,
    /// `no_ik_solution`, `joint_limit`, `self_collision` or `arm_collision` (the wire's
    /// `Verdict::as_str`).
    pub verdict: String,
    /// Position in B, m.
    pub p_BT: [f64; 3],
    /// Orientation in B, `[x, y, z, w]`.
    pub q_BT: [f64; 4],
    /// Position in W, m.
    pub p_WT: [f64; 3],
    /// Orientation in W, `[x, y, z, w]`.
    pub q_WT: [f64; 4],
    /// Covariance of `p_BT`, row-major 3x3, m^2.
    pub cov_p_BT: [f64; 9],
    /// Covariance of `p_WT`, row-major 3x3, m^2.
    pub cov_p_WT: [f64; 9],
    /// Standard deviation along the position's worst direction, m.
    pub sigma_m: f64,
    /// How far inside the reach envelope, m.
    pub margin_m: f64,
    /// Distance to the nearest obstacle, m.
    pub clearance_m: f64,
    /// The extrinsic version the point was placed with.
    pub extrinsic_version: u32,
}

json_message!(VerdictRecord, "reachline.Verdict", "Verdict.json");
