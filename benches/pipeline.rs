//! The whole pipeline as processes: `reachline run` and `reachline replay` of the real binaries,
//! every stage its own process, frames loaned from shared memory. A benchmark, not a test: it
//! prints what it measured and writes `target/bench/pipeline.json`; nothing here asserts a time.
//! `tools/bench` runs it with the micro benchmarks and writes the results in `docs/performance.md`.
//!
//! `cargo bench --bench pipeline` (`REACHLINE_BENCH_FRAMES`, default 300 frames per run, 10 s at
//! 30 Hz; `REACHLINE_BENCH_ROUNDS`, default 5 interleaved rounds of the end-to-end matrix).
//!
//! A 30 Hz run's p99 is its fifth worst target of about 400, and moves by tens of per cent from
//! round to round on this VM. So besides each round's own figures, the end-to-end entries carry
//! `pooled`: the percentiles of all rounds' targets together, from the histogram bins publish
//! writes ([`Distribution`]), with the p99's 95 % rank interval.
//!
//! The frames come from recordings, not from the synthetic camera live: a 1280x720 frame takes
//! about 55 ms to ray-cast, more than a 30 Hz period, and the renderer would compete with the
//! stages for the two cores. So each frame size is first recorded once at 10 Hz with every
//! RGB-D frame (`frames_every = 1`), then replayed (`reachline replay --speed`) at the rate a
//! measurement wants, the way a camera driver would deliver it: copied into a loaned sample,
//! nothing else to do. The robot state is recorded at 6.67 samples per frame, 200 Hz at 30 Hz,
//! and scales with the replay.
//!
//! What it measures:
//! - **end to end**: 320x240, 640x480 and 1280x720 at 30 Hz and at the size's maximum
//!   sustainable rate, with and without the recorder; latency from ingest's send to publish's
//!   send, and per hop (each split at the stage's wake-up), and CPU per frame; and at 30 Hz with
//!   the detector at a fixed stride 2, its work growing with the pixels, beside the shipped one
//!   (`samples_across = 320`), whose work per frame is held about constant as a network's with a
//!   fixed input size is;
//! - **maximum sustainable rate**: the fastest replay (doubling, then bisecting) at which every
//!   frame is processed and no stage's queue loses or skips a message;
//! - **detections per frame**: a fixed camera over a grid of 1 to 100 balls, at 30 Hz;
//! - **subscribers**: 1 to 8 `reachline targets` processes on the target service, at 30 Hz.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use reachline_stages::distribution::Distribution;
use serde_json::{Map, Value, json};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_reachline")
}

/// The rate the recordings are made at; replays multiply it by their speed.
const RECORDED_HZ: f64 = 10.0;

/// What a run's pipeline holds.
#[derive(Clone)]
struct Setup {
    w: u32,
    h: u32,
    /// Record every frame (the source recording) or one in ten (a user's run), or nothing.
    record: Option<u32>,
    /// A fixed camera over a grid of this many balls instead of the default world's lap.
    balls: Option<u32>,
    /// The detector samples every 2nd pixel of every 2nd row (`stride = 2`) at every frame size
    /// instead of the shipped 320 across: its work grows with the pixels.
    stride_2_detector: bool,
    /// Detect, backproject, reach and publish composed into one process (docs/composition.md).
    composed: bool,
}

