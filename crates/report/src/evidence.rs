//! `evidence.json`: the one saved artifact of a run that two runs are compared through.
//!
//! A summary says what a run did; the evidence record also says what it was given, so a
//! comparison can check it compares like with like. It holds the inputs (the pipeline file and
//! every config file it loaded, verbatim, and the random seed), the outputs (counts, the
//! recording, the calibration), the units, the timestamps, the latency budget, every metric with
//! its definition and its percentiles, and every failure label with its meaning and count.
//! Its schema is `crates/report/schemas/evidence.schema.json` (JSON Schema, draft 2020-12); this module's
//! types are that schema in Rust, and [`read_evidence`] refuses a file that does not match them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use reachline_record::RunMetadata;
use reachline_wire::{Refusal, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::ReportError;

/// The `schema` field of this version of the record.
pub const SCHEMA: &str = "reachline.evidence.v1";

/// The file name `reachline run` writes into the run directory.
pub const FILE: &str = "evidence.json";

/// One run's evidence record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evidence {
    /// [`SCHEMA`].
    pub schema: String,
    /// The reachline version that ran it.
    pub reachline_version: String,
    /// When and how the run went.
    pub run: RunInfo,
    /// What the run was given.
    pub inputs: Inputs,
    /// The pipeline's capture-to-publish budget, ms.
    pub latency_budget_ms: f64,
    /// The unit of each kind of quantity in this record and in the run's other files.
    pub units: BTreeMap<String, String>,
    /// Every measured quantity: its definition, unit and percentiles.
    pub metrics: BTreeMap<String, Metric>,
    /// Every verdict label the publish gate can give, with what it means and how often it was given.
    pub failure_labels: BTreeMap<String, FailureLabel>,
    /// What the run produced.
    pub outputs: Outputs,
}

/// When and how the run went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// The iceoryx2 instance the services were named under.
    pub instance: String,
    /// Every stage exited 0 and no shared-memory file was left.
    pub ok: bool,
    /// Start, UTC, RFC 3339.
    pub started_utc: String,
    /// End, UTC, RFC 3339.
    pub ended_utc: String,
    /// Start, ns since the Unix epoch.
    pub started_unix_ns: i64,
    /// Wall-clock duration, s.
    pub ran_for_s: f64,
    /// Frames asked for (`None`: until a signal or `--duration`).
    pub frames_requested: Option<u64>,
}

/// What the run was given: enough to run it again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    /// The pipeline file's path as given.
    pub pipeline_path: String,
    /// Its text.
    pub pipeline: String,
    /// Every config file the stages loaded (and the files they name), verbatim, by path.
    pub configs: BTreeMap<String, String>,
    /// The random seed (the world's), 0 when no config sets one.
    pub seed: u64,
}

/// One measured quantity over a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metric {
    /// What was measured, from where to where.
    pub definition: String,
    /// Its unit (a key of [`Evidence::units`]' values: `µs`, `m`).
    pub unit: String,
    /// How many values.
    pub n: u64,
    /// Median (nearest rank); `None` when there were no values.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// 99.9th percentile (`None` in records of runs whose stages did not report it).
    pub p999: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

/// A verdict label and how often the publish gate gave it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureLabel {
    /// What it means.
    pub meaning: String,
    /// Verdicts with this label (for `reachable`: targets published).
    pub count: u64,
}

/// What the run produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// The run summary, relative to the run directory.
    pub summary: String,
    /// The MCAP recording, relative to the run directory, when the pipeline records.
    pub recording: Option<String>,
    /// Frames the source published.
    pub frames_captured: u64,
    /// Capture slots the synthetic camera skipped.
    pub frames_dropped_by_camera: u64,
    /// Frames back-projected.
    pub frames_processed: u64,
    /// Detections published.
    pub detections: u64,
    /// Targets sent to controllers.
    pub targets_published: u64,
    /// Each extrinsic version the run used, with its error against the true mounting when known
    /// (as in `summary.json`; `null` without a refine stage).
    pub calibration: Value,
}

