//! Overload: a camera thirty times faster than the pipeline was built for. A 90-frame run of the
//! default pipeline is recorded with every RGB-D frame, then replayed at 33.3 times its pace
//! (`reachline replay --speed 33.3`: frames at 1 kHz, robot state at 6.7 kHz) through the real
//! stage processes, with this test subscribed to the targets as a controller.
//!
//! The queues must stay bounded and keep the newest: the recorder, which wakes every 50 ms and
//! compresses 1.5 MB per frame, has to lose frames rather than queue them, and detect skips the
//! frames a newer one superseded. Every loss is counted per boundary in `summary.json`, and the
//! counts agree with what each stage says it did. Nothing a controller receives is stale,
//! unreachable, non-finite or duplicated.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use reachline_stages::Ports;
use reachline_stages::ports::Wake;

use reachline_wire::service::{DETECTIONS, FRAMES, TARGETS};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn n(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// The default pipeline, its recorder keeping every RGB-D frame.
fn recording_every_frame(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let config = root().join("config");
    let record = std::fs::read_to_string(config.join("stages/record.toml"))
        .unwrap()
        .replace("frames_every = 10", "frames_every = 1")
        .replace("\"../cameras", &format!("\"{}", config.join("cameras").display()));
    assert!(record.contains("frames_every = 1\n") || record.contains("frames_every = 1 "), "{record}");
    std::fs::write(dir.join("record.toml"), record).unwrap();
    let pipeline = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config/stages/record.toml\"", &format!("\"{}\"", dir.join("record.toml").display()))
        .replace("\"../config", &format!("\"{}", config.display()));
    assert!(pipeline.contains(&dir.join("record.toml").display().to_string()));
    let path = dir.join("every_frame.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

/// What a controller received on `instance`'s targets until publish ended the stream:
/// `(seq, detection_index, verdict code, p_WT, age at receipt in ns)`.
type Received = Vec<(u64, u32, u32, [f64; 3], i64)>;

fn controller(instance: String, joined: mpsc::Sender<()>) -> std::thread::JoinHandle<Received> {
    std::thread::spawn(move || {
        let ports = Ports::new(&instance, "controller").expect("the controller joins the replay's instance");
        let targets = ports.input(&TARGETS).unwrap();
        joined.send(()).unwrap();
        let mut got = Vec::new();
        let give_up = std::time::Instant::now() + Duration::from_secs(120);
        while std::time::Instant::now() < give_up {
            targets.take_events().unwrap();
            while let Some(sample) = targets.receive().unwrap() {
                let t = sample.payload();
                let age = reachline_wire::monotonic_ns() - t.header.capture_ns;
                got.push((t.header.seq, t.detection_index, t.verdict, t.p_WT, age));
            }
            if targets.ended() {
                break;
            }
            std::thread::sleep(Duration::from_micros(500));
        }
        got
    })
}

#[test]
fn a_camera_at_1_khz_loses_the_oldest_frames_counts_every_loss_and_publishes_nothing_stale() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("overload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (run, replay) = (dir.join("run"), dir.join("replay"));
    let instance = format!("t-overload-{}", std::process::id());
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", "90", "--instance", &instance, "--out"])
        .arg(&run)
        .arg(recording_every_frame(&dir))
        .status()
        .unwrap();
    assert!(status.success(), "reachline run: {status}");
    let recorded = json(&run.join("summary.json"));
    let recorded_frames = n(&recorded["recording"]["recorded"][FRAMES.name()]);
    assert!(recorded_frames >= 80, "the recorder kept up at 30 Hz: {:#}", recorded["recording"]);

    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("replay")
        .arg(&run)
        .args(["--speed", "33.3", "--out"])
        .arg(&replay)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut log = Vec::new();
    for line in lines.by_ref() {
        let line = line.unwrap();
        log.push(line.clone());
        if line.contains("stages ready") {
            break;
        }
    }
    // Ingest starts its first frame 200 ms after every stage is ready: time for a controller.
    let (joined, has_joined) = mpsc::channel();
    let controller = controller(format!("{instance}-replay"), joined);
    has_joined.recv_timeout(Duration::from_secs(10)).expect("controller joined");
    let stderr = std::thread::spawn(move || lines.map_while(Result::ok).collect::<Vec<_>>());
    let out = child.wait_with_output().unwrap();
    log.extend(stderr.join().unwrap());
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "reachline replay: {}\n{stdout}\n{}", out.status, log.join("\n"));
    let received = controller.join().unwrap();
    println!("{stdout}");

    let s = json(&replay.join("summary.json"));
    let b = &s["boundaries"];
    println!("boundaries: {b:#}");
    for (stage, exit) in s["stage_exits"].as_object().unwrap() {
        assert_eq!(exit["code"], 0, "{stage}: {exit:#}");
        assert_eq!(exit["restarts"], Value::Array(vec![]), "{stage} was restarted under load");
    }
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]));
    assert_eq!(n(&s["frames_captured"]), recorded_frames, "the camera delivered every recorded frame");
    assert_eq!(n(&b[FRAMES.name()]["sent"]), recorded_frames);

    // Bounded queues: 50 ms between the recorder's wake-ups is 50 frames at 1 kHz, and its
    // frame queue holds 4. It loses the oldest, and every loss is counted.
    let to_record = &b[FRAMES.name()]["consumers"]["record"];
    assert!(n(&to_record["lost"]) > recorded_frames / 2, "the recorder queued frames instead: {to_record:#}");
    let rec = &s["recording"];
    // Either count can be absent: behind the camera, every RGB frame the recorder got may be
    // one whose depth it lost (it keeps RGB only beside its depth).
    let count = |group: &str| rec[group][FRAMES.name()].as_u64().unwrap_or(0);
    let seen = count("recorded") + count("subsampled");
    assert_eq!(seen, n(&to_record["received"]), "the recorder wrote what its port received: {rec:#}");

    // Detect works on the newest frame queued and skips the rest; what it received is what it
    // processed, refused or superseded, and what it sent is what it processed.
    let detect = &s["stages"]["detect"];
    let to_detect = &b[FRAMES.name()]["consumers"]["detect"];
    let refused: u64 = detect["labelled"]["rejected_frames"].as_object().into_iter().flatten().map(|(_, v)| n(v)).sum();
    let processed = n(&detect["counters"]["frames"]);
    assert_eq!(processed + refused + n(&to_detect["superseded"]), n(&to_detect["received"]), "{detect:#}");
    assert_eq!(n(&b[DETECTIONS.name()]["sent"]), processed);
    assert_eq!(n(&b[FRAMES.name()]["sent"]), n(&to_detect["received"]) + n(&to_detect["lost"]));
    let skipped = n(&to_detect["superseded"]) + n(&to_detect["lost"]);
    println!("detect: {processed} of {recorded_frames} frames processed, {skipped} skipped for newer ones");
    assert!(n(&s["frames_processed"]) > 0 && n(&s["targets_published"]) > 0, "{s:#}");
    // The launcher's summary line names the drops.
    assert!(stdout.contains("dropped (newest kept): ") && stdout.contains("frames->record"), "{stdout}");

    // What the controller received: every target the publisher sent, once each, reachable,
    // finite, and younger than the latency budget when publish let it through.
    assert_eq!(received.len() as u64, n(&s["targets_published"]), "the controller missed targets");
    assert_eq!(n(&b[TARGETS.name()]["sent"]), received.len() as u64);
    let unique: BTreeSet<(u64, u32)> = received.iter().map(|r| (r.0, r.1)).collect();
    assert_eq!(unique.len(), received.len(), "a target was published twice");
    let budget_ns = (s["latency_budget_ms"].as_f64().unwrap() * 1e6) as i64;
    let e2e_max_us = s["latency_us"]["e2e"]["max"].as_f64().unwrap();
    assert!(e2e_max_us * 1e3 <= budget_ns as f64, "publish let a stale target through: {e2e_max_us} us");
    for (seq, index, verdict, p, age) in &received {
        assert_eq!(*verdict, 1, "frame {seq} detection {index}: verdict {verdict} reached a controller");
        assert!(p.iter().all(|x| x.is_finite()), "frame {seq}: {p:?}");
        assert!(*age > 0, "frame {seq}: received before it was captured");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
