//! From raw latency records to per-hop percentiles and budget violations.
//!
//! The records are `…/gated/latency` when the recording has them: every verdict publish decided
//! on, published or rejected, with the gate's verdict, so a verdict rejected as stale is listed
//! among the violations with its trail. An older recording (or one without a `gated` boundary)
//! has only `…/targets/latency`, the published targets.

use reachline_record::Recording;
use reachline_record::reachline::LatencyRecord;
use serde::Serialize;

use crate::ReportError;
use crate::accuracy::{Accuracy, accuracy};

/// Exact percentiles of a set of durations (nearest rank over the sorted values), µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// How many values.
    pub n: usize,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest.
    pub max: f64,
}

impl Percentiles {
    /// Of `values` (any order); all zero when empty.
    pub fn of(values: &[f64]) -> Percentiles {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            // Nearest rank: the smallest value with at least q of the values at or below it.
            let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
            v[k - 1]
        };
        Percentiles { n: v.len(), p50: rank(0.5), p90: rank(0.9), p99: rank(0.99), p999: rank(0.999), max: rank(1.0) }
    }
}

/// One part of a target's trail: the transit into a stage, or a stage's work.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Component {
    /// `into <stage>` or `work <stage>`.
    pub name: String,
    /// Its durations over every target, µs.
    pub latency_us: Percentiles,
    /// Its share of the summed medians, 0 to 1.
    pub share_of_p50: f64,
}

/// What the gate did with a verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fate {
    /// Sent to the controllers.
    Published,
    /// Reachable, but older than the budget at the gate.
    Stale,
    /// Rejected by reach (or for no point).
    Rejected,
}

impl Fate {
    fn of(verdict: &str) -> Fate {
        match verdict {
            // A `targets/latency` record of an older recording has no verdict: it was published.
            "" | "reachable" => Fate::Published,
            "stale" => Fate::Stale,
            _ => Fate::Rejected,
        }
    }
}

/// A verdict that reached the gate's send later than the budget, and where its time went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// The frame.
    pub seq: u64,
    /// Which detection of it.
    pub detection_index: u32,
    /// The gate's verdict (`stale`, or reach's when it was rejected there; `reachable`: it was
    /// published, late by less than the gate's own hop).
    pub verdict: String,
    /// Capture to publish, µs.
    pub e2e_us: f64,
    /// The longest part of its trail.
    pub worst: String,
    /// How long that part took, µs.
    pub worst_us: f64,
    /// Each transit and each stage's work, µs, in trail order.
    pub parts: Vec<(String, f64)>,
}

/// One of the run's slowest targets by the pipeline's own time, with every part of its trail:
/// where a tail sample's microseconds went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Slow {
    /// The frame.
    pub seq: u64,
    /// Seconds since the first capture.
    pub at_s: f64,
    /// Ingest's send to publish's send, µs.
    pub pipeline_us: f64,
    /// The gate's verdict.
    pub verdict: String,
    /// Each transit and each stage's work, µs, in trail order (the names of [`Component`]).
    pub parts: Vec<(String, f64)>,
}

/// How many of the slowest targets a report lists.
pub const SLOWEST: usize = 8;

/// Capture to publish over one minute of the run (a soak's stability, minute by minute).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// Minutes since the first capture at the window's start.
    pub minute: u64,
    /// Capture to publish of the targets captured in it, µs.
    pub e2e_us: Percentiles,
}

/// A stage's work budget from the pipeline file and the targets whose hop through it was over.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageBudget {
    /// The stage kind, as the trail names it (`detect`).
    pub stage: String,
    /// Its budget for one message, receive to send, µs.
    pub budget_us: f64,
    /// Targets whose hop through it was over.
    pub over: usize,
    /// Of how many targets that passed it.
    pub of: usize,
    /// Each one: the frame and the stage's work, µs, in capture order.
    pub violations: Vec<(u64, f64)>,
}

