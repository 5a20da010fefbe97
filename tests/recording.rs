//! The record stage: a run of the default pipeline leaves `DIR/recording.mcap`, with a channel
//! per boundary holding exactly what the stages say they sent; a recorder killed with SIGKILL
//! leaves a file readable up to its last whole chunk; and a reader that is not ours (the PyPI
//! `mcap` package, with Foxglove's published schemas) decodes every message. The run's report and
//! evidence record are recomputed from the raw records and validated against their schema.

mod support;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use reachline_wire::service::{DEPTH, DETECTIONS, EXTRINSIC, FRAMES, GATED, POINTS, STATE, TARGETS, TRUTH, VERDICTS};
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("recording").join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs the default pipeline (which records) for `frames` frames; returns the summary.
fn run(frames: u64, instance: &str, out: &Path) -> Value {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance", instance, "--out"])
        .arg(out)
        .arg(root().join("pipelines/default.toml"))
        .status()
        .unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run: {status}\n{text}");
    serde_json::from_str(&text).unwrap()
}

fn n(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

#[test]
fn every_boundary_is_recorded_with_the_counts_its_stages_report() {
    let out = scratch("counts");
    let instance = format!("t-rec-{}", std::process::id());
    let s = run(90, &instance, &out);
    let rec = reachline_record::read(out.join("recording.mcap")).expect("the recording reads");
    assert!(!rec.truncated, "a finished recording is whole");
    let topic = |b: &str| format!("reachline/{instance}/{b}");
    let count = |b: &str| rec.message_counts.get(&topic(b)).copied().unwrap_or(0);
    let stage = |name: &str, group: &str, key: &str| s["stages"][name][group][key].as_u64().unwrap_or(0);

    // What each producer says it sent is what the file holds.
    let captured = n(&s["frames_captured"]);
    assert_eq!(captured, 90);
    for b in [FRAMES.name(), DEPTH.name()] {
        assert_eq!(count(b) + n(&s["recording"]["subsampled"][b]), captured, "{b}: recorded + subsampled = captured");
        assert_eq!(count(b), captured.div_ceil(10), "{b}: one frame in 10 is recorded");
    }
    assert_eq!(count("camera_info"), count(FRAMES.name()));
    assert_eq!(count(STATE.name()), stage("ingest", "counters", "states"));
    assert_eq!(count(TRUTH.name()), stage("ingest", "counters", "truth"));
    assert_eq!(count(DETECTIONS.name()), stage("detect", "counters", "frames"));
    assert_eq!(count(POINTS.name()), n(&s["frames_processed"]));
    assert_eq!(count(VERDICTS.name()), n(&s["detections"]), "one verdict per detection");
    assert_eq!(count(TARGETS.name()), n(&s["targets_published"]));
    assert_eq!(count(&format!("{}/latency", TARGETS.name())), count(TARGETS.name()));
    assert_eq!(count(&format!("{}/latency", GATED.name())), n(&s["detections"]), "every verdict's fate");
    assert_eq!(count(&format!("{}/scene", TARGETS.name())), count(TARGETS.name()));
    assert!(count(EXTRINSIC.name()) >= 1 && count(&format!("{}/tf", EXTRINSIC.name())) == count(EXTRINSIC.name()));
    // ... and what the recorder says it wrote.
    for (channel, recorded) in s["recording"]["recorded"].as_object().unwrap() {
        assert_eq!(count(channel), n(recorded), "{channel}");
    }
    assert!(s["recording"]["not_recorded"].is_null(), "{:#}", s["recording"]);
    // Nothing was missed, and the summary says so per channel. (Refine's first extrinsic goes
    // out before the recorder subscribes; it re-sends every 100 ms.)
    let lost = s["recording"]["lost"].as_object().expect("lost per channel");
    for b in [FRAMES, DEPTH]
        .map(|b| b.id())
        .into_iter()
        .chain([STATE.id(), TRUTH.id(), DETECTIONS.id(), POINTS.id(), VERDICTS.id(), TARGETS.id()])
        .map(|b| b.name())
    {
        assert_eq!(lost.get(b).and_then(Value::as_u64), Some(0), "{b}: {:#}", s["recording"]);
    }
    assert!(lost[EXTRINSIC.name()].as_u64().unwrap() <= 1, "{:#}", s["recording"]);

    // The run can be reproduced from the file: the pipeline and every config it loaded.
    let run = rec.run().unwrap().expect("reachline.run metadata");
    assert_eq!(run.pipeline, std::fs::read_to_string(root().join("pipelines/default.toml")).unwrap());
    assert_eq!(run.seed, 20261214, "the world's seed");
    let world = run.configs.iter().find(|(k, _)| k.ends_with("config/worlds/default.toml")).expect("world file");
    assert_eq!(world.1, &std::fs::read_to_string(root().join("config/worlds/default.toml")).unwrap());
    assert!(run.configs.keys().all(|k| !k.contains("..")), "{:?}", run.configs.keys());

    // The report, recomputed here from the raw latency records with nothing of its code.
    let o = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "reachline report: {}", show(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("| into detect |") && stdout.contains("budget"), "{stdout}");
    for f in ["report.md", "report.json", "latency_cdf.png", "e2e_timeline.png"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let report: Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let records_on = |boundary: &str| -> Vec<Value> {
        rec.messages_on(&topic(&format!("{boundary}/latency")))
            .map(|m| serde_json::from_slice(&m.data).unwrap())
            .collect()
    };
    // Capture to publish is the published targets'; the parts and the budgets, every verdict's.
    let targets = records_on(TARGETS.name());
    let records = records_on(GATED.name());
    assert_eq!(targets.len() as u64, n(&s["targets_published"]));
    assert_eq!(n(&report["targets"]), targets.len() as u64);
    assert_eq!(n(&report["verdicts"]), records.len() as u64);
    let published: Vec<&Value> = records.iter().filter(|r| r["verdict"] == "reachable").collect();
    assert_eq!(published.len(), targets.len(), "gated says reachable of exactly the published targets");
    let stale = records.iter().filter(|r| r["verdict"] == "stale").count() as u64;
    assert_eq!(n(&report["stale"]), stale);
    assert_eq!(s["rejected"]["stale"].as_u64().unwrap_or(0), stale, "{:#}", s["rejected"]);
    let nearest_rank = |mut v: Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
    };
    let i64_of = |v: &Value| v.as_i64().unwrap();
    let e2e_of = |r: &Value| {
        let hops = r["hops"].as_array().unwrap();
        (i64_of(&hops[hops.len() - 1]["send_ns"]) - i64_of(&r["capture_ns"])) as f64 * 1e-3
    };
    let e2e: Vec<f64> = targets.iter().map(e2e_of).collect();
    let every_e2e: Vec<f64> = records.iter().map(e2e_of).collect();
    let into_detect: Vec<f64> = records
        .iter()
        .map(|r| {
            let hops = r["hops"].as_array().unwrap();
            let k = hops.iter().position(|h| h["stage_name"] == "detect").expect("a detect hop");
            (i64_of(&hops[k]["recv_ns"]) - i64_of(&hops[k - 1]["send_ns"])) as f64 * 1e-3
        })
        .collect();
    let close = |a: f64, b: &Value| (a - b.as_f64().unwrap()).abs() < 1e-6;
    for q in [(0.5, "p50"), (0.99, "p99"), (1.0, "max")] {
        assert!(close(nearest_rank(e2e.clone(), q.0), &report["e2e_us"][q.1]), "e2e {}: {:#}", q.1, report["e2e_us"]);
    }
    let detect = report["components"].as_array().unwrap().iter().find(|c| c["name"] == "into detect").unwrap();
    assert!(close(nearest_rank(into_detect, 0.5), &detect["latency_us"]["p50"]), "{detect:#}");
    let budget_us = 20_000.0;
    let over = every_e2e.iter().filter(|&&x| x > budget_us).count();
    assert_eq!(report["violations"].as_array().unwrap().len(), over);
    assert_eq!(report["budget_ms"], 20.0);
    // Stage budgets from the pipeline file: detect's, recounted from the raw hops.
    let detect_budget =
        report["stage_budgets"].as_array().unwrap().iter().find(|b| b["stage"] == "detect").expect("detect's budget");
    assert_eq!(detect_budget["budget_us"], 1000.0);
    let detect_work: Vec<f64> = records
        .iter()
        .flat_map(|r| r["hops"].as_array().unwrap().iter().filter(|h| h["stage_name"] == "detect"))
        .map(|h| (i64_of(&h["send_ns"]) - i64_of(&h["recv_ns"])) as f64 * 1e-3)
        .collect();
    assert_eq!(n(&detect_budget["of"]) as usize, detect_work.len());
    assert_eq!(n(&detect_budget["over"]) as usize, detect_work.iter().filter(|&&w| w > 1000.0).count());

    // The evidence record carries the same numbers as the summary, and the inputs.
    let (_, evidence) = reachline_report::read_evidence(&out).expect("evidence.json reads");
    assert_eq!(evidence.inputs.pipeline, run.pipeline);
    assert_eq!(evidence.inputs.seed, 20261214);
    assert_eq!(evidence.outputs.targets_published, n(&s["targets_published"]));
    let e2e_metric = &evidence.metrics["latency.capture_to_publish"];
    assert_eq!(e2e_metric.p99, s["latency_us"]["e2e"]["p99"].as_f64());
    let labelled: u64 = evidence.failure_labels.values().map(|l| l.count).sum();
    assert_eq!(labelled, n(&s["detections"]), "every verdict has exactly one label");

    // Accuracy over the run, recomputed by the report from the recorded verdicts and truth
    // (exact), equals what the publish stage scored live (its HDR histogram: three significant
    // digits, the maximum exact).
    let acc = &report["accuracy"]["world_error_mm"];
    assert_eq!(n(&acc["n"]), n(&s["accuracy"]["world_error_m"]["n"]), "{acc:#}");
    for (q, tolerance) in [("p50", 1e-3), ("p99", 1e-3), ("max", 1e-12)] {
        let live = s["accuracy"]["world_error_m"][q].as_f64().unwrap() * 1e3;
        let exact = acc[q].as_f64().unwrap();
        assert!((exact - live).abs() <= exact * tolerance, "{q}: report {exact} vs live {live}");
    }
    assert!(out.join("accuracy_timeline.png").is_file());

    // A run compared with itself: the same inputs, and every ratio is 1.
    let o = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("compare").arg(&out).arg(&out).output().unwrap();
    assert!(o.status.success(), "reachline compare: {}", show(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("Same inputs"), "{table}");
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| |")).collect();
    assert!(rows.iter().any(|r| r.starts_with("| into detect p50")), "{table}");
    for r in &rows {
        assert!(r.ends_with("| 1.00 |") || r.ends_with("| - |"), "{r}");
    }
    let o =
        Command::new(env!("CARGO_BIN_EXE_reachline")).arg("compare").arg(&out).arg(out.join("nope")).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("nope"), "{}", show(&o));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_recorder_killed_with_sigkill_leaves_its_whole_chunks_readable() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let out = scratch("sigkill");
    let instance = format!("t-reckill-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--frames", "300", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(root().join("pipelines/default.toml"))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut pid = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("reachline run: started record (pid ") {
            pid = rest.trim_end_matches(')').parse::<u32>().ok();
        }
        if line.contains("stages ready") {
            break;
        }
    }
    let pid = pid.expect("the launcher names the recorder's pid");
    // Three seconds of frames: chunks close every second.
    std::thread::sleep(Duration::from_millis(3500));
    let killed_at = Instant::now();
    assert!(Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap().success());
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    assert!(killed_at.elapsed() < Duration::from_secs(30));
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The shipped pipeline restarts the recorder: the run ends well, and the new process
    // writes a file of its own beside the cut-off one.
    assert!(status.success(), "the recorder is restarted and the run ends well: {}", rest.join("\n"));
    let restarts = &summary["stage_exits"]["record"]["restarts"];
    assert_eq!(restarts, &serde_json::json!(["signal: 9 (SIGKILL)"]), "{:#}", summary["stage_exits"]);
    let second = reachline_record::read(out.join("recording.1.mcap")).expect("the restarted recorder's file");
    assert!(!second.truncated, "the restarted recorder finished its file");
    assert_eq!(summary["shm_leftovers"], Value::Array(vec![]), "the dead recorder's files are cleaned");

    let rec = reachline_record::read(out.join("recording.mcap")).expect("a cut-off recording still reads");
    assert!(rec.truncated, "no footer: the reader says the file was cut off");
    assert!(rec.chunks >= 2, "{} chunks", rec.chunks);
    let frames = rec.message_counts.get(&format!("reachline/{instance}/frames")).copied().unwrap_or(0);
    let states = rec.message_counts.get(&format!("reachline/{instance}/state")).copied().unwrap_or(0);
    // 3.5 s at 30 Hz with one frame in 10 and 200 Hz state; at most the last second is lost.
    assert!(frames >= 5 && states >= 400, "frames {frames}, states {states}");
    assert!(rec.run().unwrap().is_some(), "the run metadata was written first");
    // The report works on what is left, and says the file was cut off.
    let o = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "reachline report: {}", show(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("was cut off"), "{}", show(&o));
    let _ = std::fs::remove_dir_all(&out);
}

fn show(o: &Output) -> String {
    format!(
        "{}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn the_pypi_mcap_reader_decodes_every_message_with_foxglove_schemas() {
    let python = support::venv_python("venv-mcap", "requirements-mcap.txt");
    let out = scratch("python");
    let instance = format!("t-recpy-{}", std::process::id());
    run(60, &instance, &out);
    let file = out.join("recording.mcap");
    let check = |args: &[&str], file: &Path| {
        Command::new(&python).arg(root().join("tools/python/check_mcap.py")).args(args).arg(file).output().unwrap()
    };
    let o = check(&[], &file);
    assert!(o.status.success(), "check_mcap.py: {}", show(&o));
    let report: Value = serde_json::from_slice(&o.stdout).expect("check_mcap.py prints JSON");
    assert_eq!(report["failures"], 0);
    // The run's evidence record validates against its published JSON Schema, and a record
    // missing its inputs does not.
    let evidence = |file: &Path| {
        Command::new(&python).arg(root().join("tools/python/check_evidence.py")).arg(file).output().unwrap()
    };
    let o = evidence(&out);
    assert!(o.status.success(), "check_evidence.py: {}", show(&o));
    let mut broken: Value = serde_json::from_str(&std::fs::read_to_string(out.join("evidence.json")).unwrap()).unwrap();
    broken.as_object_mut().unwrap().remove("inputs");
    std::fs::write(out.join("broken.json"), broken.to_string()).unwrap();
    let o = evidence(&out.join("broken.json"));
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("inputs"), "{}", show(&o));
    let rec = reachline_record::read(&file).unwrap();
    for (topic, count) in &rec.message_counts {
        // check_mcap.py lists the channels that have messages (the log channel may have none).
        assert_eq!(report["channels"][topic].as_u64().unwrap_or(0), *count, "{topic}: the two readers agree");
    }
    // Cut in half, as a crash would: both readers keep the same whole chunks.
    let bytes = std::fs::read(&file).unwrap();
    let cut = out.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let ours = reachline_record::read(&cut).unwrap();
    assert!(ours.truncated);
    let o = check(&[], &cut);
    assert!(!o.status.success(), "a cut file is reported: {}", show(&o));
    let o = check(&["--allow-truncated"], &cut);
    assert!(o.status.success(), "check_mcap.py --allow-truncated: {}", show(&o));
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(n(&report["messages"]), ours.messages.len() as u64, "both readers keep the same messages");
    let _ = std::fs::remove_dir_all(&out);
}
