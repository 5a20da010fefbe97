//! `summary.json`: what a run did, merged by the launcher from the stages' reports.
//!
//! `reachline run` writes one into the run directory; [`Summary`] is its shape, and reading a
//! file with it (`serde_json::from_str::<Summary>`) refuses a field it does not know. Its JSON
//! Schema (draft 2020-12) is `crates/report/schemas/summary.schema.json`, beside the evidence
//! record's; a unit test checks that it and these types name the same fields.
//!
//! Every percentile set ([`Percentiles`]) is the publish stage's HDR histogram of the series
//! (three significant digits; `max` exact; `rejected` counts values it could not hold), µs for
//! latencies and m for errors.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// The file name `reachline run` writes into the run directory.
pub const FILE: &str = "summary.json";

/// Where the JSON Schema of [`Summary`] lives, relative to the repository.
pub const SCHEMA_PATH: &str = "crates/report/schemas/summary.schema.json";

/// The JSON Schema of [`Summary`] (draft 2020-12), as text.
pub const SCHEMA: &str = include_str!("../../report/schemas/summary.schema.json");

/// One run's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Every stage exited 0 and no iceoryx2 file of the run is left.
    pub ok: bool,
    /// The pipeline file the run was started from.
    pub pipeline: PathBuf,
    /// The iceoryx2 instance the services were named under.
    pub instance: String,
    /// Frames asked for (`None`: until a signal or `--duration`).
    pub frames_requested: Option<u64>,
    /// From every stage ready until the sources ended (or the run was stopped), s.
    pub ran_for_s: f64,
    /// The pipeline's capture-to-publish budget, ms.
    pub latency_budget_ms: f64,
    /// Frames ingest published.
    pub frames_captured: u64,
    /// Capture slots the synthetic camera skipped because rendering could not keep up.
    pub frames_dropped_by_camera: u64,
    /// Frames backproject turned into points: the points messages its processes sent, all
    /// incarnations together.
    pub frames_processed: u64,
    /// Detections the detector published (an outside detector's: those backproject received).
    pub detections: u64,
    /// Reachable, fresh targets sent to controllers.
    pub targets_published: u64,
    /// Verdicts not published, per failure label.
    pub rejected: BTreeMap<String, u64>,
    /// How far the placed points are from the truth.
    pub accuracy: Accuracy,
    /// Latencies along the published targets' trails, µs.
    pub latency_us: Latency,
    /// Extrinsic versions, and each one's error against the true mounting when known (`None`
    /// without a refine stage).
    pub calibration: Option<Calibration>,
    /// What the record stage wrote (`None` without one).
    pub recording: Option<Recording>,
    /// Every boundary's traffic, by boundary name.
    pub boundaries: BTreeMap<String, BoundaryTraffic>,
    /// The boundaries only producers outside the pipeline publish (an external detector), by
    /// boundary name: what the launcher heard of them (empty for most pipelines).
    #[serde(default)]
    pub outside_producers: BTreeMap<String, OutsideProducer>,
    /// How each stage's last process ended, by stage name.
    pub stage_exits: BTreeMap<String, StageExitSummary>,
    /// Each stage's counters as its report gave them, by stage name (stages that wrote one).
    pub stages: BTreeMap<String, StageCounts>,
    /// iceoryx2 files of the run still present after cleanup (must be empty).
    pub shm_leftovers: Vec<PathBuf>,
    /// iceoryx2 files of an earlier run of the instance (killed hard) removed before starting.
    pub stale_files_removed_at_start: u64,
    /// The merged trace, with `--trace` (absent without).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace: Option<Trace>,
    /// On one host of a split pipeline (`reachline run --host NAME`): the link to the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host: Option<HostLink>,
}

/// One series' percentiles: count, p50, p90, p95, p99, p99.9, max, and the values the histogram
/// could not hold. The quantiles are `None` when the series is empty.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Percentiles {
    /// How many values.
    pub n: u64,
    /// Median.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// 99.9th percentile.
    #[serde(default)]
    pub p999: Option<f64>,
    /// Largest (exact).
    pub max: Option<f64>,
    /// Values left out: NaN, infinite, negative or beyond the histogram's range.
    #[serde(default)]
    pub rejected: u64,
}

