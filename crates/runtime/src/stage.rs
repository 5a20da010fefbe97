//! The [`Stage`] trait every stage kind implements, and [`run`], the one loop that drives any
//! of them: load the config, open the ports, say ready, `process` each wake-up then
//! `postprocess` it, and at the end of stream `finish` and end every output.
//!
//! The split follows copper-rs's `CuTask`: `process` holds the message path (receive, compute,
//! send), `postprocess` the bookkeeping that must not delay a message (histograms, scoring),
//! run only once the wake-up's messages are out. The ports a stage opened (`Io`) are apart from
//! its state (`Self`), so the wait set can hold the inputs while `process` changes the state.
//!
//! A stage that forwards every points message it receives (its ports count the traffic):
//!
//! ```no_run
//! use std::path::Path;
//!
//! use reachline_pipeline::Kind;
//! use reachline_runtime::ports::{Input, Output, Wake};
//! use reachline_runtime::stage::{Context, Ending, Progress, Stage};
//! use reachline_runtime::{Ports, RuntimeError, Stats};
//! use reachline_wire::Points;
//! use reachline_wire::service::POINTS;
//!
//! struct Relay;
//!
//! struct Io {
//!     points_in: Input<Points>,
//!     points_out: Output<Points>,
//! }
//!
//! impl Stage for Relay {
//!     const KIND: Kind = Kind::Reach;
//!     type Config = ();
//!     type Io = Io;
//!     type Error = RuntimeError;
//!
//!     fn load(_: &Path) -> Result<(), RuntimeError> {
//!         Ok(())
//!     }
//!
//!     fn open(_: (), ports: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Relay, Io), RuntimeError> {
//!         Ok((Relay, Io { points_in: ports.input(&POINTS)?, points_out: ports.output(&POINTS)? }))
//!     }
//!
//!     fn inputs(io: &Io) -> Vec<&dyn Wake> {
//!         vec![&io.points_in]
//!     }
//!
//!     fn outputs(io: &Io) -> Vec<&dyn Ending> {
//!         vec![&io.points_out]
//!     }
//!
//!     fn process(&mut self, io: &Io, _: &Context<'_>, _: i64, _: &mut Stats) -> Result<Progress, RuntimeError> {
//!         while let Some(sample) = io.points_in.receive()? {
//!             io.points_out.send(*sample.payload())?;
//!         }
//!         Ok(Progress::Continue)
//!     }
//! }
//! ```

use std::path::{Path, PathBuf};

use reachline_pipeline::{Kind, StageSpec};

use crate::ports::{IDLE_WAKE, Output, Payload, Wake, run_until_end_waking};
use crate::{Clock, Ports, RuntimeError, Stats};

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
    /// ([`Ports::snapshot`]), so a killed stage's counts are not all lost.
    pub report: Option<PathBuf>,
}

/// What a running stage knows besides its config and its ports.
pub struct Context<'a> {
    /// The stage's pipeline entry.
    pub spec: &'a StageSpec,
    /// What it was started with.
    pub limits: &'a RunLimits,
    /// The clock every timestamp of the stage comes from.
    pub clock: &'a dyn Clock,
}

/// Whether a stage has more to do after a `process`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Go on: wait for the next wake-up (a source: produce the next message).
    Continue,
    /// The stage is done (a source whose recording or frame count ran out).
    Done,
}

/// An output the runtime ends once the stage is done, so no stage can forget to tell its
/// subscribers.
pub trait Ending {
    /// Tells the subscribers nothing more will come.
    fn end(&self) -> Result<(), RuntimeError>;
}

impl<P: Payload + ?Sized> Ending for Output<P> {
    fn end(&self) -> Result<(), RuntimeError> {
        Output::end(self)
    }
}

/// One kind of stage.
///
/// A stage with inputs is woken by them ([`run_until_end`](crate::ports::run_until_end): no
/// polling) and `process` drains
/// what is queued. A source (no inputs) is called again and again and paces itself, sleeping
/// until its next message is due, until it says [`Progress::Done`] or a signal arrives.
pub trait Stage: Sized {
    /// The kind, whose declared ports are [`Kind::ports`].
    const KIND: Kind;
    /// The stage's config, read from the file its pipeline entry names.
    type Config;
    /// The ports the stage opened.
    type Io;
    /// What the stage fails with.
    type Error: From<RuntimeError>;