/// The report of one recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The recording.
    pub file: String,
    /// The file was cut off (a crash): the report covers its whole chunks.
    pub truncated: bool,
    /// Bytes after the last whole record.
    pub unreadable_bytes: u64,
    /// The pipeline's capture-to-publish budget, when the recording names its pipeline.
    pub budget_ms: Option<f64>,
    /// The channel the latency records came from (`…/gated/latency` or `…/targets/latency`).
    pub source: String,
    /// Latency records: every verdict the gate decided on (from `…/targets/latency`: the
    /// published targets).
    pub verdicts: usize,
    /// Of them, the published targets.
    pub targets: usize,
    /// Of them, the reachable ones the gate rejected as older than the budget.
    pub stale: usize,
    /// Capture to publish of the published targets, µs.
    pub e2e_us: Percentiles,
    /// Ingest's send to publish's send of the published targets (the pipeline without the
    /// camera), µs.
    pub pipeline_us: Percentiles,
    /// Each transit and each stage's work over every verdict, in trail order.
    pub components: Vec<Component>,
    /// Every verdict over budget, published or not, in capture order.
    pub violations: Vec<Violation>,
    /// The [`SLOWEST`] verdicts by ingest's send to publish's send, slowest first.
    pub slowest: Vec<Slow>,
    /// Each stage that has a `budget_ms` in the pipeline file, in pipeline order, over every
    /// verdict.
    pub stage_budgets: Vec<StageBudget>,
    /// Capture to publish minute by minute (empty for a run shorter than two minutes).
    pub minutes: Vec<Window>,
    /// With ground truth in the recording: each placed point's world error, over the run.
    pub accuracy: Option<Accuracy>,
    /// Seconds since the first capture, capture-to-publish ms and fate of every verdict (the
    /// timeline).
    #[serde(skip)]
    pub timeline: Vec<(f64, f64, Fate)>,
    /// Every component's raw durations, µs (the CDFs).
    #[serde(skip)]
    pub raw: Vec<(String, Vec<f64>)>,
}