/// How far the placed points are from the truth, m.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Accuracy {
    /// Distance from each placed point (every verdict with a point) to the true surface point
    /// behind its pixel.
    pub world_error_m: Percentiles,
    /// The same per extrinsic version (`v1`, `v2`, ...).
    pub by_extrinsic: BTreeMap<String, Percentiles>,
}

/// Latencies of the published targets, µs, end to end and per stage (by stage name).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Latency {
    /// Capture to publish of each published target.
    pub e2e: Percentiles,
    /// Ingest's send to publish's send (without the camera's latency).
    pub pipeline: Percentiles,
    /// The stages' own work along each published target's path after ingest's send, summed:
    /// `pipeline` less its hops.
    #[serde(default)]
    pub pipeline_work: Percentiles,
    /// The stage's own work (receive to send).
    pub stages: BTreeMap<String, Percentiles>,
    /// Transport and wake-up into the stage (the previous send to its receive; for ingest the
    /// camera's latency).
    pub hops: BTreeMap<String, Percentiles>,
    /// The hop's first part: from the previous send until the stage's wait set woke it (0 when
    /// it was awake already).
    pub wake: BTreeMap<String, Percentiles>,
    /// The hop's second part: from the wake-up to the receive (dispatch, other inputs drained
    /// first).
    pub after_wake: BTreeMap<String, Percentiles>,
}

/// The extrinsic versions the run used.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Each version refine published, oldest (the configured one) first.
    pub extrinsics: Vec<Extrinsic>,
}

/// One extrinsic version (camera in the base frame), with its error against the true mounting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extrinsic {
    /// Its version (1: the configured one).
    pub version: u64,
    /// Where it came from: `config` or `refined`.
    pub source: String,
    /// Hand-eye pairs it was solved from (0 for the configured one).
    pub pairs: u64,
    /// Translation, m.
    pub p: [f64; 3],
    /// Rotation as a unit quaternion, in the order refine writes it.
    pub q: [f64; 4],
    /// Distance to the true mounting's translation, mm (`None`: the truth is not known).
    #[serde(default)]
    pub translation_error_mm: Option<f64>,
    /// Angle to the true mounting's rotation, degrees (`None`: the truth is not known).
    #[serde(default)]
    pub rotation_error_deg: Option<f64>,
}

/// One host's link to the other hosts of a split pipeline.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostLink {
    /// This host's name.
    pub name: String,
    /// The boundaries that cross into or out of it.
    pub crossing: Vec<String>,
    /// Of those, the ones it reads from another host.
    pub arriving: Vec<String>,
    /// How long it waited for its link to bridge what crosses and for the other hosts to be
    /// ready, s.
    pub waited_for_peers_s: f64,
    /// Times another host went away without ending its run (killed, its network gone).
    pub peers_lost: u64,
    /// Times a host that went away came back.
    pub peers_resumed: u64,
    /// Times another host ended its run and said so.
    pub peers_ended: u64,
    /// The boundaries this host's launcher ended itself, 3 s after the host that publishes them
    /// said it had ended and their own end had not crossed.
    pub streams_ended_here: Vec<String>,
    /// The host whose clock every stamp of the run is on: the one that captures.
    pub clock_reference: Option<String>,
    /// On any other host: what its stages add to their `CLOCK_MONOTONIC` to read the
    /// reference's, measured over the link before they started.
    pub clock_offset_ns: Option<i64>,
    /// The round trip that offset was measured over: it is right to within half of it.
    pub clock_round_trip_ns: Option<i64>,
    /// The link's cycles, and those whose discovery or propagation failed (each retried).
    pub link_cycles: u64,
    /// Discovery cycles that failed.
    pub link_discovery_errors: u64,
    /// Propagation cycles that failed.
    pub link_propagation_errors: u64,
}

/// What the record stage wrote, per channel. `recorded`, `subsampled` and `not_recorded` are
/// the recorder's own counts, `null` in the file when it counted none (as its report has them).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recording {
    /// The MCAP file (`None` when the recorder did not say).
    pub file: Option<PathBuf>,
    /// Messages recorded, per channel.
    #[serde(with = "empty_as_null")]
    pub recorded: BTreeMap<String, u64>,
    /// Messages left out by subsampling, per channel.
    #[serde(with = "empty_as_null")]
    pub subsampled: BTreeMap<String, u64>,
    /// Messages whose write failed, per channel (`null` in the file: none failed).
    #[serde(with = "empty_as_null")]
    pub not_recorded: BTreeMap<String, u64>,
    /// Messages the live view sent to its clients (each once, however many were subscribed),
    /// per channel (`null` in the file: no client was subscribed, or there was no live view).
    #[serde(default, with = "empty_as_null")]
    pub live: BTreeMap<String, u64>,
    /// Messages its producers sent that the recorder never received (its queue overwrote them
    /// while it fell behind), per boundary it records; messages it received and refused are its
    /// `rejected` labels instead.
    pub lost: BTreeMap<String, u64>,
    /// MCAP chunks written.
    pub chunks: u64,
}

