//! Starting, watching, stopping and reaping the stage processes of one run.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use iceoryx2::node::{Node, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, ipc};
use iceoryx2_bb_posix::process::{Process as OsProcess, ProcessId};
use iceoryx2_bb_posix::signal::{Signal, SignalHandler};
use reachline_pipeline::{Pipeline, Process, Restart, StageSpec};
use reachline_runtime::live;
use reachline_summary::{Summary, Trace};
use reachline_wire::service;

use crate::hosts::HostRun;
use crate::outside::OutsideWatch;
use crate::summary::{self, StageExit};
use crate::{LaunchError, RunOptions, is_source};

const READY_TIMEOUT: Duration = Duration::from_secs(30);
const DRAIN_TIMEOUT: Duration = Duration::from_secs(15);
const TERM_TIMEOUT: Duration = Duration::from_secs(5);
const TICK: Duration = Duration::from_millis(50);
/// How long a host waits for the boundaries it reads from the other hosts.
const PEER_TIMEOUT: Duration = Duration::from_secs(120);
/// How long processes outside the pipeline have to leave once its stages are gone.
const OUTSIDE_LEAVE: Duration = Duration::from_secs(2);

/// One process of the run: a stage alone, or the stages the file composes into it.
struct Running {
    process: Process,
    /// Its place in the start order (what its READY line reports).
    index: usize,
    child: Child,
    exit: Option<ExitStatus>,
    log: std::path::PathBuf,
    /// How each earlier incarnation ended, oldest first.
    restarts: Vec<String>,
    /// When the next incarnation starts (its backoff), once the launcher has decided to restart it.
    restart_at: Option<Instant>,
    /// The current process said READY.
    ready: bool,
    /// Its last heartbeat (or when it became ready).
    last_beat: Instant,
    /// The launcher killed the current process for want of heartbeats.
    hung: bool,
    /// Resident memory of its processes, KiB, sampled about once a second once ready.
    rss: Rss,
    /// The traffic counts of each incarnation, oldest first, one per stage of the process, in
    /// shared memory the launcher owns.
    boards: Vec<Vec<live::Board>>,
    /// The stage a composed process said failed (its `FAILED` line), in this incarnation.
    failed: Option<String>,
}

impl Running {
    /// The stage whose restart policy and priority the process has (its stages agree on them).
    fn spec(&self) -> &StageSpec {
        self.process.lead()
    }

    fn is_source(&self) -> bool {
        is_source(self.spec().kind)
    }

    /// How the current incarnation ended, for the summary and the log.
    fn ended(&self, status: ExitStatus) -> String {
        let status = if self.hung { Hung(status) } else { Exited(status) };
        match &self.failed {
            Some(stage) => format!("{}; stage {stage} failed", String::from(status)),
            None => status.into(),
        }
    }
}

/// Resident memory samples of one stage: the first and last once ready, and the largest.
#[derive(Debug, Clone, Copy, Default)]
struct Rss {
    first_kib: Option<u64>,
    last_kib: Option<u64>,
    max_kib: u64,
    samples: u64,
}

impl Rss {
    fn record(&mut self, kib: u64) {
        self.first_kib.get_or_insert(kib);
        self.last_kib = Some(kib);
        self.max_kib = self.max_kib.max(kib);
        self.samples += 1;
    }
}

/// `VmRSS` of a process, KiB, from `/proc/<pid>/status` (`None` once it is gone).
fn resident_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status.lines().find_map(|l| l.strip_prefix("VmRSS:")?.trim().strip_suffix("kB")?.trim().parse().ok())
}

/// How often memory is sampled.
const RSS_EVERY: Duration = Duration::from_secs(1);

/// A line a stage process printed on stdout, by its place in the start order.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Line {
    /// `READY`: every port is open.
    Ready(usize),
    /// `ALIVE`: a heartbeat.
    Alive(usize),
    /// `FAILED <stage>`: the stage of a composed process that ends it.
    Failed(usize, String),
}

