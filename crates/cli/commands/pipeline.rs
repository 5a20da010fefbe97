//! `reachline run`, `reachline validate`, `reachline stage` and `reachline process`: the process
//! graph's edge.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use reachline_launch::{RunOptions, summary};
use reachline_stages::{Kind, MonotonicClock, Pipeline, RunLimits};

/// `reachline validate`: each file checked with every stage config it names.
pub fn validate(files: &[PathBuf], out: &mut impl Write) -> Result<ExitCode> {
    let mut failed = 0;
    for file in files {
        match reachline_stages::validate(file) {
            Ok(p) => writeln!(
                out,
                "{}: ok ({} stages: {}; instance {:?}; budget {} ms)",
                file.display(),
                p.stages.len(),
                p.stages.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", "),
                p.instance,
                p.latency_budget_ns as f64 * 1e-6
            )?,
            Err(e) => {
                failed += 1;
                writeln!(out, "{}: error: {e}", file.display())?;
            }
        }
    }
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// `reachline run`'s options beside the pipeline file.
#[derive(Debug, Default)]
pub struct RunArgs {
    /// `--frames`.
    pub frames: Option<u64>,
    /// `--duration`.
    pub duration: Option<Duration>,
    /// `--out` (default: `runs/<instance>`, or `runs/<instance>-<host>` with `--host`).
    pub out: Option<PathBuf>,
    /// `--instance`.
    pub instance: Option<String>,
    /// `--quiet`.
    pub quiet: bool,
    /// `--trace`.
    pub trace: bool,
    /// `--host`.
    pub host: Option<String>,
}

