//! The messages every reachline stage process exchanges over iceoryx2 shared memory.
//!
//! Each message type is `#[repr(C)]`, derives iceoryx2's `ZeroCopySend` and carries an explicit
//! type name `reachline.<Name>.v<LAYOUT_VERSION>`. iceoryx2 compares payload and user-header
//! type names, sizes and alignments when a port opens a service, so a build of another layout
//! version fails with `PublishSubscribeOpenError::IncompatibleTypes` instead of misreading
//! memory. Every read from shared memory goes through a `validate()` that returns a
//! [`WireError`]: shared memory is written by another process, possibly in another language,
//! and is checked before it is trusted. A failed iceoryx2 call is a [`TransportError`], which
//! names the operation and keeps iceoryx2's own error as its source
//! ([`TransportError::is_incompatible_types`] tells a type mismatch apart).
//!
//! Images and depth are `[u8]` slices with an [`ImageHeader`] user header
//! (`publish_subscribe::<[u8]>().user_header::<ImageHeader>()`), loaned from shared memory with
//! `loan_slice_uninit` and written once in place by the producer. The fixed-size messages
//! ([`Detections`], [`Points`], [`Target`], [`RobotState`], [`Extrinsic`], [`Observation`],
//! [`TargetPoints`], [`GroundTruth`]) are plain payloads. [`service`] names the services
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
//! let publisher = open_image_service(&node, instance, &service::FRAMES)?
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
//! let subscriber = open_image_service(&node, instance, &service::FRAMES)?.subscriber_builder().create()?;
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
//! # Layout
//!
//! The layout reference for a reader in C, C++ or Python is `docs/wire_layout.md`: every
//! message's iceoryx2 type name, size, alignment and field offsets, the capacities, the codes,
//! each boundary's payload, user header and queue sizes, and the service names and iceoryx2 file
//! locations. [`layout_markdown`] renders it from the code, `crates/wire/tests/layout_doc.rs`
//! fails when the committed file differs, and [`LAYOUT_DOC_BLESS`] rewrites it; the compile-time
//! asserts in `layout.rs` pin the offsets themselves.
//!
//! In short: little-endian x86-64 / aarch64, natural alignment, no implicit padding (every gap is
//! an explicit `reserved` field, written as zero). All times are `i64` nanoseconds on
//! `CLOCK_MONOTONIC` ([`monotonic_ns`]); all lengths metres; all rotations unit quaternions
//! `[x, y, z, w]` (Hamilton, ROS order); matrices row-major. A code field is never 0 when valid,
//! so a zeroed message fails validation.

mod boundary;
mod clock;
mod covariance;
mod detection;
mod error;
mod extrinsic;
mod frame_name;
mod header;
mod image;
mod layout;
mod layout_doc;
mod liveness;
mod observation;
mod point;
mod pose;
pub mod service;
mod state;
mod target;
mod target_points;
mod trail;
mod transport_error;
mod truth;

pub use clock::{CLOCK_OFFSET_ENV, clock_offset_from_env, monotonic_ns, raw_monotonic_ns, set_clock_offset, unix_ns};
pub use detection::{Detection, Detections};
pub use error::WireError;
pub use extrinsic::{Extrinsic, ExtrinsicSource};
pub use frame_name::FrameName;
pub use header::Header;
pub use image::{Encoding, ImageHeader};
pub use layout::LAYOUT_VERSION;
pub use layout_doc::{LAYOUT_DOC_BLESS, layout_markdown};
pub use liveness::Liveness;
pub use observation::Observation;
pub use point::{CameraPoint, PointStatus, Points};
pub use pose::Pose;
pub use service::{
    Boundary, BoundaryId, create_node, instance_config, open_event_service, open_image_service, open_message_service,
    service_name,
};
pub use state::RobotState;
pub use target::{Refusal, Target, Verdict};
pub use target_points::{ImagePoint, TargetPoints};
pub use trail::{Hop, HopLatency, LatencyTrail, StageId};
pub use transport_error::{TransportCause, TransportError};
pub use truth::{GroundTruth, TruthPoint};
