//! A detector outside the pipeline, as docs/detectors.md defines it, against the real stage
//! processes of `pipelines/external_detector.toml` (no detect stage; `detections` open to
//! outside producers).
//!
//! - The Python example (`tools/python/colour_detector.py`, on the PyPI iceoryx2 binding and a
//!   NumPy view of each frame in shared memory) and the Rust example
//!   (`examples/external_detector.rs`, over the runtime's public API) each answer the frames:
//!   every verdict's trail carries the external hop, the producer ends its own stream, and the
//!   placed points are as accurate as the built-in detector's on the same world.
//! - A detector that dies, one too slow for the budget, and one that never joins do not stall
//!   the graph: the run ends cleanly, the launcher ends the stream for the absent producer, the
//!   frames it missed are counted, and late answers are refused as stale.

mod support;

#[allow(dead_code)] // its `main`; the test calls `detect_until_end`
#[path = "../examples/external_detector.rs"]
mod example;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Each test runs pipelines: one at a time, so none starves another of the two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

const FRAMES: &str = "150";

/// Runs `pipeline` for [`FRAMES`] frames as `instance` and returns its summary, and its stderr
/// then stdout (the table).
fn run(pipeline: &str, instance: &str) -> (Value, String) {
    let out = support::scratch(&format!("external-detector/{instance}"));
    let child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", pipeline, "--frames", FRAMES, "--instance", instance, "--out"])
        .arg(&out)
        .current_dir(support::repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start reachline run");
    let mut run = support::Running(child);
    let start = Instant::now();
    while run.0.try_wait().expect("wait for reachline run").is_none() {
        assert!(start.elapsed() < Duration::from_secs(120), "reachline run {pipeline} hung for two minutes");
        std::thread::sleep(Duration::from_millis(50));
    }
    // A few dozen lines each: the pipes never fill while it runs.
    let mut log = String::new();
    std::io::Read::read_to_string(run.0.stderr.as_mut().unwrap(), &mut log).unwrap();
    std::io::Read::read_to_string(run.0.stdout.as_mut().unwrap(), &mut log).unwrap();
    let status = run.0.wait().unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| panic!("no summary ({e}):\n{log}"));
    let summary: Value = serde_json::from_str(&text).expect("summary.json is JSON");
    assert!(status.success(), "reachline run {pipeline} failed: {status}\n{log}");
    assert_eq!(summary["ok"], true, "{log}");
    (summary, log)
}

/// The Python example detector for `instance`, started before the pipeline (it waits for it).
fn python_detector(instance: &str, extra: &[&str]) -> Child {
    let python = support::venv_python("venv-iox2", "requirements.txt");
    Command::new(python)
        .arg(support::repo().join("tools/python/colour_detector.py"))
        .args(["--instance", instance, "--timeout", "60"])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start colour_detector.py")
}

fn finish(mut detector: Child) -> (std::process::ExitStatus, String) {
    let start = Instant::now();
    while detector.try_wait().expect("wait for the detector").is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            let _ = detector.kill();
            panic!("the detector did not leave within 30 s of the run's end");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut log = String::new();
    std::io::Read::read_to_string(detector.stderr.as_mut().unwrap(), &mut log).unwrap();
    (detector.wait().unwrap(), log)
}

fn outside(summary: &Value) -> &Value {
    let o = &summary["outside_producers"]["detections"];
    assert!(o.is_object(), "the summary reports the outside detector: {:#}", summary["outside_producers"]);
    o
}

fn mm(summary: &Value, q: &str) -> f64 {
    summary["accuracy"]["world_error_m"][q].as_f64().unwrap_or_else(|| panic!("no {q} error")) * 1e3
}

/// Checks a run answered by an outside detector: every verdict passed it, it ended its own
/// stream, and its points are as accurate as the built-in detector's.
fn assert_answered_like_built_in(who: &str, summary: &Value, built_in: &Value) {
    let stages = &summary["latency_us"]["stages"];
    let (external, reach) = (stages["external"]["n"].as_u64().unwrap_or(0), stages["reach"]["n"].as_u64().unwrap_or(0));
    assert!(
        reach > 0 && external == reach,
        "{who}: every verdict's trail has the external hop ({external} of {reach})"
    );
    assert!(summary["targets_published"].as_u64().unwrap() > 0, "{who}: no target published");
    let o = outside(summary);
    assert_eq!(o["ended_by"], "producer", "{who}: {o}");
    assert_eq!(o["publishers_seen"], 1, "{who}: {o}");
    assert!(o["received"].as_u64().unwrap() > 0, "{who}: {o}");
    let (p50, p95) = (mm(summary, "p50"), mm(summary, "p95"));
    let (b50, b95) = (mm(built_in, "p50"), mm(built_in, "p95"));
    eprintln!(
        "{who}: world error p50 {p50:.2} mm p95 {p95:.2} mm (built-in {b50:.2} / {b95:.2}); its hop's work p50 {:.0} us, \
         transit p50 {:.0} us",
        stages["external"]["p50"].as_f64().unwrap_or(f64::NAN),
        summary["latency_us"]["hops"]["external"]["p50"].as_f64().unwrap_or(f64::NAN)
    );
    assert!((p50 - b50).abs() <= 0.25f64.max(0.3 * b50), "{who}: p50 {p50:.2} mm against the built-in {b50:.2} mm");
    assert!(p95 <= 1.5 * b95 + 0.5, "{who}: p95 {p95:.2} mm against the built-in {b95:.2} mm");
}

