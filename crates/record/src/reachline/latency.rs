//! `reachline.LatencyRecord`: one message's latency trail at one boundary.

use super::json_message;

/// The latency trail a message carried when the recorder received it on `boundary`: one hop
/// per stage it passed, oldest first. Transit into a hop is its `recv_ns` minus the previous
/// hop's `send_ns` (or `capture_ns`); work is `send_ns - recv_ns`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatencyRecord {
    /// The service the message was received on (`reachline/default/targets`).
    pub boundary: String,
    /// The frame's sequence number.
    pub seq: u64,
    /// Capture time, ns (CLOCK_MONOTONIC).
    pub capture_ns: i64,
    /// Which detection of the frame the message is about (0 for a message of the whole frame).
    #[serde(default)]
    pub detection_index: u32,
    /// The verdict the message carried (on `gated`, the gate's: `stale` for a reachable one
    /// over the budget); empty for a message without one. Recordings before it read as empty.
    #[serde(default)]
    pub verdict: String,
    /// The hops, oldest first.
    pub hops: Vec<HopRecord>,
}

/// One stage's pass over the message.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HopRecord {
    /// The stage id (`reachline-wire`'s `StageId`: 1 ingest ... 7 record, 100 external).
    pub stage: u16,
    /// The stage's name (`detect`), or empty for an id the recorder does not know.
    pub stage_name: String,
    /// When the stage received its input, ns.
    pub recv_ns: i64,
    /// When the stage sent this message, ns.
    pub send_ns: i64,
}

json_message!(LatencyRecord, "reachline.LatencyRecord", "LatencyRecord.json");