/// A boundary that only producers outside the pipeline publish (listed in `external_inputs`,
/// produced by none of its stages): when the launcher heard them, and who ended the stream.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutsideProducer {
    /// When the first send was heard, s after every stage was ready (`None`: nobody joined).
    pub first_heard_s: Option<f64>,
    /// When the last send was heard, s after every stage was ready.
    pub last_heard_s: Option<f64>,
    /// The longest time without a send, from the start to the sources' end (a producer that
    /// died early, or stalled, shows here), s; to within the launcher's 50 ms tick.
    pub longest_silence_s: f64,
    /// Who ended the stream: `producer` (it sent its end of stream), `launcher` (it did not
    /// within the grace after the sources ended, so the launcher did), `nobody` (the run failed first).
    pub ended_by: EndedBy,
    /// Messages the consumer that received the most got from outside.
    pub received: u64,
    /// The boundary each message answers (the input of the stage kind that would produce it
    /// inside the pipeline: `frames` for `detections`), when the pipeline has it.
    pub answers: Option<String>,
    /// Messages of that boundary its producers sent less `received`: the frames the outside
    /// producer missed (skipped for newer ones, answered too late to matter, or never seen).
    pub unanswered: Option<u64>,
    /// Publishers the consumers received samples from (each process's publisher once).
    pub publishers_seen: u64,
}

/// Who ended an outside producer's stream ([`OutsideProducer::ended_by`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndedBy {
    /// The producer sent its end of stream.
    Producer,
    /// It did not within the grace after the sources ended, so the launcher did.
    Launcher,
    /// Nobody: the run failed before the drain.
    #[default]
    Nobody,
}

impl EndedBy {
    /// The name in `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            EndedBy::Producer => "producer",
            EndedBy::Launcher => "launcher",
            EndedBy::Nobody => "nobody",
        }
    }
}

/// One boundary's traffic: what its producers sent and what each consumer made of it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryTraffic {
    /// The stages that publish on it.
    pub producers: Vec<String>,
    /// Messages its producers sent.
    pub sent: u64,
    /// Per consuming stage.
    pub consumers: BTreeMap<String, ConsumerTraffic>,
    /// True when every process of every stage on it was counted: the ports count in shared
    /// memory the launcher reads after each process ends, however it ended. False only when a
    /// restarted stage's counts could not be read there (then they are its last process's).
    pub exact: bool,
    /// Open to producers outside the pipeline (its `external_inputs`): `sent` counts only the
    /// pipeline's own. Every other boundary refuses a second publisher.
    pub open_to_outside: bool,
    /// The most publishers one consumer received samples from (each process's publisher: a
    /// restarted producer counts again); beyond the producers' processes, outside producers.
    pub publishers_seen: u64,
}

/// What one consumer of a boundary received.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConsumerTraffic {
    /// Messages it received.
    pub received: u64,
    /// Sent but never received: its queue overwrote them, keeping the newest.
    pub lost: u64,
    /// Received, then skipped for a newer one.
    pub superseded: u64,
}

/// How a stage's last process ended, and what it used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageExitSummary {
    /// The stage's kind (`ingest`, `detect`, ...).
    pub kind: String,
    /// The composed process it ran in, with the other stages that name it; absent: a process
    /// of its own. The exit, the log, the memory and the CPU time are the process's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub process: Option<String>,
    /// True when this stage's error or panic ended its composed process (its last run).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub failed: bool,
    /// The exit code (`None` when killed by a signal or never reaped).
    pub code: Option<i32>,
    /// The signal that ended it.
    pub signal: Option<i32>,
    /// Its stderr.
    pub log: PathBuf,
    /// Its last process's report.
    pub report: PathBuf,
    /// How each earlier process ended, when the launcher restarted it, oldest first (their
    /// reports, `stages/<name>.<n>.json`, are merged into the stage's counts).
    pub restarts: Vec<String>,
    /// Resident memory sampled once a second once ready (`None`: never sampled).
    pub rss_kib: Option<Rss>,
    /// CPU time the stage's process used as it stopped (`None`: no report, or not on Linux).
    pub cpu_s: Option<CpuSeconds>,
    /// The scheduling policy and nice level it ran at (`None`: no report, or not on Linux).
    pub scheduling: Option<Scheduling>,
}