/// One metric from a summary percentile object (`n`, `p50`, ... with nulls when empty).
fn metric(definition: &str, unit: &str, s: &Value) -> Metric {
    Metric {
        definition: definition.to_string(),
        unit: unit.to_string(),
        n: s["n"].as_u64().unwrap_or(0),
        p50: s["p50"].as_f64(),
        p90: s["p90"].as_f64(),
        p95: s["p95"].as_f64(),
        p99: s["p99"].as_f64(),
        p999: s["p999"].as_f64(),
        max: s["max"].as_f64(),
    }
}

/// Metric-name order for tables: end to end, then per stage in flow order, then accuracy.
const FLOW: [&str; 6] = ["ingest", "detect", "backproject", "refine", "reach", "publish"];

/// Sort key for metric names: latency first (end to end, then hops in flow order), then accuracy.
pub fn metric_order(name: &str) -> (u8, usize, String) {
    let stage_rank = |s: &str| FLOW.iter().position(|f| *f == s).unwrap_or(FLOW.len());
    if let Some(rest) = name.strip_prefix("latency.") {
        return match rest.split_once('.') {
            Some((part, stage)) => (1, stage_rank(stage) * 2 + usize::from(part == "work"), name.to_string()),
            None => (0, usize::from(rest != "capture_to_publish"), name.to_string()),
        };
    }
    (2, 0, name.to_string())
}

