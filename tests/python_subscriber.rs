//! A controller in another language can subscribe to a running pipeline's targets.
//!
//! The wire format is meant for readers outside this workspace (`docs/wire_layout.md`, generated from
//! the code, has the layout tables for C, C++ and Python), so this test holds the repository to it with a reader
//! that shares no code with the Rust side: `tools/python/print_targets.py`, on the iceoryx2
//! Python binding pinned in `tools/python/requirements.txt`. It opens `reachline/<instance>/targets`
//! under the instance's file prefix with a ctypes `reachline.Target.v3`, so a change of layout,
//! type name, QoS, prefix or event ids that breaks outside subscribers fails here. The venv lives
//! under `CARGO_TARGET_TMPDIR` and is reused; pip needs PyPI (or a pip cache) the first time, and
//! a failed install fails the test rather than skipping it.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use reachline_stages::metric::Counter;
use reachline_wire::service::{TARGETS, VERDICTS};
use serde_json::Value;

/// Each test runs a pipeline: one at a time, so none starves another of the two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn show(o: &Output) -> String {
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    format!("{}\nstdout:\n{stdout}\nstderr:\n{stderr}", o.status)
}

/// Stops the pipeline (SIGTERM: the launcher drains and reaps its stages) if a check fails first.
struct Pipeline(Child);

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            let _ = Command::new("kill").arg("-TERM").arg(self.0.id().to_string()).status();
            let _ = self.0.wait();
        }
    }
}

#[test]
fn a_python_subscriber_receives_reachable_targets_with_their_latency_trail() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = support::venv_python("venv-iox2", "requirements.txt");
    let instance = format!("t-py-{}", std::process::id());
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-subscriber").join(&instance);
    let _ = std::fs::remove_dir_all(&out);
    let mut pipeline = Pipeline(
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "pipelines/default.toml", "--frames", "240", "--instance", &instance, "--quiet", "--out"])
            .arg(&out)
            .current_dir(root())
            .stdin(Stdio::null())
            .spawn()
            .expect("start reachline run"),
    );
    // The script waits for the service to appear, so it may start before the stages are up.
    let script = Command::new(&python)
        .arg(root().join("tools/python/print_targets.py"))
        .args(["--json", "--count", "3", "--timeout", "30", "--instance", &instance])
        .output()
        .expect("run print_targets.py");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = pipeline.0.try_wait().expect("wait for reachline run") {
            break status;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "reachline run hung for two minutes");
        std::thread::sleep(Duration::from_millis(50));
    };
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
    // On a loaded machine the renderer falls behind 30 Hz and most targets go `stale`: the summary says.
    let counts: Value = serde_json::from_str(&summary).unwrap_or_default();
    let (published, rejected) = (&counts["targets_published"], &counts["rejected"]);
    let why = format!("{}\npipeline: {published} targets published, rejected {rejected}", show(&script));
    assert!(script.status.success(), "print_targets.py failed: {why}");
    assert!(status.success(), "reachline run failed: {status}\n{summary}");

    let text = String::from_utf8_lossy(&script.stdout);
    let targets: Vec<Value> =
        text.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}"))).collect();
    assert_eq!(targets.len(), 3, "{why}");
    let mut previous_seq = 0;
    for t in &targets {
        assert_eq!(t["verdict"], "reachable", "{t}");
        let seq = t["seq"].as_u64().expect("seq");
        assert!(seq >= previous_seq, "seq went back from {previous_seq} to {seq}");
        previous_seq = seq;
        let p_wt = t["p_WT"].as_array().expect("p_WT");
        assert!(p_wt.len() == 3 && p_wt.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)), "{t}");
        let trail = t["trail"].as_array().expect("trail");
        let stages: Vec<u64> = trail.iter().map(|h| h["stage"].as_u64().expect("stage")).collect();
        assert_eq!(stages.first(), Some(&1), "the trail starts at ingest: {t}");
        assert!(stages.contains(&6), "the trail holds the publish hop: {t}");
    }
}

