//! A pipeline split across two hosts (feature `link`): `pipelines/two_hosts.toml` with ingest and
//! detect on `camera` and the rest on `arm`, each a `reachline run --host` of its own. On one
//! machine each host is its own iceoryx2 domain (its own file prefix and root), so nothing
//! crosses but what the link carries, over zenoh on 127.0.0.1 with scouting off.
//!
//! - Every message of every crossing boundary the camera host sends, frames included, reaches
//!   the arm host's recorder; the arm host publishes targets and ends when the camera's streams do.
//! - A camera host killed mid-run is counted as lost; the arm host keeps running, and when a
//!   camera host comes back the link resumes without restarting the arm host.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use support::{repo, scratch};

/// One split pipeline at a time: each runs seven stage processes on two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).unwrap().port()
}

/// `pipelines/two_hosts.toml` in `dir`: config paths absolute, both hosts on free ports.
fn pipeline_in(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("pipelines/two_hosts.toml")).unwrap();
    for shipped in ["tcp/127.0.0.1:7447", "tcp/127.0.0.1:7448"] {
        assert!(text.contains(shipped), "{shipped} in pipelines/two_hosts.toml");
    }
    let text = text
        .replace("tcp/127.0.0.1:7447", &format!("tcp/127.0.0.1:{}", free_port()))
        .replace("tcp/127.0.0.1:7448", &format!("tcp/127.0.0.1:{}", free_port()))
        .replace("\"../config", &format!("\"{}/config", repo().display()));
    let path = dir.join("two_hosts.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `reachline run PIPELINE --host HOST`, its log in `<out>.log`.
fn start(pipeline: &Path, instance: &str, host: &str, out: &Path, extra: &[&str]) -> support::Running {
    let log = std::fs::File::create(out.with_extension("log")).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--host", host, "--instance", instance, "--out"])
        .arg(out)
        .args(extra)
        .arg(pipeline)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("start reachline run --host");
    support::Running(child)
}

/// Waits for `run` to end (a watchdog of `limit`, not a timing check) and returns its summary.
fn finish(run: &mut support::Running, out: &Path, limit: Duration) -> Value {
    let start = Instant::now();
    let status = loop {
        if let Some(s) = run.0.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < limit, "{} did not end within {limit:?}", out.display());
        std::thread::sleep(Duration::from_millis(100));
    };
    let log = std::fs::read_to_string(out.with_extension("log")).unwrap_or_default();
    assert!(status.success(), "{}: {status}\n{log}", out.display());
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn count(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("a count, not {v}"))
}

/// The processes whose parent is `pid` (the launcher's stages, each in its own process group).
fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else { continue };
        // pid (comm) state ppid ...: comm may hold spaces, so read after its closing parenthesis.
        let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
        if ppid == Some(pid) {
            out.push(child);
        }
    }
    out
}