#[test]
fn the_python_and_rust_examples_answer_every_frame_as_accurately_as_the_built_in_detector() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let pid = std::process::id();
    let (built_in, _) = run("pipelines/default.toml", &format!("t-ext-builtin-{pid}"));

    let instance = format!("t-ext-py-{pid}");
    let detector = python_detector(&instance, &[]);
    let (summary, log) = run("pipelines/external_detector.toml", &instance);
    let (status, said) = finish(detector);
    assert!(status.success() && said.contains("end of stream"), "colour_detector.py: {status}\n{said}\n{log}");
    assert!(log.contains("detections from outside:"), "the run's table reports the detector:\n{log}");
    assert_answered_like_built_in("python", &summary, &built_in);

    let instance = format!("t-ext-rs-{pid}");
    let config = support::repo().join("config/detectors/colour_blobs.toml");
    let joined = instance.clone();
    let detector = std::thread::spawn(move || example::detect_until_end(&joined, "rust_detector", &config));
    let (summary, _) = run("pipelines/external_detector.toml", &instance);
    let answered = detector.join().expect("the Rust detector panicked").expect("the Rust detector failed");
    assert!(answered.frames > 0 && answered.refused == 0, "{answered:?}");
    assert_eq!(outside(&summary)["received"].as_u64(), Some(answered.frames), "every answer arrived");
    assert_answered_like_built_in("rust", &summary, &built_in);
}

#[test]
fn a_detector_that_dies_does_not_stall_the_graph_and_the_run_reports_its_absence() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let instance = format!("t-ext-dead-{}", std::process::id());
    let detector = python_detector(&instance, &["--die-after", "20"]);
    let (summary, log) = run("pipelines/external_detector.toml", &instance);
    let (status, said) = finish(detector);
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(status.signal(), Some(9), "the detector killed itself: {said}");
    let o = outside(&summary);
    assert_eq!(o["ended_by"], "launcher", "{o}");
    assert_eq!(o["received"], 20, "{o}");
    let captured = summary["frames_captured"].as_u64().unwrap();
    assert_eq!(o["unanswered"].as_u64(), Some(captured - 20), "{o}");
    assert!(o["longest_silence_s"].as_f64().unwrap() >= 2.0, "{o}");
    // Every stage left on the end of stream, none on the launcher's SIGTERM after its drain timeout.
    for (name, exit) in summary["stage_exits"].as_object().unwrap() {
        assert!(exit["code"] == 0 && exit["signal"].is_null(), "{name}: {exit}\n{log}");
    }
    assert!(log.contains("stream ended by launcher"), "{log}");
}

#[test]
fn a_detector_too_slow_for_the_budget_has_its_answers_refused_as_stale() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let instance = format!("t-ext-slow-{}", std::process::id());
    // 70 ms a frame behind a 30 Hz camera: every answer is past the 20 ms budget, and the
    // detector can take at most every other frame (30 ms only just kept up in a loaded CI).
    let detector = python_detector(&instance, &["--delay-ms", "70"]);
    let (summary, _) = run("pipelines/external_detector.toml", &instance);
    let (status, said) = finish(detector);
    assert!(status.success(), "{said}");
    let stale = summary["rejected"]["stale"].as_u64().unwrap_or(0);
    assert!(stale > 0, "{:#}", summary["rejected"]);
    assert_eq!(summary["targets_published"], 0, "no late answer reaches a controller");
    let o = outside(&summary);
    assert_eq!(o["ended_by"], "producer", "{o}");
    // Newest first: behind the camera it skips frames rather than queueing them.
    assert!(o["unanswered"].as_u64().unwrap() > 0, "{o}");
}

#[test]
fn a_detector_that_never_joins_leaves_every_frame_unanswered_and_the_run_still_ends() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (summary, log) = run("pipelines/external_detector.toml", &format!("t-ext-none-{}", std::process::id()));
    let o = outside(&summary);
    assert!(o["first_heard_s"].is_null() && o["received"] == 0, "{o}");
    assert_eq!(o["ended_by"], "launcher", "{o}");
    assert_eq!(o["unanswered"], summary["frames_captured"], "{o}");
    assert_eq!(summary["targets_published"], 0);
    assert!(log.contains("detections from outside: nobody joined"), "{log}");
}
