//! Crash recovery: each stage of the default pipeline, in turn, is killed with SIGKILL during a
//! run whose pipeline restarts it (`restart = "on-failure"`), and one is frozen with SIGSTOP
//! (a hang: no heartbeat within the pipeline's `heartbeat_timeout_ms`, so the launcher kills it). The launcher reaps and restarts
//! it, the pipeline publishes targets of frames captured after the kill, nothing is published
//! twice or from invalid data, the recording survives (a killed recorder leaves a readable file
//! and its successor starts another), and no shared memory is left. The recovery time of each
//! is printed (docs/reliability.md's fault table quotes them); it is not asserted.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use reachline_wire::service::POINTS;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped default pipeline (every stage but ingest restarted on failure), with a hang
/// found within a second rather than three.
fn restarting_pipeline(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", root().join("config").display()));
    for stage in ["detect", "backproject", "refine", "reach", "publish", "record"] {
        let at = format!("name = \"{stage}\"\nkind = \"{stage}\"\nrestart = \"on-failure\"\n");
        assert!(text.contains(&at), "the shipped pipeline restarts {stage}");
    }
    text = text.replace("frames = 300", "frames = 300\nheartbeat_timeout_ms = 1000");
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("restarting.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The published targets of a recording: `(seq, detection_index, verdict, p_WT, capture, publish
/// receive, publish send)`.
#[allow(clippy::type_complexity)]
fn targets(file: &Path) -> Vec<(u64, u64, String, Vec<f64>, i64, i64, i64)> {
    let rec = reachline_record::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let topic = |tail: &str| rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with(tail));
    let (Some(targets), Some(latency)) = (topic("/targets"), topic("/targets/latency")) else { return Vec::new() };
    let publish_hops: Vec<(i64, i64)> = rec
        .messages_on(&latency)
        .map(|m| {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            let h = v["hops"].as_array().unwrap().last().unwrap().clone();
            (h["recv_ns"].as_i64().unwrap(), h["send_ns"].as_i64().unwrap())
        })
        .collect();
    rec.messages_on(&targets)
        .zip(publish_hops)
        .map(|(m, (recv, send))| {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            let p = v["p_WT"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
            (
                v["seq"].as_u64().unwrap(),
                v["detection_index"].as_u64().unwrap(),
                v["verdict"].as_str().unwrap().to_string(),
                p,
                v["capture_ns"].as_i64().unwrap(),
                recv,
                send,
            )
        })
        .collect()
}

#[test]
fn every_stage_killed_in_turn_is_restarted_and_targets_flow_again() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("faults-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pipeline = restarting_pipeline(&dir);
    let mut table = Vec::new();
    let faults = [
        ("detect", "KILL"),
        ("backproject", "KILL"),
        ("refine", "KILL"),
        ("reach", "KILL"),
        ("publish", "KILL"),
        ("record", "KILL"),
        ("backproject", "STOP"),
    ];
    for (victim, signal) in faults {
        let out = dir.join(format!("{victim}-{signal}"));
        let instance = format!("t-fault-{}-{victim}-{}", std::process::id() % 10_000, signal.to_lowercase());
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
            if let Some(rest) = line.strip_prefix(&format!("reachline run: started {victim} (pid ")) {
                pid = rest.trim_end_matches(')').parse::<u32>().ok();
            }
            if line.contains("stages ready") {
                break;
            }
        }
        let pid = pid.unwrap_or_else(|| panic!("the launcher names {victim}'s pid"));
        std::thread::sleep(Duration::from_millis(2500));
        let killed_ns = reachline_wire::monotonic_ns();
        assert!(Command::new("kill").args([&format!("-{signal}"), &pid.to_string()]).status().unwrap().success());
        let rest: Vec<String> = lines.map_while(Result::ok).collect();
        let status = child.wait().unwrap();
        let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
        let s: Value = serde_json::from_str(&text).unwrap();
        assert!(status.success(), "{victim}: the run recovers and ends well: {status}\n{}\n{text}", rest.join("\n"));
        let why = match signal {
            "KILL" => "signal: 9 (SIGKILL)",
            _ => "hung: no heartbeat, killed (signal: 9 (SIGKILL))",
        };
        assert_eq!(s["stage_exits"][victim]["restarts"], serde_json::json!([why]), "{victim}: {:#}", s["stage_exits"]);
        assert!(rest.iter().any(|l| l.contains(&format!("{victim} exited"))), "{}", rest.join("\n"));
        assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "{victim}: the dead process's files are cleaned");

        // Counted across incarnations, exactly: what the victim's processes sent, all of them
        // together, is what each stage downstream received (their queues are deep enough to
        // lose nothing; the recorder, which may fall behind, is left out).
        for (name, b) in s["boundaries"].as_object().unwrap() {
            assert_eq!(b["exact"], true, "{victim}: {name} counted over every incarnation: {b:#}");
            if !b["producers"].as_array().unwrap().iter().any(|p| p == victim) {
                continue;
            }
            for (consumer, c) in b["consumers"].as_object().unwrap() {
                if consumer != "record" {
                    assert_eq!(c["received"], b["sent"], "{victim}: {name} -> {consumer}: {b:#}");
                }
            }
        }
        let points = &s["boundaries"][POINTS.name()];
        assert_eq!(s["frames_processed"], points["sent"], "{victim}: a processed frame is one sent to reach");
        if victim != "reach" {
            let reach = &points["consumers"]["reach"];
            assert_eq!(reach["received"], s["frames_processed"], "{victim}: every processed frame reached reach");
        }

        // What was published, from the recording (a killed recorder's file and its successor's).
        let mut published = targets(&out.join("recording.mcap"));
        if victim == "record" {
            assert!(reachline_record::read(out.join("recording.mcap")).unwrap().truncated, "cut off by the kill");
            published.extend(targets(&out.join("recording.1.mcap")));
        }
        let budget_ns = 20_000_000;
        let mut seen = BTreeSet::new();
        for (seq, index, verdict, p, capture, recv, _) in &published {
            assert!(seen.insert((*seq, *index)), "{victim}: target {seq}/{index} published twice");
            assert_eq!(verdict, "reachable", "{victim}: only reachable targets are published");
            assert!(p.iter().all(|x| x.is_finite()), "{victim}: {p:?}");
            assert!(recv - capture <= budget_ns, "{victim}: a target stale at the gate was published");
        }
        // Recovery: the first target of a frame captured after the kill.
        let first = published.iter().filter(|t| t.4 > killed_ns).map(|t| t.6).min();
        let Some(first) = first else { panic!("{victim}: no target of a frame captured after the kill was published") };
        let recovery_ms = (first - killed_ns) as f64 * 1e-6;
        let captured = s["frames_captured"].as_u64().unwrap();
        let processed = s["frames_processed"].as_u64().unwrap();
        table.push(format!(
            "| {victim} (SIG{signal}) | {recovery_ms:.0} ms | {captured} | {processed} | {} |",
            s["targets_published"]
        ));
    }
    println!(
        "\n| stage killed | first target after the kill | frames captured | frames processed (every backproject process) | targets published (last publish process) |"
    );
    println!("|---|---|---|---|---|");
    for row in table {
        println!("{row}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_after_everything_was_killed_hard_starts_without_manual_cleanup() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("hard-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let instance = format!("t-hardkill-{}", std::process::id());
    let pipeline = root().join("pipelines/default.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "30", "--instance", &instance, "--out"])
        .arg(dir.join("killed"))
        .arg(&pipeline)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pids = vec![child.id()];
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("reachline run: started ") {
            let pid = rest.rsplit("(pid ").next().unwrap().trim_end_matches(')');
            pids.push(pid.parse().unwrap_or_else(|_| panic!("a pid in {line:?}")));
        }
        if line.contains("stages ready") {
            break;
        }
    }
    std::thread::sleep(Duration::from_millis(1500));
    // The launcher and every stage at once, as a power cut or an OOM kill of the group would.
    for pid in &pids {
        let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    }
    let _ = child.wait();
    std::thread::sleep(Duration::from_millis(200));
    let left = reachline_wire::service::instance_files(&instance).unwrap();
    assert!(!left.is_empty(), "a hard kill leaves iceoryx2 files behind (else this test shows nothing)");

    let out = dir.join("again");
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", "30", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(&pipeline)
        .output()
        .unwrap();
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).unwrap();
    assert!(o.status.success(), "the second run: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    println!(
        "{} stale files removed at the start; {} targets published",
        s["stale_files_removed_at_start"], s["targets_published"]
    );
    assert!(s["stale_files_removed_at_start"].as_u64().unwrap() > 0, "{s:#}");
    assert_eq!(s["frames_processed"], 30);
    assert!(s["targets_published"].as_u64().unwrap() > 0);
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]));
    assert!(reachline_wire::service::instance_files(&instance).unwrap().is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A launcher killed with SIGKILL leaves no stage running: each finds its heartbeat pipe
/// closed and stops as on SIGTERM, saying why in its log.
#[test]
fn stages_whose_launcher_was_killed_stop_on_their_own() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("orphans-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let instance = format!("t-orphans-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "60", "--instance", &instance, "--out"])
        .arg(&dir)
        .arg(root().join("pipelines/default.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stages: Vec<(String, u32)> = Vec::new();
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("reachline run: started ") {
            let (name, pid) = rest.split_once(" (pid ").unwrap_or_else(|| panic!("a stage and its pid in {line:?}"));
            stages.push((name.to_string(), pid.trim_end_matches(')').parse().unwrap()));
        }
        if line.contains("stages ready") {
            break;
        }
    }
    assert_eq!(stages.len(), 7, "the default pipeline's stages: {stages:?}");
    std::thread::sleep(Duration::from_millis(1500));
    child.kill().unwrap();
    child.wait().unwrap();

    // Alive: its /proc entry is there and not a zombie (once orphaned, init reaps it).
    let alive = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|s| s.rsplit(')').next().is_some_and(|rest| !rest.trim_start().starts_with('Z')))
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while stages.iter().any(|(_, pid)| alive(*pid)) && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(100));
    }
    let running: Vec<&(String, u32)> = stages.iter().filter(|(_, pid)| alive(*pid)).collect();
    for (_, pid) in &running {
        let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    }
    assert!(running.is_empty(), "still running 30 s after their launcher was killed: {running:?}");
    // Ingest stops first; a stage downstream may instead see its inputs end. Either way a stage
    // that was woken by its beat says so.
    let logs: Vec<String> = stages
        .iter()
        .map(|(name, _)| std::fs::read_to_string(dir.join("logs").join(format!("{name}.log"))).unwrap_or_default())
        .collect();
    let told = logs.iter().filter(|l| l.contains("the launcher is gone")).count();
    assert!(told >= 1, "no stage's log names the lost launcher:\n{}", logs.join("\n---\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