#[test]
fn every_crossing_message_reaches_the_other_host_and_targets_come_out_there() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("two-hosts/split");
    let pipeline = pipeline_in(&dir);
    let instance = format!("t-hosts-{}", std::process::id());
    let (arm_out, camera_out) = (dir.join("arm"), dir.join("camera"));
    let mut arm = start(&pipeline, &instance, "arm", &arm_out, &[]);
    let mut camera = start(&pipeline, &instance, "camera", &camera_out, &["--frames", "90"]);
    let camera = finish(&mut camera, &camera_out, Duration::from_secs(180));
    let arm = finish(&mut arm, &arm_out, Duration::from_secs(60));

    assert_eq!(count(&camera["frames_captured"]), 90);
    assert_eq!(camera["host"]["arriving"], serde_json::json!([]));
    let crossing = ["frames", "depth", "state", "detections", "truth"];
    assert_eq!(arm["host"]["crossing"], serde_json::json!(crossing));
    assert_eq!(arm["host"]["arriving"], serde_json::json!(crossing));
    for b in crossing {
        let sent = count(&camera["boundaries"][b]["sent"]);
        let at_arm = &arm["boundaries"][b];
        assert_eq!(count(&at_arm["sent"]), 0, "{b}: nothing on the arm host publishes it");
        let recorded = &at_arm["consumers"]["record"];
        assert!(sent > 0, "{b}: the camera host sent some");
        assert_eq!(count(&recorded["received"]), sent, "{b}: every message the camera host sent crossed");
        assert_eq!(count(&recorded["lost"]), 0, "{b}");
    }
    assert!(count(&arm["recording"]["recorded"]["frames"]) > 0, "frames crossed and were recorded");
    assert!(count(&arm["targets_published"]) > 0, "targets came out on the arm host");
    assert_eq!(count(&arm["frames_processed"]), count(&arm["boundaries"]["points"]["sent"]));
    // The camera host ended its run: never counted lost (the arm host may end first, on the end
    // of the streams, before it hears the camera host say so).
    assert_eq!(count(&arm["host"]["peers_lost"]), 0, "{}", arm["host"]);
    assert!(count(&arm["host"]["peers_ended"]) <= 1, "{}", arm["host"]);
    assert!(count(&arm["host"]["link_cycles"]) > 0);
    // Both hosts are this machine, so the true offset is 0: the measured one is within its bound.
    assert_eq!(arm["host"]["clock_reference"], "camera");
    let (offset, round_trip) =
        (arm["host"]["clock_offset_ns"].as_i64().unwrap(), arm["host"]["clock_round_trip_ns"].as_i64().unwrap());
    assert!(offset.abs() <= round_trip / 2, "offset {offset} ns, round trip {round_trip} ns");
    assert!(camera["host"]["clock_offset_ns"].is_null(), "the camera host's clock is the reference");
    for s in [&arm, &camera] {
        assert_eq!(s["ok"], true);
        assert_eq!(s["shm_leftovers"], serde_json::json!([]), "each host cleans up its own domain");
    }
}

#[test]
fn a_host_that_disappears_is_counted_and_the_link_resumes_when_it_is_back() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("two-hosts/disappears");
    let pipeline = pipeline_in(&dir);
    let instance = format!("t-hosts-gone-{}", std::process::id());
    let arm_out = dir.join("arm");
    let mut arm = start(&pipeline, &instance, "arm", &arm_out, &[]);

    // A first camera host, killed (launcher and stages, SIGKILL) once frames have crossed.
    let first_out = dir.join("camera-1");
    let mut first = start(&pipeline, &instance, "camera", &first_out, &["--frames", "100000"]);
    let started = Instant::now();
    while !std::fs::read_to_string(first_out.with_extension("log")).unwrap_or_default().contains("stages ready") {
        assert!(started.elapsed() < Duration::from_secs(120), "the first camera host never got ready");
        assert!(first.0.try_wait().unwrap().is_none(), "the first camera host ended early");
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(3));
    let stages = children(first.0.id());
    assert!(!stages.is_empty(), "the camera launcher's stages");
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    for pid in stages {
        let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    }
    std::thread::sleep(Duration::from_secs(3));
    assert!(arm.0.try_wait().unwrap().is_none(), "the arm host keeps running without its camera");

    // A second camera host: the arm host takes its frames and ends with its streams.
    let second_out = dir.join("camera-2");
    let mut second = start(&pipeline, &instance, "camera", &second_out, &["--frames", "60"]);
    let second = finish(&mut second, &second_out, Duration::from_secs(180));
    let arm = finish(&mut arm, &arm_out, Duration::from_secs(60));

    let host = &arm["host"];
    assert_eq!(count(&host["peers_lost"]), 1, "the killed camera host: {host}");
    assert_eq!(count(&host["peers_resumed"]), 1, "the camera host that came back: {host}");
    assert!(count(&host["peers_ended"]) <= 1, "the second camera host ended its run: {host}");
    // The second camera host's every frame crossed, after the first one's.
    let sent = count(&second["boundaries"]["frames"]["sent"]);
    assert_eq!(sent, 60);
    let received = count(&arm["boundaries"]["frames"]["consumers"]["record"]["received"]);
    assert!(received > sent, "frames from both camera hosts reached the arm host: {received} of {sent} and more");
    assert!(count(&arm["targets_published"]) > 0);
    // Its frame numbers start over; its captures are new, so none is refused as a copy.
    assert!(arm["rejected"].get("duplicate").is_none(), "{}", arm["rejected"]);
    assert_eq!(arm["shm_leftovers"], serde_json::json!([]));
}
