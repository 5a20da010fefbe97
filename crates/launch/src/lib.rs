//! The launcher behind `reachline run`.
//!
//! [`run`] takes a pipeline that `reachline_stages::validate` has already checked (the pipeline
//! file and every stage config it names: this crate does not link the stages, so the caller,
//! `reachline run`, validates first). It starts one child process per stage (`reachline stage
//! ... --name N`), each in its own process group so a terminal's Ctrl-C reaches only the
//! launcher; waits until
//! every stage says it is ready (a `READY` line on its stdout), starting the sources last; lets
//! ingest produce its frames; and, when ingest ends (or on Ctrl-C / `--duration`, when the
//! launcher tells ingest to stop), lets the end of stream drain through the graph so no message
//! in flight is lost. Stages that do not exit in time are sent SIGTERM, then SIGKILL. Once every
//! child is reaped it removes the instance's remaining iceoryx2 files and checks that none is
//! left in `/dev/shm` or the iceoryx2 root, then merges the stages' reports into
//! `summary.json` ([`summary`]). With [`RunOptions::trace`] each stage also records its
//! `tracing` spans (`reachline-trace`) into `trace/<stage>.json`, merged into one Chrome/Perfetto
//! trace, `trace.json`, in the pipeline's stage order.

mod hosts;
mod outside;
mod process;
pub mod summary;

use std::path::PathBuf;
use std::time::Duration;

use reachline_pipeline::Kind;
use thiserror::Error;

pub use process::{report_path, run};

/// Why a run could not start or failed.
#[derive(Debug, Error)]
pub enum LaunchError {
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
    /// `--host` names no host of the pipeline, the link could not start, or the other hosts'
    /// boundaries did not appear.
    #[error("{0}")]
    Host(String),
    /// The instance name is invalid.
    #[error(transparent)]
    Wire(#[from] reachline_wire::WireError),
    /// The transport (creating the launcher's node and blackboards, reading them, cleaning the
    /// instance's files) failed; iceoryx2's error is the source.
    #[error(transparent)]
    Transport(#[from] reachline_wire::TransportError),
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
    /// Run only this host's stages of a split pipeline (`[[host]]`), in its own iceoryx2
    /// domain, with a link for the boundaries that cross (`docs/two_hosts.md`).
    pub host: Option<String>,
}

/// True for the stages that start last: the sources.
pub(crate) fn is_source(kind: Kind) -> bool {
    kind.is_source()
}