/// Reads every `…/gated/latency` record of `rec` (or, without them, `…/targets/latency`) and
/// reports on them.
pub fn analyze(rec: &Recording) -> Result<Report, ReportError> {
    let file = rec.path.display().to_string();
    let channel = |tail: &str| rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with(tail));
    let topic = channel("/gated/latency")
        .or_else(|| channel("/targets/latency"))
        .ok_or_else(|| ReportError::NoLatency { file: file.clone() })?;
    let mut records: Vec<LatencyRecord> = Vec::new();
    for (index, m) in rec.messages_on(&topic).enumerate() {
        let r: LatencyRecord = serde_json::from_slice(&m.data).map_err(|e| ReportError::BadRecord {
            file: file.clone(),
            topic: topic.clone(),
            index,
            message: e.to_string(),
        })?;
        if r.hops.is_empty() {
            return Err(ReportError::BadRecord {
                file,
                topic: topic.clone(),
                index,
                message: "a trail without hops".into(),
            });
        }
        records.push(r);
    }
    if records.is_empty() {
        return Err(ReportError::NoLatency { file });
    }
    records.sort_by_key(|r| (r.capture_ns, r.seq));
    let pipeline = rec.run().ok().flatten().and_then(|run| run.pipeline.parse::<toml::Table>().ok());
    let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let budget_ms = pipeline.as_ref().and_then(|t| t.get("latency_budget_ms").and_then(number));
    let mut stage_budgets: Vec<StageBudget> = pipeline
        .as_ref()
        .and_then(|t| t.get("stage")?.as_array().cloned())
        .unwrap_or_default()
        .iter()
        .filter_map(|s| {
            let ms = s.get("budget_ms").and_then(number)?;
            let stage = s.get("kind")?.as_str()?.to_string();
            Some(StageBudget { stage, budget_us: ms * 1e3, over: 0, of: 0, violations: Vec::new() })
        })
        .collect();

    // The trail's parts, named by the stages in order of their first appearance.
    let mut names: Vec<String> = Vec::new();
    let mut raw: Vec<Vec<f64>> = Vec::new();
    let (mut e2e, mut pipeline, mut timeline, mut violations) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let t0 = records[0].capture_ns;
    let mut slowest: Vec<Slow> = Vec::new();
    let (mut targets, mut stale, mut published_at) = (0, 0, Vec::new());
    for r in &records {
        let fate = Fate::of(&r.verdict);
        targets += usize::from(fate == Fate::Published);
        stale += usize::from(fate == Fate::Stale);
        let mut parts: Vec<(String, f64)> = Vec::new();
        let mut prev_send = r.capture_ns;
        for h in &r.hops {
            parts.push((format!("into {}", h.stage_name), (h.recv_ns - prev_send) as f64 * 1e-3));
            parts.push((format!("work {}", h.stage_name), (h.send_ns - h.recv_ns) as f64 * 1e-3));
            prev_send = h.send_ns;
        }
        for b in &mut stage_budgets {
            for h in r.hops.iter().filter(|h| h.stage_name == b.stage) {
                let work_us = (h.send_ns - h.recv_ns) as f64 * 1e-3;
                b.of += 1;
                if work_us > b.budget_us {
                    b.over += 1;
                    b.violations.push((r.seq, work_us));
                }
            }
        }
        let last = r.hops[r.hops.len() - 1].send_ns;
        let total_us = (last - r.capture_ns) as f64 * 1e-3;
        let pipeline_us = (last - r.hops[0].send_ns) as f64 * 1e-3;
        let at_s = (r.capture_ns - t0) as f64 * 1e-9;
        if fate == Fate::Published {
            e2e.push(total_us);
            pipeline.push(pipeline_us);
            published_at.push(at_s);
        }
        timeline.push((at_s, total_us * 1e-3, fate));
        if slowest.len() < SLOWEST || pipeline_us > slowest[SLOWEST - 1].pipeline_us {
            let at = slowest.partition_point(|s| s.pipeline_us >= pipeline_us);
            let verdict = verdict_name(&r.verdict);
            slowest.insert(at, Slow { seq: r.seq, at_s, pipeline_us, verdict, parts: parts.clone() });
            slowest.truncate(SLOWEST);
        }
        for (name, us) in &parts {
            let k = match names.iter().position(|n| n == name) {
                Some(k) => k,
                None => {
                    names.push(name.clone());
                    raw.push(Vec::new());
                    names.len() - 1
                }
            };
            raw[k].push(*us);
        }
        if let Some(b) = budget_ms
            && total_us > b * 1e3
        {
            let (worst, worst_us) = parts
                .iter()
                .fold((String::new(), f64::MIN), |acc, (n, v)| if *v > acc.1 { (n.clone(), *v) } else { acc });
            violations.push(Violation {
                seq: r.seq,
                detection_index: r.detection_index,
                verdict: verdict_name(&r.verdict),
                e2e_us: total_us,
                worst,
                worst_us,
                parts: parts.clone(),
            });
        }
    }
    let medians: Vec<f64> = raw.iter().map(|v| Percentiles::of(v).p50).collect();
    let sum: f64 = medians.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let components = names
        .iter()
        .zip(&raw)
        .zip(&medians)
        .map(|((name, v), m)| Component { name: name.clone(), latency_us: Percentiles::of(v), share_of_p50: m / sum })
        .collect();
    let accuracy = accuracy(rec, t0)?;
    let mut by_minute: Vec<Vec<f64>> = Vec::new();
    for (&t, &us) in published_at.iter().zip(&e2e) {
        let m = (t / 60.0) as usize;
        if by_minute.len() <= m {
            by_minute.resize(m + 1, Vec::new());
        }
        by_minute[m].push(us);
    }
    let minutes = if by_minute.len() < 2 {
        Vec::new()
    } else {
        by_minute.iter().enumerate().map(|(m, v)| Window { minute: m as u64, e2e_us: Percentiles::of(v) }).collect()
    };
    Ok(Report {
        file,
        truncated: rec.truncated,
        unreadable_bytes: rec.unreadable_bytes,
        budget_ms,
        source: topic,
        verdicts: records.len(),
        targets,
        stale,
        e2e_us: Percentiles::of(&e2e),
        pipeline_us: Percentiles::of(&pipeline),
        components,
        violations,
        slowest,
        stage_budgets,
        minutes,
        accuracy,
        timeline,
        raw: names.into_iter().zip(raw).collect(),
    })
}