/// What every stage process is started with.
struct Launch<'a> {
    pipeline: &'a Pipeline,
    options: &'a RunOptions,
    instance: &'a str,
    frames: Option<u64>,
    tx: mpsc::Sender<Line>,
    /// The launcher's own node, which creates each incarnation's traffic blackboard.
    node: Node<ipc::Service>,
    /// On a host that does not capture: the offset to the capturing host's clock, for the stages.
    clock_offset: Option<i64>,
}

/// The first restart waits this long, each next one twice as long, up to [`MAX_BACKOFF`].
const FIRST_BACKOFF: Duration = Duration::from_millis(100);
const MAX_BACKOFF: Duration = Duration::from_secs(5);

fn backoff(restarts: usize) -> Duration {
    FIRST_BACKOFF.saturating_mul(1u32 << restarts.min(16)).min(MAX_BACKOFF)
}

/// Whether the stage's policy restarts it after `status`, with `restarts` restarts behind it.
/// A source is never restarted: its sequence numbers and clock anchor would start over.
fn wants_restart(spec: &StageSpec, status: ExitStatus, restarts: usize) -> bool {
    !is_source(spec.kind)
        && restarts < spec.max_restarts as usize
        && match spec.restart {
            Restart::Never => false,
            Restart::OnFailure => !status.success(),
            Restart::Always => true,
        }
}

/// Starts incarnation `restarts` (0: the first) of `process`; its stderr goes to `log` (appended
/// to on a restart, after a line saying why).
fn spawn(
    l: &Launch<'_>,
    process: &Process,
    index: usize,
    log: &Path,
    restarts: &[String],
) -> Result<(Child, Vec<live::Board>), LaunchError> {
    let io = |what: String| move |source| LaunchError::Io { what, source };
    let boards = process
        .stages
        .iter()
        .map(|s| live::Board::create(&l.node, l.instance, s, restarts.len() as u32))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = process.lead();
    let stderr = if restarts.is_empty() {
        File::create(log).map_err(io(format!("create {}", log.display())))?
    } else {
        let mut f = OpenOptions::new().append(true).open(log).map_err(io(format!("open {}", log.display())))?;
        let last = restarts.last().map_or("", String::as_str);
        let _ = writeln!(
            f,
            "--- reachline run: restart {} of {} after it exited ({last}) ---",
            restarts.len(),
            process.name
        );
        f
    };
    let options = l.options;
    // A lowered priority through chrt(1) or nice(1), which exec the stage: the pid stays the stage's.
    let (mut command, through) = if spec.idle {
        let mut c = Command::new("chrt");
        c.arg("--idle").arg("0").arg(&options.exe);
        (c, " through chrt(1) (util-linux)")
    } else if spec.nice > 0 {
        let mut c = Command::new("nice");
        c.arg("-n").arg(spec.nice.to_string()).arg(&options.exe);
        (c, " through nice(1)")
    } else {
        (Command::new(&options.exe), "")
    };
    if process.composed {
        command.arg("process").arg(&process.name);
    } else {
        command.arg("stage").arg(spec.kind.as_str()).arg("--name").arg(&spec.name);
        command.arg("--report").arg(report_path(&options.out, &spec.name, restarts.len()));
    }
    command
        .arg("--pipeline")
        .arg(&l.pipeline.path)
        .arg("--instance")
        .arg(l.instance)
        .arg("--out-dir")
        .arg(&options.out)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(stderr)
        .process_group(0);
    if let Some(h) = &options.host {
        command.env(service::HOST_ENV, h);
    }
    if let Some(offset) = l.clock_offset {
        command.env(reachline_wire::CLOCK_OFFSET_ENV, offset.to_string());
    }
    // 0 tells the stage to run until a signal rather than fall back to the pipeline's `frames`.
    command.arg("--frames").arg(l.frames.unwrap_or(0).to_string());
    if options.trace {
        command.arg("--trace").arg(trace_path(options, &process.name));
    }
    if !restarts.is_empty() {
        command.arg("--incarnation").arg(restarts.len().to_string());
    }
    if l.pipeline.heartbeat_timeout_ns.is_some() {
        command.arg("--heartbeat");
    }
    let mut child = command.spawn().map_err(io(format!("start {}{through}", describe(process))))?;
    let stdout = child.stdout.take().expect("piped");
    let tx = l.tx.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let event = match line.trim() {
                "READY" => Line::Ready(index),
                "ALIVE" => Line::Alive(index),
                l => match l.strip_prefix("FAILED ") {
                    Some(stage) => Line::Failed(index, stage.to_string()),
                    None => continue,
                },
            };
            if tx.send(event).is_err() {
                return;
            }
        }
    });
    if options.verbose {
        eprintln!("reachline run: started {} (pid {})", describe(process), child.id());
    }
    Ok((child, boards))
}