impl Evidence {
    /// The record of a run from its `summary.json` value and what it was given; `started` and
    /// `ended` are ns since the Unix epoch.
    pub fn new(meta: &RunMetadata, summary: &Value, started_unix_ns: i64, ended_unix_ns: i64) -> Evidence {
        let lat = &summary["latency_us"];
        let mut metrics = BTreeMap::new();
        metrics.insert(
            "latency.capture_to_publish".into(),
            metric(
                "each published target: its capture time to the publish stage's send (camera latency included)",
                "µs",
                &lat["e2e"],
            ),
        );
        metrics.insert(
            "latency.ingest_to_publish".into(),
            metric(
                "each published target: ingest's send to publish's send (the pipeline alone)",
                "µs",
                &lat["pipeline"],
            ),
        );
        for (stage, s) in lat["hops"].as_object().into_iter().flatten() {
            let def = if stage == "ingest" {
                "each published target: capture to ingest's receive (the camera's delivery)".to_string()
            } else {
                format!("each published target: the previous stage's send to {stage}'s receive (transport and wake-up)")
            };
            metrics.insert(format!("latency.into.{stage}"), metric(&def, "µs", s));
        }
        for (stage, s) in lat["stages"].as_object().into_iter().flatten() {
            metrics.insert(
                format!("latency.work.{stage}"),
                metric(&format!("each published target: {stage}'s receive to its send"), "µs", s),
            );
        }
        let acc = &summary["accuracy"];
        if acc["world_error_m"]["n"].as_u64().unwrap_or(0) > 0 {
            let def = "each placed point (a verdict with a point): distance in the world frame to the true surface point behind its pixel";
            metrics.insert("accuracy.world_error".into(), metric(def, "m", &acc["world_error_m"]));
            for (version, s) in acc["by_extrinsic"].as_object().into_iter().flatten() {
                metrics.insert(
                    format!("accuracy.world_error.extrinsic_{version}"),
                    metric(&format!("{def}, for points placed with extrinsic {version}"), "m", s),
                );
            }
        }
        let count = |v: &Value| v.as_u64().unwrap_or(0);
        let mut failure_labels: BTreeMap<String, FailureLabel> = Verdict::ALL
            .into_iter()
            .map(|v| {
                let n = if v == Verdict::Reachable {
                    count(&summary["targets_published"])
                } else {
                    count(&summary["rejected"][v.as_str()])
                };
                (v.as_str().to_string(), FailureLabel { meaning: v.meaning().to_string(), count: n })
            })
            .collect();
        for (label, n) in summary["rejected"].as_object().into_iter().flatten() {
            if !failure_labels.contains_key(label) {
                let refusal = Refusal::ALL.into_iter().find(|r| r.as_str() == label);
                let meaning = match (label.strip_prefix("malformed_"), refusal) {
                    (Some(why), _) => format!("the verdict message failed validation: {why}"),
                    (None, Some(r)) => r.meaning().to_string(),
                    (None, None) => "a label this version does not describe".to_string(),
                };
                failure_labels.insert(label.clone(), FailureLabel { meaning, count: count(n) });
            }
        }
        let units = [
            ("latency", "µs"),
            ("position", "m"),
            ("world_error", "m"),
            ("latency_budget", "ms"),
            (
                "message_timestamps",
                "ns, CLOCK_MONOTONIC of the machine that ran it (wire headers, recording JSON fields)",
            ),
            ("run_timestamps", "UTC, RFC 3339 (started_utc, ended_utc); ns since the Unix epoch (started_unix_ns)"),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        let recording = summary["recording"]["file"]
            .as_str()
            .map(|f| Path::new(f).file_name().map_or_else(|| f.to_string(), |n| n.to_string_lossy().into_owned()));
        Evidence {
            schema: SCHEMA.to_string(),
            reachline_version: meta.version.clone(),
            run: RunInfo {
                instance: summary["instance"].as_str().unwrap_or_default().to_string(),
                ok: summary["ok"] == Value::Bool(true),
                started_utc: utc(started_unix_ns),
                ended_utc: utc(ended_unix_ns),
                started_unix_ns,
                ran_for_s: summary["ran_for_s"].as_f64().unwrap_or((ended_unix_ns - started_unix_ns) as f64 * 1e-9),
                frames_requested: summary["frames_requested"].as_u64(),
            },
            inputs: Inputs {
                pipeline_path: meta.pipeline_path.clone(),
                pipeline: meta.pipeline.clone(),
                configs: meta.configs.clone(),
                seed: meta.seed,
            },
            latency_budget_ms: summary["latency_budget_ms"].as_f64().unwrap_or(f64::NAN),
            units,
            metrics,
            failure_labels,
            outputs: Outputs {
                summary: "summary.json".into(),
                recording,
                frames_captured: count(&summary["frames_captured"]),
                frames_dropped_by_camera: count(&summary["frames_dropped_by_camera"]),
                frames_processed: count(&summary["frames_processed"]),
                detections: count(&summary["detections"]),
                targets_published: count(&summary["targets_published"]),
                calibration: summary["calibration"].clone(),
            },
        }
    }

    /// Writes the record as pretty JSON.
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| ReportError::Write { path: path.display().to_string(), source: std::io::Error::other(e) })?;
        std::fs::write(path, text + "\n")
            .map_err(|source| ReportError::Write { path: path.display().to_string(), source })
    }

    /// The input files in which `self` and `other` differ (`pipeline`, a config path, `seed`).
    pub fn input_differences(&self, other: &Evidence) -> Vec<String> {
        let (a, b) = (&self.inputs, &other.inputs);
        let mut out = Vec::new();
        if a.pipeline != b.pipeline {
            out.push(format!("pipeline ({} / {})", a.pipeline_path, b.pipeline_path));
        }
        for path in a.configs.keys().chain(b.configs.keys().filter(|k| !a.configs.contains_key(*k))) {
            match (a.configs.get(path), b.configs.get(path)) {
                (Some(x), Some(y)) if x == y => {}
                (Some(_), Some(_)) => out.push(format!("{path} differs")),
                (Some(_), None) => out.push(format!("{path} only in A")),
                (None, _) => out.push(format!("{path} only in B")),
            }
        }
        if a.seed != b.seed {
            out.push(format!("seed {} / {}", a.seed, b.seed));
        }
        out
    }
}

