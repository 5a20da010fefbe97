//! The stage processes of a reachline pipeline and the pipeline file they are started from.
//!
//! Each stage is a library function `run(config, clock, ports, ...)` that a thin `reachline stage`
//! binary calls; the launcher (`reachline run`) starts one process per [`pipeline::StageSpec`].
//! Stages talk only through iceoryx2 services named `reachline/<instance>/<boundary>`
//! ([`reachline_wire::service`]): frames and depth are loaned from shared memory and read in place.
//!
//! ```text
//!  ingest ──frames──▶ detect ──detections──▶ backproject ──points──▶ reach ──verdicts──▶ publish ──targets──▶ controllers
//!    │ └─depth──────────────────────────────▶ ▲  ▲                                         ▲
//!    ├─state─────────────────────────────────┘  │ extrinsic                               │
//!    │ └────────────▶ refine ───────────────────┘                                         │
//!    ├─observations─▶ ┘                                                                   │
//!    └─truth (answers detections with the true point behind each pixel) ──────────────────┘
//! ```
//!
//! A `record` stage ([`record`]) may subscribe to any of these boundaries and write them to an
//! MCAP file in the run directory; no other stage waits for it.
//!
//! Every stage waits in an iceoryx2 wait set (no polling), validates every message it reads,
//! appends its hop to the message's latency trail, and on its inputs' end of stream drains what
//! is queued, ends its own outputs and returns its counters ([`Stats`]), which the launcher
//! merges into the run's `summary.json`.
#![allow(non_snake_case)] // monogram names (X_WB, p_C) are the point

pub mod backproject;
pub mod detect;
mod error;
pub mod ingest;
mod math;
mod mount;
pub mod publish;
pub mod reach;
pub mod record;
pub mod refine;
mod validate;

use std::path::PathBuf;

pub use error::StageError;
pub use pipeline::{Kind, Pipeline, StageSpec};
/// The pipeline file (its own crate, `reachline-pipeline`), re-exported under its old path.
pub use reachline_pipeline as pipeline;
/// The runtime every stage runs on (its own crate, `reachline-runtime`), re-exported under the
/// old paths.
pub use reachline_runtime::{
    Clock, MonotonicClock, Ports, RuntimeError, Stats, distribution, heartbeat, live, metric, ports, stats,
};
pub use validate::{Checked, ValidateError, check_stage, validate};

/// How long a stage runs and what it was started with, beyond its config file.
#[derive(Debug, Clone)]
pub struct RunLimits {
    /// Frames ingest produces before it ends the stream (`None`: until a signal).
    pub frames: Option<u64>,
    /// Capture-to-publish budget, ns (publish rejects older targets as stale).
    pub latency_budget_ns: i64,
    /// The pipeline file the stage belongs to (the recorder stores it and every config it names).
    pub pipeline: PathBuf,
    /// The run directory, where a stage that writes files (the recorder) writes them.
    pub out_dir: PathBuf,
    /// 0 for the first process of the stage, N for its N-th restart (a restarted recorder writes
    /// a file of its own rather than over the one its predecessor left).
    pub incarnation: u32,
    /// Where the stage's report goes: a snapshot about every second while it runs
    /// ([`ports::Ports::snapshot`]), so a killed stage's counts are not all lost.
    pub report: Option<PathBuf>,
}

/// Runs the stage `spec` of a pipeline until its inputs end or a signal arrives; `ready` is
/// called once every port is open.
pub fn run_stage(
    spec: &StageSpec,
    instance: &str,
    limits: &RunLimits,
    clock: &dyn Clock,
    ready: &mut dyn FnMut(),
) -> Result<Stats, StageError> {
    let mut ports = Ports::for_stage(instance, spec, limits.incarnation)?;
    if let Some(path) = &limits.report {
        ports.snapshot_to(path.clone());
    }
    let mut stats = match spec.kind {
        Kind::Ingest => ingest::run(&ingest::Config::load(&spec.config)?, spec, limits, clock, &ports, ready),
        Kind::Detect => detect::run(&mut detect::Config::load(&spec.config)?, clock, &ports, ready),
        Kind::Backproject => backproject::run(&backproject::Config::load(&spec.config)?, clock, &ports, ready),
        Kind::Refine => refine::run(&refine::Config::load(&spec.config)?, clock, &ports, ready),
        Kind::Reach => reach::run(&reach::Config::load(&spec.config)?, clock, &ports, ready),
        Kind::Publish => publish::run(&publish::Config::load(&spec.config)?, limits, clock, &ports, ready),
        Kind::Record => record::run(&record::Config::load(&spec.config)?, spec, limits, clock, &ports, ready),
    }?;
    ports.count_traffic(&mut stats);
    Ok(stats)
}
