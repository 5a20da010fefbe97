//! Accuracy over the run, when the recording has ground truth: how far each placed point is
//! from the true surface point behind its pixel, by the same rule the publish stage scores by,
//! recomputed from the recorded verdicts and truth alone.

use std::collections::HashMap;

use reachline_record::Recording;
use reachline_record::reachline::{TruthRecord, VerdictRecord};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{Percentiles, ReportError};

/// Verdicts that carry no placed point (nothing to score).
const NO_POINT: [&str; 3] = ["invalid_depth", "unresolved_transform", "invalid_input"];

/// `surface` of a truth point whose ray met nothing.
const NO_SURFACE: i32 = -2;

/// World error of every placed point with a truth, overall and per extrinsic version.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Accuracy {
    /// Distance from each placed point to its true surface point, mm.
    pub world_error_mm: Percentiles,
    /// The same for the points placed with each extrinsic version, in version order.
    pub by_extrinsic: Vec<(u32, Percentiles)>,
    /// Verdicts with a point but no truth in the recording (not scored).
    pub unscored: usize,
    /// Seconds since the report's first capture, error mm and extrinsic version of every point.
    #[serde(skip)]
    pub timeline: Vec<(f64, f64, u32)>,
}

fn parse<T: DeserializeOwned>(rec: &Recording, topic: &str) -> Result<Vec<T>, ReportError> {
    rec.messages_on(topic)
        .enumerate()
        .map(|(index, m)| {
            serde_json::from_slice(&m.data).map_err(|e| ReportError::BadRecord {
                file: rec.path.display().to_string(),
                topic: topic.to_string(),
                index,
                message: e.to_string(),
            })
        })
        .collect()
}

fn topic_ending(rec: &Recording, tail: &str) -> Option<String> {
    rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with(tail))
}

/// The accuracy of `rec`'s verdicts against its truth; `None` without both channels.
/// `t0_ns` is the capture time the timeline counts from.
#[allow(non_snake_case)] // p_W: a point in the world frame
pub fn accuracy(rec: &Recording, t0_ns: i64) -> Result<Option<Accuracy>, ReportError> {
    let (Some(verdicts), Some(truth)) = (topic_ending(rec, "/verdicts"), topic_ending(rec, "/truth")) else {
        return Ok(None);
    };
    let truths: Vec<TruthRecord> = parse(rec, &truth)?;
    if truths.is_empty() {
        return Ok(None);
    }
    let mut by_key: HashMap<(u64, u32), [f64; 3]> = HashMap::new();
    for t in &truths {
        for p in t.points.iter().filter(|p| p.surface != NO_SURFACE) {
            by_key.insert((t.seq, p.detection_index), p.p_W);
        }
    }
    let known_seqs: std::collections::HashSet<u64> = truths.iter().map(|t| t.seq).collect();
    let mut timeline = Vec::new();
    let mut unscored = 0;
    for v in parse::<VerdictRecord>(rec, &verdicts)? {
        if NO_POINT.contains(&v.verdict.as_str()) {
            continue;
        }
        let Some(p_W) = by_key.get(&(v.seq, v.detection_index)) else {
            // A ray that met nothing has a truth and no point to score; a missing frame is unscored.
            if !known_seqs.contains(&v.seq) {
                unscored += 1;
            }
            continue;
        };
        let e = ((v.p_WT[0] - p_W[0]).powi(2) + (v.p_WT[1] - p_W[1]).powi(2) + (v.p_WT[2] - p_W[2]).powi(2)).sqrt();
        timeline.push(((v.capture_ns - t0_ns) as f64 * 1e-9, e * 1e3, v.extrinsic_version));
    }
    if timeline.is_empty() {
        return Ok(None);
    }
    timeline.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut versions: Vec<u32> = timeline.iter().map(|p| p.2).collect();
    versions.sort_unstable();
    versions.dedup();
    let errors = |version: Option<u32>| -> Vec<f64> {
        timeline.iter().filter(|p| version.is_none_or(|v| p.2 == v)).map(|p| p.1).collect()
    };
    Ok(Some(Accuracy {
        world_error_mm: Percentiles::of(&errors(None)),
        by_extrinsic: versions.iter().map(|&v| (v, Percentiles::of(&errors(Some(v))))).collect(),
        unscored,
        timeline,
    }))
}
