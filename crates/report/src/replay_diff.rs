//! What a replay changed: the verdicts of a recording and of its replay, detection by detection,
//! over the frames the replay played.

use std::collections::{BTreeMap, BTreeSet};

use reachline_record::Recording;
use reachline_record::reachline::VerdictRecord;
use serde::Serialize;

use crate::ReportError;

/// A detection whose verdict or place differs between the two runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Difference {
    /// The frame.
    pub seq: u64,
    /// The detection.
    pub detection_index: u32,
    /// Its verdict in the recording (`-` when it had none).
    pub recorded: String,
    /// Its verdict in the replay (`-` when it had none).
    pub replayed: String,
    /// How far its world position moved, m (0 when one side has no verdict).
    pub moved_m: f64,
}

/// The recording against its replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerdictDiff {
    /// Frames with verdicts in the replay.
    pub frames: usize,
    /// Detections with a verdict in both.
    pub compared: usize,
    /// Of those, the same verdict.
    pub same_verdict: usize,
    /// The largest distance between a detection's two world positions, m.
    pub max_moved_m: f64,
    /// Verdicts of the replayed frames only in the recording.
    pub only_recorded: usize,
    /// Verdicts only in the replay.
    pub only_replayed: usize,
    /// Every detection that differs (verdict, or position by more than the tolerance).
    pub differences: Vec<Difference>,
}

fn verdicts(rec: &Recording) -> Result<BTreeMap<(u64, u32), VerdictRecord>, ReportError> {
    let Some(topic) = rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with("/verdicts")) else {
        return Ok(BTreeMap::new());
    };
    let mut out = BTreeMap::new();
    for (index, m) in rec.messages_on(&topic).enumerate() {
        let v: VerdictRecord = serde_json::from_slice(&m.data).map_err(|e| ReportError::BadRecord {
            file: rec.path.display().to_string(),
            topic: topic.clone(),
            index,
            message: e.to_string(),
        })?;
        out.insert((v.seq, v.detection_index), v);
    }
    Ok(out)
}

/// Compares the verdicts of `recorded` and `replayed` on the frames `replayed` has; positions
/// closer than `tolerance_m` count as the same.
pub fn verdict_diff(recorded: &Recording, replayed: &Recording, tolerance_m: f64) -> Result<VerdictDiff, ReportError> {
    let (a, b) = (verdicts(recorded)?, verdicts(replayed)?);
    let frames: BTreeSet<u64> = b.keys().map(|k| k.0).collect();
    let mut diff = VerdictDiff {
        frames: frames.len(),
        compared: 0,
        same_verdict: 0,
        max_moved_m: 0.0,
        only_recorded: 0,
        only_replayed: 0,
        differences: Vec::new(),
    };
    let keys: BTreeSet<(u64, u32)> = a.keys().filter(|k| frames.contains(&k.0)).chain(b.keys()).copied().collect();
    for key in keys {
        let (va, vb) = (a.get(&key), b.get(&key));
        let label = |v: Option<&VerdictRecord>| v.map_or("-".to_string(), |v| v.verdict.clone());
        let moved = match (va, vb) {
            (Some(x), Some(y)) => {
                diff.compared += 1;
                let d = (0..3).map(|i| (x.p_WT[i] - y.p_WT[i]).powi(2)).sum::<f64>().sqrt();
                // NaN (a point that could not be placed) on both sides is the same place.
                let d = if d.is_nan() && x.p_WT.iter().zip(&y.p_WT).all(|(p, q)| p.is_nan() == q.is_nan()) {
                    0.0
                } else {
                    d
                };
                if x.verdict == y.verdict {
                    diff.same_verdict += 1;
                }
                diff.max_moved_m = diff.max_moved_m.max(if d.is_nan() { f64::INFINITY } else { d });
                d
            }
            (Some(_), None) => {
                diff.only_recorded += 1;
                0.0
            }
            _ => {
                diff.only_replayed += 1;
                0.0
            }
        };
        if label(va) != label(vb) || moved.is_nan() || moved > tolerance_m {
            diff.differences.push(Difference {
                seq: key.0,
                detection_index: key.1,
                recorded: label(va),
                replayed: label(vb),
                moved_m: moved,
            });
        }
    }
    Ok(diff)
}