/// `reachline run`: validates (`reachline_stages::validate`), runs (`reachline_launch::run`),
/// prints the table; exit 1 when a stage failed.
pub fn run(pipeline: &Path, args: RunArgs) -> Result<ExitCode> {
    let RunArgs { frames, duration, out, instance, quiet, trace, host } = args;
    let p = reachline_stages::validate(pipeline)?;
    if frames == Some(0) {
        bail!("--frames 0: expected at least 1 frame");
    }
    let instance_name = instance.clone().unwrap_or_else(|| p.instance.clone());
    let run_name = match &host {
        Some(h) => format!("{instance_name}-{h}"),
        None => instance_name,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join(run_name));
    let exe = std::env::current_exe().context("cannot find the reachline binary to start the stages from")?;
    let options = RunOptions { exe, frames, duration, out: out.clone(), instance, verbose: !quiet, trace, host };
    // Read before the run, so the record holds the files the stages loaded.
    let meta = reachline_stages::record::run_metadata(pipeline)?;
    let started = reachline_wire::unix_ns();
    let summary = reachline_launch::run(&p, &options)?;
    let summary_value = serde_json::to_value(&summary).context("summary as JSON")?;
    let evidence = reachline_report::Evidence::new(&meta, &summary_value, started, reachline_wire::unix_ns());
    let evidence_path = out.join(reachline_report::evidence::FILE);
    evidence.write(&evidence_path)?;
    if !quiet {
        print!("{}", summary::table(&summary));
        println!("summary: {}", out.join("summary.json").display());
        println!("evidence: {}", evidence_path.display());
        if let Some(trace) = &summary.trace {
            if let Some(file) = &trace.file {
                let spans = trace.spans.map_or("null".into(), |n| n.to_string());
                println!("trace: {} ({spans} spans; open it in ui.perfetto.dev)", file.display());
            } else if let Some(e) = &trace.error {
                println!("trace: not merged: {e}");
            }
        }
    }
    Ok(if summary.ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// Spans one stage process keeps for `--trace` (about 48 bytes each, stored as they close).
const MAX_SPANS: usize = 1 << 20;

/// What `reachline stage` was given on its command line.
pub struct StageArgs {
    /// The stage kind.
    pub kind: String,
    /// The pipeline file.
    pub pipeline: PathBuf,
    /// The stage's name in it.
    pub name: Option<String>,
    /// The instance, instead of the pipeline's.
    pub instance: Option<String>,
    /// Frames to capture.
    pub frames: Option<u64>,
    /// Where to write the counters.
    pub report: Option<PathBuf>,
    /// The run directory.
    pub out_dir: Option<PathBuf>,
    /// Where to write the spans.
    pub trace: Option<PathBuf>,
    /// Which restart of the stage this is (the launcher passes it).
    pub incarnation: Option<u32>,
    /// Print heartbeats for the launcher.
    pub heartbeat: bool,
}

/// `reachline stage KIND`: one stage process, as the launcher starts it (or by hand, to debug).
pub fn stage(args: StageArgs) -> Result<ExitCode> {
    let StageArgs { kind, pipeline, name, instance, frames, report, out_dir, trace, incarnation, heartbeat } = args;
    if heartbeat {
        reachline_stages::heartbeat::enable();
    }
    let (kind, pipeline) = (kind.as_str(), pipeline.as_path());
    let kind = Kind::parse(kind).with_context(|| {
        format!("unknown stage kind {kind:?} (accepted: {})", Kind::ALL.map(Kind::as_str).join(", "))
    })?;
    let p = Pipeline::load(pipeline)?;
    let spec = match &name {
        Some(n) => p.stage(n).with_context(|| format!("{}: no stage named {n:?}", pipeline.display()))?,
        None => p
            .stages
            .iter()
            .find(|s| s.kind == kind)
            .with_context(|| format!("{}: no {} stage", pipeline.display(), kind.as_str()))?,
    };
    if spec.kind != kind {
        bail!(
            "stage {:?} in {} is a {} stage, not {}",
            spec.name,
            pipeline.display(),
            spec.kind.as_str(),
            kind.as_str()
        );
    }
    let instance = instance.unwrap_or_else(|| p.instance.clone());
    let limits = run_limits(&p, pipeline, frames, out_dir, incarnation.unwrap_or(0), report.clone());
    let mut run = ProcessRun::start(trace.as_deref())?;
    let result = reachline_stages::run_stage(spec, &instance, &limits, &MonotonicClock, &mut || run.ready());
    // The spans are written even when the stage failed: they show what it was doing.
    run.write_trace(trace.as_deref(), &spec.name)?;
    let mut stats = result.with_context(|| format!("stage {} ({})", spec.name, kind.as_str()))?;
    run.add_process_figures(&mut stats);
    if let Some(path) = report {
        write_report(&path, &stats)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// What `reachline process` was given on its command line.
pub struct ProcessArgs {
    /// The process's name in the pipeline (a `process = ...` of its stages).
    pub name: String,
    /// The pipeline file.
    pub pipeline: PathBuf,
    /// The instance, instead of the pipeline's.
    pub instance: Option<String>,
    /// Frames to capture.
    pub frames: Option<u64>,
    /// The run directory: each stage's report goes to `stages/<stage>.json` in it.
    pub out_dir: Option<PathBuf>,
    /// Where to write the spans.
    pub trace: Option<PathBuf>,
    /// Which restart of the process this is (the launcher passes it).
    pub incarnation: Option<u32>,
    /// Print heartbeats for the launcher.
    pub heartbeat: bool,
}

/// `reachline process NAME`: the stages a pipeline file composes into process NAME, on one
/// thread, as the launcher starts them. A stage that fails or panics ends the process: the
/// line `FAILED <stage>` on stdout tells the launcher which.
pub fn process(args: ProcessArgs) -> Result<ExitCode> {
    let ProcessArgs { name, pipeline, instance, frames, out_dir, trace, incarnation, heartbeat } = args;
    if heartbeat {
        reachline_stages::heartbeat::enable();
    }
    let p = Pipeline::load(&pipeline)?;
    let process = p.processes.iter().find(|q| q.name == name).with_context(|| {
        let names: Vec<&str> = p.processes.iter().map(|q| q.name.as_str()).collect();
        format!("{}: no process named {name:?} (processes: {})", pipeline.display(), names.join(", "))
    })?;
    let instance = instance.unwrap_or_else(|| p.instance.clone());
    let out = out_dir.unwrap_or_else(|| PathBuf::from("."));
    let incarnation = incarnation.unwrap_or(0);
    let reports_dir = out.join("stages");
    std::fs::create_dir_all(&reports_dir).with_context(|| format!("cannot create {}", reports_dir.display()))?;
    let limits: Vec<RunLimits> = process
        .stages
        .iter()
        .map(|s| {
            let report = reachline_launch::report_path(&out, &s.name, incarnation as usize);
            run_limits(&p, &pipeline, frames, Some(out.clone()), incarnation, Some(report))
        })
        .collect();
    let mut run = ProcessRun::start(trace.as_deref())?;
    let result =
        reachline_stages::run_process(process, &instance, limits.clone(), &MonotonicClock, &mut || run.ready());
    run.write_trace(trace.as_deref(), &process.name)?;
    let reports = match result {
        Ok(reports) => reports,
        Err(fault) => {
            let stage = fault.stage.as_deref().unwrap_or("(the process's wait loop)");
            let _ = writeln!(std::io::stdout(), "FAILED {stage}"); // not a panic if the launcher is gone
            let _ = std::io::stdout().flush();
            return Err(anyhow::Error::new(fault.error)
                .context(format!("process {name}: stage {stage} failed, and the process with it")));
        }
    };
    for (mut stats, limits) in reports.into_iter().zip(&limits) {
        run.add_process_figures(&mut stats);
        stats.extra.insert("process".into(), name.clone().into());
        if let Some(path) = &limits.report {
            write_report(path, &stats)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn run_limits(
    p: &Pipeline,
    pipeline: &Path,
    frames: Option<u64>,
    out_dir: Option<PathBuf>,
    incarnation: u32,
    report: Option<PathBuf>,
) -> RunLimits {
    RunLimits {
        // 0: until a signal (the launcher's --duration runs), absent: the pipeline's `frames`.
        frames: match frames {
            Some(0) => None,
            Some(n) => Some(n),
            None => p.frames,
        },
        latency_budget_ns: p.latency_budget_ns,
        pipeline: pipeline.to_path_buf(),
        out_dir: out_dir.unwrap_or_else(|| PathBuf::from(".")),
        incarnation,
        report,
    }
}

fn write_report(path: &Path, stats: &reachline_stages::Stats) -> Result<()> {
    let text = serde_json::to_string(&stats.to_json())?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// What a stage process measures of itself: its CPU time from READY on, and its spans.
struct ProcessRun {
    at_ready: Option<f64>,
    recorder: Option<reachline_trace::Recorder>,
}

impl ProcessRun {
    fn start(trace: Option<&Path>) -> Result<ProcessRun> {
        let recorder = match trace {
            Some(_) => {
                let r = reachline_trace::Recorder::new(reachline_wire::monotonic_ns, MAX_SPANS);
                r.install()?;
                Some(r)
            }
            None => None,
        };
        Ok(ProcessRun { at_ready: None, recorder })
    }

    /// Says READY; CPU time from here on, so a run's CPU per frame leaves out loading the
    /// configs (the ray table).
    fn ready(&mut self) {
        self.at_ready = main_thread_cpu_seconds();
        let mut out = std::io::stdout().lock();
        if writeln!(out, "READY").and_then(|()| out.flush()).is_err_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
        {
            reachline_stages::heartbeat::orphaned();
        }
    }

    fn write_trace(&self, path: Option<&Path>, name: &str) -> Result<()> {
        if let (Some(r), Some(path)) = (&self.recorder, path) {
            r.write_chrome(path, name, std::process::id())?;
        }
        Ok(())
    }

    /// The process's CPU time and scheduling, into a report's `extra`.
    fn add_process_figures(&self, stats: &mut reachline_stages::Stats) {
        if let Some((user, system)) = cpu_seconds() {
            let main_thread = main_thread_cpu_seconds();
            let since_ready = main_thread.zip(self.at_ready).map(|(end, start)| end - start);
            stats.extra.insert(
                "cpu_s".into(),
                serde_json::json!({ "user": user, "system": system, "main_thread": main_thread, "main_thread_since_ready": since_ready }),
            );
        }
        if let Some((policy, nice)) = scheduling() {
            stats.extra.insert("scheduling".into(), serde_json::json!({ "policy": policy, "nice": nice }));
        }
    }
}

/// The CPU time this process has used so far, user and system, s: fields 14 and 15 of
/// `/proc/self/stat`, which count every thread, ended ones too (the renderer's), in clock ticks
/// of 1/100 s (Linux's `USER_HZ` on every architecture it runs reachline on). `None` off Linux.
fn cpu_seconds() -> Option<(f64, f64)> {
    let ticks = |field: usize| stat_field(field)?.parse::<u64>().ok();
    Some((ticks(14)? as f64 / 100.0, ticks(15)? as f64 / 100.0))
}

/// Field `n` (counted from 1, as proc(5) does) of `/proc/self/stat`.
fn stat_field(n: usize) -> Option<String> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count from its end,
    // where field 3 begins.
    stat.get(stat.rfind(')')? + 1..)?.split_whitespace().nth(n.checked_sub(3)?).map(str::to_owned)
}

/// The scheduling policy and nice level this process runs at (fields 41 and 19 of
/// `/proc/self/stat`), so a run's summary shows that a pipeline file's `idle` or `nice` took.
fn scheduling() -> Option<(&'static str, i64)> {
    let nice = stat_field(19)?.parse::<i64>().ok()?;
    let policy = match stat_field(41)?.parse::<u32>().ok()? {
        0 => "normal",
        1 => "fifo",
        2 => "rr",
        3 => "batch",
        5 => "idle",
        6 => "deadline",
        _ => "other",
    };
    Some((policy, nice))
}

/// The CPU time of this process's main thread, s, to the nanosecond: the first field of
/// `/proc/self/schedstat`. Every stage but ingest (whose renderer has threads of its own) runs
/// on its main thread alone, so this is its CPU time without `cpu_seconds`' 10 ms ticks.
pub(crate) fn main_thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<u64>().ok()? as f64 * 1e-9)
}