/// Resident memory samples, KiB.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rss {
    /// The first sample once ready.
    pub first: u64,
    /// The last one.
    pub last: u64,
    /// The largest.
    pub max: u64,
}

/// CPU time a stage's process used, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpuSeconds {
    /// User time, all threads (10 ms ticks of `/proc/self/stat`).
    pub user: f64,
    /// System time, all threads (10 ms ticks).
    pub system: f64,
    /// The main thread's (ns resolution, `/proc/self/schedstat`): the whole stage but for
    /// ingest's renderer threads.
    pub main_thread: Option<f64>,
    /// The same from READY on: without loading the configs.
    pub main_thread_since_ready: Option<f64>,
}

/// The scheduling a stage's process ran at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheduling {
    /// `normal`, `batch`, `idle`, `fifo`, `rr`, `deadline` or `other`.
    pub policy: String,
    /// Its nice level.
    pub nice: i64,
}

/// A stage's counters as its report gave them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageCounts {
    /// Plain counters (`frames`, `detections`, ...).
    pub counters: BTreeMap<String, u64>,
    /// Counts per label, grouped (`rejected`, `sent`, `received`, ...).
    pub labelled: BTreeMap<String, BTreeMap<String, u64>>,
}

/// The stages' trace files merged into `trace.json` (`--trace`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trace {
    /// The merged file (`None` when merging failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Spans in it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spans: Option<u64>,
    /// Spans the processes dropped (their buffers were full).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dropped_spans: Option<u64>,
    /// Why merging failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Stages that wrote no trace file.
    pub stages_without_trace: Vec<String>,
}

