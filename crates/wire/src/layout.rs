//! The layout version and compile-time checks of every size, alignment and offset.
//!
//! Changing a field's type, order or meaning changes the wire format: bump
//! [`LAYOUT_VERSION`], rename every `#[type_name("reachline.<Name>.v<N>")]` to match (the
//! `type_names_carry_the_layout_version` test enforces it), update the asserts below and the
//! field meanings in `layout_doc.rs`, and regenerate `docs/wire_layout.md` with
//! [`crate::LAYOUT_DOC_BLESS`] (`tests/layout_doc.rs` fails until then). A subscriber built
//! against another version then fails to open the service with `IncompatibleTypes` instead of
//! misreading memory.

use core::mem::{align_of, offset_of, size_of};

use crate::{
    CameraPoint, Detection, Detections, Extrinsic, FrameName, GroundTruth, Header, Hop, ImageHeader, ImagePoint,
    LatencyTrail, Observation, Points, Pose, RobotState, Target, TargetPoints, TruthPoint,
};

/// The wire layout version, the `v<N>` suffix of every type name.
pub const LAYOUT_VERSION: u32 = 3;

macro_rules! layout {
    ($t:ty, size $size:expr, align $align:expr $(, $field:ident @ $offset:expr)* $(,)?) => {
        const _: () = assert!(size_of::<$t>() == $size);
        const _: () = assert!(align_of::<$t>() == $align);
        $(const _: () = assert!(offset_of!($t, $field) == $offset);)*
    };
}

layout!(FrameName, size 32, align 1);
layout!(Hop, size 24, align 8, recv_ns @ 0, send_ns @ 8, stage @ 16, reserved @ 18, woke_before_recv_ns @ 20);
layout!(LatencyTrail, size 200, align 8);
layout!(Header, size 248, align 8, seq @ 0, capture_ns @ 8, frame @ 16, trail @ 48);
layout!(
    ImageHeader, size 272, align 8,
    header @ 0, width @ 248, height @ 252, encoding @ 256, stride_bytes @ 260, depth_units_per_metre @ 264,
);
layout!(
    Detection, size 56, align 8,
    u @ 0, v @ 8, box_min_u @ 16, box_min_v @ 24, box_max_u @ 32, box_max_v @ 40, score @ 48, class @ 52, reserved @ 54,
);
layout!(Detections, size 7424, align 8, header @ 0, count @ 248, reserved @ 252, items @ 256);
layout!(
    CameraPoint, size 112, align 8,
    p @ 0, covariance @ 24, status @ 96, detection_index @ 100, score @ 104, class @ 108, reserved @ 110,
);
layout!(
    Points, size 14656, align 8,
    header @ 0, count @ 248, reserved @ 252, items @ 256, X_WB @ 14592, extrinsic_version @ 14648, reserved2 @ 14652,
);
layout!(Pose, size 56, align 8, p @ 0, q @ 24);
layout!(RobotState, size 336, align 8, header @ 0, child @ 248, X_PC @ 280);
layout!(
    Extrinsic, size 384, align 8,
    header @ 0, child @ 248, X_BC @ 280, version @ 336, source @ 340, pairs @ 344, reserved @ 348,
    std_rotation_deg @ 352, std_translation_m @ 360, rms_rotation_deg @ 368, rms_translation_m @ 376,
);
layout!(Observation, size 336, align 8, header @ 0, target @ 248, X_CT @ 280);
layout!(ImagePoint, size 24, align 8, u @ 0, v @ 8, point @ 16, reserved @ 20);
layout!(TargetPoints, size 24864, align 8, header @ 0, target @ 248, count @ 280, reserved @ 284, points @ 288);
layout!(TruthPoint, size 32, align 8, p_W @ 0, detection_index @ 24, surface @ 28);
layout!(GroundTruth, size 4464, align 8, header @ 0, X_WB @ 248, X_WC @ 304, count @ 360, reserved @ 364, items @ 368);
layout!(
    Target, size 584, align 8,
    header @ 0, world_frame @ 248, p_BT @ 280, q_BT @ 304, p_WT @ 336, q_WT @ 360, cov_p_BT @ 392, cov_p_WT @ 464,
    sigma_m @ 536, margin_m @ 544, clearance_m @ 552, score @ 560, class @ 564, reserved @ 566, verdict @ 568,
    detection_index @ 572, extrinsic_version @ 576, reserved2 @ 580,
);

#[cfg(test)]
mod tests {
    use iceoryx2::service::static_config::message_type_details::{TypeDetail, TypeVariant};

    use super::*;
    use crate::StageId;

    fn name_of<T: iceoryx2::prelude::ZeroCopySend>() -> String {
        TypeDetail::new::<T>(TypeVariant::FixedSize).type_name().to_string()
    }

    #[test]
    fn type_names_carry_the_layout_version() {
        let v = LAYOUT_VERSION;
        for (name, type_name) in [
            ("FrameName", name_of::<FrameName>()),
            ("StageId", name_of::<StageId>()),
            ("Hop", name_of::<Hop>()),
            ("LatencyTrail", name_of::<LatencyTrail>()),
            ("Header", name_of::<Header>()),
            ("ImageHeader", name_of::<ImageHeader>()),
            ("Detection", name_of::<Detection>()),
            ("Detections", name_of::<Detections>()),
            ("CameraPoint", name_of::<CameraPoint>()),
            ("Points", name_of::<Points>()),
            ("Target", name_of::<Target>()),
            ("Pose", name_of::<Pose>()),
            ("RobotState", name_of::<RobotState>()),
            ("Extrinsic", name_of::<Extrinsic>()),
            ("Observation", name_of::<Observation>()),
            ("ImagePoint", name_of::<ImagePoint>()),
            ("TargetPoints", name_of::<TargetPoints>()),
            ("TruthPoint", name_of::<TruthPoint>()),
            ("GroundTruth", name_of::<GroundTruth>()),
        ] {
            assert_eq!(type_name, format!("reachline.{name}.v{v}"));
        }
    }
}