/// Writes the default pipeline's files for `setup` into `dir` and returns the pipeline file.
fn pipeline_for(dir: &Path, setup: &Setup) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let config = root().join("config");
    let (w, h) = (setup.w, setup.h);
    // The D435i's IR intrinsics, scaled: the same field of view at every size.
    let s = f64::from(w) / 640.0;
    let (f, cx, cy) = (385.7544860839844 * s, 323.1204833984375 * s, 236.7432098388672 * s);
    let camera = format!(
        "image_width: {w}\nimage_height: {h}\ncamera_name: bench_{w}x{h}\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [{f}, 0.0, {cx}, 0.0, {f}, {cy}, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
    );
    let camera_file = dir.join("camera.yaml");
    std::fs::write(&camera_file, camera).unwrap();
    let cam = format!("{:?}", camera_file);
    let replace = |text: String, from: &str, to: &str| {
        assert!(text.contains(from), "{from:?} is not in the shipped config any more");
        text.replace(from, to)
    };
    let read = |p: &str| std::fs::read_to_string(config.join(p)).unwrap();
    let mut world = replace(read("worlds/default.toml"), "\"../cameras/realsense_d435i_ir_left.yaml\"", &cam);
    world = replace(world, "frame_rate_hz = 30.0", &format!("frame_rate_hz = {RECORDED_HZ:.1}"));
    world = replace(world, "state_rate_hz = 200.0", &format!("state_rate_hz = {:.2}", 200.0 * RECORDED_HZ / 30.0));
    let mut detector = read("detectors/colour_blobs.toml");
    if setup.stride_2_detector {
        detector = replace(detector, "samples_across = 320 ", "stride = 2 ");
    }
    if let Some(n) = setup.balls {
        world = ball_grid(&world, n);
        detector = replace(detector, "max_detections = 32", "max_detections = 128");
    }
    std::fs::write(dir.join("world.toml"), world).unwrap();
    std::fs::write(dir.join("detector.toml"), detector).unwrap();
    let ingest =
        replace(read("stages/ingest.toml"), "\"../worlds/default.toml\"", &format!("{:?}", dir.join("world.toml")));
    std::fs::write(dir.join("ingest.toml"), ingest).unwrap();
    let backproject = replace(read("stages/backproject.toml"), "\"../cameras/realsense_d435i_ir_left.yaml\"", &cam);
    std::fs::write(dir.join("backproject.toml"), backproject).unwrap();
    let mut record = replace(read("stages/record.toml"), "\"../cameras/realsense_d435i_ir_left.yaml\"", &cam);
    if let Some(every) = setup.record {
        record = replace(record, "frames_every = 10", &format!("frames_every = {every}"));
    }
    std::fs::write(dir.join("record.toml"), record).unwrap();
    let mut pipeline = std::fs::read_to_string(root().join("pipelines/default.toml")).unwrap();
    for (shipped, ours) in [
        ("stages/ingest.toml", "ingest.toml"),
        ("stages/backproject.toml", "backproject.toml"),
        ("stages/record.toml", "record.toml"),
        ("detectors/colour_blobs.toml", "detector.toml"),
    ] {
        pipeline = replace(pipeline, &format!("\"../config/{shipped}\""), &format!("{:?}", dir.join(ours)));
    }
    pipeline = pipeline.replace("\"../config", &format!("\"{}", config.display()));
    // The recorder under SCHED_IDLE: on a machine that runs nothing else, it then never takes a
    // core from a stage (the shipped pipeline keeps nice 10, which does not lose frames when
    // other work loads the machine).
    pipeline = replace(pipeline, "\nnice = 10 ", "\nidle = true ");
    if setup.record.is_none() {
        let at = pipeline.find("[[stage]]\nname = \"record\"").expect("the default pipeline records");
        pipeline.truncate(at);
    }
    if setup.composed {
        for stage in HOPS {
            let at = format!("name = \"{stage}\"\n");
            pipeline = replace(pipeline, &at, &format!("{at}process = \"perception\"\n"));
        }
    }
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

