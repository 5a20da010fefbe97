//! What a stage counts and measures, named by enums rather than strings: a misspelt counter is
//! a compile error, and nothing is formatted per message (a series' key is written once, when
//! the report is). Each name below is the key in the stage's report and in `summary.json`.

use core::fmt;

use reachline_wire::StageId;

macro_rules! names {
    ($(#[$doc:meta])* $name:ident { $( $variant:ident = $key:literal ),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        #[allow(missing_docs)] // each variant is its report key
        pub enum $name { $( $variant ),* }

        impl $name {
            /// Every one of them.
            pub const ALL: &'static [$name] = &[$($name::$variant),*];

            /// Its key in the stage's report.
            pub const fn name(self) -> &'static str {
                match self { $($name::$variant => $key),* }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

names! {
    /// A plain counter of a stage (`counters` in its report).
    Counter {
        BatchesSkippedBehind = "batches_skipped_behind",
        Chunks = "chunks",
        DepthWaitExpired = "depth_wait_expired",
        Detections = "detections",
        DetectionsWaitedForDepth = "detections_waited_for_depth",
        DroppedFrames = "dropped_frames",
        ExtrinsicSent = "extrinsic_sent",
        ExtrinsicUpdates = "extrinsic_updates",
        Frames = "frames",
        FramesBeforeStart = "frames_before_start",
        FramesWithoutDepth = "frames_without_depth",
        LateFrames = "late_frames",
        Observations = "observations",
        Pairs = "pairs",
        Published = "published",
        RosCameraInfo = "ros_camera_info",
        RosMarkerArrays = "ros_marker_arrays",
        RosTargetArrays = "ros_target_arrays",
        RosTargets = "ros_targets",
        RosTf = "ros_tf",
        RosTfStatic = "ros_tf_static",
        Solves = "solves",
        TargetPoints = "target_points",
        TargetSeen = "target_seen",
        States = "states",
        TfWaitExpired = "tf_wait_expired",
        Truth = "truth",
        TruthMismatchedCaptureTime = "truth_mismatched_capture_time",
        TruthUnanswered = "truth_unanswered",
        TruthUnknownFrame = "truth_unknown_frame",
        UnnumberedFrames = "unnumbered_frames",
        UnpairedDepth = "unpaired_depth",
        UnpairedRgb = "unpaired_rgb",
        UnscoredFrames = "unscored_frames",
        Views = "views",
        ValidDepthPixels = "valid_depth_pixels",
        Verdicts = "verdicts",
    }
}

names! {
    /// A group of counts per label (`labelled` in its report): rejections per reason, traffic per
    /// boundary, recorded messages per channel.
    Group {
        NotRecorded = "not_recorded",
        Points = "points",
        Live = "live",
        Recorded = "recorded",
        Rejected = "rejected",
        RejectedDepth = "rejected_depth",
        RejectedDetections = "rejected_detections",
        RejectedExtrinsic = "rejected_extrinsic",
        RejectedFrames = "rejected_frames",
        RejectedObservations = "rejected_observations",
        RejectedPoints = "rejected_points",
        RejectedRos = "rejected_ros",
        RosIncompatibleQos = "ros_incompatible_qos",
        RosUnacknowledged = "ros_unacknowledged",
        RejectedState = "rejected_state",
        RejectedStates = "rejected_states",
        RejectedTargetPoints = "rejected_target_points",
        RejectedTruth = "rejected_truth",
        SolvesRefused = "solves_refused",
        Subsampled = "subsampled",
        Unrecordable = "unrecordable",
        Sent = "sent",
        Received = "received",
        Superseded = "superseded",
        PublishersSeen = "publishers_seen",
    }
}

names! {
    /// A series of one value a message, measured on its own.
    Measure {
        BridgeUs = "bridge_us",
        BufferCopyUs = "buffer_copy_us",
        CaptureToDeliveryUs = "capture_to_delivery_us",
        CopyAheadMs = "copy_ahead_ms",
        DdsToShmUs = "dds_to_shm_us",
        DecodeMs = "decode_ms",
        DetectTargetMs = "detect_target_ms",
        E2eUs = "e2e_us",
        FrameTakenAfterSendMs = "frame_taken_after_send_ms",
        LateByMs = "late_by_ms",
        PipelineUs = "pipeline_us",
        PipelineWorkUs = "pipeline_work_us",
        RenderMs = "render_ms",
        SolveMs = "solve_ms",
        StampOffsetUncertaintyUs = "stamp_offset_uncertainty_us",
        SubscribersWaitedMs = "subscribers_waited_ms",
        WorldErrorM = "world_error_m",
    }
}

/// A sample series (`samples` in the report): a measure of its own, or one per stage on the
/// latency trail, or the world error per extrinsic version.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SeriesId {
    /// A measure of its own.
    Of(Measure),
    /// The hop into a stage: the previous send to its receive, µs (`transit_us.<stage>`).
    Transit(StageId),
    /// A stage's own work, receive to send, µs (`work_us.<stage>`).
    Work(StageId),
    /// The hop's first part: until the stage's wait set woke it, µs (`wake_us.<stage>`).
    Wake(StageId),
    /// The hop's second part: from waking to the receive, µs (`after_wake_us.<stage>`).
    AfterWake(StageId),
    /// The world error of the points placed with one extrinsic version, m
    /// (`world_error_m.extrinsic_v<version>`).
    WorldErrorWithExtrinsic(u32),
}

impl From<Measure> for SeriesId {
    fn from(m: Measure) -> SeriesId {
        SeriesId::Of(m)
    }
}

impl SeriesId {
    /// Its key in the stage's report.
    pub fn key(&self) -> String {
        let stage = |s: &StageId| s.name().unwrap_or("external");
        match self {
            SeriesId::Of(m) => m.name().to_string(),
            SeriesId::Transit(s) => format!("transit_us.{}", stage(s)),
            SeriesId::Work(s) => format!("work_us.{}", stage(s)),
            SeriesId::Wake(s) => format!("wake_us.{}", stage(s)),
            SeriesId::AfterWake(s) => format!("after_wake_us.{}", stage(s)),
            SeriesId::WorldErrorWithExtrinsic(v) => format!("world_error_m.extrinsic_v{v}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_keys_are_unique_and_keep_their_names() {
        let mut keys: Vec<&str> = Counter::ALL.iter().map(|c| c.name()).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), Counter::ALL.len());
        assert_eq!(Counter::Frames.name(), "frames");
        assert_eq!(Group::RejectedState.name(), "rejected_state");
        assert_eq!(SeriesId::Transit(StageId::DETECT).key(), "transit_us.detect");
        assert_eq!(SeriesId::WorldErrorWithExtrinsic(2).key(), "world_error_m.extrinsic_v2");
        assert_eq!(SeriesId::from(Measure::E2eUs).key(), "e2e_us");
    }
}
