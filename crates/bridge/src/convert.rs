//! reachline's wire types as ROS 2 messages. Frames keep their names (`world`, `base_link`,
//! `camera_optical`), positions are metres and orientations `[x, y, z, w]` (REP 103), and every
//! stamp is the capture time through a [`StampClock`].

use reachline_camera::{Camera, Distortion};
use reachline_ros2::msg::{
    CameraInfo, ColorRgba, Duration, Header, Marker, MarkerArray, Point, Pose, PoseArray, PoseStamped, Quaternion,
    RegionOfInterest, TfMessage, TransformStamped, Vector3,
};
use reachline_wire::{Extrinsic, RobotState, Target, Verdict, WireError};

use crate::clock::StampClock;

/// Why a message could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// A frame name on the wire is not valid UTF-8 (a validated message never has one).
    #[error(transparent)]
    Wire(#[from] WireError),
    /// A capture time beyond what a ROS stamp holds (before 1970 or past 2038).
    #[error("capture time {capture_ns} ns cannot be a ROS stamp")]
    Stamp {
        /// The monotonic capture time.
        capture_ns: i64,
    },
}

impl ConvertError {
    /// A snake_case label to count it under.
    pub fn label(&self) -> &'static str {
        match self {
            ConvertError::Wire(e) => e.label(),
            ConvertError::Stamp { .. } => "stamp_out_of_range",
        }
    }
}

fn header(clock: &StampClock, capture_ns: i64, frame_id: &str) -> Result<Header, ConvertError> {
    let stamp = clock.stamp(capture_ns).ok_or(ConvertError::Stamp { capture_ns })?;
    Ok(Header { stamp, frame_id: frame_id.to_owned() })
}

fn pose(p: [f64; 3], q: [f64; 4]) -> Pose {
    Pose {
        position: Point { x: p[0], y: p[1], z: p[2] },
        orientation: Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] },
    }
}

/// A target as `geometry_msgs/msg/PoseStamped` in the world frame, at its capture time.
pub fn target_pose(clock: &StampClock, t: &Target) -> Result<PoseStamped, ConvertError> {
    Ok(PoseStamped { header: header(clock, t.header.capture_ns, t.world_frame.as_str()?)?, pose: pose(t.p_WT, t.q_WT) })
}

/// The targets of one frame as one `geometry_msgs/msg/PoseArray` in the world frame.
pub fn frame_poses(clock: &StampClock, capture_ns: i64, targets: &[Target]) -> Result<PoseArray, ConvertError> {
    let frame = targets.first().map(|t| t.world_frame.as_str()).transpose()?.unwrap_or("world");
    Ok(PoseArray {
        header: header(clock, capture_ns, frame)?,
        poses: targets.iter().map(|t| pose(t.p_WT, t.q_WT)).collect(),
    })
}

/// The colour a verdict is drawn in: green for a published target, and one colour per reason
/// for the rest (a viewer's legend is the text beside each).
pub fn verdict_colour(v: Verdict) -> ColorRgba {
    let (r, g, b) = match v {
        Verdict::Reachable => (0.1, 0.85, 0.2),
        Verdict::OutsideEnvelope | Verdict::NoIkSolution => (0.9, 0.1, 0.1),
        Verdict::JointLimit => (0.7, 0.0, 0.3),
        Verdict::SelfCollision | Verdict::ArmCollision => (1.0, 0.3, 0.3),
        Verdict::InCollision => (1.0, 0.5, 0.0),
        Verdict::KeepOut => (0.85, 0.1, 0.85),
        Verdict::ApproachBlocked => (0.6, 0.3, 0.0),
        Verdict::Uncertain => (1.0, 0.9, 0.1),
        Verdict::Stale => (0.5, 0.5, 0.5),
        Verdict::InvalidDepth | Verdict::InvalidInput | Verdict::UnresolvedTransform => (0.3, 0.3, 0.9),
    };
    ColorRgba { r, g, b, a: 0.9 }
}

/// How long a verdict's markers stay up: a few frames, so a viewer shows the current ones.
pub const MARKER_LIFETIME: Duration = Duration { sec: 0, nanosec: 500_000_000 };

/// Every verdict of a frame as markers: a sphere at its point (its diameter six standard
/// deviations, at least 2 cm) in its verdict's colour, and the verdict's label above it. The
/// namespace is the label, the id the detection's (`2 · index`, `2 · index + 1`), so a viewer can
/// hide a reason and a marker is replaced by the next frame's of the same detection.
pub fn verdict_markers(clock: &StampClock, verdicts: &[Target]) -> Result<MarkerArray, ConvertError> {
    let mut markers = Vec::with_capacity(verdicts.len() * 2);
    for t in verdicts {
        let verdict = Verdict::from_code(t.verdict);
        let label = verdict.map_or("unknown", Verdict::as_str);
        let colour = verdict.map_or(ColorRgba { r: 1.0, g: 1.0, b: 1.0, a: 0.9 }, verdict_colour);
        let header = header(clock, t.header.capture_ns, t.world_frame.as_str()?)?;
        let diameter = (6.0 * t.sigma_m).max(0.02);
        let id = i32::try_from(t.detection_index).unwrap_or(i32::MAX / 2) * 2;
        let sphere = Marker {
            header: header.clone(),
            ns: label.to_owned(),
            id,
            type_: Marker::SPHERE,
            action: Marker::ADD,
            pose: pose(t.p_WT, [0.0, 0.0, 0.0, 1.0]),
            scale: Vector3 { x: diameter, y: diameter, z: diameter },
            color: colour,
            lifetime: MARKER_LIFETIME,
            ..Marker::default()
        };
        let above = [t.p_WT[0], t.p_WT[1], t.p_WT[2] + diameter / 2.0 + 0.03];
        let text = Marker {
            header,
            ns: label.to_owned(),
            id: id + 1,
            type_: Marker::TEXT_VIEW_FACING,
            action: Marker::ADD,
            pose: pose(above, [0.0, 0.0, 0.0, 1.0]),
            scale: Vector3 { x: 0.0, y: 0.0, z: 0.04 },
            color: colour,
            lifetime: MARKER_LIFETIME,
            text: label.to_owned(),
            ..Marker::default()
        };
        markers.push(sphere);
        markers.push(text);
    }
    Ok(MarkerArray { markers })
}

