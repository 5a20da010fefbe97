//! The wire layout reference, `docs/wire_layout.md`, rendered from the code.
//!
//! Every number in it comes from the code: the layout version from [`LAYOUT_VERSION`], each
//! type's iceoryx2 type name, size and alignment from what iceoryx2 itself records for it
//! ([`TypeDetail`]), each field's offset, size and type from `offset_of!`, `size_of` and
//! `type_name`, the capacities from their constants, the codes from the enums, the service
//! names, file prefix and root from [`service`], and each boundary's payload, user header and
//! queue sizes from its typed definition ([`Boundary`], [`BoundaryId`]). Only the prose (what
//! a field means) lives here. `crates/wire/tests/layout_doc.rs` compares the rendering with the
//! committed file, so a change of version, capacity or offset cannot leave the reference wrong;
//! the tests below check that every table covers its type byte for byte and that the boundary
//! table is what iceoryx2 records for a service the stages open.

use core::fmt::Write as _;
use core::mem::{offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;
use iceoryx2::service::static_config::message_type_details::{TypeDetail, TypeVariant};

use crate::service::{self, Boundary, BoundaryId, CLOSED_PUBLISHERS, Qos};
use crate::{
    CameraPoint, Detection, Detections, Encoding, Extrinsic, ExtrinsicSource, FrameName, GroundTruth, Header, Hop,
    ImageHeader, ImagePoint, LAYOUT_VERSION, LatencyTrail, Liveness, Observation, PointStatus, Points, Pose,
    RobotState, StageId, Target, TargetPoints, TruthPoint, Verdict,
};

/// The command that rewrites `docs/wire_layout.md` from the code.
pub const LAYOUT_DOC_BLESS: &str = "REACHLINE_BLESS=1 cargo test -p reachline-wire --test layout_doc";

/// One field of a message, as the code lays it out.
pub(crate) struct Field {
    pub(crate) name: &'static str,
    pub(crate) offset: usize,
    pub(crate) size: usize,
    pub(crate) ty: String,
    pub(crate) meaning: String,
}

/// One message type: its iceoryx2 type detail, what it is, and its fields in offset order.
pub(crate) struct Message {
    pub(crate) rust_name: &'static str,
    pub(crate) detail: TypeDetail,
    pub(crate) about: String,
    pub(crate) fields: Vec<Field>,
}

/// What iceoryx2 records of a payload or user header type and compares when a port opens a
/// service: name, size and alignment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Detail {
    pub(crate) type_name: String,
    pub(crate) size: usize,
    pub(crate) alignment: usize,
}

impl Detail {
    pub(crate) fn of(detail: &TypeDetail) -> Detail {
        Detail { type_name: detail.type_name().to_string(), size: detail.size(), alignment: detail.alignment() }
    }
}

/// The payload and user header types a boundary's publish-subscribe service is opened with.
pub(crate) struct BoundaryTypes {
    pub(crate) id: BoundaryId,
    pub(crate) payload: Detail,
    pub(crate) payload_rust: &'static str,
    pub(crate) user_header: Detail,
    pub(crate) user_header_rust: &'static str,
}

fn field_size<S, F>(_: fn(&S) -> &F) -> usize {
    size_of::<F>()
}

fn field_type<S, F>(_: fn(&S) -> &F) -> String {
    wire_type(core::any::type_name::<F>())
}

macro_rules! field {
    ($t:ty, $field:tt, $meaning:expr) => {
        Field {
            name: stringify!($field),
            offset: offset_of!($t, $field),
            size: field_size(|m: &$t| &m.$field),
            ty: field_type(|m: &$t| &m.$field),
            meaning: String::from($meaning),
        }
    };
}

/// The iceoryx2 type detail of a fixed-size type: the name, size and alignment a service records.
fn detail<T: ZeroCopySend>() -> TypeDetail {
    TypeDetail::new::<T>(TypeVariant::FixedSize)
}

fn message<T: ZeroCopySend>(rust_name: &'static str, about: impl Into<String>, fields: Vec<Field>) -> Message {
    Message { rust_name, detail: detail::<T>(), about: about.into(), fields }
}

/// A Rust type name as a C reader writes it: no module paths, `[T; N]` as `T[N]`.
fn wire_type(rust: &str) -> String {
    let mut short = String::new();
    let mut chars = rust.chars().peekable();
    while let Some(c) = chars.next() {
        if c == ':' && chars.peek() == Some(&':') {
            chars.next();
            // Drop the path segment just written.
            while short.ends_with(|c: char| c.is_alphanumeric() || c == '_') {
                short.pop();
            }
        } else {
            short.push(c);
        }
    }
    match short.strip_prefix('[').and_then(|s| s.strip_suffix(']')).and_then(|s| s.rsplit_once("; ")) {
        Some((element, n)) => format!("{}[{n}]", wire_type(element)),
        None => short,
    }
}