/// A map of counts written as `null` when empty, and read from `null` as empty.
mod empty_as_null {
    use std::collections::BTreeMap;

    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(counts: &BTreeMap<String, u64>, s: S) -> Result<S::Ok, S::Error> {
        if counts.is_empty() { s.serialize_none() } else { counts.serialize(s) }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, u64>, D::Error> {
        Ok(Option::<BTreeMap<String, u64>>::deserialize(d)?.unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reachline_wire::service::{DETECTIONS, FRAMES};
    use serde_json::{Value, json};

    fn percentiles(n: u64) -> Percentiles {
        let q = (n > 0).then_some(1.5);
        Percentiles { n, p50: q, p90: q, p95: q, p99: q, p999: q, max: q, rejected: 0 }
    }

    /// A summary with every optional part present and every map holding an entry.
    fn full() -> Summary {
        let by_stage = |stage: &str| [(stage.to_string(), percentiles(3))].into_iter().collect();
        let counts = |k: &str, n: u64| -> BTreeMap<String, u64> { [(k.to_string(), n)].into_iter().collect() };
        Summary {
            ok: true,
            pipeline: "pipelines/default.toml".into(),
            instance: "default".into(),
            frames_requested: Some(90),
            ran_for_s: 3.2,
            latency_budget_ms: 20.0,
            frames_captured: 90,
            frames_dropped_by_camera: 0,
            frames_processed: 90,
            detections: 270,
            targets_published: 120,
            rejected: counts("outside_envelope", 150),
            accuracy: Accuracy { world_error_m: percentiles(270), by_extrinsic: by_stage("v1") },
            latency_us: Latency {
                e2e: percentiles(120),
                pipeline: percentiles(120),
                pipeline_work: percentiles(120),
                stages: by_stage("detect"),
                hops: by_stage("detect"),
                wake: by_stage("detect"),
                after_wake: by_stage("detect"),
            },
            calibration: Some(Calibration {
                extrinsics: vec![Extrinsic {
                    version: 1,
                    source: "config".into(),
                    pairs: 0,
                    p: [0.1, 0.0, 0.5],
                    q: [1.0, 0.0, 0.0, 0.0],
                    translation_error_mm: Some(27.0),
                    rotation_error_deg: Some(1.9),
                }],
            }),
            recording: Some(Recording {
                file: Some("runs/default/recording.mcap".into()),
                recorded: counts(FRAMES.name(), 90),
                subsampled: counts(FRAMES.name(), 0),
                not_recorded: counts(FRAMES.name(), 0),
                live: BTreeMap::new(),
                lost: counts(FRAMES.name(), 0),
                chunks: 4,
            }),
            boundaries: [(
                FRAMES.name().to_string(),
                BoundaryTraffic {
                    producers: vec!["ingest".into()],
                    sent: 90,
                    consumers: [("detect".to_string(), ConsumerTraffic { received: 90, lost: 0, superseded: 0 })]
                        .into_iter()
                        .collect(),
                    exact: true,
                    open_to_outside: false,
                    publishers_seen: 1,
                },
            )]
            .into_iter()
            .collect(),
            outside_producers: [(
                DETECTIONS.name().to_string(),
                OutsideProducer {
                    first_heard_s: Some(0.9),
                    last_heard_s: Some(5.4),
                    longest_silence_s: 0.2,
                    ended_by: EndedBy::Producer,
                    received: 132,
                    answers: Some(FRAMES.name().into()),
                    unanswered: Some(18),
                    publishers_seen: 1,
                },
            )]
            .into_iter()
            .collect(),
            stage_exits: [(
                "detect".to_string(),
                StageExitSummary {
                    kind: "detect".into(),
                    process: None,
                    failed: false,
                    code: Some(0),
                    signal: None,
                    log: "runs/default/logs/detect.log".into(),
                    report: "runs/default/stages/detect.json".into(),
                    restarts: vec!["exit status: 1".into()],
                    rss_kib: Some(Rss { first: 1000, last: 1100, max: 1200 }),
                    cpu_s: Some(CpuSeconds {
                        user: 0.5,
                        system: 0.1,
                        main_thread: Some(0.55),
                        main_thread_since_ready: Some(0.4),
                    }),
                    scheduling: Some(Scheduling { policy: "normal".into(), nice: 0 }),
                },
            )]
            .into_iter()
            .collect(),
            stages: [(
                "detect".to_string(),
                StageCounts {
                    counters: counts("frames", 90),
                    labelled: [("sent".to_string(), counts(DETECTIONS.name(), 90))].into_iter().collect(),
                },
            )]
            .into_iter()
            .collect(),
            shm_leftovers: vec!["/dev/shm/iox2_x".into()],
            stale_files_removed_at_start: 0,
            trace: Some(Trace {
                file: Some("runs/default/trace.json".into()),
                spans: Some(10),
                dropped_spans: Some(0),
                error: Some("(both, to name every field)".into()),
                stages_without_trace: vec!["record".into()],
            }),
            host: Some(HostLink {
                name: "arm".into(),
                crossing: vec!["frames".into(), "detections".into()],
                arriving: vec!["frames".into(), "detections".into()],
                waited_for_peers_s: 0.4,
                peers_lost: 1,
                peers_resumed: 1,
                peers_ended: 1,
                streams_ended_here: vec!["frames".into()],
                clock_reference: Some("camera".into()),
                clock_offset_ns: Some(-1200),
                clock_round_trip_ns: Some(90_000),
                link_cycles: 20_000,
                link_discovery_errors: 0,
                link_propagation_errors: 0,
            }),
        }
    }

    /// `node` with a `$ref` followed and, of a `oneOf` with `null`, the other branch.
    fn resolve<'a>(schema: &'a Value, node: &'a Value) -> &'a Value {
        if let Some(r) = node["$ref"].as_str() {
            let name = r.strip_prefix("#/$defs/").unwrap_or_else(|| panic!("unexpected $ref {r}"));
            return resolve(schema, &schema["$defs"][name]);
        }
        if let Some(branches) = node["oneOf"].as_array() {
            let other: Vec<&Value> = branches.iter().filter(|b| b["type"] != "null").collect();
            assert_eq!(other.len(), 1, "{node}");
            return resolve(schema, other[0]);
        }
        node
    }

    fn sorted<'a>(keys: impl Iterator<Item = &'a String>) -> Vec<&'a str> {
        let mut k: Vec<&str> = keys.map(String::as_str).collect();
        k.sort();
        k
    }

    /// The fields a [`Summary`] leaves out when they are `None` (`skip_serializing_if`).
    const OPTIONAL: [&str; 6] = [
        "summary.trace",
        "summary.host",
        "summary.trace.file",
        "summary.trace.spans",
        "summary.trace.dropped_spans",
        "summary.trace.error",
    ];

    /// Walks `value` along `node`: where the schema lists an object's properties, the value has
    /// exactly those fields, all required but the optional ones and no other allowed; maps and arrays are walked entry by entry.
    fn same_fields(schema: &Value, node: &Value, value: &Value, at: &str) {
        let node = resolve(schema, node);
        match value {
            Value::Object(fields) if node["properties"].is_object() => {
                let props = node["properties"].as_object().unwrap();
                let required: Vec<String> =
                    node["required"].as_array().unwrap().iter().map(|r| r.as_str().unwrap().to_string()).collect();
                assert_eq!(sorted(fields.keys()), sorted(props.keys()), "{at}: the type's fields and the schema's");
                let must: Vec<&String> =
                    props.keys().filter(|k| !OPTIONAL.contains(&format!("{at}.{k}").as_str())).collect();
                assert_eq!(
                    sorted(required.iter()),
                    sorted(must.into_iter()),
                    "{at}: the fields the type always writes"
                );
                assert_eq!(node["additionalProperties"], false, "{at}: the type denies unknown fields");
                for (k, v) in fields {
                    same_fields(schema, &props[k], v, &format!("{at}.{k}"));
                }
            }
            Value::Object(entries) => {
                assert!(node["additionalProperties"].is_object(), "{at}: a map in the schema");
                for (k, v) in entries {
                    same_fields(schema, &node["additionalProperties"], v, &format!("{at}.{k}"));
                }
            }
            Value::Array(items) if node["items"].is_object() => {
                for (i, v) in items.iter().enumerate() {
                    same_fields(schema, &node["items"], v, &format!("{at}[{i}]"));
                }
            }
            _ => assert!(!node["properties"].is_object(), "{at}: {value} is not an object"),
        }
    }

    /// The published schema and these types name the same fields at every level.
    #[test]
    fn the_json_schema_matches_the_types() {
        let schema: Value = serde_json::from_str(SCHEMA).unwrap();
        assert_eq!(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
        let value = serde_json::to_value(full()).unwrap();
        same_fields(&schema, &schema, &value, "summary");
        // Without the optional parts, the fields left are still the schema's required ones.
        let bare = Summary { trace: None, host: None, calibration: None, recording: None, ..full() };
        let bare = serde_json::to_value(bare).unwrap();
        let required: Vec<&str> = schema["required"].as_array().unwrap().iter().map(|r| r.as_str().unwrap()).collect();
        let mut keys: Vec<&str> = bare.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort();
        let mut want = required.clone();
        want.sort();
        assert_eq!(keys, want);
        assert!(bare["calibration"].is_null() && bare["recording"].is_null());
    }

    #[test]
    fn a_summary_reads_back_and_refuses_unknown_fields() {
        let s = full();
        let text = serde_json::to_string_pretty(&s).unwrap();
        assert_eq!(serde_json::from_str::<Summary>(&text).unwrap(), s);
        let mut v = serde_json::to_value(&s).unwrap();
        v["frames_capturd"] = json!(90);
        let err = serde_json::from_value::<Summary>(v).unwrap_err().to_string();
        assert!(err.contains("frames_capturd"), "{err}");
        let mut v = serde_json::to_value(&s).unwrap();
        v["frames_captured"] = json!("90");
        assert!(serde_json::from_value::<Summary>(v).is_err());
        // A recorder that counted no failed write: `null`, as its report has it, read back as empty.
        let mut s = full();
        s.recording.as_mut().unwrap().not_recorded.clear();
        let v = serde_json::to_value(&s).unwrap();
        assert!(v["recording"]["not_recorded"].is_null(), "{}", v["recording"]);
        assert_eq!(serde_json::from_value::<Summary>(v).unwrap(), s);
        // A percentile set of a stage that reports neither p99.9 nor rejections (stats::summarize).
        let old: Percentiles =
            serde_json::from_value(json!({ "n": 0, "p50": null, "p90": null, "p95": null, "p99": null, "max": null }))
                .unwrap();
        assert_eq!(old, Percentiles::default());
    }
}
