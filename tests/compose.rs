//! Composed stages (docs/composition.md): the default pipeline with detect, backproject, reach
//! and publish in one process, `perception`, run by the real launcher. Every message is still
//! published on iceoryx2 (the recorder gets all of them) and every hop is on the latency trail;
//! a process killed mid-run is restarted as a whole, and the summary says so for each of its
//! stages.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;

const COMPOSED: [&str; 4] = ["detect", "backproject", "reach", "publish"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn composed_pipeline(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", root().join("config").display()));
    for stage in COMPOSED {
        let at = format!("name = \"{stage}\"\n");
        assert!(text.contains(&at), "the shipped pipeline has {stage}");
        text = text.replacen(&at, &format!("{at}process = \"perception\"\n"), 1);
    }
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("composed.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn summary(out: &Path) -> Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).unwrap()
}

/// Every boundary counted exactly, and, of those `from` produce (every one when `None`), every
/// consumer but the recorder (which may fall behind) received all that was sent.
fn assert_nothing_lost(s: &Value, from: Option<&[&str]>) {
    for (name, b) in s["boundaries"].as_object().unwrap() {
        assert_eq!(b["exact"], true, "{name} counted exactly: {b:#}");
        let producers = b["producers"].as_array().unwrap();
        if from.is_some_and(|f| !producers.iter().any(|p| f.iter().any(|f| p == f))) {
            continue;
        }
        for (consumer, c) in b["consumers"].as_object().unwrap() {
            if consumer != "record" {
                assert_eq!(c["received"], b["sent"], "{name} -> {consumer}: {b:#}");
            }
        }
    }
}

#[test]
fn four_stages_in_one_process_hand_every_message_on_and_the_recorder_still_sees_it() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("compose-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pipeline = composed_pipeline(&dir);
    let out = dir.join("run");
    let instance = format!("t-compose-{}", std::process::id());
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--frames", "90", "--quiet", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(&pipeline)
        .output()
        .unwrap();
    let s = summary(&out);
    assert!(o.status.success(), "{}\n{s:#}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(s["ok"], true);
    for stage in COMPOSED {
        let e = &s["stage_exits"][stage];
        assert_eq!(e["process"], "perception", "{stage}: {e:#}");
        assert!(e["log"].as_str().unwrap().ends_with("logs/perception.log"), "{e:#}");
        let report: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("stages/{stage}.json"))).unwrap()).unwrap();
        assert_eq!(report["extra"]["process"], "perception", "{stage}'s own report");
    }
    for alone in ["ingest", "refine", "record"] {
        assert!(s["stage_exits"][alone].get("process").is_none(), "{alone} runs alone");
    }
    assert_nothing_lost(&s, None);
    let published = s["targets_published"].as_u64().unwrap();
    assert!(published > 20, "{s:#}");
    let targets = &s["boundaries"]["targets"];
    assert_eq!(targets["sent"].as_u64(), Some(published));
    assert_eq!(targets["consumers"]["record"]["received"].as_u64(), Some(published), "the recorder got every target");
    // Every hop is on the trail, the composed ones too.
    for stage in COMPOSED {
        let hops = &s["latency_us"]["hops"][stage];
        assert!(hops["n"].as_u64().is_some_and(|n| n > 0), "{stage}'s hop: {:#}", s["latency_us"]);
        assert!(hops["p50"].as_f64().is_some_and(|v| v >= 0.0), "{stage}: {:#}", s["latency_us"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_composed_process_killed_mid_run_is_restarted_as_one_and_targets_flow_again() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("compose-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pipeline = composed_pipeline(&dir);
    let out = dir.join("run");
    let instance = format!("t-compose-kill-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "6s", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(&pipeline)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut pid = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        let started = "reachline run: started perception (detect, backproject, reach, publish) (pid ";
        if let Some(rest) = line.strip_prefix(started) {
            pid = rest.trim_end_matches(')').parse::<u32>().ok();
        }
        if line.contains("stages ready") {
            break;
        }
    }
    let pid = pid.expect("the launcher names the composed process and its pid");
    std::thread::sleep(Duration::from_millis(2500));
    let killed_ns = reachline_wire::monotonic_ns();
    assert!(Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap().success());
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    let s = summary(&out);
    assert!(status.success(), "the run recovers: {status}\n{}\n{s:#}", rest.join("\n"));
    for stage in COMPOSED {
        assert_eq!(s["stage_exits"][stage]["restarts"], serde_json::json!(["signal: 9 (SIGKILL)"]), "{stage}");
        assert!(out.join(format!("stages/{stage}.1.json")).is_file(), "{stage}'s second process wrote its report");
    }
    assert!(rest.iter().any(|l| l.contains("perception (detect, backproject, reach, publish) exited")), "{rest:?}");
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "the dead process's files are cleaned");
    // What reached the process while it was down is lost to it; what it sent, all its
    // incarnations together, reached every consumer.
    assert_nothing_lost(&s, Some(&COMPOSED));
    // Targets of frames captured after the kill were published.
    let rec = reachline_record::read(out.join("recording.mcap")).unwrap();
    let topic = rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with("/targets")).unwrap();
    let after = rec
        .messages_on(&topic)
        .filter(|m| {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            v["capture_ns"].as_i64().unwrap() > killed_ns
        })
        .count();
    assert!(after > 0, "no target of a frame captured after the kill");
    let _ = std::fs::remove_dir_all(&dir);
}