/// The body's pose as one `/tf` transform (`world` → `base_link`).
pub fn state_tf(clock: &StampClock, s: &RobotState) -> Result<TfMessage, ConvertError> {
    Ok(TfMessage {
        transforms: vec![TransformStamped {
            header: header(clock, s.header.capture_ns, s.header.frame.as_str()?)?,
            child_frame_id: s.child.as_str()?.to_owned(),
            translation: s.X_PC.p,
            rotation_xyzw: s.X_PC.q,
        }],
    })
}

/// The camera extrinsic as one `/tf_static` transform (`base_link` → the camera's optical frame).
pub fn extrinsic_tf(clock: &StampClock, e: &Extrinsic) -> Result<TfMessage, ConvertError> {
    Ok(TfMessage {
        transforms: vec![TransformStamped {
            header: header(clock, e.header.capture_ns, e.header.frame.as_str()?)?,
            child_frame_id: e.child.as_str()?.to_owned(),
            translation: e.X_BC.p,
            rotation_xyzw: e.X_BC.q,
        }],
    })
}

/// The camera model as `sensor_msgs/msg/CameraInfo` (raw images: R the identity, P = [K | 0]).
pub fn camera_info(
    clock: &StampClock,
    capture_ns: i64,
    frame_id: &str,
    camera: &Camera,
) -> Result<CameraInfo, ConvertError> {
    let k = camera.intrinsics();
    let (model, d) = match camera.distortion() {
        Distortion::None => ("", Vec::new()),
        Distortion::PlumbBob(c) => ("plumb_bob", c.to_vec()),
        Distortion::RationalPolynomial(c) => ("rational_polynomial", c.to_vec()),
        Distortion::Equidistant(c) => ("equidistant", c.to_vec()),
    };
    Ok(CameraInfo {
        header: header(clock, capture_ns, frame_id)?,
        height: camera.height(),
        width: camera.width(),
        distortion_model: model.to_owned(),
        d,
        k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        binning_x: 0,
        binning_y: 0,
        roi: RegionOfInterest::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use reachline_ros2::check;

    const CLOCK: StampClock = StampClock { offset_ns: 1_700_000_000_000_000_000, uncertainty_ns: 0 };

    #[test]
    fn the_camera_info_it_writes_is_the_camera_a_ros_reader_checks_back() {
        use reachline_camera::Intrinsics;
        let camera = Camera::new(
            640,
            480,
            Intrinsics::new(385.75, 385.5, 321.1, 238.9),
            Distortion::PlumbBob([0.1, -0.05, 0.001, -0.002, 0.01]),
        )
        .unwrap();
        let info = camera_info(&CLOCK, 5, "camera_optical", &camera).unwrap();
        let back = check::camera_info(&CameraInfo::decode(&info.encode()).unwrap()).unwrap();
        assert_eq!(back, camera);
        assert_eq!((info.header.stamp.sec, info.header.stamp.nanosec), (1_700_000_000, 5));
    }

    #[test]
    fn each_verdict_is_a_sphere_and_its_label_in_the_verdicts_colour() {
        use reachline_wire::{FrameName, Header};
        let t = Target {
            header: Header::new(1, 10, FrameName::new("base_link").unwrap()),
            world_frame: FrameName::new("world").unwrap(),
            p_BT: [0.5, -0.1, 0.3],
            q_BT: [0.0, 0.0, 0.0, 1.0],
            p_WT: [1.0, 2.0, 0.5],
            q_WT: [0.0, 0.0, 0.0, 1.0],
            cov_p_BT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            cov_p_WT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            sigma_m: 0.01,
            margin_m: -0.2,
            clearance_m: 0.1,
            score: 0.8,
            class: 2,
            reserved: 0,
            verdict: Verdict::OutsideEnvelope.code(),
            detection_index: 3,
            extrinsic_version: 1,
            reserved2: 0,
        };
        let m = verdict_markers(&CLOCK, &[t]).unwrap();
        assert_eq!(m.markers.len(), 2);
        let (sphere, text) = (&m.markers[0], &m.markers[1]);
        assert_eq!((sphere.type_, sphere.id, sphere.ns.as_str()), (Marker::SPHERE, 6, "outside_envelope"));
        assert_eq!((text.type_, text.id, text.text.as_str()), (Marker::TEXT_VIEW_FACING, 7, "outside_envelope"));
        assert!((sphere.scale.x - 0.06).abs() < 1e-12 && sphere.pose.position.x == 1.0);
        assert_eq!(sphere.color, verdict_colour(Verdict::OutsideEnvelope));
        assert_ne!(verdict_colour(Verdict::Reachable), verdict_colour(Verdict::OutsideEnvelope));
        assert_eq!(m, MarkerArray::decode(&m.encode()).unwrap());
    }
}
