//! `summary.json`: what a run did, merged from the stages' reports into a
//! [`reachline_summary::Summary`] (its fields say what each key means; its JSON Schema is
//! `crates/report/schemas/summary.schema.json`).
//!
//! The stages' reports (`stages/<name>.json`, [`reachline_runtime::Stats::to_json`]) are read
//! as JSON by the small functions at the end of this file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use reachline_pipeline::{Kind, Pipeline};
use reachline_runtime::live::{self, Flow};
use reachline_runtime::metric::{Counter, Group};
pub use reachline_summary::Summary;
use reachline_summary::{
    Accuracy, BoundaryTraffic, Calibration, ConsumerTraffic, CpuSeconds, Extrinsic, Latency, OutsideProducer,
    Percentiles, Recording, Rss, Scheduling, StageCounts, StageExitSummary,
};
use reachline_wire::BoundaryId;
use serde_json::Value;

/// How one stage process ended.
#[derive(Debug, Clone)]
pub struct StageExit {
    /// The stage's name.
    pub name: String,
    /// Its kind.
    pub kind: Kind,
    /// The composed process it ran in (`None`: a process of its own).
    pub process: Option<String>,
    /// Its failure (an error or a panic) ended its composed process, last time it ran.
    pub failed: bool,
    /// The exit code (None when killed by a signal or never reaped).
    pub code: Option<i32>,
    /// The signal that ended it.
    pub signal: Option<i32>,
    /// Its stderr.
    pub log: PathBuf,
    /// Its last process's report.
    pub report: PathBuf,
    /// The reports of its earlier processes, oldest first: each written whole when it stopped,
    /// or the snapshot of at most a second before it was killed.
    pub earlier_reports: Vec<PathBuf>,
    /// How each earlier incarnation ended, when the launcher restarted it (oldest first).
    pub restarts: Vec<String>,
    /// Resident memory, KiB: the first and the last sample once ready, and the largest.
    pub rss_kib: Option<[u64; 3]>,
    /// Each incarnation's traffic, oldest first, as its ports left it in the launcher's
    /// blackboard ([`live`]): there however the process ended.
    pub traffic: Vec<live::Counts>,
}

impl StageExit {
    /// Whether every incarnation's traffic was read.
    fn counted(&self) -> bool {
        self.traffic.len() == self.restarts.len() + 1
    }

    /// `boundary`'s `flow`, added up over every incarnation.
    fn total(&self, boundary: BoundaryId, flow: Flow) -> u64 {
        self.traffic.iter().filter_map(|c| c.get(&(boundary, flow))).sum()
    }
}

