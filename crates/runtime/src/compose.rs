//! Composed processes: several stages on one thread (ROS 2's component container, dora's
//! operators). The same [`Stage`] code runs as in a process of its own; what changes is the hop
//! between two stages of the process: the consumer is called right after its producer sent, in
//! data-flow order, with no wake-up of another process in between. Every boundary is still
//! published on iceoryx2 (the consumer takes the sample from shared memory as ever; the
//! recorder and outside subscribers are woken once the pass's stages have run), and each stage
//! appends its hop to the latency trail as it always does.
//!
//! The trade is fault isolation: a stage that fails or panics takes its process down, and with
//! it the other stages of the process; [`Fault`] names the stage, and the launcher restarts the
//! process as a whole.

use core::cell::RefCell;
use core::time::Duration;
use std::panic::{AssertUnwindSafe, catch_unwind};

use iceoryx2::prelude::{CallbackProgression, WaitSetBuilder, ipc};
use iceoryx2::waitset::WaitSetRunResult;
use reachline_pipeline::StageSpec;
use reachline_wire::{BoundaryId, TransportError};

use crate::ports::{Due, IDLE_WAKE, SNAPSHOT_IDLE, Wake};
use crate::stage::{Context, Stage};
use crate::{Clock, Ports, RunLimits, RuntimeError, Stats};

/// A stage opened in a composed process, whatever its kind.
pub trait Composed<E> {
    /// Its pipeline entry.
    fn spec(&self) -> &StageSpec;
    /// The inputs that wake it, handed-on ones among them (they have no listener).
    fn inputs(&self) -> Vec<&dyn Wake>;
    /// [`Stage::wake_within`].
    fn wake_within(&self) -> Option<Duration>;
    /// [`Stage::process`]: everything queued on its inputs.
    fn process(&self, woke_ns: i64) -> Result<(), E>;
    /// Wakes the other processes' subscribers to what the stage sent ([`Ports::flush_notifications`]).
    fn notify(&self) -> Result<(), E>;
    /// [`Stage::postprocess`], once every stage of the pass has processed.
    fn postprocess(&self) -> Result<(), E>;
    /// Writes a snapshot of its report when one is due ([`Ports::snapshot`]).
    fn snapshot_if(&self, now_ns: i64, idle: bool);
    /// Whether a snapshot is due.
    fn snapshot_due(&self, now_ns: i64) -> Due;
    /// [`Stage::finish`], then ends its outputs; its report. Once only.
    fn finish(&self) -> Result<Stats, E>;
}

/// A stage of kind `S`, opened: its state, its ports and its counts.
pub struct Opened<'a, S: Stage> {
    stage: RefCell<Option<S>>,
    io: S::Io,
    ports: Ports,
    stats: RefCell<Stats>,
    spec: &'a StageSpec,
    limits: RunLimits,
    clock: &'a dyn Clock,
}

/// Loads and opens stage `S` (entry `spec`) for a composed process: the inputs in `handed` are
/// published by a stage of the same process, and get no listener ([`Ports::hand_off`]).
pub fn open<'a, S: Stage + 'a>(
    spec: &'a StageSpec,
    handed: &[BoundaryId],
    instance: &str,
    limits: RunLimits,
    clock: &'a dyn Clock,
) -> Result<Opened<'a, S>, S::Error> {
    debug_assert_eq!(spec.kind, S::KIND, "open::<S> for a stage of another kind");
    let config = S::load(&spec.config)?;
    let mut ports = Ports::for_stage(instance, spec, limits.incarnation)?;
    ports.hand_off(handed);
    ports.defer_notifications();
    if let Some(path) = &limits.report {
        ports.snapshot_to(path.clone());
    }
    let mut stats = Stats::default();
    let (stage, io) = S::open(config, &ports, &Context { spec, limits: &limits, clock }, &mut stats)?;
    Ok(Opened { stage: RefCell::new(Some(stage)), io, ports, stats: RefCell::new(stats), spec, limits, clock })
}

impl<S: Stage> Opened<'_, S> {
    fn cx(&self) -> Context<'_> {
        Context { spec: self.spec, limits: &self.limits, clock: self.clock }
    }
}

