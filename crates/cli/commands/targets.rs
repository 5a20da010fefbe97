//! `reachline targets`: a running pipeline's targets as a controller receives them.
//!
//! It joins the instance's `targets` service as one more subscriber (there is room for eight),
//! waits in an iceoryx2 wait set like a stage, validates every target, and prints one line per
//! target. When publish ends the stream (or on Ctrl-C) it reports what it received and how long
//! delivery took: from publish's send to this receive, and from the capture. The benchmark runs
//! up to eight of them to measure what each extra subscriber costs.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use reachline_stages::ports::{Wake, run_until_end};
use reachline_stages::stats::Series;
use reachline_stages::{Clock, MonotonicClock, Ports, RuntimeError};
use reachline_wire::service::TARGETS;
use serde_json::json;

/// What `reachline targets` was given.
pub struct TargetsArgs<'a> {
    /// The pipeline instance to join.
    pub instance: &'a str,
    /// Write the summary as JSON here.
    pub summary: Option<&'a Path>,
    /// Print no line per target, only the summary.
    pub quiet: bool,
}

/// Subscribes until the stream ends; prints each target and the summary to `out`.
pub fn run(args: &TargetsArgs<'_>, out: &mut impl Write) -> Result<ExitCode> {
    let clock = MonotonicClock;
    // Node names need not be unique, but one per process keeps `iox2 node list` readable.
    let ports = Ports::new(args.instance, &format!("targets-{}", std::process::id()))
        .with_context(|| format!("cannot join instance {:?}", args.instance))?;
    let targets = ports.input(&TARGETS)?;
    let (mut received, mut refused) = (0u64, 0u64);
    let (mut delivery, mut age) = (Series::default(), Series::default());
    let joined_cpu = super::pipeline::main_thread_cpu_seconds();
    writeln!(out, "# joined {}; seq detection p_WT(m) capture->here(us) publish->here(us)", args.instance)?;
    out.flush()?;
    let inputs: [&dyn Wake; 1] = [&targets];
    let mut stats = reachline_stages::Stats::default(); // a subscriber writes no report
    run_until_end::<RuntimeError>(&clock, &ports, &inputs, &mut stats, |_, _| {
        while let Some(sample) = targets.receive()? {
            let now = clock.now_ns();
            let t = sample.payload();
            if let Err(e) = t.validate() {
                refused += 1;
                eprintln!("targets: refused a target: {e}");
                continue;
            }
            received += 1;
            let sent = t.header.trail.last_send_ns().unwrap_or(t.header.capture_ns);
            let (to_here, from_publish) = ((now - t.header.capture_ns) as f64 * 1e-3, (now - sent) as f64 * 1e-3);
            age.record(to_here);
            delivery.record(from_publish);
            if !args.quiet {
                let p = t.p_WT;
                let line = format!(
                    "{} {} {:.4} {:.4} {:.4} {to_here:.1} {from_publish:.1}",
                    t.header.seq, t.detection_index, p[0], p[1], p[2]
                );
                // A closed pipe (`| head`) ends the printing, not the subscription.
                let _ = writeln!(out, "{line}");
            }
        }
        Ok(())
    })?;
    let summary = json!({
        "instance": args.instance,
        "received": received,
        "refused": refused,
        // What a subscriber costs: this process's CPU time while it listened.
        "cpu_s": super::pipeline::main_thread_cpu_seconds().zip(joined_cpu).map(|(end, start)| end - start),
        "publish_to_here_us": delivery.summary(),
        "capture_to_here_us": age.summary(),
    });
    let f = |v: &serde_json::Value| v.as_f64().map_or("-".to_string(), |x| format!("{x:.1}"));
    writeln!(
        out,
        "# {received} targets ({refused} refused); publish->here p50 {} p99 {} us; capture->here p50 {} p99 {} us",
        f(&summary["publish_to_here_us"]["p50"]),
        f(&summary["publish_to_here_us"]["p99"]),
        f(&summary["capture_to_here_us"]["p50"]),
        f(&summary["capture_to_here_us"]["p99"]),
    )?;
    if let Some(path) = args.summary {
        std::fs::write(path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