/// A second process tries to publish verdicts into a running pipeline, as an outside user would
/// with the PyPI `iceoryx2` package and only the documented layouts: the default pipeline does
/// not open `verdicts` to outside producers, so its one publisher (reach) is all it allows.
#[test]
fn an_outside_process_cannot_publish_on_a_boundary_the_pipeline_keeps_closed() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    use std::io::{BufRead, BufReader};

    let python = support::venv_python("venv-iox2", "requirements.txt");
    let instance = format!("t-pyforge-{}", std::process::id());
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-forger").join(&instance);
    let _ = std::fs::remove_dir_all(&out);
    let mut pipeline = Pipeline(
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "pipelines/default.toml", "--duration", "4s", "--instance", &instance, "--out"])
            .arg(&out)
            .current_dir(root())
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start reachline run"),
    );
    // Once every stage is ready, reach's publisher exists: the one slot is taken.
    let mut lines = BufReader::new(pipeline.0.stderr.take().unwrap()).lines();
    assert!(lines.any(|l| l.is_ok_and(|l| l.contains("stages ready"))), "the pipeline never got ready");
    let attempt = |boundary: &str| {
        let o = Command::new(&python)
            .arg(root().join("tools/python/try_publish.py"))
            .args(["--instance", &instance, "--boundary", boundary])
            .output()
            .expect("run try_publish.py");
        assert!(o.status.success(), "try_publish.py on {boundary}: {}", show(&o));
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    };
    for boundary in [VERDICTS.name(), TARGETS.name()] {
        let said = attempt(boundary);
        assert!(said.starts_with("refused:") && said.contains("ExceedsMaxSupportedPublishers"), "{boundary}: {said}");
    }
    lines.for_each(drop); // the rest of its stderr, so the launcher never blocks on the pipe
    let status = pipeline.0.wait().unwrap();
    assert!(status.success(), "the pipeline ran on undisturbed: {status}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["boundaries"][VERDICTS.name()]["open_to_outside"], false, "{:#}", s["boundaries"][VERDICTS.name()]);
    assert_eq!(s["boundaries"][VERDICTS.name()]["publishers_seen"], 1, "{:#}", s["boundaries"][VERDICTS.name()]);
}

/// The same outside process on a pipeline that opens `verdicts` to outside producers: its
/// publisher is accepted, and the three forged verdicts it sends (5 s ahead, 50 m away, a trail
/// that goes backwards; `try_publish.py --forge`) are refused, each under its label, none is
/// published and none enters the latency histograms.
#[test]
fn forged_verdicts_from_an_outside_process_on_an_open_boundary_are_refused_under_their_labels() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    use std::io::{BufRead, BufReader};

    let python = support::venv_python("venv-iox2", "requirements.txt");
    let instance = format!("t-pyopen-{}", std::process::id());
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-open").join(&instance);
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let text = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", root().join("config").display()))
        .replace("frames = 300", "frames = 300\nexternal_inputs = [\"verdicts\"]");
    let file = out.join("open.toml");
    std::fs::write(&file, text).unwrap();
    let mut pipeline = Pipeline(
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "--duration", "4s", "--instance", &instance, "--out"])
            .arg(&out)
            .arg(&file)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start reachline run"),
    );
    let mut lines = BufReader::new(pipeline.0.stderr.take().unwrap()).lines();
    assert!(lines.any(|l| l.is_ok_and(|l| l.contains("stages ready"))), "the pipeline never got ready");
    let o = Command::new(&python)
        .arg(root().join("tools/python/try_publish.py"))
        .args(["--instance", &instance, "--boundary", VERDICTS.name(), "--forge"])
        .output()
        .expect("run try_publish.py");
    assert!(o.status.success(), "try_publish.py --forge: {}", show(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.starts_with("accepted; sent 3 forged verdicts"), "{said}");
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let mut table = String::new();
    std::io::Read::read_to_string(&mut pipeline.0.stdout.take().unwrap(), &mut table).unwrap();
    let status = pipeline.0.wait().unwrap();
    assert!(status.success(), "{status}\n{}", rest.join("\n"));
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rejected = &s["rejected"];
    assert_eq!(rejected["clock_error"], 1, "5 s ahead: {rejected:#}");
    assert_eq!(rejected["outside_workspace"], 1, "50 m away: {rejected:#}");
    assert_eq!(rejected["malformed_bad_trail"], 1, "received before captured: {rejected:#}");
    assert_eq!(s["boundaries"][VERDICTS.name()]["open_to_outside"], true);
    assert_eq!(s["boundaries"][VERDICTS.name()]["publishers_seen"], 2, "reach and the outsider");
    // The histograms hold reach's verdicts and nothing else.
    let real = s["stages"]["reach"]["counters"][Counter::Verdicts.name()].as_u64().unwrap();
    for (hop, p) in s["latency_us"]["hops"].as_object().unwrap() {
        assert_eq!(p["n"], real, "{hop}: {p}");
    }
    assert!(table.contains("open to outside producers: verdicts (2 publishers seen"), "{table}");
    let _ = std::fs::remove_dir_all(&out);
}