/// Builds the summary from the stages' reports.
pub fn build(
    pipeline: &Pipeline,
    instance: &str,
    frames: Option<u64>,
    exits: &[StageExit],
    left: &[PathBuf],
    stale_files_removed: usize,
    ran_for: Duration,
) -> Summary {
    let reports: BTreeMap<&str, Value> = exits
        .iter()
        .filter_map(|e| {
            let last = read(&e.report);
            if e.earlier_reports.is_empty() {
                return last.map(|r| (e.name.as_str(), r));
            }
            let all: Vec<Value> =
                e.earlier_reports.iter().map(|p| read(p).unwrap_or(Value::Null)).chain(last).collect();
            Some((e.name.as_str(), reachline_runtime::stats::merge_reports(&all)))
        })
        .collect();
    let of_kind = |kind: Kind| exits.iter().find(|e| e.kind == kind).and_then(|e| reports.get(e.name.as_str()));
    let traffic = boundaries(pipeline, exits, &reports);
    let recording = of_kind(Kind::Record).map(|r| Recording {
        file: r["extra"]["file"].as_str().map(PathBuf::from),
        recorded: labels(Some(r), "recorded"),
        subsampled: labels(Some(r), "subsampled"),
        not_recorded: labels(Some(r), "not_recorded"),
        live: labels(Some(r), "live"),
        lost: exits.iter().find(|e| e.kind == Kind::Record).map(|e| lost(&e.name, &traffic)).unwrap_or_default(),
        chunks: counter(Some(r), Counter::Chunks),
    });
    let (ingest, detect, backproject, publish, refine) = (
        of_kind(Kind::Ingest),
        of_kind(Kind::Detect),
        of_kind(Kind::Backproject),
        of_kind(Kind::Publish),
        of_kind(Kind::Refine),
    );
    let by = per_stage_series(publish);
    let ok = exits.iter().all(|e| e.code == Some(0)) && left.is_empty();
    let stage_exits = exits
        .iter()
        .map(|e| {
            let report = reports.get(e.name.as_str());
            let exit = StageExitSummary {
                kind: e.kind.as_str().to_string(),
                process: e.process.clone(),
                failed: e.failed,
                code: e.code,
                signal: e.signal,
                log: e.log.clone(),
                report: e.report.clone(),
                restarts: e.restarts.clone(),
                rss_kib: e.rss_kib.map(|[first, last, max]| Rss { first, last, max }),
                cpu_s: report.and_then(cpu_seconds),
                scheduling: report.and_then(scheduling),
            };
            (e.name.clone(), exit)
        })
        .collect();
    let stages = reports.iter().map(|(name, r)| ((*name).to_string(), stage_counts(r))).collect();
    Summary {
        ok,
        pipeline: pipeline.path.clone(),
        instance: instance.to_string(),
        frames_requested: frames,
        ran_for_s: ran_for.as_secs_f64(),
        latency_budget_ms: pipeline.latency_budget_ns as f64 * 1e-6,
        frames_captured: counter(ingest, Counter::Frames),
        frames_dropped_by_camera: counter(ingest, Counter::DroppedFrames),
        // A frame is processed when backproject sends its points: counted in shared memory, so
        // the frames of a killed backproject's last second are not lost with it.
        frames_processed: exits
            .iter()
            .filter(|e| e.kind == Kind::Backproject)
            .map(|e| e.counted().then(|| e.total(BoundaryId::Points, Flow::Sent)))
            .sum::<Option<u64>>()
            .unwrap_or_else(|| counter(backproject, Counter::Frames)),
        // The built-in detector's own count; without one (an outside detector), what reached
        // backproject.
        detections: counter(detect.or(backproject), Counter::Detections),
        targets_published: counter(publish, Counter::Published),
        rejected: labels(publish, "rejected"),
        accuracy: Accuracy { world_error_m: series(publish, "world_error_m"), by_extrinsic: by.by_extrinsic },
        latency_us: Latency {
            e2e: series(publish, "e2e_us"),
            pipeline: series(publish, "pipeline_us"),
            pipeline_work: series(publish, "pipeline_work_us"),
            stages: by.work,
            hops: by.transit,
            wake: by.wake,
            after_wake: by.after_wake,
        },
        calibration: calibration(ingest, refine),
        recording,
        outside_producers: BTreeMap::new(),
        boundaries: traffic,
        stage_exits,
        stages,
        shm_leftovers: left.to_vec(),
        stale_files_removed_at_start: stale_files_removed as u64,
        trace: None,
        host: None,
    }
}