/// A record's verdict as the report names it: a published target's is `reachable`.
fn verdict_name(verdict: &str) -> String {
    if verdict.is_empty() { "reachable".to_string() } else { verdict.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recording of one target every second for 130 s, each 1 ms plus its minute in µs.
    #[test]
    fn a_long_run_is_reported_minute_by_minute() {
        use reachline_record::reachline::HopRecord;
        use reachline_record::{RecordWriter, WriterOptions};
        let path = std::env::temp_dir().join(format!("report-minutes-{}.mcap", std::process::id()));
        let mut w = RecordWriter::create(&path, WriterOptions::default()).unwrap();
        let ch = w.add_typed_channel::<LatencyRecord>("reachline/x/targets/latency").unwrap();
        for s in 0..130u64 {
            let capture = s as i64 * 1_000_000_000;
            let send = capture + 1_000_000 + (s / 60) as i64 * 1000;
            let hop = HopRecord { stage: 6, stage_name: "publish".into(), recv_ns: send, send_ns: send };
            let r = LatencyRecord {
                boundary: reachline_wire::service::TARGETS.name().into(),
                seq: s,
                capture_ns: capture,
                detection_index: 0,
                verdict: "reachable".into(),
                hops: vec![hop],
            };
            w.write_message(ch, s + 1, &r).unwrap();
        }
        w.finish().unwrap();
        let report = analyze(&reachline_record::read(&path).unwrap()).unwrap();
        std::fs::remove_file(&path).unwrap();
        let got: Vec<(u64, usize, f64)> = report.minutes.iter().map(|w| (w.minute, w.e2e_us.n, w.e2e_us.p50)).collect();
        assert_eq!(got, [(0, 60, 1000.0), (1, 60, 1001.0), (2, 10, 1002.0)]);
    }

    /// Twenty targets, target k taking 100 + k µs from ingest's send, one the slowest at 5 ms.
    #[test]
    fn the_slowest_targets_are_listed_slowest_first_with_their_parts() {
        use reachline_record::reachline::HopRecord;
        use reachline_record::{RecordWriter, WriterOptions};
        let path = std::env::temp_dir().join(format!("report-slowest-{}.mcap", std::process::id()));
        let mut w = RecordWriter::create(&path, WriterOptions::default()).unwrap();
        let ch = w.add_typed_channel::<LatencyRecord>("reachline/x/targets/latency").unwrap();
        for s in 0..20u64 {
            let capture = s as i64 * 33_000_000;
            let sent = capture + 8_000_000;
            let took = if s == 7 { 5_000_000 } else { 100_000 + s as i64 * 1000 };
            let hop = |stage: u16, name: &str, recv: i64, send: i64| HopRecord {
                stage,
                stage_name: name.into(),
                recv_ns: recv,
                send_ns: send,
            };
            let hops = vec![hop(1, "ingest", sent, sent), hop(6, "publish", sent + took - 2000, sent + took)];
            let r = LatencyRecord {
                boundary: reachline_wire::service::TARGETS.name().into(),
                seq: s,
                capture_ns: capture,
                detection_index: 0,
                verdict: "reachable".into(),
                hops,
            };
            w.write_message(ch, s + 1, &r).unwrap();
        }
        w.finish().unwrap();
        let report = analyze(&reachline_record::read(&path).unwrap()).unwrap();
        std::fs::remove_file(&path).unwrap();
        let seqs: Vec<u64> = report.slowest.iter().map(|s| s.seq).collect();
        assert_eq!(seqs, [7, 19, 18, 17, 16, 15, 14, 13]);
        let first = &report.slowest[0];
        assert_eq!((first.pipeline_us, first.at_s), (5000.0, 7.0 * 0.033));
        let parts: Vec<(&str, f64)> = first.parts.iter().map(|(n, us)| (n.as_str(), *us)).collect();
        assert_eq!(
            parts,
            [("into ingest", 8000.0), ("work ingest", 0.0), ("into publish", 4998.0), ("work publish", 2.0)]
        );
        let md = crate::write::slowest_section(&report);
        assert!(md.contains("| into publish | work publish |"), "{md}");
        assert!(md.contains("| 7 | reachable | 0.23 | 5000.0 | 4998.0 | 2.0 |"), "{md}");
    }

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=1000).map(f64::from).collect();
        let p = Percentiles::of(&v);
        assert_eq!((p.n, p.p50, p.p90, p.p99, p.p999, p.max), (1000, 500.0, 900.0, 990.0, 999.0, 1000.0));
        assert_eq!(Percentiles::of(&[7.0]).p999, 7.0);
        assert_eq!(Percentiles::of(&[]).n, 0);
        assert_eq!(Percentiles::of(&[3.0, f64::NAN, 1.0]).max, 3.0);
    }
}
