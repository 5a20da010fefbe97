//! What stops a stage.

use thiserror::Error;

/// Why a stage could not start or had to stop.
#[derive(Debug, Error)]
pub enum StageError {
    /// A config or pipeline file is invalid.
    #[error(transparent)]
    Config(#[from] reachline_config::ConfigError),
    /// The transport failed, or a message could not be built.
    #[error(transparent)]
    Wire(#[from] reachline_wire::WireError),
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
    /// The synthetic world could not render a frame.
    #[error("render: {0}")]
    Render(#[from] reachline_world::RenderError),
    /// A stage opened a port its pipeline entry does not list.
    #[error("the stage opened {} {boundary}, which its pipeline entry does not list", direction(.output))]
    NotListed {
        /// The boundary.
        boundary: reachline_wire::BoundaryId,
        /// An output (else an input).
        output: bool,
    },
    /// Something else, said in words.
    #[error("{0}")]
    Other(String),
}

fn direction(output: &bool) -> &'static str {
    if *output { "output" } else { "input" }
}