/// The default world with the body parked at the origin facing +x and its objects replaced by
/// `n` balls of 3 cm on the floor in front, on a grid the camera sees whole, in the detector's
/// five colours; no two neighbours share one, so no two balls merge into one blob.
fn ball_grid(world: &str, n: u32) -> String {
    let at = world.find("[[object]]").expect("the default world has objects");
    let mut out = world[..at].to_string();
    let lap = out.lines().find(|l| l.starts_with("trajectory = ")).expect("a trajectory line").to_string();
    out = out.replace(&lap, "trajectory = { kind = \"fixed\", translation_m = [0.0, 0.0, 0.0] }");
    let colours = [[220, 30, 30], [30, 200, 60], [40, 70, 220], [230, 210, 40], [210, 40, 200]];
    let cols = (f64::from(n).sqrt().ceil() as u32).max(1);
    for k in 0..n {
        let (r, c) = (k / cols, k % cols);
        let x = 1.0 + 0.12 * f64::from(r);
        let y = 0.16 * (f64::from(c) - f64::from(cols - 1) / 2.0);
        let rgb = colours[((r + 2 * c) % 5) as usize];
        out += &format!(
            "[[object]]\nname = \"ball_{k}\"\nshape = \"sphere\"\ncentre_m = [{x:.3}, {y:.3}, 0.03]\nradius_m = 0.03\nrgb = {rgb:?}\n\n"
        );
    }
    out
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Records `frames` frames of `setup` at 10 Hz with every RGB-D frame; returns the run dir.
fn record(out: &Path, name: &str, setup: &Setup, frames: u64) -> PathBuf {
    let setup = Setup { record: Some(1), ..setup.clone() };
    let pipeline = pipeline_for(&out.join("config").join(name), &setup);
    let run_dir = out.join("recordings").join(name);
    let _ = std::fs::remove_dir_all(&run_dir);
    let status = Command::new(exe())
        .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance", &format!("bench-rec-{name}"), "--out"])
        .arg(&run_dir)
        .arg(&pipeline)
        .status()
        .expect("start reachline run");
    assert!(status.success(), "recording {name} failed: see {}", run_dir.display());
    eprintln!("recorded {name}: {frames} frames");
    run_dir
}

/// The machine's CPU time so far, in clock ticks: (stolen by the hypervisor, all), from the
/// `cpu` line of /proc/stat; (0, 0) where there is none.
fn cpu_ticks() -> (u64, u64) {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let fields: Vec<u64> = stat
        .lines()
        .find_map(|l| l.strip_prefix("cpu "))
        .map(|l| l.split_whitespace().filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_default();
    // user nice system idle iowait irq softirq steal (guest time is inside user already).
    (fields.get(7).copied().unwrap_or(0), fields.iter().take(8).sum())
}

/// Runs `run`, and puts the share of the machine's CPU time the hypervisor stole meanwhile into
/// its summary (`steal_share`): on a shared host, what a run's tail is to be read against.
fn with_steal(run: impl FnOnce() -> Value) -> Value {
    let (steal0, all0) = cpu_ticks();
    let mut summary = run();
    let (steal1, all1) = cpu_ticks();
    let all = all1.saturating_sub(all0);
    summary["steal_share"] =
        if all > 0 { json!(steal1.saturating_sub(steal0) as f64 / all as f64) } else { Value::Null };
    summary
}

/// Replays `recording` through `pipeline` at `rate_hz`, with `subscribers` `reachline targets`
/// processes joined once the stages are ready; returns the run's summary, with the
/// subscribers' summaries under `subscribers`.
fn replay(recording: &Path, pipeline: &Path, out: &Path, rate_hz: f64, subscribers: usize) -> Value {
    with_steal(|| replay_once(recording, pipeline, out, rate_hz, subscribers))
}

fn replay_once(recording: &Path, pipeline: &Path, out: &Path, rate_hz: f64, subscribers: usize) -> Value {
    let _ = std::fs::remove_dir_all(out);
    let mut child = Command::new(exe())
        .args(["replay", "--speed", &format!("{}", rate_hz / RECORDED_HZ), "--pipeline"])
        .arg(pipeline)
        .arg("--out")
        .arg(out)
        .arg(recording)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start reachline replay");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut log = String::new();
    let mut line = String::new();
    while stderr.read_line(&mut line).unwrap() > 0 {
        log += &line;
        if line.contains("stages ready") {
            break;
        }
        line.clear();
    }
    // `reachline replay` runs under the recorded instance + `-replay` (see `record`).
    let recorded = recording.file_name().unwrap().to_string_lossy();
    let instance = format!("bench-rec-{recorded}-replay");
    let controllers: Vec<(Child, PathBuf)> = (0..subscribers)
        .map(|k| {
            let path = out.with_extension(format!("subscriber-{k}.json"));
            let child = Command::new(exe())
                .args(["targets", "--quiet", "--instance", &instance, "--summary"])
                .arg(&path)
                .stdout(Stdio::null())
                .spawn()
                .expect("start reachline targets");
            (child, path)
        })
        .collect();
    std::io::copy(&mut stderr, &mut std::io::sink()).unwrap();
    let status = child.wait().unwrap();
    let mut summary = read_json(&out.join("summary.json"));
    assert!(status.success() && summary["ok"] == json!(true), "replay into {} failed:\n{log}", out.display());
    let subs: Vec<Value> = controllers
        .into_iter()
        .map(|(mut c, path)| {
            assert!(c.wait().unwrap().success(), "a targets subscriber failed");
            read_json(&path)
        })
        .collect();
    summary["subscribers"] = Value::Array(subs);
    summary
}

/// The run's latency distributions from publish's report, to pool over rounds: ingest's send to
/// publish's send, the stages' work summed along the same path, and each hop into `HOPS`.
struct Latencies {
    pipeline: Distribution,
    work: Distribution,
    hops: [Distribution; 4],
}

const HOPS: [&str; 4] = ["detect", "backproject", "reach", "publish"];

impl Latencies {
    fn of(summary: &Value) -> Latencies {
        let path = summary["stage_exits"]["publish"]["report"].as_str().expect("publish's report is in the summary");
        let report = read_json(Path::new(path));
        let series = |name: &str| {
            Distribution::from_json(&report["samples"][name]["distribution"])
                .unwrap_or_else(|e| panic!("{path}: {name}: {e}"))
        };
        Latencies {
            pipeline: series("pipeline_us"),
            work: series("pipeline_work_us"),
            hops: HOPS.map(|st| series(&format!("transit_us.{st}"))),
        }
    }

    fn merge(&mut self, other: &Latencies) {
        self.pipeline.merge(&other.pipeline);
        self.work.merge(&other.work);
        for (a, b) in self.hops.iter_mut().zip(&other.hops) {
            a.merge(b);
        }
    }

    /// The pooled figures: pipeline p50 and p99 with the p99's rank interval, the work's p50 and
    /// p99, each hop's p99, and the pipeline's tail, `[share of targets slower, µs]` from a half down to one target in
    /// ten steps a decade, then the slowest (share 0).
    fn figures(&self) -> Value {
        let q = |d: &Distribution, q: f64| json!(d.quantile(q));
        let interval = self.pipeline.quantile_interval(0.99).map(|(lo, hi)| json!([lo, hi]));
        let n = self.pipeline.len() as f64;
        let mut tail: Vec<Value> = (0..)
            .map(|k| 0.5 * 10f64.powf(-f64::from(k) / 10.0))
            .take_while(|p| p * n >= 1.0)
            .map(|p| json!([p, self.pipeline.quantile(1.0 - p)]))
            .collect();
        tail.push(json!([0.0, self.pipeline.quantile(1.0)]));
        let hops: Map<String, Value> =
            HOPS.iter().zip(&self.hops).map(|(st, d)| (st.to_string(), json!({ "p99": q(d, 0.99) }))).collect();
        json!({
            "pipeline_us": {
                "n": self.pipeline.len(), "p50": q(&self.pipeline, 0.5), "p99": q(&self.pipeline, 0.99),
                "p99_interval": interval, "tail": tail,
            },
            "pipeline_work_us": { "p50": q(&self.work, 0.5), "p99": q(&self.work, 0.99) },
            "hops": hops,
        })
    }
}

/// Whether a run kept up: every frame processed, and no consumer but the recorder lost or
/// skipped a message on any boundary.
fn sustained(s: &Value) -> bool {
    let all_frames = num(&s["frames_processed"]) == num(&s["frames_captured"]) && num(&s["frames_captured"]) > 0.0;
    let no_drops = s["boundaries"].as_object().into_iter().flatten().all(|(_, b)| {
        b["consumers"]
            .as_object()
            .into_iter()
            .flatten()
            .filter(|(c, _)| c.as_str() != "record")
            .all(|(_, c)| c["lost"].as_u64() == Some(0) && c["superseded"].as_u64() == Some(0))
    });
    let none_stale = s["rejected"]["stale"].as_u64().unwrap_or(0) == 0;
    all_frames && no_drops && none_stale
}

/// The figures of one run that the tables use.
fn figures(s: &Value) -> Value {
    let lat = &s["latency_us"];
    let frames = num(&s["frames_processed"]).max(1.0);
    let mut cpu = Map::new();
    let mut pipeline_cpu = 0.0;
    let mut composed = std::collections::BTreeSet::new();
    for (stage, e) in s["stage_exits"].as_object().into_iter().flatten() {
        let since_ready = num(&e["cpu_s"]["main_thread_since_ready"]);
        // A composed process's CPU time is in each of its stages' reports: counted once.
        let process = e["process"].as_str().map(str::to_owned);
        let first = process.as_ref().is_none_or(|p| composed.insert(p.clone()));
        if stage != "ingest" && first {
            pipeline_cpu += since_ready;
        }
        cpu.insert(process.unwrap_or_else(|| stage.clone()), json!(since_ready / frames * 1e6));
    }
    let hop = |stage: &str| {
        json!({
            "p50": lat["hops"][stage]["p50"], "p99": lat["hops"][stage]["p99"],
            "wake_p50": lat["wake"][stage]["p50"], "after_wake_p50": lat["after_wake"][stage]["p50"],
            "work_p50": lat["stages"][stage]["p50"],
        })
    };
    let subscribers: Vec<Value> = s["subscribers"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| {
            json!({
                "received": c["received"], "p50": c["publish_to_here_us"]["p50"], "p99": c["publish_to_here_us"]["p99"],
                "cpu_us_per_frame": c["cpu_s"].as_f64().map(|s| s / frames * 1e6),
            })
        })
        .collect();
    json!({
        "frames": s["frames_captured"], "processed": s["frames_processed"], "detections": s["detections"],
        "targets": s["targets_published"], "sustained": sustained(s),
        "pipeline_us": lat["pipeline"], "pipeline_work_us": lat["pipeline_work"],
        "hops": { "detect": hop("detect"), "backproject": hop("backproject"), "reach": hop("reach"), "publish": hop("publish") },
        "cpu_us_per_frame": { "stages": cpu, "pipeline": pipeline_cpu / frames * 1e6 },
        "subscribers": subscribers,
        "recording_lost": s["recording"]["lost"],
        "steal_share": s["steal_share"],
    })
}

/// The fastest rate (Hz) at which `recording` replays through `pipeline` sustained: doubling
/// from 30 Hz (halving instead if 30 Hz falls behind), then three bisections between the last
/// rate that kept up and the first that did not. A rate that falls behind is run once more and
/// counts as fallen behind only if it does again: one hiccup of this VM (a stale target when
/// ingest was descheduled) must not set the figure.
fn max_rate(recording: &Path, pipeline: &Path, out: &Path) -> (f64, Vec<Value>) {
    let mut tried = Vec::new();
    let mut attempt = |rate: f64| -> bool {
        for run in 0..2 {
            let s = replay(recording, pipeline, &out.join(format!("{rate:.0}hz-{run}")), rate, 0);
            let ok = sustained(&s);
            eprintln!("  {rate:.0} Hz: {}", if ok { "sustained" } else { "fell behind" });
            tried.push(json!({ "rate_hz": rate, "sustained": ok, "figures": figures(&s) }));
            if ok {
                return true;
            }
        }
        false
    };
    let (mut good, mut bad) = (0.0, f64::NAN);
    let mut rate: f64 = 30.0;
    while rate <= RECORDED_HZ * 100.0 {
        if attempt(rate) {
            good = rate;
            rate *= 2.0;
        } else {
            bad = rate;
            break;
        }
    }
    while good == 0.0 {
        rate = (bad / 2.0).round();
        assert!(rate >= 1.0, "{} fell behind at every rate down to {bad} Hz", recording.display());
        if attempt(rate) { good = rate } else { bad = rate }
    }
    for _ in 0..3 {
        let mid = ((good + bad) / 2.0).round();
        if !bad.is_finite() || mid == good || mid == bad {
            break;
        }
        if attempt(mid) { good = mid } else { bad = mid }
    }
    (good, tried)
}

fn machine() -> Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model =
        cpuinfo.lines().find_map(|l| l.strip_prefix("model name")).map(|m| m.trim_start_matches([' ', '\t', ':']));
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let mem_kib = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:")?.trim().strip_suffix("kB")?.trim().parse::<u64>().ok());
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default();
    json!({
        "cpu": model,
        "cpus": std::thread::available_parallelism().map(|n| n.get()).ok(),
        "memory_gib": mem_kib.map(|k| (k as f64 / 1048576.0).round()),
        "kernel": kernel.trim(),
        "date": String::from_utf8_lossy(&Command::new("date").arg("-u").arg("+%Y-%m-%d").output().map(|o| o.stdout).unwrap_or_default()).trim(),
    })
}

fn main() {
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let frames = env("REACHLINE_BENCH_FRAMES", 300);
    let rounds = env("REACHLINE_BENCH_ROUNDS", 5).max(1);
    let out = root().join("target/bench/pipeline");
    std::fs::create_dir_all(&out).unwrap();
    let sizes = [(320, 240), (640, 480), (1280, 720)];
    let mut results = Map::new();
    results.insert("machine".into(), machine());
    results.insert("frames_per_run".into(), json!(frames));
    results.insert("rounds".into(), json!(rounds));

    let setup =
        |w, h, record: Option<u32>| Setup { w, h, record, balls: None, stride_2_detector: false, composed: false };
    if std::env::var("REACHLINE_BENCH_ONLY").as_deref() == Ok("composition") {
        let recording = record(&out, "640x480", &setup(640, 480, None), frames);
        results.insert("composition".into(), composition(&out, &recording, rounds));
        results.insert("main_job".into(), main_job(&out, &recording, frames, rounds));
        let path = root().join("target/bench/composition.json");
        std::fs::write(&path, serde_json::to_string_pretty(&Value::Object(results)).unwrap()).unwrap();
        println!("written: {}", path.display());
        return;
    }
    let recordings: Vec<PathBuf> =
        sizes.iter().map(|&(w, h)| record(&out, &format!("{w}x{h}"), &setup(w, h, None), frames)).collect();
    // Per size: without the recorder, with it, and without it with the detector at stride 2.
    let pipelines: Vec<[PathBuf; 3]> = sizes
        .iter()
        .map(|&(w, h)| {
            [(false, false), (true, false), (false, true)].map(|(rec, stride_2_detector)| {
                let name = format!(
                    "{w}x{h}{}{}",
                    if rec { "-recording" } else { "" },
                    if stride_2_detector { "-detector-stride-2" } else { "" }
                );
                pipeline_for(
                    &out.join("config").join(name),
                    &Setup { stride_2_detector, ..setup(w, h, rec.then_some(10)) },
                )
            })
        })
        .collect();

    // The fastest rate each size keeps up with, without the recorder.
    let mut max_rates = Vec::new();
    for (k, &(w, h)) in sizes.iter().enumerate() {
        eprintln!("maximum sustainable rate, {w}x{h}:");
        let (rate, tried) = max_rate(&recordings[k], &pipelines[k][0], &out.join(format!("max-{w}x{h}")));
        max_rates.push(rate);
        results
            .insert(format!("max_rate_{w}x{h}"), json!({ "width": w, "height": h, "rate_hz": rate, "tried": tried }));
    }

    // End to end: every size at 30 Hz and at its maximum, with and without the recorder, and at
    // 30 Hz with the detector at stride 2, in interleaved rounds so a noisy minute hits every
    // variant alike.
    let mut e2e: Vec<(String, Value, Vec<Value>, Option<Latencies>)> = Vec::new();
    for (k, &(w, h)) in sizes.iter().enumerate() {
        let rates = if max_rates[k] == 30.0 { vec![30.0] } else { vec![30.0, max_rates[k]] };
        for rate in rates {
            for rec in [false, true] {
                let name = format!("{w}x{h}-{rate:.0}hz{}", if rec { "-recording" } else { "" });
                let key = json!({ "width": w, "height": h, "rate_hz": rate, "recording": rec, "size_index": k, "stride_2_detector": false });
                e2e.push((name, key, Vec::new(), None));
            }
        }
        let key = json!({ "width": w, "height": h, "rate_hz": 30.0, "recording": false, "size_index": k, "stride_2_detector": true });
        e2e.push((format!("{w}x{h}-30hz-detector-stride-2"), key, Vec::new(), None));
    }
    for round in 0..rounds {
        for (name, key, runs, pooled) in &mut e2e {
            let k = key["size_index"].as_u64().unwrap() as usize;
            let variant =
                if key["stride_2_detector"] == json!(true) { 2 } else { usize::from(key["recording"] == json!(true)) };
            let s = replay(&recordings[k], &pipelines[k][variant], &out.join(&*name), num(&key["rate_hz"]), 0);
            runs.push(figures(&s));
            let latencies = Latencies::of(&s);
            match pooled {
                Some(p) => p.merge(&latencies),
                None => *pooled = Some(latencies),
            }
            eprintln!(
                "round {}/{rounds}: {name}: pipeline p50 {:.0} us",
                round + 1,
                num(&s["latency_us"]["pipeline"]["p50"])
            );
        }
    }
    results.insert(
        "e2e".into(),
        Value::Array(
            e2e.into_iter()
                .map(|(name, key, runs, pooled)| {
                    json!({ "name": name, "setup": key, "runs": runs, "pooled": pooled.map(|p| p.figures()) })
                })
                .collect(),
        ),
    );

    // Detections per frame: a parked camera over a grid of balls, recorded, replayed at 30 Hz.
    let mut detections = Vec::new();
    for n in [1u32, 10, 30, 100] {
        let name = format!("balls-{n}");
        let grid = Setup { w: 640, h: 480, record: None, balls: Some(n), stride_2_detector: false, composed: false };
        let recording = record(&out, &name, &grid, frames.min(60));
        let pipeline = pipeline_for(&out.join("config").join(format!("{name}-replay")), &grid);
        let s = replay(&recording, &pipeline, &out.join(&name), 30.0, 0);
        eprintln!("{n} balls: {} detections in {} frames", s["detections"], s["frames_processed"]);
        detections.push(json!({ "balls": n, "figures": figures(&s) }));
    }
    results.insert("detections".into(), Value::Array(detections));

    results.insert("composition".into(), composition(&out, &recordings[1], rounds));
    results.insert("main_job".into(), main_job(&out, &recordings[1], frames, rounds));

    // Subscribers on the target service.
    let mut subscribers = Vec::new();
    for k in [1usize, 2, 4, 8] {
        let s = replay(&recordings[1], &pipelines[1][0], &out.join(format!("subscribers-{k}")), 30.0, k);
        eprintln!("{k} subscribers: {} targets", s["targets_published"]);
        subscribers.push(json!({ "subscribers": k, "figures": figures(&s) }));
    }
    results.insert("subscribers".into(), Value::Array(subscribers));

    let path = root().join("target/bench/pipeline.json");
    std::fs::write(&path, serde_json::to_string_pretty(&Value::Object(results)).unwrap()).unwrap();
    println!("written: {}", path.display());
}

/// Composed beside separate processes: 640x480 at 30 Hz without the recorder, replayed from
/// `recording` in `rounds` interleaved rounds; each variant's runs and its pooled latencies.
fn composition(out: &Path, recording: &Path, rounds: u64) -> Value {
    let variants = [false, true].map(|composed| {
        let name = if composed { "640x480-30hz-composed" } else { "640x480-30hz-separate" };
        let setup = Setup { w: 640, h: 480, record: None, balls: None, stride_2_detector: false, composed };
        (name, pipeline_for(&out.join("config").join(name), &setup))
    });
    let mut runs: [Vec<Value>; 2] = Default::default();
    let mut pooled: [Option<Latencies>; 2] = [None, None];
    for round in 0..rounds {
        for (k, (name, pipeline)) in variants.iter().enumerate() {
            let s = replay(recording, pipeline, &out.join(name), 30.0, 0);
            let p = &s["latency_us"]["pipeline"];
            eprintln!(
                "round {}/{rounds}: {name}: pipeline p50 {:.0} us, p99 {:.0} us, {:.1} % of the CPU stolen",
                round + 1,
                num(&p["p50"]),
                num(&p["p99"]),
                num(&s["steal_share"]) * 100.0
            );
            runs[k].push(figures(&s));
            let latencies = Latencies::of(&s);
            match &mut pooled[k] {
                Some(p) => p.merge(&latencies),
                None => pooled[k] = Some(latencies),
            }
        }
    }
    let [separate, composed] = [0, 1].map(
        |k| json!({ "name": variants[k].0, "runs": runs[k], "pooled": pooled[k].as_ref().map(Latencies::figures) }),
    );
    json!({ "separate": separate, "composed": composed })
}

/// The main job's tail: `reachline run pipelines/default.toml` live (the synthetic camera
/// rendering beside the stages, its render threads at the shipped nice 10, and at 0 as before),
/// beside a replay of 640x480 frames through the same pipeline at 30 Hz, in interleaved rounds;
/// each variant's runs, and under `pooled` its latencies over all the rounds' targets.
fn main_job(out: &Path, recording: &Path, frames: u64, rounds: u64) -> Value {
    let shipped = root().join("pipelines/default.toml");
    let dir = out.join("config").join("main-job-render-nice-0");
    std::fs::create_dir_all(&dir).unwrap();
    let ingest = std::fs::read_to_string(root().join("config/stages/ingest.toml")).unwrap().replace(
        "\"../worlds/default.toml\"",
        &format!("{:?}\nrender_nice = 0", root().join("config/worlds/default.toml")),
    );
    std::fs::write(dir.join("ingest.toml"), ingest).unwrap();
    let nice_0 = std::fs::read_to_string(&shipped)
        .unwrap()
        .replace("\"../config/stages/ingest.toml\"", &format!("{:?}", dir.join("ingest.toml")))
        .replace("\"../config", &format!("\"{}", root().join("config").display()));
    let nice_0_path = dir.join("pipeline.toml");
    std::fs::write(&nice_0_path, nice_0).unwrap();
    let live = |pipeline: &Path, name: &str| {
        with_steal(|| {
            let run_dir = out.join(name);
            let _ = std::fs::remove_dir_all(&run_dir);
            let status = Command::new(exe())
                .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance", "bench-main-job", "--out"])
                .arg(&run_dir)
                .arg(pipeline)
                .stdout(Stdio::null())
                .status()
                .expect("start reachline run");
            let s = read_json(&run_dir.join("summary.json"));
            assert!(status.success() && s["ok"] == json!(true), "{name} failed: see {}", run_dir.display());
            s
        })
    };
    let names = ["live-render-nice-10", "live-render-nice-0", "replay"];
    let mut runs: [Vec<Value>; 3] = Default::default();
    let mut pooled: [Option<Latencies>; 3] = [None, None, None];
    for round in 0..rounds {
        for (k, name) in names.iter().enumerate() {
            let s = match k {
                0 => live(&shipped, &format!("main-job-{name}")),
                1 => live(&nice_0_path, &format!("main-job-{name}")),
                _ => replay(recording, &shipped, &out.join("main-job-replay"), 30.0, 0),
            };
            let p = &s["latency_us"]["pipeline"];
            eprintln!(
                "round {}/{rounds}: main job, {name}: pipeline p50 {:.0} us, p99 {:.0} us, {:.1} % of the CPU stolen",
                round + 1,
                num(&p["p50"]),
                num(&p["p99"]),
                num(&s["steal_share"]) * 100.0
            );
            runs[k].push(figures(&s));
            let latencies = Latencies::of(&s);
            match &mut pooled[k] {
                Some(p) => p.merge(&latencies),
                None => pooled[k] = Some(latencies),
            }
        }
    }
    let mut out: Map<String, Value> = names.iter().zip(runs).map(|(n, r)| (n.to_string(), Value::Array(r))).collect();
    // Each variant's targets pooled over the rounds: a p99 of three times as many targets.
    let pooled: Map<String, Value> = names
        .iter()
        .zip(&pooled)
        .map(|(n, p)| (n.to_string(), p.as_ref().map_or(Value::Null, Latencies::figures)))
        .collect();
    out.insert("pooled".into(), Value::Object(pooled));
    Value::Object(out)
}
