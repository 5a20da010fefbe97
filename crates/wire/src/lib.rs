//! The messages every reachline stage process exchanges over iceoryx2 shared memory.
//!
//! Each message type is `#[repr(C)]`, derives iceoryx2's `ZeroCopySend` and carries an explicit
//! type name `reachline.<Name>.v<LAYOUT_VERSION>`. iceoryx2 compares payload and user-header
//! type names, sizes and alignments when a port opens a service, so a build of another layout
//! version fails with `PublishSubscribeOpenError::IncompatibleTypes` instead of misreading
//! memory. Every read from shared memory goes through a `validate()` that returns a
//! [`WireError`]: shared memory is written by another process, possibly in another language,
//! and is checked before it is trusted.
//!
//! Images and depth are `[u8]` slices with an [`ImageHeader`] user header
//! (`publish_subscribe::<[u8]>().user_header::<ImageHeader>()`), loaned from shared memory with
//! `loan_slice_uninit` and written once in place by the producer. The fixed-size messages
//! ([`Detections`], [`Points`], [`Target`], [`RobotState`], [`Extrinsic`], [`Observation`],
//! [`GroundTruth`]) are plain payloads. [`service`] names the services
//! `reachline/<instance>/<boundary>` and gives every pipeline instance its own iceoryx2 file
//! prefix; a publisher notifies the event service of the same name after each send, so a
//! subscriber sleeps in `Listener::timed_wait` instead of polling.
//!
//! # Example: one hop of an RGB frame
//!
//! ```no_run
//! use reachline_wire::{service, Encoding, FrameName, Header, ImageHeader, StageId};
//! use reachline_wire::{create_node, monotonic_ns, open_event_service, open_image_service};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let instance = "default";
//! // Producer (ingest): loan, write once in place, send, wake the subscribers.
//! let node = create_node(instance, "ingest")?;
//! let publisher = open_image_service(&node, instance, service::FRAMES)?
//!     .publisher_builder()
//!     .initial_max_slice_len(640 * 480 * 3)
//!     .create()?;
//! let notifier = open_event_service(&node, instance, service::FRAMES)?.notifier_builder().create()?;
//! let capture_ns = monotonic_ns();
//! let header = Header::new(0, capture_ns, FrameName::new("camera_optical")?);
//! let image = ImageHeader::packed(header, 640, 480, Encoding::Rgb8, 0.0);
//! let mut sample = publisher.loan_slice_uninit(image.payload_len())?;
//! *sample.user_header_mut() = image;
//! let mut sample = sample.write_from_fn(|i| (i % 256) as u8); // render straight into shared memory
//! sample.user_header_mut().header.trail.push_hop(StageId::INGEST, capture_ns, monotonic_ns())?;
//! sample.send()?;
//! notifier.notify()?;
//!
//! // Consumer (detect, another process): sleep until notified, validate, then read in place.
//! let node = create_node(instance, "detect")?;
//! let subscriber = open_image_service(&node, instance, service::FRAMES)?.subscriber_builder().create()?;
//! let listener = open_event_service(&node, instance, service::FRAMES)?.listener_builder().create()?;
//! listener.timed_wait(|_| {}, std::time::Duration::from_secs(1))?;
//! while let Some(sample) = subscriber.receive()? {
//!     sample.user_header().validate(sample.payload().len())?;
//!     let pixels: &[u8] = sample.payload();
//!     # let _ = pixels;
//! }
//! # Ok(())
//! # }
//! ```
//!
//! # Layout (version 1)
//!
//! For a reader in C, C++ or Python. Little-endian x86-64 / aarch64, natural alignment, no
//! implicit padding (every gap is an explicit `reserved` field, written as zero). All times are
//! `i64` nanoseconds on `CLOCK_MONOTONIC` ([`monotonic_ns`]); all lengths metres; all angles
//! unit quaternions `[x, y, z, w]` (Hamilton, ROS order); matrices row-major. A code field is
//! never 0 when valid, so a zeroed message fails validation. The compile-time asserts in
//! `layout.rs` keep these tables true.
//!
//! `FrameName` (32 B, align 1): `u8[32]`, 1 to 31 bytes of UTF-8 without whitespace or control
//! characters, then NUL padding (always NUL-terminated).
//!
//! `Hop` (24 B, align 8), one stage's pass:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `recv_ns` | i64 | ns; when the stage received its input (ingest: the capture time) |
//! | 8 | `send_ns` | i64 | ns; when the stage sent this message, >= `recv_ns` |
//! | 16 | `stage` | u16 | [`StageId`]: 1 ingest, 2 detect, 3 backproject, 4 refine, 5 reach, 6 publish, 7 record, 100 external; never 0 |
//! | 18 | `reserved` | u16 | 0 |
//! | 20 | `woke_before_recv_ns` | u32 | ns; how long before `recv_ns` the stage's wait set woke it; 0 not recorded |
//!
//! `LatencyTrail` (200 B, align 8): `hops: Hop[8]` at 0, `len: u32` at 192 (0 to 8, oldest
//! first), `reserved: u32` at 196. Hop times never go backwards: capture <= recv <= send <=
//! the next hop's recv.
//!
//! `Header` (248 B, align 8), the start of every message:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `seq` | u64 | the captured frame's sequence number, set by ingest, carried unchanged |
//! | 8 | `capture_ns` | i64 | ns; when the camera captured the frame, > 0 |
//! | 16 | `frame` | FrameName | the frame the geometry is expressed in |
//! | 48 | `trail` | LatencyTrail | receive and send time of each stage passed |
//!
//! `ImageHeader` (272 B, align 8), user header of a `[u8]` image of `stride_bytes * height` bytes:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `header` | Header | `frame` is the camera's optical frame |
//! | 248 | `width` | u32 | px, 1 to 8192 |
//! | 252 | `height` | u32 | rows, 1 to 8192 |
//! | 256 | `encoding` | u32 | [`Encoding`]: 1 RGB8 (3 B/px), 2 DEPTH_U16 (2 B/px, native-endian), 3 DEPTH_F32 (4 B/px, metres) |
//! | 260 | `stride_bytes` | u32 | bytes per row, >= `width` * bytes per pixel |
//! | 264 | `depth_units_per_metre` | f64 | DEPTH_U16: raw units per metre (1000 mm, 5000 TUM), > 0; DEPTH_F32: 1; RGB8: 0 |
//!
//! `Detection` (56 B, align 8); pixels follow OpenCV (centres at integers):
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `u` | f64 | px; the pixel to back-project, column |
//! | 8 | `v` | f64 | px; row |
//! | 16 | `box_min_u` | f64 | px |
//! | 24 | `box_min_v` | f64 | px |
//! | 32 | `box_max_u` | f64 | px, >= `box_min_u` |
//! | 40 | `box_max_v` | f64 | px, >= `box_min_v` |
//! | 48 | `score` | f32 | 0 to 1 |
//! | 52 | `class` | u16 | the detector's class id |
//! | 54 | `reserved` | u16 | 0 |
//!
//! `Detections` (7424 B, align 8): `header: Header` at 0 (the frame's `seq`, `capture_ns`,
//! optical frame), `count: u32` at 248 (0 to 128), `reserved: u32` at 252, `items: Detection[128]`
//! at 256.
//!
//! `CameraPoint` (112 B, align 8), a detection's point in the message header's frame:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `p` | f64\[3\] | m; (x, y, z), read only when `status` is ok |
//! | 24 | `covariance` | f64\[9\] | m^2; row-major 3x3, symmetric, diagonal >= 0 |
//! | 96 | `status` | u32 | [`PointStatus`]: 1 ok, 2 invalid_depth, 3 outside_image, 4 no_convergence, 5 behind_camera, 6 outside_fov, 7 unresolved_transform |
//! | 100 | `detection_index` | u32 | index into the frame's `Detections.items`, < 128 |
//! | 104 | `score` | f32 | the detection's score |
//! | 108 | `class` | u16 | the detection's class id |
//! | 110 | `reserved` | u16 | 0 |
//!
//! `Points` (14656 B, align 8): `header: Header` at 0, `count: u32` at 248 (0 to 128),
//! `reserved: u32` at 252, `items: CameraPoint[128]` at 256, `X_WB: Pose` at 14592 (the robot state
//! used; identity for camera-frame points), `extrinsic_version: u32` at 14648 (0 for camera-frame
//! points), `reserved2: u32` at 14652.
//!
//! `Pose` (56 B, align 8), `X_PC`: `p: f64[3]` at 0 (m), `q: f64[4]` at 24 (unit quaternion
//! \[x, y, z, w\], norm 1 to 1e-6).
//!
//! `RobotState` (336 B, align 8), one sample of the robot state stream: `header: Header` at 0
//! (`seq` the sample index, `capture_ns` when the pose held, `frame` the parent, e.g. `world`),
//! `child: FrameName` at 248 (e.g. `base_link`), `X_PC: Pose` at 280.
//!
//! `Extrinsic` (384 B, align 8), the camera mounting refine serves:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `header` | Header | `seq` = version, `capture_ns` when made, `frame` the body frame |
//! | 248 | `child` | FrameName | the optical frame |
//! | 280 | `X_BC` | Pose | the mounting |
//! | 336 | `version` | u32 | 1 = configured, +1 per refinement |
//! | 340 | `source` | u32 | 1 config, 2 refined |
//! | 344 | `pairs` | u32 | observation pairs used |
//! | 348 | `reserved` | u32 | 0 |
//! | 352 | `std_rotation_deg` | f64 | deg, 1-sigma, largest axis; 0 unknown |
//! | 360 | `std_translation_m` | f64 | m, 1-sigma, largest axis; 0 unknown |
//! | 368 | `rms_rotation_deg` | f64 | deg over inlier pairs |
//! | 376 | `rms_translation_m` | f64 | m over inlier pairs |
//!
//! `Observation` (336 B, align 8): `header: Header` at 0 (the frame's `seq`, `capture_ns`, optical
//! frame), `target: FrameName` at 248, `X_CT: Pose` at 280 (the calibration target in the camera).
//!
//! `GroundTruth` (4464 B, align 8), from a synthetic source: `header: Header` at 0 (`frame` the
//! world), `X_WB: Pose` at 248, `X_WC: Pose` at 304 (true poses at capture), `count: u32` at 360,
//! `reserved: u32` at 364, `items: TruthPoint[128]` at 368; `TruthPoint` (32 B): `p_W: f64[3]` at 0
//! (m), `detection_index: u32` at 24, `surface: i32` at 28 (object index, -1 ground, -2 nothing).
//!
//! `Target` (504 B, align 8); monograms: `p_BT` is target T's position in base B:
//!
//! | offset | field | type | unit / meaning |
//! |---|---|---|---|
//! | 0 | `header` | Header | `frame` is the base frame (e.g. `base_link`); the trail is the full per-hop record |
//! | 248 | `world_frame` | FrameName | e.g. `world` |
//! | 280 | `p_BT` | f64\[3\] | m |
//! | 304 | `q_BT` | f64\[4\] | unit quaternion \[x, y, z, w\], norm 1 to 1e-6 |
//! | 336 | `p_WT` | f64\[3\] | m; via `X_WB` at capture time |
//! | 360 | `q_WT` | f64\[4\] | unit quaternion \[x, y, z, w\] |
//! | 392 | `cov_p_BT` | f64\[9\] | m^2; row-major 3x3 covariance of `p_BT` |
//! | 464 | `margin_m` | f64 | m; inside the reach envelope, >= 0 when reachable |
//! | 472 | `clearance_m` | f64 | m; to the nearest obstacle, >= 0 when reachable |
//! | 480 | `score` | f32 | the detection's score, 0 to 1 |
//! | 484 | `class` | u16 | the detection's class id |
//! | 486 | `reserved` | u16 | 0 |
//! | 488 | `verdict` | u32 | [`Verdict`]: 1 reachable, 2 invalid_input, 3 keep_out, 4 in_collision, 5 outside_envelope, 6 approach_blocked, 7 invalid_depth, 8 unresolved_transform, 9 stale |
//! | 492 | `detection_index` | u32 | index into the frame's `Detections.items`, < 32 |
//! | 496 | `extrinsic_version` | u32 | the `Extrinsic.version` that placed the point |
//! | 500 | `reserved2` | u32 | 0 |
//!
//! Poses, covariance, margin and clearance are read only when the verdict is reachable; the
//! publish stage sends nothing else to controllers.

mod clock;
mod covariance;
mod detection;
mod error;
mod extrinsic;
mod frame_name;
mod header;
mod image;
mod layout;
mod observation;
mod point;
mod pose;
pub mod service;
mod state;
mod target;
mod trail;
mod truth;

pub use clock::{monotonic_ns, unix_ns};
pub use detection::{Detection, Detections};
pub use error::WireError;
pub use extrinsic::{Extrinsic, ExtrinsicSource};
pub use frame_name::FrameName;
pub use header::Header;
pub use image::{Encoding, ImageHeader};
pub use layout::LAYOUT_VERSION;
pub use observation::Observation;
pub use point::{CameraPoint, PointStatus, Points};
pub use pose::Pose;
pub use service::{
    create_node, instance_config, open_event_service, open_image_service, open_message_service, service_name,
};
pub use state::RobotState;
pub use target::{Target, Verdict};
pub use trail::{Hop, HopLatency, LatencyTrail, StageId};
pub use truth::{GroundTruth, TruthPoint};
