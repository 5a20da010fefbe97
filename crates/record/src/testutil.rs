//! Sample messages for the unit tests.

use crate::reachline::{
    DetectionRecord, DetectionsRecord, ExtrinsicUpdate, HopRecord, LatencyRecord, ObservationRecord, PointRecord,
    PointsRecord, PoseRecord, TruthPointRecord, TruthRecord, VerdictRecord,
};

pub(crate) fn latency() -> LatencyRecord {
    LatencyRecord {
        boundary: "reachline/default/targets".into(),
        seq: 7,
        capture_ns: 1_000,
        detection_index: 2,
        verdict: "stale".into(),
        hops: vec![
            HopRecord { stage: 1, stage_name: "ingest".into(), recv_ns: 1_000, send_ns: 1_010 },
            HopRecord { stage: 2, stage_name: "detect".into(), recv_ns: 1_050, send_ns: 1_400 },
        ],
    }
}

pub(crate) fn verdict() -> VerdictRecord {
    VerdictRecord {
        seq: 7,
        capture_ns: 1_000,
        frame: "base_link".into(),
        world_frame: "world".into(),
        detection_index: 0,
        class: 2,
        score: 0.75,
        verdict: "reachable".into(),
        p_BT: [0.5, -0.1, 0.3],
        q_BT: [0.0, 0.0, 0.0, 1.0],
        p_WT: [1.5, 2.0, 0.3],
        q_WT: [0.0, 0.0, 0.0, 1.0],
        cov_p_BT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
        cov_p_WT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
        sigma_m: 0.01,
        margin_m: 0.2,
        clearance_m: 0.1,
        extrinsic_version: 1,
    }
}

pub(crate) fn points() -> PointsRecord {
    PointsRecord {
        seq: 7,
        capture_ns: 1_000,
        frame: "camera_optical".into(),
        X_WB: PoseRecord { p: [1.0, 2.0, 0.0], q: [0.0, 0.0, 0.0, 1.0] },
        extrinsic_version: 1,
        points: vec![PointRecord {
            p: [0.2, -0.1, 2.0],
            covariance: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 4e-4],
            status: "ok".into(),
            detection_index: 0,
            score: 0.75,
            class: 2,
        }],
    }
}

pub(crate) fn extrinsic() -> ExtrinsicUpdate {
    ExtrinsicUpdate {
        seq: 1,
        capture_ns: 0,
        frame: "base_link".into(),
        child: "camera_optical".into(),
        X_BC: PoseRecord { p: [0.3, 0.0, 0.8], q: [-0.5, 0.5, -0.5, 0.5] },
        version: 1,
        source: "config".into(),
        pairs: 0,
        std_rotation_deg: 0.0,
        std_translation_m: 0.0,
        rms_rotation_deg: 0.0,
        rms_translation_m: 0.0,
    }
}

pub(crate) fn detections() -> DetectionsRecord {
    DetectionsRecord {
        seq: 7,
        capture_ns: 1_000,
        frame: "camera_optical".into(),
        detections: vec![DetectionRecord {
            u: 380.0,
            v: 210.5,
            box_min_u: 370.0,
            box_min_v: 200.0,
            box_max_u: 390.0,
            box_max_v: 221.0,
            score: 0.75,
            class: 2,
        }],
    }
}

pub(crate) fn truth() -> TruthRecord {
    TruthRecord {
        seq: 7,
        capture_ns: 1_000,
        X_WB: PoseRecord { p: [1.0, 2.0, 0.0], q: [0.0, 0.0, 0.0, 1.0] },
        X_WC: PoseRecord { p: [1.3, 2.0, 0.8], q: [-0.5, 0.5, -0.5, 0.5] },
        points: vec![
            TruthPointRecord { detection_index: 0, p_W: [3.3, 1.9, 0.6], surface: 0 },
            TruthPointRecord { detection_index: 1, p_W: [2.5, 2.2, 0.0], surface: -1 },
            TruthPointRecord { detection_index: 2, p_W: [0.0, 0.0, 0.0], surface: -2 },
        ],
    }
}

pub(crate) fn observation() -> ObservationRecord {
    ObservationRecord {
        seq: 7,
        capture_ns: 1_000,
        frame: "camera_optical".into(),
        target: "calibration_target".into(),
        X_CT: PoseRecord { p: [0.05, -0.02, 0.6], q: [1.0, 0.0, 0.0, 0.0] },
    }
}