fn codes<C: Copy>(all: impl IntoIterator<Item = C>, describe: impl Fn(C) -> (u32, String)) -> String {
    all.into_iter()
        .map(|c| {
            let (code, name) = describe(c);
            format!("{code} {name}")
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn stage_ids() -> impl Iterator<Item = StageId> {
    (0..=u16::MAX).map(StageId).filter(|s| s.name().is_some())
}

fn encodings() -> impl Iterator<Item = Encoding> {
    (0..=255).filter_map(Encoding::from_code)
}

fn extrinsic_sources() -> impl Iterator<Item = ExtrinsicSource> {
    (0..=255).filter_map(ExtrinsicSource::from_code)
}

fn stage_codes() -> String {
    codes(stage_ids(), |s| (u32::from(s.0), s.name().unwrap_or_default().to_string()))
}

fn encoding_codes() -> String {
    codes(encodings(), |e| (e.code(), format!("{e:?} ({} B/px)", e.bytes_per_pixel())))
}

fn status_codes() -> String {
    codes(PointStatus::ALL, |s| (s.code(), s.as_str().to_string()))
}

fn verdict_codes() -> String {
    codes(Verdict::ALL, |v| (v.code(), v.as_str().to_string()))
}

fn source_codes() -> String {
    codes(extrinsic_sources(), |s| (s as u32, s.as_str().to_string()))
}

/// Every message type on the wire, each field in offset order.
pub(crate) fn messages() -> Vec<Message> {
    let trail = LatencyTrail::CAPACITY;
    let detections = Detections::CAPACITY;
    let points = Points::CAPACITY;
    vec![
        message::<FrameName>(
            "FrameName",
            format!(
                "A frame id (`camera_optical`, `base_link`, `world`): 1 to {} bytes of UTF-8 without \
                 whitespace or control characters, then NUL padding, so it is always NUL-terminated and \
                 every byte after the first NUL is NUL.",
                FrameName::MAX_LEN
            ),
            vec![field!(FrameName, bytes, "the name, NUL-padded")],
        ),
        message::<StageId>(
            "StageId",
            "Which stage a hop belongs to; never 0. An external producer picks any other non-zero value.",
            vec![field!(StageId, 0, format!("the stage: {}", stage_codes()))],
        ),
        message::<Hop>(
            "Hop",
            "One stage's pass over a message.",
            vec![
                field!(Hop, recv_ns, "ns; when the stage received its input (ingest: the capture time)"),
                field!(Hop, send_ns, "ns; when the stage sent this message, >= `recv_ns`"),
                field!(Hop, stage, "`StageId`, never 0"),
                field!(Hop, reserved, "0"),
                field!(
                    Hop,
                    woke_before_recv_ns,
                    "ns; how long before `recv_ns` the stage's wait set woke it; 0 not recorded"
                ),
            ],
        ),
        message::<LatencyTrail>(
            "LatencyTrail",
            "The hops a message has passed through, oldest first. Hop times never go backwards: \
             capture <= recv <= send <= the next hop's recv.",
            vec![
                field!(LatencyTrail, hops, "the hops; entries past `len` are ignored"),
                field!(LatencyTrail, len, format!("hops used, 0 to {trail}")),
                field!(LatencyTrail, reserved, "0"),
            ],
        ),
        message::<Header>(
            "Header",
            "The start of every message.",
            vec![
                field!(Header, seq, "the captured frame's sequence number, set by ingest, carried unchanged"),
                field!(Header, capture_ns, "ns; when the camera captured the frame, > 0"),
                field!(Header, frame, "the frame the geometry is expressed in"),
                field!(Header, trail, "receive and send time of each stage passed"),
            ],
        ),
        message::<ImageHeader>(
            "ImageHeader",
            "The user header of an image or depth frame, whose pixels are the sample's `[u8]` payload \
             of exactly `stride_bytes * height` bytes, rows `stride_bytes` apart; depth pixels are \
             native-endian.",
            vec![
                field!(ImageHeader, header, "`frame` is the camera's optical frame"),
                field!(ImageHeader, width, format!("px, 1 to {}", ImageHeader::MAX_SIDE)),
                field!(ImageHeader, height, format!("rows, 1 to {}", ImageHeader::MAX_SIDE)),
                field!(ImageHeader, encoding, format!("`Encoding`: {}", encoding_codes())),
                field!(ImageHeader, stride_bytes, "bytes per row, >= `width` * bytes per pixel"),
                field!(
                    ImageHeader,
                    depth_units_per_metre,
                    "DepthU16: raw units per metre (1000 mm, 5000 TUM), > 0; DepthF32: 1 (metres); Rgb8: 0"
                ),
            ],
        ),
        message::<Detection>(
            "Detection",
            "One detected object. Pixels follow OpenCV: centres at integers, the image spans \
             `[-0.5, width - 0.5)` by `[-0.5, height - 0.5)`.",
            vec![
                field!(Detection, u, "px; the pixel to back-project, column"),
                field!(Detection, v, "px; row"),
                field!(Detection, box_min_u, "px"),
                field!(Detection, box_min_v, "px"),
                field!(Detection, box_max_u, "px, >= `box_min_u`"),
                field!(Detection, box_max_v, "px, >= `box_min_v`"),
                field!(Detection, score, "0 to 1"),
                field!(Detection, class, "the detector's class id"),
                field!(Detection, reserved, "0"),
            ],
        ),
        message::<Detections>(
            "Detections",
            "The detections in one frame (possibly none).",
            vec![
                field!(Detections, header, "the frame's `seq` and `capture_ns`; `frame` the camera's optical frame"),
                field!(Detections, count, format!("items used, 0 to {detections}")),
                field!(Detections, reserved, "0"),
                field!(Detections, items, "the detections; entries past `count` are ignored"),
            ],
        ),
        message::<CameraPoint>(
            "CameraPoint",
            "A detection's 3D point, in the frame the message header names.",
            vec![
                field!(CameraPoint, p, "m; (x, y, z), read only when `status` is ok"),
                field!(CameraPoint, covariance, "m^2; row-major 3x3, symmetric, diagonal >= 0; read only when ok"),
                field!(CameraPoint, status, format!("`PointStatus`: {}", status_codes())),
                field!(
                    CameraPoint,
                    detection_index,
                    format!("index into the frame's `Detections.items`, < {detections}")
                ),
                field!(CameraPoint, score, "the detection's score, 0 to 1"),
                field!(CameraPoint, class, "the detection's class id"),
                field!(CameraPoint, reserved, "0"),
            ],
        ),
        message::<Points>(
            "Points",
            "The points of one frame's detections, all in the header's frame.",
            vec![
                field!(Points, header, "the frame's `seq` and `capture_ns`; `frame` the frame the points are in"),
                field!(Points, count, format!("items used, 0 to {points}")),
                field!(Points, reserved, "0"),
                field!(Points, items, "the points; entries past `count` are ignored"),
                field!(Points, X_WB, "the robot state used (`X_WB` at capture); identity for camera-frame points"),
                field!(
                    Points,
                    extrinsic_version,
                    "the `Extrinsic.version` that placed the points; 0 for camera-frame points"
                ),
                field!(Points, reserved2, "0"),
            ],
        ),
        message::<Pose>(
            "Pose",
            "`X_PC`: frame C's pose in frame P.",
            vec![
                field!(Pose, p, "m; translation `p_PC`"),
                field!(Pose, q, "rotation `q_PC`, unit quaternion [x, y, z, w], norm 1 to 1e-6"),
            ],
        ),
        message::<RobotState>(
            "RobotState",
            "One sample of the robot state stream (e.g. `X_WB`, world to `base_link`, at 200 Hz).",
            vec![
                field!(
                    RobotState,
                    header,
                    "`seq` the sample index, `capture_ns` when the pose held, `frame` the parent (e.g. `world`)"
                ),
                field!(RobotState, child, "the moving frame (e.g. `base_link`)"),
                field!(RobotState, X_PC, "the child's pose in the parent"),
            ],
        ),
        message::<Extrinsic>(
            "Extrinsic",
            "`X_BC`: the camera mounting refine serves, with its quality.",
            vec![
                field!(Extrinsic, header, "`seq` the version, `capture_ns` when made, `frame` the body frame"),
                field!(Extrinsic, child, "the camera's optical frame"),
                field!(Extrinsic, X_BC, "the mounting"),
                field!(Extrinsic, version, "1 = configured, +1 per refinement; never 0"),
                field!(Extrinsic, source, format!("`ExtrinsicSource`: {}", source_codes())),
                field!(Extrinsic, pairs, "observation pairs the solve used (0 for the configured one)"),
                field!(Extrinsic, reserved, "0"),
                field!(Extrinsic, std_rotation_deg, "deg, 1-sigma, largest axis; 0 unknown"),
                field!(Extrinsic, std_translation_m, "m, 1-sigma, largest axis; 0 unknown"),
                field!(Extrinsic, rms_rotation_deg, "deg, RMS residual over the inlier pairs"),
                field!(Extrinsic, rms_translation_m, "m, RMS residual over the inlier pairs"),
            ],
        ),
        message::<Liveness>(
            "Liveness",
            "Publish's announcement that the pipeline is alive, at a fixed rate: no announcement for a few periods \
             means the pipeline is dead; announcements whose `last_frame_capture_ns` stops advancing mean a live gate \
             behind a stalled camera or stage.",
            vec![
                field!(
                    Liveness,
                    header,
                    "`seq` the announcement from 0, `capture_ns` when sent, `frame` the world frame"
                ),
                field!(Liveness, last_frame_seq, "the newest frame publish weighed a verdict of (0 before the first)"),
                field!(Liveness, last_frame_capture_ns, "its capture time, ns (0 before the first)"),
                field!(Liveness, verdicts, "verdicts weighed at the gate so far"),
                field!(Liveness, targets_published, "targets published so far"),
                field!(Liveness, period_ns, "the announcement period, ns, > 0"),
            ],
        ),
        message::<Observation>(
            "Observation",
            "A calibration target seen by the camera, the input of a hand-eye refinement.",
            vec![
                field!(Observation, header, "the frame's `seq` and `capture_ns`; `frame` the camera's optical frame"),
                field!(Observation, target, "the calibration target's frame name"),
                field!(Observation, X_CT, "the target's pose in the camera"),
            ],
        ),
        message::<ImagePoint>(
            "ImagePoint",
            "One calibration target point seen in the image.",
            vec![
                field!(ImagePoint, u, "px; column, OpenCV's convention (pixel centres at integers)"),
                field!(ImagePoint, v, "px; row"),
                field!(ImagePoint, point, "the point's id on the target (Kalibr's numbering for an AprilGrid)"),
                field!(ImagePoint, reserved, "0"),
            ],
        ),
        message::<TargetPoints>(
            "TargetPoints",
            "A calibration target's points found in one frame, the input of a hand-eye refinement from image points.",
            vec![
                field!(TargetPoints, header, "the frame's `seq` and `capture_ns`; `frame` the camera's optical frame"),
                field!(TargetPoints, target, "the calibration target's frame name"),
                field!(TargetPoints, count, format!("points used, 0 to {}", TargetPoints::CAPACITY)),
                field!(TargetPoints, reserved, "0"),
                field!(TargetPoints, points, "the points; entries past `count` are ignored"),
            ],
        ),
        message::<TruthPoint>(
            "TruthPoint",
            "The true surface point behind one detection's pixel.",
            vec![
                field!(TruthPoint, p_W, "m; in the world, from the true camera pose and exact geometry"),
                field!(
                    TruthPoint,
                    detection_index,
                    format!("index into the frame's `Detections.items`, < {detections}")
                ),
                field!(
                    TruthPoint,
                    surface,
                    "the object hit (its index in the world file), -1 the ground, -2 nothing (then `p_W` is not read)"
                ),
            ],
        ),
        message::<GroundTruth>(
            "GroundTruth",
            "Ground truth for one frame, from a synthetic source.",
            vec![
                field!(GroundTruth, header, "the frame's `seq` and `capture_ns`; `frame` the world"),
                field!(GroundTruth, X_WB, "the body's true pose at capture"),
                field!(GroundTruth, X_WC, "the camera's true pose at capture"),
                field!(GroundTruth, count, format!("items used, 0 to {detections}")),
                field!(GroundTruth, reserved, "0"),
                field!(GroundTruth, items, "one per detection; entries past `count` are ignored"),
            ],
        ),
        message::<Target>(
            "Target",
            "A verdict on one detection and, when reachable, the pose a controller acts on. Monograms: \
             `p_BT` is target T's position in base B. Poses, covariance, margin and clearance are read \
             only when the verdict is reachable; the publish stage sends nothing else to controllers.",
            vec![
                field!(
                    Target,
                    header,
                    "`frame` is the base frame (e.g. `base_link`); the trail is the full per-hop record"
                ),
                field!(Target, world_frame, "the frame of `p_WT` and `q_WT` (e.g. `world`)"),
                field!(Target, p_BT, "m"),
                field!(Target, q_BT, "unit quaternion [x, y, z, w], norm 1 to 1e-6"),
                field!(Target, p_WT, "m; via `X_WB` at capture time"),
                field!(Target, q_WT, "unit quaternion [x, y, z, w], norm 1 to 1e-6"),
                field!(
                    Target,
                    cov_p_BT,
                    "m^2; row-major 3x3 covariance of `p_BT` (pixel, depth and, when estimated, extrinsic noise)"
                ),
                field!(Target, cov_p_WT, "m^2; row-major 3x3 covariance of `p_WT`"),
                field!(
                    Target,
                    sigma_m,
                    "m; standard deviation along the covariance's worst direction, >= 0 when reachable"
                ),
                field!(Target, margin_m, "m; inside the reach envelope, >= 0 when reachable"),
                field!(Target, clearance_m, "m; to the nearest obstacle, >= 0 when reachable"),
                field!(Target, score, "the detection's score, 0 to 1"),
                field!(Target, class, "the detection's class id"),
                field!(Target, reserved, "0"),
                field!(Target, verdict, format!("`Verdict`: {}", verdict_codes())),
                field!(Target, detection_index, format!("index into the frame's `Detections.items`, < {detections}")),
                field!(Target, extrinsic_version, "the `Extrinsic.version` that placed the point"),
                field!(Target, reserved2, "0"),
            ],
        ),
    ]
}

/// What iceoryx2 records for a payload type: a fixed-size type, or the element of a slice.
trait PayloadDetail {
    fn payload_detail() -> Detail;
}

impl<T: ZeroCopySend> PayloadDetail for T {
    fn payload_detail() -> Detail {
        Detail::of(&TypeDetail::new::<T>(TypeVariant::FixedSize))
    }
}

impl<T: ZeroCopySend> PayloadDetail for [T] {
    fn payload_detail() -> Detail {
        Detail::of(&TypeDetail::new::<T>(TypeVariant::Dynamic))
    }
}

fn types_of<P: PayloadDetail + ?Sized, H: ZeroCopySend>(boundary: &Boundary<P, H>) -> BoundaryTypes {
    let (payload_rust, user_header_rust) = boundary.id().types();
    BoundaryTypes {
        id: boundary.id(),
        payload: P::payload_detail(),
        payload_rust,
        user_header: Detail::of(&detail::<H>()),
        user_header_rust,
    }
}

/// The payload and user header of a boundary's service, from its typed definition.
pub(crate) fn boundary_types(id: BoundaryId) -> BoundaryTypes {
    match id {
        BoundaryId::Frames => types_of(&service::FRAMES),
        BoundaryId::Depth => types_of(&service::DEPTH),
        BoundaryId::State => types_of(&service::STATE),
        BoundaryId::Extrinsic => types_of(&service::EXTRINSIC),
        BoundaryId::Observations => types_of(&service::OBSERVATIONS),
        BoundaryId::TargetPoints => types_of(&service::TARGET_POINTS),
        BoundaryId::Detections => types_of(&service::DETECTIONS),
        BoundaryId::Points => types_of(&service::POINTS),
        BoundaryId::Verdicts => types_of(&service::VERDICTS),
        BoundaryId::Targets => types_of(&service::TARGETS),
        BoundaryId::Gated => types_of(&service::GATED),
        BoundaryId::Truth => types_of(&service::TRUTH),
        BoundaryId::Alive => types_of(&service::ALIVE),
    }
}

fn boundary_meaning(id: BoundaryId) -> &'static str {
    match id {
        BoundaryId::Frames => "ingest's RGB frames",
        BoundaryId::Depth => "ingest's depth frames",
        BoundaryId::State => "the robot state stream (`X_WB` samples)",
        BoundaryId::Extrinsic => "refine's camera mounting; a late subscriber gets the current one",
        BoundaryId::Observations => "calibration target observations",
        BoundaryId::TargetPoints => {
            "a calibration target's points found in the frames, one message per frame looked at"
        }
        BoundaryId::Detections => "the detector's detections, one message per frame",
        BoundaryId::Points => "backproject's points in the body frame, one message per frame",
        BoundaryId::Verdicts => "reach's verdicts: a `Target` of any verdict, one per detection",
        BoundaryId::Targets => "the published, reachable and fresh targets, for controllers",
        BoundaryId::Gated => {
            "every verdict the gate decided on, published or rejected, with publish's hop and the gate's verdict (`stale` over the budget)"
        }
        BoundaryId::Truth => "a synthetic source's ground truth",
        BoundaryId::Alive => {
            "publish's announcement that the pipeline is alive, at a fixed rate; a late subscriber gets the newest"
        }
    }
}

/// `rust: name (size B, align N)` of a type detail, as iceoryx2 compares it (the Rust type
/// only when its name differs).
fn describe(rust: &str, detail: &Detail) -> String {
    let named = format!("`{}` ({} B, align {})", detail.type_name, detail.size, detail.alignment);
    if rust == detail.type_name { named } else { format!("`{rust}`: {named}") }
}

/// `template` with this user's id replaced by `<uid>` (the first `u<uid>` only).
fn without_uid(text: &str) -> String {
    match service::user_id() {
        Ok(uid) => text.replacen(&format!("u{uid}"), "u<uid>", 1),
        Err(_) => text.to_string(),
    }
}

/// An instance name that stands for `<instance>` in the rendered templates.
const SOME_INSTANCE: &str = "zz-instance-zz";

fn instance_template(text: &str) -> String {
    without_uid(text).replace(SOME_INSTANCE, "<instance>")
}

/// The wire layout reference (`docs/wire_layout.md`) rendered from the code.
///
/// # Panics
///
/// When the current user cannot be found from `/proc/self` (the file root and prefix are
/// rendered with the uid replaced by `<uid>`).
pub fn layout_markdown() -> String {
    let mut out = String::new();
    render(&mut out).expect("writing to a String cannot fail");
    out
}

fn render(out: &mut String) -> core::fmt::Result {
    let v = LAYOUT_VERSION;
    writeln!(out, "# reachline wire layout (version {v})")?;
    writeln!(out)?;
    writeln!(
        out,
        "<!-- Generated from the code by `reachline_wire::layout_markdown()` (crates/wire/src/layout_doc.rs). \
         Do not edit by hand: `{LAYOUT_DOC_BLESS}` rewrites it, and `cargo test -p reachline-wire` fails \
         while it differs. -->"
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "For a reader in C, C++ or Python (e.g. PyPI `iceoryx2` with ctypes): every message on every reachline \
         boundary, as the Rust crate `reachline-wire` lays it out. The layout version, type names, sizes, \
         alignments, offsets, capacities, codes, service names and queue sizes below are rendered from the \
         code, and a test fails when this file disagrees with it."
    )?;
    writeln!(out)?;

    writeln!(out, "## Conventions")?;
    writeln!(out)?;
    for line in [
        "Little-endian x86-64 / aarch64, `#[repr(C)]`, natural alignment, no implicit padding: every gap is an \
         explicit `reserved` field, written as zero (each table below covers its type byte for byte)."
            .to_string(),
        "All times are `i64` nanoseconds on `CLOCK_MONOTONIC` (Python: `time.monotonic_ns()`); all lengths \
         metres; all rotations unit quaternions `[x, y, z, w]` (Hamilton, ROS order); matrices row-major."
            .to_string(),
        "A code field is never 0 when valid, so a zeroed message fails validation.".to_string(),
        "Shared memory is written by another process: check a message as its `validate()` in the Rust crate \
         does before trusting it."
            .to_string(),
        format!(
            "Every type carries the iceoryx2 type name `reachline.<Name>.v{v}` (`{v}` is `LAYOUT_VERSION`). \
             iceoryx2 compares the payload's and the user header's type name, size and alignment when a port \
             opens a service, so a reader of another layout version fails with `IncompatibleTypes` instead of \
             misreading memory. A Python ctypes structure declares its name with a static `type_name()` method."
        ),
    ] {
        writeln!(out, "- {line}")?;
    }
    writeln!(out)?;

    render_services(out)?;
    render_capacities(out)?;

    writeln!(out, "## Messages")?;
    writeln!(out)?;
    for m in messages() {
        writeln!(out, "### {}", m.rust_name)?;
        writeln!(out)?;
        writeln!(
            out,
            "Type name `{}`, {} B, align {}. {}",
            m.detail.type_name(),
            m.detail.size(),
            m.detail.alignment(),
            m.about
        )?;
        writeln!(out)?;
        writeln!(out, "| offset | field | type | size | unit / meaning |")?;
        writeln!(out, "|---:|---|---|---:|---|")?;
        for f in &m.fields {
            writeln!(out, "| {} | `{}` | `{}` | {} | {} |", f.offset, f.name, f.ty, f.size, f.meaning)?;
        }
        writeln!(out)?;
    }
    Ok(())
}

fn render_services(out: &mut String) -> core::fmt::Result {
    let prefix = service::instance_prefix(SOME_INSTANCE).expect("the placeholder is a valid instance name");
    let root = service::root_dir().expect("find the current user");
    let first = BoundaryId::ALL[0];
    let name = service::service_name(SOME_INSTANCE, first).expect("valid names").to_string();
    writeln!(out, "## Services")?;
    writeln!(out)?;
    for line in [
        format!(
            "**Name.** Each boundary of pipeline `<instance>` (`[a-z0-9_-]{{1,32}}`, e.g. `default`) is the \
             publish-subscribe service `{}`.",
            instance_template(&name).replace(first.name(), "<boundary>")
        ),
        format!(
            "**Prefix and root.** A node reaches a pipeline's services only with its iceoryx2 config: file prefix \
             (`global.prefix`) `{}` and root directory (`global.root_path`) `{}`, this user's own, not iceoryx2's \
             defaults (`iox2_`, `/tmp/iceoryx2/`). In Python: `config = iox2.config.global_config()`, \
             `config.global_cfg.prefix = iox2.FileName.new(...)`, `config.global_cfg.root_path = iox2.Path.new(...)`, \
             then `iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)`.",
            instance_template(&prefix),
            without_uid(&root)
        ),
        format!(
            "**Files.** iceoryx2 keeps a service's static configuration under `{0}services/` and its nodes under \
             `{0}nodes/`, and the shared memory itself in `/dev/shm/`, every file named with the prefix first.",
            without_uid(&root)
        ),
        format!(
            "**Waking.** The event service of the same name is notified with event id {} after each send and id {} \
             once after the producer's last send (end of stream): a send is queued before its notification, so a \
             subscriber that drains after seeing id {} has everything.",
            service::DATA_EVENT,
            service::END_OF_STREAM,
            service::END_OF_STREAM
        ),
        "**Queue sizes.** Every process opens a boundary with the sizes below (`reachline_wire::BoundaryId::qos`); \
         iceoryx2 refuses an opener that asks for more than the creator set up. A full subscriber queue \
         overwrites its oldest sample."
            .to_string(),
        "**Publishers.** The launcher creates every boundary's service before any stage starts. One the pipeline \
         file lists in `external_inputs` allows the publishers below (the pipeline's stage and outside producers, \
         an external detector); every other allows one (`CLOSED_PUBLISHERS`), the stage that produces it, and \
         refuses an outside publisher (iceoryx2's `ExceedsMaxSupportedPublishers`). An outside process that \
         opens a boundary asks for one publisher at most."
            .to_string(),
    ] {
        writeln!(out, "- {line}")?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "| boundary | payload | user header | buffer | borrowed | publishers (open / closed) | subscribers | history | carries |"
    )?;
    writeln!(out, "|---|---|---|---:|---:|---:|---:|---:|---|")?;
    for &id in BoundaryId::ALL {
        let types = boundary_types(id);
        let boundary = types.id.name();
        let Qos { buffer, borrowed, publishers, subscribers, history } = id.qos();
        writeln!(
            out,
            "| `{boundary}` | {} | {} | {buffer} | {borrowed} | {publishers} / {CLOSED_PUBLISHERS} | {subscribers} | {history} | {} |",
            describe(types.payload_rust, &types.payload),
            describe(types.user_header_rust, &types.user_header),
            boundary_meaning(id)
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "A `[u8]` payload is a slice: iceoryx2 records its element type, `u8`. The bytes follow the 8-aligned \
         `ImageHeader`, so depth pixels can be read as `u16` or `f32` in place; the service asks for no payload \
         alignment of its own, which iceoryx2's link (0.10) could not carry to another host. `()` is \
         iceoryx2's empty user header, what a service opened without a user header declares."
    )?;
    writeln!(out)?;
    Ok(())
}

fn render_capacities(out: &mut String) -> core::fmt::Result {
    writeln!(out, "## Capacities")?;
    writeln!(out)?;
    writeln!(out, "| constant | value | meaning |")?;
    writeln!(out, "|---|---:|---|")?;
    for (name, value, meaning) in [
        (
            "Detections::CAPACITY",
            Detections::CAPACITY,
            "detections per message, and truth points per `GroundTruth`; every `detection_index` is below it",
        ),
        ("Points::CAPACITY", Points::CAPACITY, "points per message (one per detection)"),
        (
            "LatencyTrail::CAPACITY",
            LatencyTrail::CAPACITY,
            "hops per trail (six stages, a recorder and an external producer)",
        ),
        ("FrameName::MAX_LEN", FrameName::MAX_LEN, "bytes of a frame name (the 32-byte field keeps one NUL)"),
        ("ImageHeader::MAX_SIDE", ImageHeader::MAX_SIDE as usize, "largest image width or height accepted"),
    ] {
        writeln!(out, "| `{name}` | {value} | {meaning} |")?;
    }
    writeln!(out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use iceoryx2::prelude::PortFactory as _;
    use iceoryx2::service::static_config::message_type_details::MessageTypeDetails;

    use super::*;

    #[test]
    fn every_table_covers_its_type_byte_for_byte() {
        for m in messages() {
            let name = m.rust_name;
            assert_eq!(m.detail.type_name().to_string(), format!("reachline.{name}.v{LAYOUT_VERSION}"));
            let mut end = 0;
            for f in &m.fields {
                assert_eq!(f.offset, end, "{name}.{}: a gap or an overlap before it (a field missing?)", f.name);
                end = f.offset + f.size;
            }
            assert_eq!(end, m.detail.size(), "{name}: the fields end before the type does");
        }
    }

    #[test]
    fn renders_c_type_names() {
        assert_eq!(wire_type("[reachline_wire::trail::Hop; 8]"), "Hop[8]");
        assert_eq!(wire_type("[f64; 3]"), "f64[3]");
        assert_eq!(wire_type("reachline_wire::header::Header"), "Header");
        assert_eq!(wire_type("u32"), "u32");
    }

    #[test]
    fn maps_every_boundary_to_its_own_definition_and_documents_only_templates() {
        for &id in BoundaryId::ALL {
            assert_eq!(boundary_types(id).id, id, "boundary_types maps {id} to another boundary's definition");
        }
        let doc = layout_markdown();
        assert!(!doc.contains(SOME_INSTANCE), "the placeholder instance leaked into the doc");
        assert!(doc.contains("`/tmp/reachline_iox2_u<uid>/`"), "the root is rendered as a template");
        assert!(doc.contains("`iox2_rl_u<uid>_<instance>_`"), "the prefix is rendered as a template");
        assert!(doc.contains("`reachline/<instance>/<boundary>`"), "the service name is rendered as a template");
    }

    type Stored = (MessageTypeDetails, Qos);

    fn stored(config: &iceoryx2::service::static_config::publish_subscribe::StaticConfig) -> Stored {
        let qos = Qos {
            buffer: config.subscriber_max_buffer_size(),
            borrowed: config.subscriber_max_borrowed_samples(),
            publishers: config.max_publishers(),
            subscribers: config.max_subscribers(),
            history: config.history_size(),
        };
        (*config.message_type_details(), qos)
    }

    fn open_message<T: core::fmt::Debug + ZeroCopySend>(
        node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
        instance: &str,
        boundary: &Boundary<T>,
    ) -> Stored {
        stored(service::open_message_service(node, instance, boundary).unwrap().static_config())
    }

    /// The boundary table says what a real service records: open each boundary's service as the
    /// stages do and compare the type details and queue sizes iceoryx2 stored.
    #[test]
    fn the_boundary_table_matches_the_services_iceoryx2_creates() {
        let instance = format!("t-doc-{}", std::process::id());
        {
            let node = service::create_node(&instance, "layout-doc").unwrap();
            let open = |id: BoundaryId| -> Stored {
                match id {
                    BoundaryId::Frames => {
                        stored(service::open_image_service(&node, &instance, &service::FRAMES).unwrap().static_config())
                    }
                    BoundaryId::Depth => {
                        stored(service::open_image_service(&node, &instance, &service::DEPTH).unwrap().static_config())
                    }
                    BoundaryId::State => open_message(&node, &instance, &service::STATE),
                    BoundaryId::Extrinsic => open_message(&node, &instance, &service::EXTRINSIC),
                    BoundaryId::Observations => open_message(&node, &instance, &service::OBSERVATIONS),
                    BoundaryId::TargetPoints => open_message(&node, &instance, &service::TARGET_POINTS),
                    BoundaryId::Detections => open_message(&node, &instance, &service::DETECTIONS),
                    BoundaryId::Points => open_message(&node, &instance, &service::POINTS),
                    BoundaryId::Verdicts => open_message(&node, &instance, &service::VERDICTS),
                    BoundaryId::Targets => open_message(&node, &instance, &service::TARGETS),
                    BoundaryId::Gated => open_message(&node, &instance, &service::GATED),
                    BoundaryId::Truth => open_message(&node, &instance, &service::TRUTH),
                    BoundaryId::Alive => open_message(&node, &instance, &service::ALIVE),
                }
            };
            let root = service::root_dir().unwrap();
            // Created by a stage, outside a launched pipeline: closed (one publisher).
            let _held = service::open_message_service(&node, &instance, &service::TARGETS).unwrap();
            let files = service::instance_files(&instance).unwrap();
            for dir in [format!("{root}services/"), format!("{root}nodes/"), "/dev/shm/".to_string()] {
                assert!(files.iter().any(|f| f.starts_with(&dir)), "the doc says files live in {dir}: {files:?}");
            }
            for &id in BoundaryId::ALL {
                let expected = boundary_types(id);
                // Created as the launcher does for a boundary open to outside producers, then
                // opened as a stage does.
                let held = (id != BoundaryId::Targets)
                    .then(|| id.hold_service(&node, &instance, id.qos().publishers).unwrap());
                let (details, qos) = open(id);
                drop(held);
                assert_eq!(Detail::of(&details.payload), expected.payload, "{id}: payload");
                assert_eq!(Detail::of(&details.user_header), expected.user_header, "{id}: user header");
                let publishers =
                    if id == BoundaryId::Targets { service::CLOSED_PUBLISHERS } else { id.qos().publishers };
                assert_eq!(qos, Qos { publishers, ..id.qos() }, "{id}: queue sizes");
            }
        }
        service::remove_instance_leftovers(&instance).unwrap();
    }
}
