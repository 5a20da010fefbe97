//! The ports each stage kind declares ([`Kind::ports`](crate::Kind::ports)): what a stage of the
//! kind may subscribe to and publish, and which of those every stage of the kind must have. The
//! stage (in `reachline-stages`) opens only what its pipeline entry lists, out of these.

use reachline_wire::service::{
    ALIVE, DEPTH, DETECTIONS, EXTRINSIC, FRAMES, GATED, OBSERVATIONS, POINTS, STATE, TARGET_POINTS, TARGETS, TRUTH,
    VERDICTS,
};

use crate::{StagePorts, may, needs};

/// The ports of an ingest stage: detections in and truth out only to answer a detector with the
/// true point behind each pixel (synthetic and recorded sources), observations only with a
/// calibration target.
pub const INGEST: StagePorts = StagePorts {
    inputs: &[may(DETECTIONS)],
    outputs: &[needs(FRAMES), needs(DEPTH), needs(STATE), may(TRUTH), may(OBSERVATIONS)],
    any_input: false,
};

/// The ports of a detect stage.
pub const DETECT: StagePorts = StagePorts { inputs: &[needs(FRAMES)], outputs: &[needs(DETECTIONS)], any_input: false };

/// The ports of a backproject stage.
pub const BACKPROJECT: StagePorts = StagePorts {
    inputs: &[needs(DEPTH), needs(DETECTIONS), needs(STATE), needs(EXTRINSIC)],
    outputs: &[needs(POINTS)],
    any_input: false,
};

/// The ports of a target stage: the calibration target's points found in the frames.
pub const TARGET: StagePorts =
    StagePorts { inputs: &[needs(FRAMES)], outputs: &[needs(TARGET_POINTS)], any_input: false };

/// The ports of a refine stage: target poses (observations) or target points only when it
/// calibrates.
pub const REFINE: StagePorts = StagePorts {
    inputs: &[needs(STATE), may(OBSERVATIONS), may(TARGET_POINTS)],
    outputs: &[needs(EXTRINSIC)],
    any_input: false,
};

/// The ports of a reach stage.
pub const REACH: StagePorts = StagePorts { inputs: &[needs(POINTS)], outputs: &[needs(VERDICTS)], any_input: false };

/// The ports of a publish stage: the ground truth only to score the run; `alive` to announce
/// the pipeline is alive; `gated` to tell every verdict's fate and latency.
pub const PUBLISH: StagePorts = StagePorts {
    inputs: &[needs(VERDICTS), may(TRUTH)],
    outputs: &[needs(TARGETS), may(ALIVE), may(GATED)],
    any_input: false,
};

/// The ports of a bridge stage: the targets, and what it can show beside them (every verdict's
/// fate as markers, the body's pose as `/tf`, the extrinsic as `/tf_static`); nothing out.
pub const BRIDGE: StagePorts =
    StagePorts { inputs: &[needs(TARGETS), may(GATED), may(STATE), may(EXTRINSIC)], outputs: &[], any_input: false };

/// The ports of a record stage: any boundary in, nothing out (no stage waits for it).
pub const RECORD: StagePorts = StagePorts { inputs: &[], outputs: &[], any_input: true };
