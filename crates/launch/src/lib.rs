//! The launcher behind `reachline run` and `reachline validate`.
//!
//! [`validate`] checks a pipeline file and every stage config it names, before any process
//! starts. [`run`] then starts one child process per stage (`reachline stage ... --name N`),
//! each in its own process group so a terminal's Ctrl-C reaches only the launcher; waits until
//! every stage says it is ready (a `READY` line on its stdout), starting the sources last; lets
//! ingest produce its frames; and, when ingest ends (or on Ctrl-C / `--duration`, when the
//! launcher tells ingest to stop), lets the end of stream drain through the graph so no message
//! in flight is lost. Stages that do not exit in time are sent SIGTERM, then SIGKILL. Once every
//! child is reaped it removes the instance's remaining iceoryx2 files and checks that none is
//! left in `/dev/shm` or the iceoryx2 root, then merges the stages' reports into
//! `summary.json` ([`summary`]). With [`RunOptions::trace`] each stage also records its
//! `tracing` spans (`reachline-trace`) into `trace/<stage>.json`, merged into one Chrome/Perfetto
//! trace, `trace.json`, in the pipeline's stage order.

mod process;
pub mod summary;

use std::path::{Path, PathBuf};
use std::time::Duration;

use reachline_pipeline::{Kind, Pipeline};
use reachline_stages::{StageError, check_stage};
use thiserror::Error;

pub use process::run;

/// Why a run could not start or failed.
#[derive(Debug, Error)]
pub enum LaunchError {
    /// The pipeline file or a stage config is invalid.
    #[error("{0}")]
    Invalid(Box<StageError>),
    /// A stage config is invalid; names the stage.
    #[error("stage {stage:?} ({kind}): {source}")]
    StageConfig {
        /// The stage's name.
        stage: String,
        /// Its kind.
        kind: &'static str,
        /// What is wrong.
        source: Box<StageError>,
    },
    /// A stage's camera file does not describe the frames the source delivers.
    #[error(
        "stage {stage:?}: camera file {} is {}x{} but the frames are {}x{} ({frames_from}): name a camera file of the frames' size",
        camera.display(), camera_size.0, camera_size.1, frames.0, frames.1
    )]
    CameraMismatch {
        /// The stage reading the frames through the camera file.
        stage: String,
        /// The camera file.
        camera: PathBuf,
        /// Its width and height.
        camera_size: (u32, u32),
        /// The frames' width and height.
        frames: (u32, u32),
        /// Where the frames' size comes from.
        frames_from: String,
    },
    /// Another run of the same instance is alive.
    #[error("instance {instance:?} is already running (live iceoryx2 node {node}); stop it or use another --instance")]
    Busy {
        /// The instance.
        instance: String,
        /// A live node's name.
        node: String,
    },
    /// A process could not be started or signalled, or the run directory written.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The error.
        source: std::io::Error,
    },
    /// A stage did not report ready: it exited first, or the wait timed out.
    #[error("stage {stage:?} {reason} (see {log})")]
    NotReady {
        /// The stage.
        stage: String,
        /// What happened.
        reason: String,
        /// Its log file.
        log: String,
    },
    /// The instance name is invalid.
    #[error(transparent)]
    Wire(#[from] reachline_wire::WireError),
    /// The transport (creating the launcher's node and blackboards, reading them, cleaning the
    /// instance's files) failed; iceoryx2's error is the source.
    #[error(transparent)]
    Transport(#[from] reachline_wire::TransportError),
}

impl From<StageError> for LaunchError {
    fn from(e: StageError) -> Self {
        LaunchError::Invalid(Box::new(e))
    }
}

/// Checks a pipeline file and every stage's config file, as `reachline validate` does.
pub fn validate(path: &Path) -> Result<Pipeline, LaunchError> {
    let pipeline = Pipeline::load(path).map_err(StageError::from)?;
    let mut checked = Vec::new();
    for stage in &pipeline.stages {
        let c = check_stage(stage).map_err(|source| LaunchError::StageConfig {
            stage: stage.name.clone(),
            kind: stage.kind.as_str(),
            source: Box::new(source),
        })?;
        checked.push((stage, c));
    }
    // Across stages: every camera file must describe the frames the source delivers (a
    // different size would reject every frame at run time, or mis-scale every pixel).
    let source = checked.iter().find_map(|(_, c)| c.frames.clone());
    if let Some((frames, frames_from)) = source {
        for (stage, c) in &checked {
            if let Some((camera_size, camera)) = &c.camera
                && *camera_size != frames
            {
                return Err(LaunchError::CameraMismatch {
                    stage: stage.name.clone(),
                    camera: camera.clone(),
                    camera_size: *camera_size,
                    frames,
                    frames_from: frames_from.clone(),
                });
            }
        }
    }
    Ok(pipeline)
}

/// How to run a pipeline.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The `reachline` binary the stages are started from.
    pub exe: PathBuf,
    /// Frames to capture (overrides the pipeline's `frames`).
    pub frames: Option<u64>,
    /// Stop after this long instead (ingest is told to stop; the graph drains).
    pub duration: Option<Duration>,
    /// The run directory: `summary.json`, `stages/<name>.json`, `logs/<name>.log`.
    pub out: PathBuf,
    /// Overrides the pipeline's instance name (two runs of one file side by side).
    pub instance: Option<String>,
    /// Print progress to stderr.
    pub verbose: bool,
    /// Record every stage's `tracing` spans and merge them into `<out>/trace.json`.
    pub trace: bool,
}

/// True for the stages that start last: the sources.
pub(crate) fn is_source(kind: Kind) -> bool {
    kind == Kind::Ingest
}