/// "reach", or "perception (detect, backproject, reach, publish)" for a composed process.
fn describe(process: &Process) -> String {
    if process.composed {
        let names: Vec<&str> = process.stages.iter().map(|s| s.name.as_str()).collect();
        format!("{} ({})", process.name, names.join(", "))
    } else {
        process.name.clone()
    }
}

/// Runs `pipeline` to completion (or Ctrl-C) and returns the summary written to
/// `<out>/summary.json`; the summary's `ok` is false when a stage failed or files were left.
/// `pipeline` is one `reachline_stages::validate` returned: the launcher does not check the
/// stages' configs itself.
pub fn run(pipeline: &Pipeline, options: &RunOptions) -> Result<Summary, LaunchError> {
    SignalHandler::termination_requested(); // installs the SIGINT/SIGTERM handlers now
    let instance = options.instance.clone().unwrap_or_else(|| pipeline.instance.clone());
    service::validate_name("instance", &instance)?;
    if let Some(h) = &options.host {
        crate::hosts::check(pipeline, h)?;
        service::set_host(h)?;
    }
    refuse_if_running(&instance)?;
    // A run killed hard (launcher included) leaves files behind; no process of it is alive.
    let stale = service::remove_instance_leftovers(&instance)?;
    let whole = pipeline;
    let crossing = options.host.as_deref().map(|h| whole.crossing(h)).unwrap_or_default();
    let local = options.host.as_deref().map(|h| whole.on_host(h));
    let pipeline = local.as_ref().unwrap_or(whole);
    let io = |what: String| move |source| LaunchError::Io { what, source };
    for dir in ["stages", "logs"] {
        let dir = options.out.join(dir);
        std::fs::create_dir_all(&dir).map_err(io(format!("create {}", dir.display())))?;
    }
    for spec in &pipeline.stages {
        for incarnation in 0..=spec.max_restarts as usize {
            let _ = std::fs::remove_file(report_path(&options.out, &spec.name, incarnation));
        }
    }
    for process in &pipeline.processes {
        let _ = std::fs::remove_file(trace_path(options, &process.name));
    }
    if options.trace {
        let dir = options.out.join("trace");
        std::fs::create_dir_all(&dir).map_err(io(format!("create {}", dir.display())))?;
    }
    let frames = if options.duration.is_some() { options.frames } else { options.frames.or(pipeline.frames) };

    let (tx, rx) = mpsc::channel::<Line>();
    let node = service::create_node(&instance, "launcher")?;
    // Every boundary's service before any stage opens it, so the pipeline file decides who may
    // publish: one publisher (its stage) where the file does not open it to outside producers.
    let mut boundaries: Vec<service::BoundaryId> =
        pipeline.stages.iter().flat_map(|s| s.inputs.iter().chain(&s.outputs)).copied().collect();
    boundaries.extend(&pipeline.external_inputs);
    boundaries.sort();
    boundaries.dedup();
    let held = boundaries
        .iter()
        .map(|b| {
            let open = pipeline.external_inputs.contains(b);
            let link = usize::from(crossing.contains(b));
            let publishers = if open { b.qos().publishers } else { service::CLOSED_PUBLISHERS };
            b.hold_service(&node, &instance, publishers + link)
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The link after the services: one started first could mirror a peer's service here, with
    // iceoryx2's default settings instead of the boundary's.
    let mut host = options.host.as_deref().map(|h| HostRun::start(whole, h, &instance)).transpose()?;
    let clock_offset = match &mut host {
        Some(h) => {
            h.read_reference_clock(&instance, PEER_TIMEOUT, options.verbose, &SignalHandler::termination_requested)?
        }
        None => None,
    };
    let mut outside = OutsideWatch::open(pipeline, &node, &instance)?;
    let launch = Launch { pipeline, options, instance: &instance, frames, tx, node, clock_offset };
    let mut running: Vec<Running> = Vec::new();
    let order: Vec<&Process> = pipeline
        .processes
        .iter()
        .filter(|p| !is_source(p.lead().kind))
        .chain(pipeline.processes.iter().filter(|p| is_source(p.lead().kind)))
        .collect();
    let started = Instant::now();
    let mut ready: Vec<bool> = Vec::new();
    let mut failure: Option<LaunchError> = None;
    for (i, process) in order.iter().enumerate() {
        // Sources start only once every consumer is ready, so no frame is published to nobody.
        if is_source(process.lead().kind)
            && ready.iter().any(|r| !r)
            && let Err(e) = wait_ready(&rx, &mut ready, &mut running)
        {
            failure = Some(e);
            break;
        }
        // On a split pipeline, the other hosts' readers must be ready too.
        if is_source(process.lead().kind)
            && let Some(h) = &mut host
            && let Err(e) =
                h.wait_for_hosts_ready(&instance, PEER_TIMEOUT, options.verbose, &SignalHandler::termination_requested)
        {
            failure = Some(e);
            break;
        }
        let log = options.out.join("logs").join(format!("{}.log", process.name));
        let (child, boards) = spawn(&launch, process, i, &log, &[])?;
        running.push(Running {
            process: (*process).clone(),
            index: i,
            child,
            exit: None,
            log,
            restarts: Vec::new(),
            restart_at: None,
            ready: false,
            last_beat: Instant::now(),
            hung: false,
            rss: Rss::default(),
            boards: vec![boards],
            failed: None,
        });
        ready.push(false);
    }
    if failure.is_none()
        && let Err(e) = wait_ready(&rx, &mut ready, &mut running)
    {
        failure = Some(e);
    }
    if failure.is_none()
        && let Some(h) = &mut host
        && let Err(e) = h.announce_ready(&instance, &SignalHandler::termination_requested)
    {
        failure = Some(e);
    }
    let ran_from = Instant::now();
    if options.verbose && failure.is_none() {
        eprintln!(
            "reachline run: all {} stages ready ({} processes) after {:.2} s",
            pipeline.stages.len(),
            running.len(),
            started.elapsed().as_secs_f64()
        );
    }

    // Run: until every source has ended, a stage fails, Ctrl-C, or the duration is up.
    let mut stop_sent = failure.is_some();
    if stop_sent {
        signal_all(&running, Signal::Terminate, |_| true);
    }
    let has_source = running.iter().any(Running::is_source);
    let mut rss_at = Instant::now();
    loop {
        reap(&mut running);
        heard(&rx, &mut running);
        outside.hear(ran_from, options.verbose && !stop_sent);
        if rss_at.elapsed() >= RSS_EVERY {
            rss_at = Instant::now();
            for r in running.iter_mut().filter(|r| r.exit.is_none() && r.ready) {
                if let Some(kib) = resident_kib(r.child.id()) {
                    r.rss.record(kib);
                }
            }
        }
        if !stop_sent {
            kill_hung(pipeline, options, &mut running);
            restart_due(&launch, &mut running)?;
        }
        if let Some(h) = &mut host {
            h.watch(options.verbose);
            h.end_streams_after_peer(&launch.node, &instance, options.verbose);
        }
        // A host without a source (its frames come from another) ends when its stages have.
        let ended = |r: &Running| r.exit.is_some();
        if running.iter().filter(|r| r.is_source() || !has_source).all(ended) {
            break;
        }
        let failed = running
            .iter()
            .any(|r| r.exit.is_some_and(|s| !s.success() && !wants_restart(r.spec(), s, r.restarts.len())));
        let interrupted = SignalHandler::termination_requested();
        let timed_out = options.duration.is_some_and(|d| ran_from.elapsed() >= d);
        if !stop_sent && (failed || interrupted || timed_out) {
            if options.verbose {
                eprintln!(
                    "reachline run: stopping the sources ({})",
                    if failed {
                        "a stage failed"
                    } else if interrupted {
                        "interrupted"
                    } else {
                        "duration reached"
                    }
                );
            }
            signal_all(&running, Signal::Terminate, |r| r.is_source() || !has_source);
            stop_sent = true;
        }
        std::thread::sleep(TICK);
    }
    // Drain: every stage ends once its inputs have (the launcher ends the streams of outside
    // producers that do not); then SIGTERM, then SIGKILL.
    let sources_ended = Instant::now();
    outside.end_streams(ran_from, sources_ended, TICK);
    wait_all(&mut running, DRAIN_TIMEOUT);
    if running.iter().any(|r| r.exit.is_none()) {
        signal_all(&running, Signal::Terminate, |r| r.exit.is_none());
        wait_all(&mut running, TERM_TIMEOUT);
    }
    if running.iter().any(|r| r.exit.is_none()) {
        signal_all(&running, Signal::Kill, |r| r.exit.is_none());
        wait_all(&mut running, TERM_TIMEOUT);
    }
    // Every stage process is gone: read what each incarnation counted, then let go of the
    // launcher's own iceoryx2 resources before removing what iceoryx2 keeps.
    let heard = outside.report(ran_from, sources_ended);
    drop(outside);
    // Per process, per stage of it, per incarnation.
    let traffic: Vec<Vec<Vec<live::Counts>>> = running
        .iter()
        .map(|r| {
            (0..r.process.stages.len())
                .map(|k| r.boards.iter().map(|b| b[k].read()).collect::<Result<Vec<_>, _>>())
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    for r in &mut running {
        r.boards.clear();
    }
    let host = host.map(|mut h| {
        let report = h.report();
        h.stop(failure.is_none());
        report
    });
    drop(held);
    drop(launch);
    if !pipeline.external_inputs.is_empty() {
        wait_for_outside_nodes(&instance, OUTSIDE_LEAVE)?;
    }
    service::remove_instance_leftovers(&instance)?;
    let left = service::instance_files(&instance)?;
    let exits: Vec<StageExit> = running
        .iter()
        .zip(traffic)
        .flat_map(|(r, traffic)| {
            r.process.stages.iter().zip(traffic).map(move |(spec, traffic)| StageExit {
                traffic,
                name: spec.name.clone(),
                kind: spec.kind,
                process: r.process.composed.then(|| r.process.name.clone()),
                failed: r.failed.as_ref() == Some(&spec.name),
                code: r.exit.and_then(|s| s.code()),
                signal: r.exit.and_then(|s| s.signal()),
                log: r.log.clone(),
                report: report_path(&options.out, &spec.name, r.restarts.len()),
                earlier_reports: (0..r.restarts.len()).map(|n| report_path(&options.out, &spec.name, n)).collect(),
                restarts: r.restarts.clone(),
                rss_kib: (r.rss.samples > 0)
                    .then(|| [r.rss.first_kib.unwrap_or(0), r.rss.last_kib.unwrap_or(0), r.rss.max_kib]),
            })
        })
        .collect();
    let mut summary = summary::build(pipeline, &instance, frames, &exits, &left, stale.len(), ran_from.elapsed());
    summary.outside_producers = summary::outside_producers(heard, &summary.boundaries);
    summary.host = host;
    if options.trace {
        summary.trace = Some(merge_traces(pipeline, options));
    }
    let path = options.out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(&path, text + "\n").map_err(io(format!("write {}", path.display())))?;
    match failure {
        Some(e) => Err(e),
        None => Ok(summary),
    }
}

/// How an earlier process of a stage ended, as the summary and the log say it.
enum Ended {
    Exited(ExitStatus),
    Hung(ExitStatus),
}
use Ended::{Exited, Hung};

impl From<Ended> for String {
    fn from(e: Ended) -> String {
        match e {
            Exited(s) => s.to_string(),
            Hung(s) => format!("hung: no heartbeat, killed ({s})"),
        }
    }
}

/// Takes every line the stages printed since the last look.
fn heard(rx: &mpsc::Receiver<Line>, running: &mut [Running]) {
    while let Ok(line) = rx.try_recv() {
        let (Line::Ready(i) | Line::Alive(i) | Line::Failed(i, _)) = line;
        let Some(r) = running.iter_mut().find(|r| r.index == i) else { continue };
        match line {
            // Printed just before the process exits: it may have been reaped already (its
            // restart, at least a backoff later, clears it).
            Line::Failed(_, stage) => r.failed = Some(stage),
            _ if r.exit.is_some() => {}
            Line::Ready(_) => (r.ready, r.last_beat) = (true, Instant::now()),
            Line::Alive(_) => r.last_beat = Instant::now(),
        }
    }
}

/// Kills each ready stage whose last heartbeat is older than the pipeline's timeout: from here
/// on it is a crashed stage, and its restart policy applies.
fn kill_hung(pipeline: &Pipeline, options: &RunOptions, running: &mut [Running]) {
    let Some(timeout) = pipeline.heartbeat_timeout_ns else { return };
    let timeout = Duration::from_nanos(timeout as u64);
    for r in running.iter_mut().filter(|r| r.exit.is_none() && r.ready && !r.hung) {
        let silent = r.last_beat.elapsed();
        if silent > timeout {
            if options.verbose {
                eprintln!(
                    "reachline run: {} sent no heartbeat for {} ms: killing it as hung",
                    describe(&r.process),
                    silent.as_millis()
                );
            }
            r.hung = true;
            let _ = OsProcess::from_pid(ProcessId::new(r.child.id() as i32)).send_signal(Signal::Kill);
        }
    }
}

/// Restarts each exited stage whose policy says so, once its backoff has passed.
fn restart_due(launch: &Launch<'_>, running: &mut [Running]) -> Result<(), LaunchError> {
    let now = Instant::now();
    for r in running.iter_mut() {
        let Some(status) = r.exit else { continue };
        if !wants_restart(r.spec(), status, r.restarts.len()) {
            continue;
        }
        match r.restart_at {
            None => {
                let wait = backoff(r.restarts.len());
                r.restart_at = Some(now + wait);
                if launch.options.verbose {
                    eprintln!(
                        "reachline run: {} exited ({}); restart {} of at most {} in {} ms",
                        describe(&r.process),
                        r.ended(status),
                        r.restarts.len() + 1,
                        r.spec().max_restarts,
                        wait.as_millis()
                    );
                }
            }
            Some(at) if now >= at => {
                r.restarts.push(r.ended(status));
                let (child, boards) = spawn(launch, &r.process, r.index, &r.log, &r.restarts)?;
                r.child = child;
                r.boards.push(boards);
                r.exit = None;
                r.restart_at = None;
                r.failed = None;
                (r.ready, r.hung) = (false, false);
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// `<out>/stages/<stage>.json` for the first process of a stage, `stages/<stage>.<n>.json` for
/// its n-th restart.
pub fn report_path(out: &Path, stage: &str, incarnation: usize) -> std::path::PathBuf {
    let file = match incarnation {
        0 => format!("{stage}.json"),
        n => format!("{stage}.{n}.json"),
    };
    out.join("stages").join(file)
}

/// `trace/<process>.json`: one per process (a composed one's holds every stage's spans).
fn trace_path(options: &RunOptions, process: &str) -> std::path::PathBuf {
    options.out.join("trace").join(format!("{process}.json"))
}

/// Merges the stages' trace files (those that wrote one) into `trace.json`, for the summary.
fn merge_traces(pipeline: &Pipeline, options: &RunOptions) -> Trace {
    let path = |p: &Process| trace_path(options, &p.name);
    let files: Vec<_> = pipeline.processes.iter().map(path).filter(|p| p.is_file()).collect();
    let missing: Vec<String> =
        pipeline.processes.iter().filter(|p| !path(p).is_file()).map(|p| p.name.clone()).collect();
    let out = options.out.join("trace.json");
    match reachline_trace::merge(&files, &out) {
        Ok(m) => Trace {
            file: Some(out),
            spans: Some(m.spans),
            dropped_spans: Some(m.dropped),
            error: None,
            stages_without_trace: missing,
        },
        Err(e) => Trace { error: Some(e.to_string()), stages_without_trace: missing, ..Trace::default() },
    }
}

/// Waits until every started stage has printed `READY`; fails at once when one exits first.
fn wait_ready(rx: &mpsc::Receiver<Line>, ready: &mut Vec<bool>, running: &mut [Running]) -> Result<(), LaunchError> {
    ready.resize(running.len(), false);
    let deadline = Instant::now() + READY_TIMEOUT;
    while ready.iter().any(|r| !r) {
        match rx.recv_timeout(TICK) {
            Ok(Line::Ready(i)) => {
                ready[i] = true;
                running[i].ready = true;
                running[i].last_beat = Instant::now();
            }
            Ok(Line::Alive(i)) => running[i].last_beat = Instant::now(),
            Ok(Line::Failed(i, stage)) => running[i].failed = Some(stage),
            Err(_) if SignalHandler::termination_requested() => {
                return Err(LaunchError::Io {
                    what: "wait for the stages to become ready".into(),
                    source: std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted"),
                });
            }
            Err(_) => {}
        }
        reap(running);
        let not_ready = |reason: String| {
            let r = running.iter().zip(ready.iter()).find(|(_, ok)| !**ok).map(|(r, _)| r);
            LaunchError::NotReady {
                stage: r.map_or_else(String::new, |r| describe(&r.process)),
                reason,
                log: r.map_or_else(String::new, |r| r.log.display().to_string()),
            }
        };
        if let Some((r, _)) = running.iter().zip(ready.iter()).find(|(r, ok)| !**ok && r.exit.is_some()) {
            let status = r.exit.expect("checked");
            return Err(LaunchError::NotReady {
                stage: describe(&r.process),
                reason: format!("exited ({status}) before it was ready"),
                log: r.log.display().to_string(),
            });
        }
        if Instant::now() >= deadline {
            return Err(not_ready(format!("did not become ready within {} s", READY_TIMEOUT.as_secs())));
        }
    }
    Ok(())
}

fn reap(running: &mut [Running]) {
    for r in running.iter_mut().filter(|r| r.exit.is_none()) {
        if let Ok(Some(status)) = r.child.try_wait() {
            r.exit = Some(status);
        }
    }
}

fn wait_all(running: &mut [Running], timeout: Duration) {
    let deadline = Instant::now() + timeout;
    loop {
        reap(running);
        if running.iter().all(|r| r.exit.is_some()) || Instant::now() >= deadline {
            return;
        }
        std::thread::sleep(TICK);
    }
}

fn signal_all(running: &[Running], signal: Signal, which: impl Fn(&Running) -> bool) {
    for r in running.iter().filter(|r| r.exit.is_none() && which(r)) {
        let _ = OsProcess::from_pid(ProcessId::new(r.child.id() as i32)).send_signal(signal);
    }
}

fn refuse_if_running(instance: &str) -> Result<(), LaunchError> {
    match live_node(instance)? {
        Some(node) => Err(LaunchError::Busy { instance: instance.to_string(), node }),
        None => Ok(()),
    }
}

/// The name of a live node of `instance`, if any is alive.
fn live_node(instance: &str) -> Result<Option<String>, LaunchError> {
    let config = reachline_wire::instance_config(instance)?;
    let mut alive = None;
    Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Alive(view) = state {
            alive = Some(view.details().as_ref().map_or_else(|| format!("{:?}", view.id()), |d| d.name().to_string()));
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    })
    .map_err(|e| reachline_wire::TransportError::new(format!("list the nodes of {instance}"), e))?;
    Ok(alive)
}

/// Once every stage is gone: gives the processes outside the pipeline (an external detector
/// leaving after its end of stream) `timeout` to drop their nodes, so that their files are
/// not counted as the run's leftovers. One still alive after it is named on stderr.
fn wait_for_outside_nodes(instance: &str, timeout: Duration) -> Result<(), LaunchError> {
    let start = Instant::now();
    while let Some(node) = live_node(instance)? {
        if start.elapsed() >= timeout {
            eprintln!(
                "reachline run: node {node} of instance {instance} is still alive (a process outside the pipeline)"
            );
            break;
        }
        std::thread::sleep(TICK);
    }
    Ok(())
}