impl<S: Stage> Composed<S::Error> for Opened<'_, S> {
    fn spec(&self) -> &StageSpec {
        self.spec
    }

    fn inputs(&self) -> Vec<&dyn Wake> {
        S::inputs(&self.io)
    }

    fn wake_within(&self) -> Option<Duration> {
        self.stage.borrow().as_ref().and_then(S::wake_within)
    }

    fn process(&self, woke_ns: i64) -> Result<(), S::Error> {
        let mut stage = self.stage.borrow_mut();
        let Some(stage) = stage.as_mut() else { return Ok(()) };
        let stats = &mut self.stats.borrow_mut();
        let cx = self.cx();
        tracing::trace_span!("wake", stage = self.spec.name.as_str())
            .in_scope(|| stage.process(&self.io, &cx, woke_ns, stats).map(|_| ()))
    }

    fn notify(&self) -> Result<(), S::Error> {
        Ok(self.ports.flush_notifications()?)
    }

    fn postprocess(&self) -> Result<(), S::Error> {
        let mut stage = self.stage.borrow_mut();
        let Some(stage) = stage.as_mut() else { return Ok(()) };
        stage.postprocess(&self.io, &self.cx(), &mut self.stats.borrow_mut())
    }

    fn snapshot_due(&self, now_ns: i64) -> Due {
        self.ports.snapshot_due(now_ns)
    }

    fn snapshot_if(&self, now_ns: i64, idle: bool) {
        match self.ports.snapshot_due(now_ns) {
            Due::Overdue => self.ports.snapshot(now_ns, &self.stats.borrow()),
            Due::Yes if idle => self.ports.snapshot(now_ns, &self.stats.borrow()),
            _ => {}
        }
    }

    fn finish(&self) -> Result<Stats, S::Error> {
        let Some(stage) = self.stage.borrow_mut().take() else { return Ok(Stats::default()) };
        let mut stats = self.stats.take();
        stage.finish(&self.io, &self.cx(), &mut stats)?;
        for output in S::outputs(&self.io) {
            output.end()?;
        }
        self.ports.count_traffic(&mut stats);
        Ok(stats)
    }
}

/// Why a composed process stopped early: the stage that failed (`None`: the process's own wait
/// loop), and its error.
#[derive(Debug)]
pub struct Fault<E> {
    /// The stage's name.
    pub stage: Option<String>,
    /// What it failed with; a panic is [`RuntimeError::Panicked`].
    pub error: E,
}