    /// Reads and checks the config file, as `reachline validate` and the stage itself do.
    fn load(path: &Path) -> Result<Self::Config, Self::Error>;

    /// Opens the stage's ports (only those its entry lists, [`Ports::for_stage`]) and builds its
    /// state; what it waits for before it is ready (backproject: the first extrinsic) it waits
    /// for here, counting into `stats`.
    fn open(
        config: Self::Config,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Self, Self::Io), Self::Error>;

    /// The inputs that wake the stage; none for a source.
    fn inputs(io: &Self::Io) -> Vec<&dyn Wake>;

    /// The outputs [`run`] ends after [`Stage::finish`].
    fn outputs(io: &Self::Io) -> Vec<&dyn Ending>;

    /// One wake-up: everything queued on the inputs (a source: its next message), `woke_ns`
    /// the time the stage woke on [`Context::clock`].
    fn process(
        &mut self,
        io: &Self::Io,
        cx: &Context<'_>,
        woke_ns: i64,
        stats: &mut Stats,
    ) -> Result<Progress, Self::Error>;

    /// The longest the stage may sleep without input before `process` and `postprocess` are
    /// called anyway (a periodic duty: publish's liveness); `None`: only a safety net's 500 ms.
    fn wake_within(&self) -> Option<core::time::Duration> {
        None
    }

    /// The wake-up's bookkeeping, once its messages are sent.
    fn postprocess(&mut self, _io: &Self::Io, _cx: &Context<'_>, _stats: &mut Stats) -> Result<(), Self::Error> {
        Ok(())
    }

    /// The last work before the outputs end: the inputs have ended (or a signal came) and
    /// everything queued was processed.
    fn finish(self, _io: &Self::Io, _cx: &Context<'_>, _stats: &mut Stats) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Runs stage `S` of a pipeline (entry `spec`, instance `instance`) until its inputs end, it is
/// done or a signal arrives; `ready` is called once every port is open. Returns its report.
pub fn run<S: Stage>(
    spec: &StageSpec,
    instance: &str,
    limits: &RunLimits,
    clock: &dyn Clock,
    ready: &mut dyn FnMut(),
) -> Result<Stats, S::Error> {
    debug_assert_eq!(spec.kind, S::KIND, "run::<S> for a stage of another kind");
    let config = S::load(&spec.config)?;
    let mut ports = Ports::for_stage(instance, spec, limits.incarnation)?;
    if let Some(path) = &limits.report {
        ports.snapshot_to(path.clone());
    }
    let cx = Context { spec, limits, clock };
    let mut stats = Stats::default();
    let (mut stage, io) = S::open(config, &ports, &cx, &mut stats)?;
    ready();
    let inputs = S::inputs(&io);
    if inputs.is_empty() {
        // Nothing here between one process and the next, which falls right after a frame's
        // send, while the first stage is being woken for it: no heartbeat (a write that wakes
        // the launcher; a source beats while it sleeps until its next message, in
        // MonotonicClock's sleep_until) and no report snapshot (milliseconds of CPU and a file
        // write; a source is not restarted, its clock and frame numbers would start over, so its
        // final report is the one that counts).
        while !iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            let progress = stage.process(&io, &cx, clock.now_ns(), &mut stats)?;
            stage.postprocess(&io, &cx, &mut stats)?;
            if progress == Progress::Done {
                break;
            }
        }
    } else {
        let max_sleep = stage.wake_within().map_or(IDLE_WAKE, |d| d.min(IDLE_WAKE));
        run_until_end_waking::<S::Error>(clock, &ports, &inputs, &mut stats, max_sleep, |woke_ns, stats| {
            stage.process(&io, &cx, woke_ns, stats)?;
            stage.postprocess(&io, &cx, stats)
        })?;
    }
    stage.finish(&io, &cx, &mut stats)?;
    for output in S::outputs(&io) {
        output.end()?;
    }
    ports.count_traffic(&mut stats);
    Ok(stats)
}
