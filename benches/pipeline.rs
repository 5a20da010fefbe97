//! End-to-end latency of the real process graph: `reachline run` of the default pipeline at
//! 320x240, 640x480 and 1280x720 RGB-D without its recorder, and at 640x480 with it and with
//! `--trace`, every stage its own process, frames loaned from shared memory. The variants run in
//! interleaved rounds (`REACHLINE_BENCH_ROUNDS`, default 3) and the table gives the median and
//! spread over them, so the cost of recording or tracing is told apart from the machine's noise. A benchmark, not a test: it prints a table and writes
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

/// One configuration of the bench.
struct Variant {
    w: u32,
    h: u32,
    rate: f64,
    record: bool,
    trace: bool,
}

impl Variant {
    fn name(&self) -> String {
        format!(
            "{}x{}{}{}",
            self.w,
            self.h,
            if self.record { "-recording" } else { "" },
            if self.trace { "-trace" } else { "" }
        )
    }
}

/// The median of `values` (the lower middle one of an even count), and the smallest and largest.
fn median_range(mut values: Vec<f64>) -> (f64, f64, f64) {
    values.sort_by(f64::total_cmp);
    (values[(values.len() - 1) / 2], values[0], values[values.len() - 1])
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported, everything runs.
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let frames = env("REACHLINE_BENCH_FRAMES", 300);
    // Rounds of every variant in turn, so a noisy minute on a shared machine hits each variant
    // alike; the table gives each variant's median over the rounds and the spread.
    let rounds = env("REACHLINE_BENCH_ROUNDS", 3).max(1);
    let out = root().join("target/bench-pipeline");
    let v = |w, h, rate, record, trace| Variant { w, h, rate, record, trace };
    let variants = [
        v(320, 240, 30.0, false, false),
        v(640, 480, 30.0, false, false),
        v(640, 480, 30.0, true, false),
        v(640, 480, 30.0, false, true),
        v(1280, 720, 10.0, false, false),
    ];
    let mut runs: Vec<Vec<Value>> = variants.iter().map(|_| Vec::new()).collect();
    for round in 0..rounds {
        for (k, var) in variants.iter().enumerate() {
            let dir = out.join(var.name());
            let pipeline = pipeline_for(&dir.join("config"), var.w, var.h, var.rate, var.record);
            let run_dir = dir.join(format!("run-{round}"));
            let mut command = Command::new(env!("CARGO_BIN_EXE_reachline"));
            command
                .args([
                    "run",
                    "--quiet",
                    "--frames",
                    &frames.to_string(),
                    "--instance",
                    &format!("bench-{}", var.name()),
                    "--out",
                ])
                .arg(&run_dir)
                .arg(&pipeline);
            if var.trace {
                command.arg("--trace");
            }
            let status = command.status().expect("start reachline run");
            let summary: Value =
                serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).expect("summary")).unwrap();
            assert!(status.success(), "run {} failed: {summary:#}", var.name());
            eprintln!("round {}/{rounds}: {} done", round + 1, var.name());
            runs[k].push(summary);
        }
    }
    println!(
        "\nend-to-end latency, µs (ingest's send to publish's send: the pipeline's own cost); median of {rounds} interleaved runs of {frames} frames, [min, max] over the runs\n"
    );
    println!(
        "| frame | rate | recording | trace | dropped frames | targets | p50 | p90 | p99 | max | into detect p50 / p99 | into backproject p50 / p99 | into reach p50 / p99 | into publish p50 / p99 | detect work p50 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut results = Vec::new();
    for (var, summaries) in variants.iter().zip(&runs) {
        let stat = |f: &dyn Fn(&Value) -> f64| median_range(summaries.iter().map(f).collect());
        let num = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
        let spread = |(m, lo, hi): (f64, f64, f64)| {
            if summaries.len() > 1 { format!("{m:.0} [{lo:.0}, {hi:.0}]") } else { format!("{m:.0}") }
        };
        let pipe = |q: &'static str| move |s: &Value| num(&s["latency_us"]["pipeline"][q]);
        let hop = |stage: &str| {
            let p50 = stat(&|s: &Value| num(&s["latency_us"]["hops"][stage]["p50"])).0;
            let p99 = stat(&|s: &Value| num(&s["latency_us"]["hops"][stage]["p99"])).0;
            format!("{} / {}", us(&json!(p50)), us(&json!(p99)))
        };
        println!(
            "| {}x{} | {} Hz | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            var.w,
            var.h,
            var.rate,
            if var.record { "on" } else { "off" },
            if var.trace { "on" } else { "off" },
            stat(&|s: &Value| num(&s["frames_dropped_by_camera"])).0,
            stat(&|s: &Value| num(&s["targets_published"])).0,
            spread(stat(&pipe("p50"))),
            spread(stat(&pipe("p90"))),
            spread(stat(&pipe("p99"))),
            spread(stat(&pipe("max"))),
            hop("detect"),
            hop("backproject"),
            hop("reach"),
            hop("publish"),
            us(&json!(stat(&|s: &Value| num(&s["latency_us"]["stages"]["detect"]["p50"])).0)),
        );
        results.push(json!({
            "width": var.w, "height": var.h, "rate_hz": var.rate, "recording": var.record, "trace": var.trace,
            "frames": frames, "runs": summaries,
        }));
    }
    let path = out.join("results.json");
    std::fs::write(&path, serde_json::to_string_pretty(&Value::Array(results)).unwrap()).unwrap();
    println!("\nresults: {}", path.display());
}
