//! `summary.json`: what a run did, merged from the stages' reports.
//!
//! | key | meaning |
//! |---|---|
//! | `ok` | every stage exited 0 and no iceoryx2 file of the run is left |
//! | `frames_captured` | frames ingest published |
//! | `frames_dropped_by_camera` | capture slots the synthetic camera skipped because rendering could not keep up |
//! | `frames_processed` | frames backproject turned into points |
//! | `detections` | detections the detector published |
//! | `targets_published` | reachable, fresh targets sent to controllers |
//! | `rejected` | verdicts not published, per failure label |
//! | `accuracy.world_error_m` | distance from each placed point (every verdict with a point) to the true surface point behind its pixel: n, p50, p90, p95, p99, p999, max; `by_extrinsic` the same per extrinsic version |
//! | `latency_us.e2e` | capture to publish of each published target, µs |
//! | | every percentile set is the publish stage's HDR histogram (three significant digits; `max` exact; `rejected` counts values it could not hold) |
//! | `latency_us.pipeline` | ingest's send to publish's send (without the camera's latency), µs |
//! | `latency_us.stages.<stage>` | the stage's own work (receive to send), µs |
//! | `latency_us.hops.<stage>` | transport and wake-up into the stage (the previous send to its receive; for ingest the camera's latency), µs |
//! | `latency_us.wake.<stage>`, `latency_us.after_wake.<stage>` | the hop's two parts: from the previous send until the stage's wait set woke it (0 when it was awake already), and from then to the receive (dispatch, other inputs drained first), µs |
//! | `stage_exits.<stage>.cpu_s` | CPU time the stage's process used as it stopped, s: `user` and `system` (all threads, 10 ms ticks of `/proc/self/stat`) `main_thread` (ns resolution, `/proc/self/schedstat`; the whole stage but for ingest's renderer threads) and `main_thread_since_ready` (the same from READY on: without loading configs) |
//! | `calibration` | extrinsic versions, and each one's error against the true mounting when known |
//! | `recording` | with a record stage: its MCAP `file`, messages `recorded`, `subsampled` and `not_recorded` (a write failed) per channel, `lost` per channel (sent by its producer but never received: the recorder fell behind), `chunks` |
//! | `boundaries.<boundary>` | `sent` by its producers, and per consuming stage: `received`, `lost` (sent but never received: its queue overwrote them, keeping the newest) and `superseded` (received, then skipped for a newer one); `exact` is false when a stage on it restarted (a killed process's counts die with it) |
//! | `stage_exits.<stage>` | exit code or signal of its last process, log and report files, `restarts`: how each earlier process ended (the counters of a killed process are lost with it), `rss_kib`: resident memory sampled once a second once ready (`first`, `last`, `max`) |
//! | `shm_leftovers` | iceoryx2 files of the run still present after cleanup (must be empty) |

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use reachline_stages::stats::summarize;
use reachline_stages::{Kind, Pipeline};
use serde_json::{Map, Value, json};

/// How one stage process ended.
#[derive(Debug, Clone)]
pub struct StageExit {
    /// The stage's name.
    pub name: String,
    /// Its kind.
    pub kind: Kind,
    /// The exit code (None when killed by a signal or never reaped).
    pub code: Option<i32>,
    /// The signal that ended it.
    pub signal: Option<i32>,
    /// Its stderr.
    pub log: PathBuf,
    /// Its report.
    pub report: PathBuf,
    /// How each earlier incarnation ended, when the launcher restarted it (oldest first).
    pub restarts: Vec<String>,
    /// Resident memory, KiB: the first and the last sample once ready, and the largest.
    pub rss_kib: Option<[u64; 3]>,
}