/// Every boundary's traffic from the ports' counts: what its producers sent, and what each
/// consumer received, lost and superseded.
fn boundaries(
    pipeline: &Pipeline,
    exits: &[StageExit],
    reports: &BTreeMap<&str, Value>,
) -> BTreeMap<String, BoundaryTraffic> {
    // From the launcher's blackboards when every incarnation was counted there, else from the
    // report of the stage's last process.
    let exit = |stage: &str| exits.iter().find(|e| e.name == stage);
    let traffic = |stage: &str, flow: Flow, boundary: &str| match (exit(stage), BoundaryId::parse(boundary)) {
        (Some(e), Some(b)) if e.counted() => e.total(b, flow),
        _ => label(reports.get(stage), flow.name(), boundary),
    };
    let exact_for = |stage: &str| exit(stage).is_some_and(|e| e.counted() || e.restarts.is_empty());
    let mut names: Vec<String> =
        pipeline.stages.iter().flat_map(|s| s.outputs.iter().chain(&s.inputs)).map(|b| b.to_string()).collect();
    names.sort();
    names.dedup();
    let mut out = BTreeMap::new();
    for boundary in names {
        let boundary = boundary.as_str();
        let producers: Vec<&str> =
            pipeline.stages.iter().filter(|s| on(&s.outputs, boundary)).map(|s| s.name.as_str()).collect();
        let consumers: Vec<&str> =
            pipeline.stages.iter().filter(|s| on(&s.inputs, boundary)).map(|s| s.name.as_str()).collect();
        let sent: u64 = producers.iter().map(|p| traffic(p, Flow::Sent, boundary)).sum();
        let by_consumer = consumers
            .iter()
            .map(|c| {
                let received = traffic(c, Flow::Received, boundary);
                let entry = ConsumerTraffic {
                    received,
                    // An external producer (a rogue or a Python detector) can make it negative.
                    lost: sent.saturating_sub(received),
                    superseded: traffic(c, Flow::Superseded, boundary),
                };
                ((*c).to_string(), entry)
            })
            .collect();
        let exact = producers.iter().chain(&consumers).all(|s| exact_for(s));
        let producers = producers.into_iter().map(str::to_string).collect();
        let open_to_outside = BoundaryId::parse(boundary).is_some_and(|b| pipeline.external_inputs.contains(&b));
        let publishers_seen =
            consumers.iter().map(|c| label(reports.get(*c), Group::PublishersSeen.name(), boundary)).max().unwrap_or(0);
        let traffic =
            BoundaryTraffic { producers, sent, consumers: by_consumer, exact, open_to_outside, publishers_seen };
        out.insert(boundary.to_string(), traffic);
    }
    out
}

/// What the launcher heard of each boundary only outside producers publish, with what its
/// consumers received and how many of the messages it answers went unanswered.
pub fn outside_producers(
    heard: Vec<(BoundaryId, OutsideProducer)>,
    traffic: &BTreeMap<String, BoundaryTraffic>,
) -> BTreeMap<String, OutsideProducer> {
    heard
        .into_iter()
        .map(|(boundary, mut p)| {
            if let Some(t) = traffic.get(boundary.name()) {
                p.received = t.consumers.values().map(|c| c.received).max().unwrap_or(0);
                p.publishers_seen = t.publishers_seen;
            }
            // The kind that would produce it inside the pipeline, and the input it answers.
            let answers = Kind::ALL
                .iter()
                .filter(|k| k.ports().outputs.iter().any(|o| o.boundary == boundary))
                .flat_map(|k| k.ports().inputs.iter().filter(|i| i.required))
                .map(|i| i.boundary.name())
                .find(|name| traffic.get(*name).is_some_and(|t| !t.producers.is_empty()));
            if let Some(name) = answers {
                p.unanswered = Some(traffic[name].sent.saturating_sub(p.received));
                p.answers = Some(name.to_string());
            }
            (boundary.name().to_string(), p)
        })
        .collect()
}

/// Whether `boundary` is one of `ports` (by name, as the stages' reports count them).
fn on(ports: &[impl std::fmt::Display], boundary: &str) -> bool {
    ports.iter().any(|b| b.to_string() == boundary)
}