/// Runs the stages of one process, `stages` in data-flow order (each after those it reads
/// from: [`reachline_pipeline::Process`]), until every one has ended or a signal came; each
/// stage's report, in the same order.
///
/// One wait set holds the listeners of every input from outside the process. When it wakes, a
/// pass calls `process` on each stage in order that an input woke, that has a sample queued
/// (a handed-on one: its producer just sent it) or whose own period is up
/// ([`Stage::wake_within`]). Then, so that no system call or bookkeeping delays the next stage
/// of the process: the notifications to other processes, every `postprocess`, and the taking
/// of the wake-ups' events; a sample that came in meanwhile gets a pass of its own at once. A
/// stage whose inputs have all ended is processed a last time and finished, which ends the
/// handed-on inputs it fed.
pub fn run<E: From<RuntimeError>>(clock: &dyn Clock, stages: &[&dyn Composed<E>]) -> Result<Vec<Stats>, Fault<E>> {
    let process = |e: RuntimeError| Fault { stage: None, error: E::from(e) };
    let guarded = |j: usize, f: &mut dyn FnMut() -> Result<(), E>| -> Result<(), Fault<E>> {
        let name = &stages[j].spec().name;
        match catch_unwind(AssertUnwindSafe(f)) {
            Ok(r) => r.map_err(|error| Fault { stage: Some(name.clone()), error }),
            Err(payload) => Err(Fault {
                stage: Some(name.clone()),
                error: E::from(RuntimeError::Panicked { stage: name.clone(), message: panic_message(&*payload) }),
            }),
        }
    };
    let inputs: Vec<Vec<&dyn Wake>> = stages.iter().map(|s| s.inputs()).collect();
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| process(TransportError::new("create wait set", e).into()))?;
    let mut guards = Vec::new();
    for (j, list) in inputs.iter().enumerate() {
        for (k, input) in list.iter().enumerate() {
            if let Some(l) = input.listener() {
                let guard = waitset
                    .attach_notification(l)
                    .map_err(|e| process(TransportError::new("attach listener to wait set", e).into()))?;
                guards.push((j, k, guard));
            }
        }
    }
    let max_sleep = stages.iter().filter_map(|s| s.wake_within()).fold(IDLE_WAKE, Duration::min);
    let mut fired: Vec<Vec<bool>> = inputs.iter().map(|l| vec![false; l.len()]).collect();
    let mut last_step = vec![i64::MIN; stages.len()];
    let mut reports: Vec<Option<Stats>> = stages.iter().map(|_| None).collect();
    let mut stepped = vec![false; stages.len()];
    // Samples were queued after their events were taken: one pass more before waiting.
    let mut again = false;
    loop {
        crate::heartbeat::beat();
        fired.iter_mut().for_each(|f| f.fill(false));
        let (timed_out, signal) = if again {
            (false, false)
        } else {
            let now = clock.now_ns();
            let snapshot_due =
                (0..stages.len()).any(|j| reports[j].is_none() && stages[j].snapshot_due(now) != Due::No);
            let timeout = if snapshot_due { SNAPSHOT_IDLE.min(max_sleep) } else { max_sleep };
            let result = waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        for (j, k, g) in &guards {
                            fired[*j][*k] |= id.has_event_from(g);
                        }
                        CallbackProgression::Continue
                    },
                    timeout,
                )
                .map_err(|e| process(TransportError::new("wait", e).into()))?;
            let signal = match result {
                WaitSetRunResult::TerminationRequest => true,
                WaitSetRunResult::Interrupt => iceoryx2_bb_posix::signal::SignalHandler::termination_requested(),
                _ => false,
            };
            (!fired.iter().flatten().any(|&f| f), signal)
        };
        let woke_ns = clock.now_ns();
        let live = |j: usize, reports: &[Option<Stats>]| reports[j].is_none();

        // The pass: each stage with something to do, in data-flow order.
        let mut first = true;
        stepped.fill(false);
        for j in (0..stages.len()).filter(|&j| live(j, &reports)) {
            let period_up =
                stages[j].wake_within().is_some_and(|d| woke_ns.saturating_sub(last_step[j]) >= d.as_nanos() as i64);
            if timed_out || signal || period_up || fired[j].contains(&true) || inputs[j].iter().any(|i| i.queued()) {
                // The first stage woke at the wake-up; each after it when the one before returned.
                let at = if first { woke_ns } else { clock.now_ns() };
                first = false;
                guarded(j, &mut || stages[j].process(at))?;
                (stepped[j], last_step[j]) = (true, at);
            }
        }
        for j in (0..stages.len()).filter(|&j| stepped[j]) {
            guarded(j, &mut || stages[j].notify())?;
        }
        for j in (0..stages.len()).filter(|&j| stepped[j]) {
            guarded(j, &mut || stages[j].postprocess())?;
        }
        for (j, list) in inputs.iter().enumerate().filter(|&(j, _)| live(j, &reports)) {
            for (k, input) in list.iter().enumerate() {
                if fired[j][k] || timed_out {
                    input
                        .take_events()
                        .map_err(|e| Fault { stage: Some(stages[j].spec().name.clone()), error: e.into() })?;
                }
            }
        }

        // Ends: a stage whose inputs have all ended drains them a last time and finishes.
        for j in 0..stages.len() {
            if !live(j, &reports) || !(signal || inputs[j].iter().all(|i| i.ended())) {
                continue;
            }
            let mut report = None;
            guarded(j, &mut || {
                stages[j].process(clock.now_ns())?;
                stages[j].postprocess()?;
                report = Some(stages[j].finish()?);
                Ok(())
            })?;
            reports[j] = report;
            let outputs = &stages[j].spec().outputs;
            for input in inputs[j + 1..].iter().flatten() {
                if input.listener().is_none() && outputs.contains(&input.boundary_id()) {
                    input.end_handed();
                }
            }
        }
        for j in (0..stages.len()).filter(|&j| live(j, &reports)) {
            stages[j].snapshot_if(woke_ns, timed_out);
        }
        if reports.iter().all(Option::is_some) {
            return Ok(reports.into_iter().flatten().collect());
        }
        again = !again && (0..stages.len()).any(|j| live(j, &reports) && inputs[j].iter().any(|i| i.queued()));
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with no message".into())
}
