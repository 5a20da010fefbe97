//! What stops a stage.

use thiserror::Error;

/// Why a stage could not start or had to stop.
#[derive(Debug, Error)]
pub enum StageError {
    /// A config or pipeline file is invalid.
    #[error(transparent)]
    Config(#[from] reachline_config::ConfigError),
    /// A message or a name failed its check (a message could not be built).
    #[error(transparent)]
    Wire(#[from] reachline_wire::WireError),
    /// An iceoryx2 call failed; iceoryx2's error is the source.
    #[error(transparent)]
    Transport(#[from] reachline_wire::TransportError),
    /// A file or directory could not be written.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, e.g. `create out/run`.
        what: String,
        /// The error.
        source: std::io::Error,
    },
    /// A recording could not be written, or a recorded message read.
    #[error(transparent)]
    Record(#[from] reachline_record::RecordError),
    /// A stage kind whose cargo feature this build lacks.
    #[error(
        "the {kind} stage needs reachline built with the `{feature}` feature: cargo build --release --features {feature}"
    )]
    NotBuilt {
        /// The kind.
        kind: &'static str,
        /// The feature.
        feature: &'static str,
    },
    /// The live view's server could not start or advertise a channel.
    #[error("record [live]: {0}")]
    Live(String),
    /// A message could not be converted to its ROS 2 form.
    #[error(transparent)]
    Convert(#[from] reachline_bridge::convert::ConvertError),
    /// The DDS participant, a writer or a write failed.
    #[cfg(feature = "dds")]
    #[error(transparent)]
    Dds(#[from] reachline_bridge::dds::DdsError),
    /// The GStreamer source's pipeline failed (an element's error, caps the camera file asked
    /// for that it cannot produce, no first frame).
    #[error(transparent)]
    Gstreamer(#[from] crate::ingest::gstreamer::GstError),
    /// A ROS 2 bag could not be read.
    #[error(transparent)]
    Bag(#[from] reachline_ros2::bag::BagError),
    /// A ROS 2 message read again at replay failed the check it passed when the bag was indexed.
    #[error("a ROS 2 message: {0}")]
    RosMessage(#[from] reachline_ros2::check::Refusal),
    /// Replaying a bag, it ended before an image the index had found.
    #[error("{}: ended before message {ordinal}, which it held when indexed (did it change?)", bag.display())]
    BagEnded {
        /// The bag.
        bag: std::path::PathBuf,
        /// The image's position among its messages.
        ordinal: u64,
    },
    /// An image of a TUM sequence could not be read.
    #[error(transparent)]
    Tum(#[from] reachline_tum::TumError),
    /// A frame tree edge could not be added or set.
    #[error(transparent)]
    FrameTree(#[from] reachline_frames::tree::TreeError),
    /// A world file is invalid.
    #[error(transparent)]
    World(#[from] reachline_world::WorldFileError),
    /// A camera file is invalid.
    #[error(transparent)]
    Camera(#[from] reachline_camera::file::CameraFileError),
    /// A workspace file is invalid.
    #[error(transparent)]
    Workspace(#[from] reachline_workspace::file::WorkspaceFileError),
    /// A frame tree file is invalid.
    #[error(transparent)]
    Frames(#[from] reachline_frames::tree::file::FrameFileError),
    /// A detector config is invalid.
    #[error(transparent)]
    Detect(#[from] reachline_detect::DetectError),
    /// A frame the target stage cannot view as a grey image.
    #[error("target: {0}")]
    TargetImage(#[from] reachline_apriltag::ImageError),
    /// The AprilTag detector refused its options or could not be made.
    #[cfg(feature = "apriltag")]
    #[error("target: {0}")]
    TargetDetector(#[from] reachline_apriltag::detector::DetectorError),
    /// The synthetic world could not render a frame.
    #[error("render: {0}")]
    Render(#[from] reachline_world::RenderError),
    /// A port could not be opened or used, or the wait loop could not wait.
    #[error(transparent)]
    Runtime(#[from] reachline_runtime::RuntimeError),
    /// A source stage's entry lists a port the source has nothing for.
    #[error("stage {stage:?}: {reason}, so it cannot serve `{boundary}`: {fix}")]
    Port {
        /// The stage.
        stage: String,
        /// The port.
        boundary: reachline_wire::BoundaryId,
        /// What the source lacks, e.g. `the recording has no ground truth`.
        reason: String,
        /// What to change in the pipeline file.
        fix: &'static str,
    },
    /// A recorder's entry lists no input.
    #[error("stage {stage:?}: a recorder needs at least one input")]
    NoInputs {
        /// The stage.
        stage: String,
    },
    /// A depth frame loaned from shared memory cannot be seen as `u16` pixels.
    #[error("depth frame in shared memory is not u16-aligned: {cast}")]
    DepthNotAligned {
        /// bytemuck's reason.
        cast: bytemuck::PodCastError,
    },
    /// Pixels to copy into a loaned frame are not the frame's size.
    #[error("cannot copy a {len} B {what} frame into a {width}x{height} loan")]
    FrameSize {
        /// `RGB` or `depth`.
        what: &'static str,
        /// The bytes given.
        len: usize,
        /// The loan's width in pixels.
        width: u32,
        /// The loan's height in rows.
        height: u32,
    },
    /// A recorded image's rows do not fit its data, or are shorter than its pixels.
    #[error("a recorded {width}x{height} image with {step} B rows in {len} B")]
    RecordedImage {
        /// The width in pixels.
        width: u32,
        /// The height in rows.
        height: u32,
        /// The row stride in bytes.
        step: usize,
        /// The bytes of pixel data.
        len: usize,
    },
    /// Replaying a recording, a frame came due that was not copied ahead of its delivery.
    #[error("frame {seq} was not copied ahead of its delivery")]
    FrameNotCopied {
        /// The frame's sequence number.
        seq: u64,
    },
    /// Replaying a recording, an item copied as a frame is not one.
    #[error("item {item} of the recording is not a frame")]
    NotAFrame {
        /// The item's index in the replay plan.
        item: usize,
    },
}
