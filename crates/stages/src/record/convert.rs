//! Wire messages (validated) to their recorded form: the project's JSON records, with codes
//! spelled out, and the times kept as the wire has them (`CLOCK_MONOTONIC` ns).

use reachline_record::reachline::{
    DetectionRecord, DetectionsRecord, ExtrinsicUpdate, HopRecord, LatencyRecord, ObservationRecord, PointRecord,
    PointsRecord, PoseRecord, TruthPointRecord, TruthRecord, VerdictRecord,
};
use reachline_wire::{
    Detections, Extrinsic, ExtrinsicSource, FrameName, GroundTruth, Observation, PointStatus, Points, Pose, Target,
    Verdict,
};

fn name(f: &FrameName) -> String {
    f.as_str().unwrap_or("?").to_string()
}

fn pose(p: &Pose) -> PoseRecord {
    PoseRecord { p: p.p, q: p.q }
}

/// A target's latency trail, with its detection and verdict.
pub fn latency(boundary: &str, target: &Target) -> LatencyRecord {
    let header = &target.header;
    LatencyRecord {
        boundary: boundary.to_string(),
        seq: header.seq,
        capture_ns: header.capture_ns,
        detection_index: target.detection_index,
        verdict: target.verdict().map_or("unknown", Verdict::as_str).to_string(),
        hops: header
            .trail
            .iter()
            .map(|h| HopRecord {
                stage: h.stage.0,
                stage_name: h.stage.name().unwrap_or("unknown").to_string(),
                recv_ns: h.recv_ns,
                send_ns: h.send_ns,
            })
            .collect(),
    }
}

/// A frame's detections.
pub fn detections(d: &Detections) -> DetectionsRecord {
    DetectionsRecord {
        seq: d.header.seq,
        capture_ns: d.header.capture_ns,
        frame: name(&d.header.frame),
        detections: d
            .as_slice()
            .iter()
            .map(|x| DetectionRecord {
                u: x.u,
                v: x.v,
                box_min_u: x.box_min_u,
                box_min_v: x.box_min_v,
                box_max_u: x.box_max_u,
                box_max_v: x.box_max_v,
                score: f64::from(x.score),
                class: x.class,
            })
            .collect(),
    }
}

/// A frame's points in the body frame.
pub fn points(p: &Points) -> PointsRecord {
    PointsRecord {
        seq: p.header.seq,
        capture_ns: p.header.capture_ns,
        frame: name(&p.header.frame),
        X_WB: pose(&p.X_WB),
        extrinsic_version: p.extrinsic_version,
        points: p
            .as_slice()
            .iter()
            .map(|x| PointRecord {
                p: x.p,
                covariance: x.covariance,
                status: PointStatus::from_code(x.status).map_or("unknown", PointStatus::as_str).to_string(),
                detection_index: x.detection_index,
                score: f64::from(x.score),
                class: x.class,
            })
            .collect(),
    }
}

/// A verdict or a published target.
pub fn verdict(t: &Target) -> VerdictRecord {
    VerdictRecord {
        seq: t.header.seq,
        capture_ns: t.header.capture_ns,
        frame: name(&t.header.frame),
        world_frame: name(&t.world_frame),
        detection_index: t.detection_index,
        class: t.class,
        score: f64::from(t.score),
        verdict: t.verdict().map_or("unknown", |v| v.as_str()).to_string(),
        p_BT: t.p_BT,
        q_BT: t.q_BT,
        p_WT: t.p_WT,
        q_WT: t.q_WT,
        cov_p_BT: t.cov_p_BT,
        cov_p_WT: t.cov_p_WT,
        sigma_m: t.sigma_m,
        margin_m: t.margin_m,
        clearance_m: t.clearance_m,
        extrinsic_version: t.extrinsic_version,
    }
}

/// An extrinsic version from refine.
pub fn extrinsic(e: &Extrinsic) -> ExtrinsicUpdate {
    ExtrinsicUpdate {
        seq: e.header.seq,
        capture_ns: e.header.capture_ns,
        frame: name(&e.header.frame),
        child: name(&e.child),
        X_BC: pose(&e.X_BC),
        version: e.version,
        source: ExtrinsicSource::from_code(e.source).map_or("unknown", ExtrinsicSource::as_str).to_string(),
        pairs: e.pairs,
        std_rotation_deg: e.std_rotation_deg,
        std_translation_m: e.std_translation_m,
        rms_rotation_deg: e.rms_rotation_deg,
        rms_translation_m: e.rms_translation_m,
    }
}

/// A frame's ground truth.
pub fn truth(g: &GroundTruth) -> TruthRecord {
    TruthRecord {
        seq: g.header.seq,
        capture_ns: g.header.capture_ns,
        X_WB: pose(&g.X_WB),
        X_WC: pose(&g.X_WC),
        points: g
            .as_slice()
            .iter()
            .map(|p| TruthPointRecord { detection_index: p.detection_index, p_W: p.p_W, surface: p.surface })
            .collect(),
    }
}

/// A calibration target observation.
pub fn observation(o: &Observation) -> ObservationRecord {
    ObservationRecord {
        seq: o.header.seq,
        capture_ns: o.header.capture_ns,
        frame: name(&o.header.frame),
        target: name(&o.target),
        X_CT: pose(&o.X_CT),
    }
}

#[cfg(test)]
mod tests {
    use reachline_record::reachline::VerdictRecord;
    use reachline_wire::Verdict;

    /// A recording's verdict names are the wire's, every one of them: a verdict the schema does
    /// not list would make the recording fail its own schema in Foxglove or the PyPI reader.
    #[test]
    fn the_recorded_verdict_schema_lists_every_wire_verdict() {
        let schema: serde_json::Value = serde_json::from_str(VerdictRecord::JSON_SCHEMA).unwrap();
        let listed: Vec<&str> =
            schema["properties"]["verdict"]["enum"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        let wire: Vec<&str> = Verdict::ALL.iter().map(|v| v.as_str()).collect();
        assert_eq!(listed, wire);
    }
}