/// The boundaries where a consumer lost or superseded messages, as one line (`None`: nowhere).
fn drops(boundaries: &BTreeMap<String, BoundaryTraffic>) -> Option<String> {
    let mut list = Vec::new();
    for (boundary, b) in boundaries {
        for (consumer, c) in &b.consumers {
            let mut parts = Vec::new();
            if c.lost > 0 {
                parts.push(format!("{} lost", c.lost));
            }
            if c.superseded > 0 {
                parts.push(format!("{} superseded", c.superseded));
            }
            if !parts.is_empty() {
                list.push(format!("{boundary}->{consumer} {} of {}", parts.join(" + "), b.sent));
            }
        }
    }
    (!list.is_empty()).then(|| list.join(", "))
}

/// What the recorder `record` never received per boundary it records: sent by the producers but
/// overwritten in its queue while it fell behind (iceoryx2 keeps the newest). Messages it
/// received and refused are its `rejected` labels, not lost.
fn lost(record: &str, boundaries: &BTreeMap<String, BoundaryTraffic>) -> BTreeMap<String, u64> {
    boundaries.iter().filter_map(|(name, b)| Some((name.clone(), b.consumers.get(record)?.lost))).collect()
}

/// Each extrinsic version refine published, with its error against the true mounting.
fn calibration(ingest: Option<&Value>, refine: Option<&Value>) -> Option<Calibration> {
    let list = refine.and_then(|r| r["extra"]["extrinsics"].as_array())?;
    let truth =
        ingest.and_then(|i| Some((floats::<3>(&i["extra"]["X_BC_true"])?, floats::<4>(&i["extra"]["q_BC_true"])?)));
    let extrinsics = list
        .iter()
        .filter_map(extrinsic)
        .map(|mut e| {
            if let Some((tp, tq)) = truth {
                let (p, q) = (e.p, e.q);
                let dt = ((p[0] - tp[0]).powi(2) + (p[1] - tp[1]).powi(2) + (p[2] - tp[2]).powi(2)).sqrt();
                let dot = (q[0] * tq[0] + q[1] * tq[1] + q[2] * tq[2] + q[3] * tq[3]).abs().min(1.0);
                e.translation_error_mm = Some(dt * 1e3);
                e.rotation_error_deg = Some((2.0 * dot.acos()).to_degrees());
            }
            e
        })
        .collect();
    Some(Calibration { extrinsics })
}

/// One outside producer's line of the table: whether it joined, what it missed, how long it was
/// silent and who ended its stream.
fn outside_line(p: &OutsideProducer) -> String {
    let Some(first) = p.first_heard_s else {
        return format!("nobody joined (stream ended by {})", p.ended_by.as_str());
    };
    let missed = match (&p.answers, p.unanswered) {
        (Some(of), Some(n)) => format!(", {n} {of} unanswered"),
        _ => String::new(),
    };
    format!(
        "{} received from {} publishers{missed}; first heard at {first:.1} s, longest silence {:.1} s; stream ended by {}",
        p.received,
        p.publishers_seen,
        p.longest_silence_s,
        p.ended_by.as_str()
    )
}

