//! `reachline run --trace`: every stage process records its `tracing` spans on the wire's
//! clock, and the launcher merges them into one Chrome/Perfetto trace. The spans and the latency
//! trails the messages carry agree: each hop of each published target (read back from the
//! run's recording) lies inside the span of the stage that handled that frame.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A span: its process's stage name, its name, seq, and start and end in ns.
struct Span {
    stage: String,
    name: String,
    seq: Option<u64>,
    start_ns: f64,
    end_ns: f64,
}

#[test]
fn every_hop_of_every_target_lies_inside_its_stages_span() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("trace-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let instance = format!("t-trace-{}", std::process::id());
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--trace", "--frames", "60", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(root().join("pipelines/default.toml"))
        .status()
        .unwrap();
    assert!(status.success(), "reachline run --trace: {status}");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["trace"]["dropped_spans"], 0, "{:#}", summary["trace"]);
    assert_eq!(summary["trace"]["stages_without_trace"], Value::Array(vec![]));

    // The merged file: Chrome trace events, each process named after its stage.
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    let events = doc["traceEvents"].as_array().expect("a traceEvents array");
    let names: HashMap<u64, String> = events
        .iter()
        .filter(|e| e["ph"] == "M" && e["name"] == "process_name")
        .map(|e| (e["pid"].as_u64().unwrap(), e["args"]["name"].as_str().unwrap().to_string()))
        .collect();
    let mut stages: Vec<&str> = names.values().map(String::as_str).collect();
    stages.sort_unstable();
    assert_eq!(stages, ["backproject", "detect", "ingest", "publish", "reach", "record", "refine"]);
    let spans: Vec<Span> = events
        .iter()
        .filter(|e| e["ph"] == "X")
        .map(|e| {
            let (ts, dur) = (e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap());
            assert!(dur >= 0.0, "{e}");
            Span {
                stage: names[&e["pid"].as_u64().unwrap()].clone(),
                name: e["name"].as_str().unwrap().to_string(),
                seq: e["args"]["seq"].as_u64(),
                start_ns: ts * 1e3,
                end_ns: (ts + dur) * 1e3,
            }
        })
        .collect();
    assert_eq!(spans.len() as u64, summary["trace"]["spans"].as_u64().unwrap());
    for boundary in ["receive frames", "send detections", "receive points", "send targets", "wake"] {
        assert!(spans.iter().any(|s| s.name == boundary), "a {boundary:?} span");
    }

    // Each hop of each published target, from the recording, inside its stage's span for that frame.
    let rec = reachline_record::read(out.join("recording.mcap")).unwrap();
    let topic = format!("reachline/{instance}/targets/latency");
    let mut by_key: HashMap<(&str, u64), Vec<&Span>> = HashMap::new();
    for s in spans.iter().filter(|s| s.name == s.stage) {
        by_key.entry((s.stage.as_str(), s.seq.expect("a stage's span has the frame's seq"))).or_default().push(s);
    }
    // Float µs in the file: allow for the rounding of a ~1e12 ns value.
    let slack = 1.0;
    let mut hops = 0;
    for m in rec.messages_on(&topic) {
        let r: Value = serde_json::from_slice(&m.data).unwrap();
        let seq = r["seq"].as_u64().unwrap();
        for h in r["hops"].as_array().unwrap() {
            let stage = h["stage_name"].as_str().unwrap();
            let (recv, send) = (h["recv_ns"].as_i64().unwrap() as f64, h["send_ns"].as_i64().unwrap() as f64);
            let found = by_key
                .get(&(stage, seq))
                .into_iter()
                .flatten()
                .any(|s| s.start_ns <= recv + slack && send <= s.end_ns + slack);
            assert!(found, "frame {seq}: {stage}'s hop [{recv}, {send}] is inside no {stage} span of that frame");
            hops += 1;
        }
    }
    assert!(hops >= 5 * 20, "{hops} hops checked");
    let _ = std::fs::remove_dir_all(&out);
}
