//! `reachline replay`: a recorded run of the default pipeline, fed back through the real stage
//! processes from its recording alone, places the same targets; a changed stage, replayed on the
//! same input, shows up detection by detection.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn show(o: &Output) -> String {
    format!(
        "{}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn json(path: PathBuf) -> Value {
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

#[test]
fn a_replayed_run_places_the_same_targets() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("replay-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (run, replay) = (dir.join("run"), dir.join("replay"));
    let instance = format!("t-replay-{}", std::process::id());
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", "90", "--instance", &instance, "--out"])
        .arg(&run)
        .arg(root().join("pipelines/default.toml"))
        .status()
        .unwrap();
    assert!(status.success(), "reachline run: {status}");

    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("replay")
        .arg(&run)
        .arg("--out")
        .arg(&replay)
        .output()
        .unwrap();
    assert!(o.status.success(), "reachline replay: {}", show(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("replay against the recording"), "{stdout}");

    // One frame in ten was recorded: those nine are replayed, every one processed.
    let s = json(replay.join("summary.json"));
    assert_eq!(s["frames_captured"], 9, "{s:#}");
    assert_eq!(s["frames_processed"], 9);
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]));
    // Ingest answered every frame's detections with the recorded truth, so the replay is scored.
    assert!(s["accuracy"]["world_error_m"]["n"].as_u64().unwrap() > 0, "{:#}", s["accuracy"]);
    // The recorded pipeline was rebuilt from the recording's metadata, ingest swapped.
    let pipeline = std::fs::read_to_string(replay.join("replay_pipeline.toml")).unwrap();
    assert!(pipeline.contains("replay_ingest.toml") && pipeline.contains("inputs"), "{pipeline}");
    // ... without the live run's length (`frames = 300`), so a longer recording plays to its end.
    assert!(!pipeline.lines().any(|l| l.trim_start().starts_with("frames")), "{pipeline}");

    // Detection by detection, the same verdicts at the same places.
    let diff = json(replay.join("replay_diff.json"));
    assert_eq!(diff["frames"], 9, "{diff:#}");
    assert!(diff["compared"].as_u64().unwrap() >= 9 * 3, "{diff:#}");
    assert_eq!(diff["compared"], diff["same_verdict"], "{diff:#}");
    assert_eq!(diff["only_recorded"], 0, "{diff:#}");
    assert_eq!(diff["only_replayed"], 0, "{diff:#}");
    assert_eq!(diff["differences"], Value::Array(vec![]), "{diff:#}");
    assert!(diff["max_moved_m"].as_f64().unwrap() <= 1e-9, "{diff:#}");
    // ... and the published targets are the recorded ones of those frames, independently of the diff.
    let targets = |file: PathBuf| -> Vec<(u64, u32, [f64; 3])> {
        let rec = reachline_record::read(file).unwrap();
        let topic = rec.channels.values().map(|c| c.topic.clone()).find(|t| t.ends_with("/targets")).unwrap();
        rec.messages_on(&topic)
            .map(|m| {
                let v: Value = serde_json::from_slice(&m.data).unwrap();
                let p: Vec<f64> = v["p_WT"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                (v["seq"].as_u64().unwrap(), v["detection_index"].as_u64().unwrap() as u32, [p[0], p[1], p[2]])
            })
            .collect()
    };
    let replayed = targets(replay.join("recording.mcap"));
    let frames: std::collections::BTreeSet<u64> = replayed.iter().map(|t| t.0).collect();
    let recorded: Vec<_> = targets(run.join("recording.mcap")).into_iter().filter(|t| frames.contains(&t.0)).collect();
    assert!(!replayed.is_empty());
    // The publish gate's freshness check is the one timing-dependent verdict: a target one run
    // published and the other did not was stale in the other.
    let stale = |summary: &Value| summary["rejected"]["stale"].as_u64().unwrap_or(0) as usize;
    let mut matched = 0;
    for b in &replayed {
        let Some(a) = recorded.iter().find(|a| (a.0, a.1) == (b.0, b.1)) else { continue };
        let d = ((a.2[0] - b.2[0]).powi(2) + (a.2[1] - b.2[1]).powi(2) + (a.2[2] - b.2[2]).powi(2)).sqrt();
        assert!(d <= 1e-9, "frame {} detection {}: moved {d} m", a.0, a.1);
        matched += 1;
    }
    let original = json(run.join("summary.json"));
    assert!(replayed.len() - matched <= stale(&original), "replayed targets the run published neither fresh nor stale");
    assert!(recorded.len() - matched <= stale(&s), "{} recorded, {matched} replayed", recorded.len());
    assert!(matched * 2 >= recorded.len(), "most targets are reproduced: {matched} of {}", recorded.len());

    // A changed stage on the same input: the recorded inputs with the configured camera mount
    // 5 cm further forward. Every placed point moves by those 5 cm, and the diff says so.
    let changed = dir.join("changed");
    copy_tree(&replay.join("inputs"), &changed);
    let files = walk(&changed);
    let world = files.iter().find(|p| p.ends_with("config/worlds/default.toml")).expect("the world file in inputs");
    let text = std::fs::read_to_string(world).unwrap();
    assert!(text.contains("translation_m = [0.25, 0.0, 0.6]"), "{text}");
    std::fs::write(world, text.replace("translation_m = [0.25, 0.0, 0.6]", "translation_m = [0.30, 0.0, 0.6]"))
        .unwrap();
    let pipeline = files.iter().find(|p| p.ends_with("pipelines/default.toml")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("replay")
        .arg(&run)
        .arg("--pipeline")
        .arg(pipeline)
        .arg("--out")
        .arg(dir.join("changed-run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "reachline replay --pipeline: {}", show(&o));
    let diff = json(dir.join("changed-run/replay_diff.json"));
    let moved = diff["max_moved_m"].as_f64().unwrap();
    assert!((moved - 0.05).abs() < 1e-6, "the mount moved 5 cm: {diff:#}");
    assert!(diff["differences"].as_array().unwrap().len() >= 9, "{diff:#}");

    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("replay")
        .arg(run.join("recording.mcap"))
        .arg("--out")
        .arg(&replay)
        .output()
        .unwrap();
    assert!(o.status.success(), "a second replay into the same directory: {}", show(&o));
    let o =
        Command::new(env!("CARGO_BIN_EXE_reachline")).arg("replay").arg(&run).arg("--out").arg(&run).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("write over"), "{}", show(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

fn copy_tree(from: &std::path::Path, to: &std::path::Path) {
    for p in walk(from) {
        let dest = to.join(p.strip_prefix(from).unwrap());
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(&p, &dest).unwrap();
    }
}

fn walk(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
