//! The live view (feature `live`): `pipelines/live.toml`'s recorder serves its channels over the
//! Foxglove WebSocket protocol, and a client that is not ours (`tools/python/foxglove_live.py`,
//! the PyPI `websockets` package speaking `foxglove.sdk.v1`, decoding with Foxglove's published
//! protobuf classes) subscribes to the targets and the camera while the real stage processes run.
//!
//! - What the client decodes is what the summary says the live view sent, channel by channel,
//!   and each target it got is in the recording, in the same order.
//! - A client that never reads and one that keeps reconnecting do not hold the recorder back:
//!   every target is still recorded, nothing is lost from its queues, and the run ends as usual.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use support::{repo, scratch, show, venv_python};

/// One pipeline at a time: two would share the two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `pipelines/live.toml` in `dir`, every path absolute and the live view on a free port.
fn pipeline_in(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let config = repo().join("config");
    let absolute = |text: &str| text.replace("\"../", &format!("\"{}/", config.display()));
    let record = std::fs::read_to_string(config.join("stages/record_live.toml")).unwrap();
    assert!(record.contains("bind = \"127.0.0.1:8765\""), "config/stages/record_live.toml binds 8765");
    let record = record.replace("bind = \"127.0.0.1:8765\"", "bind = \"127.0.0.1:0\"");
    std::fs::write(dir.join("record_live.toml"), absolute(&record)).unwrap();
    let pipeline = std::fs::read_to_string(repo().join("pipelines/live.toml")).unwrap();
    let from = "\"../config/stages/record_live.toml\"";
    assert!(pipeline.contains(from), "{from} in pipelines/live.toml");
    let pipeline = pipeline
        .replace(from, &format!("{:?}", dir.join("record_live.toml").display().to_string()))
        .replace("\"../config", &format!("\"{}", config.display()));
    let path = dir.join("live.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

/// Starts `reachline run` of the live pipeline; returns it and its run directory.
fn start(name: &str, frames: u64) -> (support::Running, PathBuf) {
    let dir = scratch(&format!("live-view/{name}"));
    let pipeline = pipeline_in(&dir);
    let out = dir.join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance"])
        .arg(format!("t-live-{name}-{}", std::process::id()))
        .arg("--out")
        .arg(&out)
        .arg(&pipeline)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start reachline run");
    (support::Running(run), out)
}

/// The live view's URL, from the `live.json` the recorder writes once its server listens.
fn live_url(run: &mut support::Running, out: &Path) -> String {
    let file = out.join("live.json");
    let start = Instant::now();
    while !file.is_file() {
        assert!(run.0.try_wait().unwrap().is_none(), "the run ended before the live view started");
        assert!(start.elapsed() < Duration::from_secs(60), "no {} after a minute", file.display());
        std::thread::sleep(Duration::from_millis(20));
    }
    // Written in one call, but read it until it parses in case we caught it mid-write.
    loop {
        if let Ok(v) = serde_json::from_str::<Value>(&std::fs::read_to_string(&file).unwrap()) {
            let url = v["url"].as_str().expect("live.json has a url").to_string();
            assert!(url.starts_with("ws://127.0.0.1:") && !url.ends_with(":0"), "{url}");
            return url;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for the run (two minutes at most) and returns its summary.
fn finish(mut run: support::Running, out: &Path) -> Value {
    let start = Instant::now();
    while run.0.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(120), "reachline run hung for two minutes");
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut log = String::new();
    std::io::Read::read_to_string(run.0.stderr.as_mut().unwrap(), &mut log).unwrap();
    let status = run.0.wait().unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| panic!("no summary ({e}):\n{log}"));
    assert!(status.success(), "reachline run: {status}\n{log}");
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["ok"], true, "{log}");
    summary
}

fn client(python: &Path, url: &str, args: &[&str]) -> Child {
    Command::new(python)
        .arg(repo().join("tools/python/foxglove_live.py"))
        .arg(url)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start foxglove_live.py")
}

fn output(child: Child) -> Output {
    child.wait_with_output().expect("foxglove_live.py ends")
}

fn n(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

#[test]
fn a_foxglove_client_decodes_the_targets_and_the_camera_the_summary_says_were_sent() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = venv_python("venv-live", "requirements-live.txt");
    let (mut run, out) = start("read", 150);
    let url = live_url(&mut run, &out);
    let reader = client(&python, &url, &["--topics", "targets", "frames", "camera_info"]);
    let summary = finish(run, &out);
    let o = output(reader);
    assert!(o.status.success(), "{}", show(&o));
    let got: Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", show(&o)));

    let instance = summary["instance"].as_str().unwrap();
    let topic = |b: &str| format!("reachline/{instance}/{b}");
    let live = &summary["recording"]["live"];
    for b in ["targets", "frames", "camera_info"] {
        let decoded = n(&got["counts"][topic(b)]);
        assert_eq!(decoded, n(&live[b]), "{b}: decoded by the client, sent by the live view\n{got}\n{live}");
        assert!(decoded > 0, "{b}: nothing arrived");
    }
    // The camera at the live view's size (config/stages/record_live.toml: downscale = 2), the
    // recording at the camera's.
    assert_eq!(got["images"][topic("frames")], serde_json::json!([[320, 240, "rgb8"]]), "{got}");
    // The live view sends only what it records, once a client is subscribed.
    let published = n(&summary["targets_published"]);
    assert!(n(&live["targets"]) <= published && n(&live["frames"]) <= n(&summary["recording"]["recorded"]["frames"]));

    // Each target the client decoded is a recorded one, in the order it was recorded.
    let recording = reachline_record::read(out.join("recording.mcap")).expect("the recording reads");
    let recorded: Vec<(u64, u64)> = recording
        .messages_on(&topic("targets"))
        .map(|m| {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            (n(&v["seq"]), n(&v["detection_index"]))
        })
        .collect();
    let decoded: Vec<(u64, u64)> = got["targets"].as_array().unwrap().iter().map(|t| (n(&t[0]), n(&t[1]))).collect();
    assert_eq!(recorded.len() as u64, published);
    assert_eq!(&recorded[recorded.len() - decoded.len()..], &decoded[..], "the live targets are the recording's last");
}

#[test]
fn a_client_that_never_reads_and_one_that_keeps_reconnecting_do_not_hold_the_recorder_back() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = venv_python("venv-live", "requirements-live.txt");
    let (mut run, out) = start("stall", 150);
    let url = live_url(&mut run, &out);
    let mut stalled = client(&python, &url, &["--mode", "stall"]);
    let churn = client(&python, &url, &["--mode", "churn"]);
    let summary = finish(run, &out);
    // The stalled client never read, so it is still there; it is stopped now.
    assert!(stalled.try_wait().unwrap().is_none(), "the stalled client ended: {}", show(&output(stalled)));
    stalled.kill().unwrap();
    let _ = stalled.wait();
    let o = output(churn);
    assert!(o.status.success(), "{}", show(&o));
    let churned: Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", show(&o)));
    assert!(n(&churned["connections"]) >= 10, "{churned}");

    // The recorder kept up: every target, nothing lost from any queue it reads.
    let rec = &summary["recording"];
    assert_eq!(rec["recorded"]["targets"], summary["targets_published"], "{rec:#}");
    for (boundary, lost) in rec["lost"].as_object().unwrap() {
        // Refine's first extrinsic goes out before the recorder subscribes (tests/recording.rs).
        let allowed = if boundary == "extrinsic" { 1 } else { 0 };
        assert!(n(lost) <= allowed, "{boundary}: {rec:#}");
    }
    // And the live view did send: the stalled client was subscribed to everything from the start.
    assert!(n(&rec["live"]["targets"]) > 0 && n(&rec["live"]["frames"]) > 0, "{rec:#}");
}
