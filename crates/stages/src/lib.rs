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
pub mod bridge;
pub mod detect;
mod dispatch;
mod error;
pub mod ingest;
mod math;
mod mount;
pub mod publish;
pub mod reach;
pub mod record;
pub mod refine;
pub mod target;
mod validate;

pub use dispatch::{Checks, WithKind, dispatch, run_process, run_stage};
pub use error::StageError;
pub use pipeline::{Kind, Pipeline, StageSpec};
/// The pipeline file (its own crate, `reachline-pipeline`), re-exported under its old path.
pub use reachline_pipeline as pipeline;
/// The runtime every stage runs on (its own crate, `reachline-runtime`), re-exported under the
/// old paths.
pub use reachline_runtime::{
    Clock, MonotonicClock, Ports, RunLimits, RuntimeError, Stats, distribution, heartbeat, live, metric, ports, stage,
    stats,
};
pub use validate::{Checked, ValidateError, check_stage, validate};