/// A run's evidence record, from a run directory or an `evidence.json` file.
pub fn read_evidence(run: &Path) -> Result<(PathBuf, Evidence), ReportError> {
    let path = if run.is_dir() { run.join(FILE) } else { run.to_path_buf() };
    let text = std::fs::read_to_string(&path)
        .map_err(|source| ReportError::Write { path: path.display().to_string(), source })?;
    let bad = |message: String| ReportError::BadSummary { file: path.display().to_string(), message };
    let value: Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    match value["schema"].as_str() {
        Some(SCHEMA) => {}
        Some(other) => return Err(bad(format!("schema `{other}`; this version reads `{SCHEMA}`"))),
        None => return Err(bad(format!("no `schema` field: not an {FILE} written by `reachline run`"))),
    }
    let evidence: Evidence = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    Ok((path, evidence))
}

/// `ns` since the Unix epoch as `YYYY-MM-DDTHH:MM:SS.mmmZ` (proleptic Gregorian, UTC).
pub fn utc(ns: i64) -> String {
    let ms = ns.div_euclid(1_000_000);
    let (days, ms_of_day) = (ms.div_euclid(86_400_000), ms.rem_euclid(86_400_000));
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (h, m, s, milli) = (ms_of_day / 3_600_000, ms_of_day / 60_000 % 60, ms_of_day / 1000 % 60, ms_of_day % 1000);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}.{milli:03}Z")
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn utc_formats_known_instants() {
        assert_eq!(utc(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(utc(951_782_400_000_000_000), "2000-02-29T00:00:00.000Z");
        assert_eq!(utc(1_781_654_400_123_000_000), "2026-06-17T00:00:00.123Z");
        assert_eq!(utc(-1_000_000), "1969-12-31T23:59:59.999Z");
    }

    fn meta(seed: u64, world: &str) -> RunMetadata {
        let configs = [("config/worlds/default.toml".to_string(), world.to_string())].into_iter().collect();
        RunMetadata::new("pipelines/default.toml", "latency_budget_ms = 20\n", configs, seed)
    }

    fn summary() -> Value {
        json!({
            "ok": true, "instance": "default", "ran_for_s": 10.0, "frames_requested": 300,
            "latency_budget_ms": 20.0, "frames_captured": 300, "frames_dropped_by_camera": 2,
            "frames_processed": 298, "detections": 600, "targets_published": 380,
            "rejected": { "outside_envelope": 200, "malformed_frame": 1 },
            "accuracy": { "world_error_m": { "n": 500, "p50": 0.0006, "p90": 0.001, "p95": 0.0012, "p99": 0.002, "max": 0.004 },
                          "by_extrinsic": { "v1": { "n": 500, "p50": 0.0006, "p90": 0.001, "p95": 0.0012, "p99": 0.002, "max": 0.004 } } },
            "latency_us": { "e2e": { "n": 380, "p50": 9000.0, "p90": 9500.0, "p95": 9600.0, "p99": 9900.0, "max": 12000.0 },
                            "pipeline": { "n": 380, "p50": 800.0, "p90": null, "p95": null, "p99": null, "max": null },
                            "stages": { "detect": { "n": 380, "p50": 300.0 } },
                            "hops": { "detect": { "n": 380, "p50": 150.0 } } },
            "calibration": null,
            "recording": { "file": "runs/default/recording.mcap" },
        })
    }

    #[test]
    fn the_record_carries_every_metric_label_and_input_and_reads_back() {
        let e = Evidence::new(&meta(7, "seed = 7\n"), &summary(), 1_781_654_400_000_000_000, 1_781_654_410_000_000_000);
        assert_eq!(e.metrics["latency.capture_to_publish"].p50, Some(9000.0));
        assert_eq!(e.metrics["latency.ingest_to_publish"].p90, None, "null stays null");
        assert_eq!(e.metrics["latency.into.detect"].unit, "µs");
        assert_eq!(e.metrics["latency.work.detect"].p50, Some(300.0));
        assert_eq!(e.metrics["accuracy.world_error.extrinsic_v1"].n, 500);
        assert_eq!(e.failure_labels.len(), Verdict::ALL.len() + 1, "every verdict, and the malformed label");
        assert_eq!(e.failure_labels["reachable"].count, 380);
        assert_eq!(e.failure_labels["outside_envelope"].count, 200);
        assert_eq!(e.failure_labels["keep_out"].count, 0);
        assert!(e.failure_labels["malformed_frame"].meaning.contains("frame"));
        assert_eq!(e.outputs.recording.as_deref(), Some("recording.mcap"));
        assert_eq!(e.run.ended_utc, "2026-06-17T00:00:10.000Z");
        let dir = std::env::temp_dir().join(format!("evidence-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        e.write(&dir.join(FILE)).unwrap();
        let (_, back) = read_evidence(&dir).unwrap();
        assert_eq!(back, e);
        std::fs::write(dir.join("x.json"), r#"{"schema":"reachline.evidence.v0"}"#).unwrap();
        let err = read_evidence(&dir.join("x.json")).unwrap_err().to_string();
        assert!(err.contains("reachline.evidence.v0"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The published schema and these types name the same fields at every level.
    #[test]
    fn the_json_schema_matches_the_types() {
        let schema: Value = serde_json::from_str(include_str!("../schemas/evidence.schema.json")).unwrap();
        let e = serde_json::to_value(Evidence::new(&meta(7, ""), &summary(), 0, 1)).unwrap();
        let keys = |v: &Value| -> Vec<String> {
            let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        let required = |v: &Value| -> Vec<String> {
            let mut k: Vec<String> =
                v["required"].as_array().unwrap().iter().map(|s| s.as_str().unwrap().into()).collect();
            k.sort();
            k
        };
        assert_eq!(keys(&e), required(&schema));
        assert_eq!(keys(&schema["properties"]), required(&schema));
        for part in ["run", "inputs", "outputs"] {
            assert_eq!(keys(&e[part]), required(&schema["properties"][part]), "{part}");
            assert_eq!(
                keys(&schema["properties"][part]["properties"]),
                required(&schema["properties"][part]),
                "{part}"
            );
        }
        assert_eq!(keys(&e["metrics"]["latency.work.detect"]), required(&schema["$defs"]["metric"]));
        assert_eq!(keys(&e["units"]), required(&schema["properties"]["units"]));
        let labels: Vec<String> = Verdict::ALL.iter().map(|v| v.as_str().to_string()).collect();
        let mut want = labels.clone();
        want.sort();
        assert_eq!(required(&schema["properties"]["failure_labels"]), want);
    }

    #[test]
    fn input_differences_name_each_file_and_the_seed() {
        let s = summary();
        let a = Evidence::new(&meta(7, "seed = 7\n"), &s, 0, 1);
        assert!(a.input_differences(&a).is_empty());
        let b = Evidence::new(&meta(8, "seed = 8\n"), &s, 0, 1);
        assert_eq!(a.input_differences(&b), ["config/worlds/default.toml differs", "seed 7 / 8"]);
    }

    #[test]
    fn metrics_sort_end_to_end_first_then_by_flow() {
        let mut names = vec![
            "accuracy.world_error",
            "latency.work.reach",
            "latency.into.detect",
            "latency.ingest_to_publish",
            "latency.work.detect",
            "latency.capture_to_publish",
            "latency.into.ingest",
        ];
        names.sort_by_key(|n| metric_order(n));
        assert_eq!(
            names,
            [
                "latency.capture_to_publish",
                "latency.ingest_to_publish",
                "latency.into.ingest",
                "latency.into.detect",
                "latency.work.detect",
                "latency.work.reach",
                "accuracy.world_error",
            ]
        );
    }
}