/// The short table `reachline run` prints.
pub fn table(summary: &Summary) -> String {
    let mut out = String::new();
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.1}"));
    out += &format!(
        "frames {} captured ({} dropped by the camera), {} processed; {} detections; {} targets published\n",
        summary.frames_captured,
        summary.frames_dropped_by_camera,
        summary.frames_processed,
        summary.detections,
        summary.targets_published
    );
    if !summary.rejected.is_empty() {
        let list: Vec<String> = summary.rejected.iter().map(|(k, v)| format!("{k} {v}")).collect();
        out += &format!("rejected: {}\n", list.join(", "));
    }
    if let Some(drops) = drops(&summary.boundaries) {
        out += &format!("dropped (newest kept): {drops}\n");
    }
    let open: Vec<String> = summary
        .boundaries
        .iter()
        .filter(|(_, b)| b.open_to_outside)
        .map(|(name, b)| {
            format!("{name} ({} publishers seen, {} of the pipeline's stages)", b.publishers_seen, b.producers.len())
        })
        .collect();
    if !open.is_empty() {
        out += &format!("open to outside producers: {}\n", open.join(", "));
    }
    for (name, p) in &summary.outside_producers {
        out += &format!("{name} from outside: {}\n", outside_line(p));
    }
    let acc = &summary.accuracy.world_error_m;
    if acc.n > 0 {
        let mm = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.1}", x * 1e3));
        out += &format!(
            "world error vs ground truth (mm): p50 {}  p95 {}  max {}  (n {})\n",
            mm(acc.p50),
            mm(acc.p95),
            mm(acc.max),
            acc.n
        );
        let by = &summary.accuracy.by_extrinsic;
        if by.len() > 1 {
            let mut by: Vec<_> = by.iter().collect();
            by.sort_by_key(|(v, _)| v.trim_start_matches('v').parse::<u64>().unwrap_or(u64::MAX));
            for (v, s) in by {
                out += &format!("  with extrinsic {v}: p50 {} mm (n {})\n", mm(s.p50), s.n);
            }
        }
    }
    for e in summary.calibration.iter().flat_map(|c| &c.extrinsics) {
        out += &format!(
            "extrinsic v{} ({}, {} pairs): error {} mm, {} deg\n",
            e.version,
            e.source,
            e.pairs,
            e.translation_error_mm.map_or("-".into(), |x| format!("{x:.2}")),
            e.rotation_error_deg.map_or("-".into(), |x| format!("{x:.3}"))
        );
    }
    out += "latency (us)        p50      p90      p99      max\n";
    let row = |name: &str, s: &Percentiles| {
        format!("{name:<16}{:>8} {:>8} {:>8} {:>8}\n", f(s.p50), f(s.p90), f(s.p99), f(s.max))
    };
    let lat = &summary.latency_us;
    out += &row("capture->publish", &lat.e2e);
    out += &row("ingest->publish", &lat.pipeline);
    for (what, m) in [("into", &lat.hops), ("work", &lat.stages)] {
        for stage in ["ingest", "detect", "backproject", "reach", "publish", "external"] {
            if let Some(s) = m.get(stage) {
                out += &row(&format!("  {what} {stage}"), s);
            }
        }
    }
    if let Some(r) = &summary.recording {
        let total: u64 = r.recorded.values().sum();
        let (failed, lost): (u64, u64) = (r.not_recorded.values().sum(), r.lost.values().sum());
        out += &format!(
            "recording: {} ({total} messages in {} chunks{}{})\n",
            r.file.as_deref().map_or("?".into(), Path::to_string_lossy),
            r.chunks,
            if failed > 0 { format!(", {failed} NOT written") } else { String::new() },
            if lost > 0 { format!(", {lost} missed by the recorder") } else { String::new() }
        );
    }
    let or_null = |v: Option<i32>| v.map_or("null".to_string(), |x| x.to_string());
    let mut told = std::collections::BTreeSet::new();
    for (name, e) in &summary.stage_exits {
        // A composed process restarts and exits as one: said once, for the process.
        let who = match &e.process {
            Some(p) if !told.insert(p.as_str()) => continue,
            Some(p) => format!("process {p}"),
            None => format!("stage {name}"),
        };
        if !e.restarts.is_empty() {
            out += &format!("{who} restarted {} times (after: {})\n", e.restarts.len(), e.restarts.join("; "));
        }
        if e.code != Some(0) {
            let culprit = match &e.process {
                Some(p) => summary
                    .stage_exits
                    .iter()
                    .find(|(_, x)| x.failed && x.process.as_deref() == Some(p))
                    .map_or(String::new(), |(n, _)| format!(", stage {n} failing")),
                None => String::new(),
            };
            out += &format!(
                "{who} failed{culprit}: code {} signal {} (log {})\n",
                or_null(e.code),
                or_null(e.signal),
                e.log.display()
            );
        }
    }
    if !summary.shm_leftovers.is_empty() {
        out += &format!("{} shared-memory files left behind\n", summary.shm_leftovers.len());
    }
    out
}