fn read(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn counter(report: Option<&Value>, name: &str) -> u64 {
    report.and_then(|r| r["counters"][name].as_u64()).unwrap_or(0)
}

/// A series' percentiles as the stage reported them (empty when it has none).
fn series(report: Option<&Value>, name: &str) -> Value {
    report.map(|r| r["samples"][name]["summary"].clone()).filter(Value::is_object).unwrap_or_else(|| summarize(&[]))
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
) -> Value {
    let reports: BTreeMap<&str, Value> =
        exits.iter().filter_map(|e| read(&e.report).map(|r| (e.name.as_str(), r))).collect();
    let of_kind = |kind: Kind| exits.iter().find(|e| e.kind == kind).and_then(|e| reports.get(e.name.as_str()));
    let recording = of_kind(Kind::Record).map(|r| {
        json!({
            "file": r["extra"]["file"],
            "recorded": r["labelled"]["recorded"],
            "subsampled": r["labelled"]["subsampled"],
            "not_recorded": r["labelled"]["not_recorded"],
            "lost": lost(r, &|kind, name| counter(of_kind(kind), name)),
            "chunks": r["counters"]["chunks"],
        })
    });
    let (ingest, detect, backproject, publish, refine) = (
        of_kind(Kind::Ingest),
        of_kind(Kind::Detect),
        of_kind(Kind::Backproject),
        of_kind(Kind::Publish),
        of_kind(Kind::Refine),
    );

    let mut by_extrinsic = Map::new();
    let mut stages = Map::new();
    let mut hops = Map::new();
    let (mut wake, mut after_wake) = (Map::new(), Map::new());
    if let Some(samples) = publish.and_then(|p| p["samples"].as_object()) {
        for (name, value) in samples {
            let summary = value["summary"].clone();
            if let Some(v) = name.strip_prefix("world_error_m.extrinsic_") {
                by_extrinsic.insert(v.to_string(), summary);
            } else if let Some(stage) = name.strip_prefix("work_us.") {
                stages.insert(stage.to_string(), summary);
            } else if let Some(stage) = name.strip_prefix("transit_us.") {
                hops.insert(stage.to_string(), summary);
            } else if let Some(stage) = name.strip_prefix("wake_us.") {
                wake.insert(stage.to_string(), summary);
            } else if let Some(stage) = name.strip_prefix("after_wake_us.") {
                after_wake.insert(stage.to_string(), summary);
            }
        }
    }
    let ok = exits.iter().all(|e| e.code == Some(0)) && left.is_empty();
    let stage_exits: Map<String, Value> = exits
        .iter()
        .map(|e| {
            (
                e.name.clone(),
                json!({
                    "kind": e.kind.as_str(),
                    "code": e.code,
                    "signal": e.signal,
                    "log": e.log,
                    "report": e.report,
                    "restarts": e.restarts,
                    "rss_kib": e.rss_kib.map(|[first, last, max]| json!({ "first": first, "last": last, "max": max })),
                    "cpu_s": reports.get(e.name.as_str()).map_or(Value::Null, |r| r["extra"]["cpu_s"].clone()),
                    "scheduling": reports.get(e.name.as_str()).map_or(Value::Null, |r| r["extra"]["scheduling"].clone()),
                }),
            )
        })
        .collect();
    let stage_counters: Map<String, Value> = reports
        .iter()
        .map(|(name, r)| ((*name).to_string(), json!({ "counters": r["counters"], "labelled": r["labelled"] })))
        .collect();
    json!({
        "ok": ok,
        "pipeline": pipeline.path,
        "instance": instance,
        "frames_requested": frames,
        "ran_for_s": ran_for.as_secs_f64(),
        "latency_budget_ms": pipeline.latency_budget_ns as f64 * 1e-6,
        "frames_captured": counter(ingest, "frames"),
        "frames_dropped_by_camera": counter(ingest, "dropped_frames"),
        "frames_processed": counter(backproject, "frames"),
        "detections": counter(detect, "detections"),
        "targets_published": counter(publish, "published"),
        "rejected": publish.map_or(json!({}), |p| p["labelled"]["rejected"].clone()),
        "accuracy": {
            "world_error_m": series(publish, "world_error_m"),
            "by_extrinsic": by_extrinsic,
        },
        "latency_us": {
            "e2e": series(publish, "e2e_us"),
            "pipeline": series(publish, "pipeline_us"),
            "stages": stages,
            "hops": hops,
            "wake": wake,
            "after_wake": after_wake,
        },
        "calibration": calibration(ingest, refine),
        "recording": recording,
        "boundaries": boundaries(pipeline, exits, &reports),
        "stage_exits": stage_exits,
        "stages": stage_counters,
        "shm_leftovers": left,
        "stale_files_removed_at_start": stale_files_removed,
    })
}

/// Every boundary's traffic from the ports' counts: what its producers sent, and what each
/// consumer received, lost and superseded.
fn boundaries(pipeline: &Pipeline, exits: &[StageExit], reports: &BTreeMap<&str, Value>) -> Value {
    let traffic = |stage: &str, group: &str, boundary: &str| {
        reports.get(stage).and_then(|r| r["labelled"][group][boundary].as_u64()).unwrap_or(0)
    };
    let restarted = |stage: &str| exits.iter().any(|e| e.name == stage && !e.restarts.is_empty());
    let mut names: Vec<&String> = pipeline.stages.iter().flat_map(|s| s.outputs.iter().chain(&s.inputs)).collect();
    names.sort();
    names.dedup();
    let mut out = Map::new();
    for boundary in names {
        let producers: Vec<&str> =
            pipeline.stages.iter().filter(|s| s.has_output(boundary)).map(|s| s.name.as_str()).collect();
        let consumers: Vec<&str> =
            pipeline.stages.iter().filter(|s| s.has_input(boundary)).map(|s| s.name.as_str()).collect();
        let sent: u64 = producers.iter().map(|p| traffic(p, "sent", boundary)).sum();
        let by_consumer: Map<String, Value> = consumers
            .iter()
            .map(|c| {
                let received = traffic(c, "received", boundary);
                let entry = json!({
                    "received": received,
                    // An external producer (a rogue or a Python detector) can make it negative.
                    "lost": sent.saturating_sub(received),
                    "superseded": traffic(c, "superseded", boundary),
                });
                ((*c).to_string(), entry)
            })
            .collect();
        let exact = !producers.iter().chain(&consumers).any(|s| restarted(s));
        out.insert(
            boundary.clone(),
            json!({ "producers": producers, "sent": sent, "consumers": by_consumer, "exact": exact }),
        );
    }
    Value::Object(out)
}

/// The boundaries where a consumer lost or superseded messages, as one line (`None`: nowhere).
fn drops(boundaries: &Value) -> Option<String> {
    let mut list = Vec::new();
    for (boundary, b) in boundaries.as_object()? {
        for (consumer, c) in b["consumers"].as_object().into_iter().flatten() {
            let (lost, superseded) = (c["lost"].as_u64().unwrap_or(0), c["superseded"].as_u64().unwrap_or(0));
            let mut parts = Vec::new();
            if lost > 0 {
                parts.push(format!("{lost} lost"));
            }
            if superseded > 0 {
                parts.push(format!("{superseded} superseded"));
            }
            if !parts.is_empty() {
                list.push(format!("{boundary}->{consumer} {} of {}", parts.join(" + "), b["sent"]));
            }
        }
    }
    (!list.is_empty()).then(|| list.join(", "))
}

/// What the recorder missed per channel: what the producer says it sent, less what was
/// recorded, subsampled or failed to write (messages the recorder's queue dropped while it fell
/// behind; iceoryx2 does not count them for the subscriber). Channels whose producer does not
/// count its sends (or a derived channel) are left out.
fn lost(record: &Value, sent: &dyn Fn(Kind, &str) -> u64) -> Value {
    let producers: [(&str, Kind, &str); 9] = [
        ("frames", Kind::Ingest, "frames"),
        ("depth", Kind::Ingest, "frames"),
        ("state", Kind::Ingest, "states"),
        ("truth", Kind::Ingest, "truth"),
        ("observations", Kind::Ingest, "observations"),
        ("detections", Kind::Detect, "frames"),
        ("points", Kind::Backproject, "frames"),
        ("verdicts", Kind::Reach, "verdicts"),
        ("targets", Kind::Publish, "published"),
    ];
    let extrinsic = ("extrinsic", Kind::Refine, "extrinsic_sent");
    let get = |group: &str, channel: &str| record["labelled"][group][channel].as_u64().unwrap_or(0);
    let mut out = Map::new();
    for (channel, kind, name) in producers.into_iter().chain([extrinsic]) {
        let seen = get("recorded", channel) + get("subsampled", channel) + get("not_recorded", channel);
        if seen == 0 && record["labelled"]["recorded"].get(channel).is_none() {
            continue; // not a recorded channel
        }
        out.insert(channel.to_string(), json!(sent(kind, name).saturating_sub(seen)));
    }
    Value::Object(out)
}

/// Each extrinsic version refine published, with its error against the true mounting.
fn calibration(ingest: Option<&Value>, refine: Option<&Value>) -> Value {
    let Some(list) = refine.and_then(|r| r["extra"]["extrinsics"].as_array()) else { return Value::Null };
    let truth = ingest.and_then(|i| {
        let p: Vec<f64> = i["extra"]["X_BC_true"].as_array()?.iter().filter_map(Value::as_f64).collect();
        let q: Vec<f64> = i["extra"]["q_BC_true"].as_array()?.iter().filter_map(Value::as_f64).collect();
        (p.len() == 3 && q.len() == 4).then_some((p, q))
    });
    let versions: Vec<Value> = list
        .iter()
        .map(|e| {
            let mut e = e.clone();
            if let (Some((tp, tq)), Some(p), Some(q)) = (&truth, e["p"].as_array().cloned(), e["q"].as_array().cloned())
            {
                let p: Vec<f64> = p.iter().filter_map(Value::as_f64).collect();
                let q: Vec<f64> = q.iter().filter_map(Value::as_f64).collect();
                if p.len() == 3 && q.len() == 4 {
                    let dt = ((p[0] - tp[0]).powi(2) + (p[1] - tp[1]).powi(2) + (p[2] - tp[2]).powi(2)).sqrt();
                    let dot = (q[0] * tq[0] + q[1] * tq[1] + q[2] * tq[2] + q[3] * tq[3]).abs().min(1.0);
                    e["translation_error_mm"] = json!(dt * 1e3);
                    e["rotation_error_deg"] = json!((2.0 * dot.acos()).to_degrees());
                }
            }
            e
        })
        .collect();
    json!({ "extrinsics": versions })
}

/// The short table `reachline run` prints.
pub fn table(summary: &Value) -> String {
    let mut out = String::new();
    let f = |v: &Value| v.as_f64().map_or("-".to_string(), |x| format!("{x:.1}"));
    out += &format!(
        "frames {} captured ({} dropped by the camera), {} processed; {} detections; {} targets published\n",
        summary["frames_captured"],
        summary["frames_dropped_by_camera"],
        summary["frames_processed"],
        summary["detections"],
        summary["targets_published"]
    );
    if let Some(r) = summary["rejected"].as_object().filter(|r| !r.is_empty()) {
        let list: Vec<String> = r.iter().map(|(k, v)| format!("{k} {v}")).collect();
        out += &format!("rejected: {}\n", list.join(", "));
    }
    if let Some(drops) = drops(&summary["boundaries"]) {
        out += &format!("dropped (newest kept): {drops}\n");
    }
    let acc = &summary["accuracy"]["world_error_m"];
    if acc["n"].as_u64().unwrap_or(0) > 0 {
        let mm = |v: &Value| v.as_f64().map_or("-".to_string(), |x| format!("{:.1}", x * 1e3));
        out += &format!(
            "world error vs ground truth (mm): p50 {}  p95 {}  max {}  (n {})\n",
            mm(&acc["p50"]),
            mm(&acc["p95"]),
            mm(&acc["max"]),
            acc["n"]
        );
        if let Some(by) = summary["accuracy"]["by_extrinsic"].as_object().filter(|b| b.len() > 1) {
            let mut by: Vec<_> = by.iter().collect();
            by.sort_by_key(|(v, _)| v.trim_start_matches('v').parse::<u64>().unwrap_or(u64::MAX));
            for (v, s) in by {
                out += &format!("  with extrinsic {v}: p50 {} mm (n {})\n", mm(&s["p50"]), s["n"]);
            }
        }
    }
    if let Some(list) = summary["calibration"]["extrinsics"].as_array() {
        for e in list {
            out += &format!(
                "extrinsic v{} ({}, {} pairs): error {} mm, {} deg\n",
                e["version"],
                e["source"].as_str().unwrap_or("?"),
                e["pairs"],
                e["translation_error_mm"].as_f64().map_or("-".into(), |x| format!("{x:.2}")),
                e["rotation_error_deg"].as_f64().map_or("-".into(), |x| format!("{x:.3}"))
            );
        }
    }
    out += "latency (us)        p50      p90      p99      max\n";
    let row = |name: &str, s: &Value| {
        format!("{name:<16}{:>8} {:>8} {:>8} {:>8}\n", f(&s["p50"]), f(&s["p90"]), f(&s["p99"]), f(&s["max"]))
    };
    out += &row("capture->publish", &summary["latency_us"]["e2e"]);
    out += &row("ingest->publish", &summary["latency_us"]["pipeline"]);
    for key in ["hops", "stages"] {
        if let Some(m) = summary["latency_us"][key].as_object() {
            for stage in ["ingest", "detect", "backproject", "reach", "publish", "external"] {
                if let Some(s) = m.get(stage) {
                    let what = if key == "hops" { "into" } else { "work" };
                    out += &row(&format!("  {what} {stage}"), s);
                }
            }
        }
    }
    if let Some(r) = summary["recording"].as_object() {
        let total: u64 = r["recorded"].as_object().into_iter().flatten().filter_map(|(_, v)| v.as_u64()).sum();
        let sum = |key: &str| -> u64 { r[key].as_object().into_iter().flatten().filter_map(|(_, v)| v.as_u64()).sum() };
        let (failed, lost) = (sum("not_recorded"), sum("lost"));
        out += &format!(
            "recording: {} ({total} messages in {} chunks{}{})\n",
            r["file"].as_str().unwrap_or("?"),
            r["chunks"],
            if failed > 0 { format!(", {failed} NOT written") } else { String::new() },
            if lost > 0 { format!(", {lost} missed by the recorder") } else { String::new() }
        );
    }
    for (name, e) in summary["stage_exits"].as_object().into_iter().flatten() {
        if let Some(list) = e["restarts"].as_array().filter(|l| !l.is_empty()) {
            let why: Vec<&str> = list.iter().filter_map(Value::as_str).collect();
            out += &format!("stage {name} restarted {} times (after: {})\n", list.len(), why.join("; "));
        }
        if e["code"] != json!(0) {
            out += &format!(
                "stage {name} failed: code {} signal {} (log {})\n",
                e["code"],
                e["signal"],
                e["log"].as_str().unwrap_or("")
            );
        }
    }
    if let Some(left) = summary["shm_leftovers"].as_array().filter(|l| !l.is_empty()) {
        out += &format!("{} shared-memory files left behind\n", left.len());
    }
    out
}
