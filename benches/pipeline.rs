//! End-to-end latency of the real process graph: `reachline run` of the default pipeline at
//! 320x240, 640x480 and 1280x720 RGB-D without its recorder, and at 640x480 with it, every stage
//! its own process, frames loaned from shared memory. A benchmark, not a test: it prints a table and writes
//! `target/bench-pipeline/results.json`; nothing here asserts a time.
//!
//! `cargo bench --bench pipeline` (frames per run: `REACHLINE_BENCH_FRAMES`, default 300).
//!
//! The synthetic camera is the one part that costs CPU a real camera does not: it ray-casts each
//! frame on both cores, starting 3 ms after the previous frame was sent, so it does not compete
//! with the stages. At 1280x720 that takes longer than a 30 Hz period, so that size runs at 10 Hz;
//! per-hop costs do not depend on the rate.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Value, json};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Writes the default pipeline's files for a camera of `w` x `h` at `rate_hz` into `dir`, with
/// or without its record stage.
fn pipeline_for(dir: &Path, w: u32, h: u32, rate_hz: f64, record: bool) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let config = root().join("config");
    // The D435i's IR intrinsics, scaled: the same field of view at every size.
    let s = f64::from(w) / 640.0;
    let (f, cx, cy) = (385.7544860839844 * s, 323.1204833984375 * s, 236.7432098388672 * s);
    let camera = format!(
        "image_width: {w}\nimage_height: {h}\ncamera_name: bench_{w}x{h}\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [{f}, 0.0, {cx}, 0.0, {f}, {cy}, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
    );
    std::fs::write(dir.join("camera.yaml"), camera).unwrap();
    let world = std::fs::read_to_string(config.join("worlds/default.toml"))
        .unwrap()
        .replace("\"../cameras/realsense_d435i_ir_left.yaml\"", &format!("{:?}", dir.join("camera.yaml")))
        .replace("frame_rate_hz = 30.0", &format!("frame_rate_hz = {rate_hz:.1}"));
    std::fs::write(dir.join("world.toml"), world).unwrap();
    let ingest = std::fs::read_to_string(config.join("stages/ingest.toml"))
        .unwrap()
        .replace("\"../worlds/default.toml\"", &format!("{:?}", dir.join("world.toml")));
    std::fs::write(dir.join("ingest.toml"), ingest).unwrap();
    let backproject = std::fs::read_to_string(config.join("stages/backproject.toml"))
        .unwrap()
        .replace("\"../cameras/realsense_d435i_ir_left.yaml\"", &format!("{:?}", dir.join("camera.yaml")));
    std::fs::write(dir.join("backproject.toml"), backproject).unwrap();
    let pipeline = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config/stages/ingest.toml\"", &format!("{:?}", dir.join("ingest.toml")))
        .replace("\"../config/stages/backproject.toml\"", &format!("{:?}", dir.join("backproject.toml")))
        .replace("\"../config", &format!("\"{}", config.display()));
    let pipeline = if record {
        pipeline
    } else {
        let at = pipeline.find("[[stage]]\nname = \"record\"").expect("the default pipeline records");
        pipeline[..at].to_string()
    };
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

fn us(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.0}"))
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported, everything runs.
    let frames: u64 = std::env::var("REACHLINE_BENCH_FRAMES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let out = root().join("target/bench-pipeline");
    let mut results = Vec::new();
    let runs =
        [(320u32, 240u32, 30.0, false), (640, 480, 30.0, false), (640, 480, 30.0, true), (1280, 720, 10.0, false)];
    for (w, h, rate, record) in runs {
        let dir = out.join(format!("{w}x{h}{}", if record { "-recording" } else { "" }));
        let pipeline = pipeline_for(&dir.join("config"), w, h, rate, record);
        let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance", &format!("bench-{w}x{h}"), "--out"])
            .arg(dir.join("run"))
            .arg(&pipeline)
            .status()
            .expect("start reachline run");
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).expect("summary")).unwrap();
        assert!(status.success(), "run at {w}x{h} failed: {summary:#}");
        results.push(json!({ "width": w, "height": h, "rate_hz": rate, "recording": record, "frames": frames, "summary": summary }));
    }
    println!("\nend-to-end latency, µs (ingest's send to publish's send: the pipeline's own cost)\n");
    println!(
        "| frame | rate | recording | dropped frames | targets | p50 | p90 | p99 | max | into detect p50 / p99 | into backproject p50 / p99 | into reach p50 / p99 | into publish p50 / p99 | detect work p50 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &results {
        let s = &r["summary"];
        let p = &s["latency_us"]["pipeline"];
        let hop = |stage: &str| {
            let h = &s["latency_us"]["hops"][stage];
            format!("{} / {}", us(&h["p50"]), us(&h["p99"]))
        };
        println!(
            "| {}x{} | {} Hz | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r["width"],
            r["height"],
            r["rate_hz"],
            if r["recording"] == json!(true) { "on" } else { "off" },
            s["frames_dropped_by_camera"],
            s["targets_published"],
            us(&p["p50"]),
            us(&p["p90"]),
            us(&p["p99"]),
            us(&p["max"]),
            hop("detect"),
            hop("backproject"),
            hop("reach"),
            hop("publish"),
            us(&s["latency_us"]["stages"]["detect"]["p50"]),
        );
    }
    let path = out.join("results.json");
    std::fs::write(&path, serde_json::to_string_pretty(&Value::Array(results)).unwrap()).unwrap();
    println!("\nresults: {}", path.display());
}