// Reading the stages' reports: `stages/<name>.json`, as `reachline_runtime::Stats::to_json`
// writes them (`counters`, `labelled`, `samples.<series>.summary`, `extra`).

fn read(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// A report's counter (0 when absent).
fn counter(report: Option<&Value>, counter: Counter) -> u64 {
    report.and_then(|r| r["counters"][counter.name()].as_u64()).unwrap_or(0)
}

/// A report's count of `label` in `group` (0 when absent).
fn label(report: Option<&Value>, group: &str, label: &str) -> u64 {
    report.and_then(|r| r["labelled"][group][label].as_u64()).unwrap_or(0)
}

/// A report's counts in `group`, by label (empty when absent).
fn labels(report: Option<&Value>, group: &str) -> BTreeMap<String, u64> {
    counts(report.map_or(&Value::Null, |r| &r["labelled"][group]))
}

fn counts(v: &Value) -> BTreeMap<String, u64> {
    v.as_object().into_iter().flatten().filter_map(|(k, n)| Some((k.clone(), n.as_u64()?))).collect()
}

/// A report's counters and labelled counts.
fn stage_counts(report: &Value) -> StageCounts {
    let labelled = report["labelled"].as_object().into_iter().flatten().map(|(g, l)| (g.clone(), counts(l))).collect();
    StageCounts { counters: counts(&report["counters"]), labelled }
}

/// A series' percentiles as the stage reported them (empty when it has none).
fn series(report: Option<&Value>, name: &str) -> Percentiles {
    report.map_or_else(Percentiles::default, |r| percentiles(&r["samples"][name]["summary"]))
}

/// A stage's percentile set (`Series::summary`; a missing field is `None`, or 0 rejected).
fn percentiles(s: &Value) -> Percentiles {
    Percentiles {
        n: s["n"].as_u64().unwrap_or(0),
        p50: s["p50"].as_f64(),
        p90: s["p90"].as_f64(),
        p95: s["p95"].as_f64(),
        p99: s["p99"].as_f64(),
        p999: s["p999"].as_f64(),
        max: s["max"].as_f64(),
        rejected: s["rejected"].as_u64().unwrap_or(0),
    }
}

/// The series publish keeps per stage or per extrinsic version, by the prefix of their names.
#[derive(Default)]
struct PerStage {
    by_extrinsic: BTreeMap<String, Percentiles>,
    work: BTreeMap<String, Percentiles>,
    transit: BTreeMap<String, Percentiles>,
    wake: BTreeMap<String, Percentiles>,
    after_wake: BTreeMap<String, Percentiles>,
}

fn per_stage_series(publish: Option<&Value>) -> PerStage {
    let mut out = PerStage::default();
    for (name, value) in publish.and_then(|p| p["samples"].as_object()).into_iter().flatten() {
        let s = || percentiles(&value["summary"]);
        let groups: [(&str, &mut BTreeMap<String, Percentiles>); 5] = [
            ("world_error_m.extrinsic_", &mut out.by_extrinsic),
            ("work_us.", &mut out.work),
            ("transit_us.", &mut out.transit),
            ("wake_us.", &mut out.wake),
            ("after_wake_us.", &mut out.after_wake),
        ];
        for (prefix, map) in groups {
            if let Some(key) = name.strip_prefix(prefix) {
                map.insert(key.to_string(), s());
                break;
            }
        }
    }
    out
}

/// The CPU time a stage wrote into its report's `extra.cpu_s`.
fn cpu_seconds(report: &Value) -> Option<CpuSeconds> {
    let c = &report["extra"]["cpu_s"];
    Some(CpuSeconds {
        user: c["user"].as_f64()?,
        system: c["system"].as_f64()?,
        main_thread: c["main_thread"].as_f64(),
        main_thread_since_ready: c["main_thread_since_ready"].as_f64(),
    })
}

/// The scheduling a stage wrote into its report's `extra.scheduling`.
fn scheduling(report: &Value) -> Option<Scheduling> {
    let s = &report["extra"]["scheduling"];
    Some(Scheduling { policy: s["policy"].as_str()?.to_string(), nice: s["nice"].as_i64()? })
}

/// One entry of refine's `extra.extrinsics` (without the errors: the truth is ingest's).
fn extrinsic(e: &Value) -> Option<Extrinsic> {
    Some(Extrinsic {
        version: e["version"].as_u64()?,
        source: e["source"].as_str()?.to_string(),
        pairs: e["pairs"].as_u64()?,
        p: floats(&e["p"])?,
        q: floats(&e["q"])?,
        translation_error_mm: None,
        rotation_error_deg: None,
    })
}

/// An array of exactly `N` numbers.
fn floats<const N: usize>(v: &Value) -> Option<[f64; N]> {
    let list: Vec<f64> = v.as_array()?.iter().map(Value::as_f64).collect::<Option<_>>()?;
    list.try_into().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A percentile set as `Series::summary` writes it.
    fn set(n: u64, p50: f64) -> Value {
        json!({ "n": n, "p50": p50, "p90": p50, "p95": p50, "p99": p50, "p999": p50, "max": p50, "rejected": 0 })
    }

    #[test]
    fn the_stage_reports_become_typed_parts() {
        let publish = json!({
            "counters": { "published": 3 },
            "labelled": { "rejected": { "stale": 2 } },
            "samples": {
                "e2e_us": { "summary": set(3, 9000.0) },
                "transit_us.detect": { "summary": set(3, 60.0) },
                "work_us.detect": { "summary": set(3, 80.0) },
                "wake_us.detect": { "summary": set(3, 50.0) },
                "after_wake_us.detect": { "summary": set(3, 10.0) },
                "world_error_m.extrinsic_v2": { "summary": set(3, 0.001) },
                "something_else": { "summary": set(3, 1.0) },
            },
        });
        let by = per_stage_series(Some(&publish));
        assert_eq!(by.transit["detect"].p50, Some(60.0));
        assert_eq!(by.work["detect"].p50, Some(80.0));
        assert_eq!((by.wake["detect"].p50, by.after_wake["detect"].p50), (Some(50.0), Some(10.0)));
        assert_eq!(by.by_extrinsic["v2"].n, 3);
        assert_eq!(series(Some(&publish), "e2e_us").p999, Some(9000.0));
        assert_eq!(series(Some(&publish), "pipeline_us"), Percentiles::default(), "absent: empty");
        assert_eq!(labels(Some(&publish), "rejected")["stale"], 2);

        let ingest = json!({ "extra": { "X_BC_true": [0.0, 0.0, 0.5], "q_BC_true": [1.0, 0.0, 0.0, 0.0] } });
        let refine = json!({ "extra": { "extrinsics": [
            { "version": 1, "source": "config", "pairs": 0, "p": [0.01, 0.0, 0.5], "q": [1.0, 0.0, 0.0, 0.0] },
        ] } });
        let c = calibration(Some(&ingest), Some(&refine)).expect("refine ran");
        assert!((c.extrinsics[0].translation_error_mm.unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(c.extrinsics[0].rotation_error_deg, Some(0.0));
        assert!(calibration(None, Some(&refine)).unwrap().extrinsics[0].translation_error_mm.is_none());
        assert!(calibration(Some(&ingest), None).is_none());

        let cpu = json!({ "extra": { "cpu_s": { "user": 0.5, "system": 0.1, "main_thread": 0.4, "main_thread_since_ready": null } } });
        let cpu = cpu_seconds(&cpu).unwrap();
        assert_eq!((cpu.user, cpu.main_thread, cpu.main_thread_since_ready), (0.5, Some(0.4), None));
        assert!(cpu_seconds(&json!({})).is_none() && scheduling(&json!({})).is_none());
    }
}
