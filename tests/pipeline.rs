//! End-to-end: the real stage processes, started by `reachline run` from the shipped pipeline
//! files, scored against the synthetic world's ground truth.
//!
//! Each run gets its own instance name, so its services and iceoryx2 files are its own; the test
//! checks both the launcher's own account (`shm_leftovers`) and, independently, that no file with
//! the instance's prefix is left in `/dev/shm` or the iceoryx2 root. Runs are serialised: each is
//! six processes at 30 Hz on a 2-core machine.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use reachline_wire::service::FRAMES;
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `pipeline` for `frames` frames as `instance` and returns its summary.
fn run(pipeline: &Path, frames: u64, instance: &str) -> Value {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pipeline-runs").join(instance);
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", &frames.to_string(), "--instance", instance, "--out"])
        .arg(&out)
        .arg(pipeline)
        .status()
        .expect("start reachline run");
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    let summary: Value = serde_json::from_str(&text).expect("summary.json is JSON");
    assert!(status.success(), "reachline run failed: {status}\n{text}");
    // The file matches its published schema, checked by an independent validator, and reads
    // back as the type the launcher wrote it from.
    let errors = schema_errors(&summary);
    assert!(errors.is_empty(), "summary.json does not match {SUMMARY_SCHEMA}:\n{}\n{text}", errors.join("\n"));
    let typed: reachline_launch::summary::Summary =
        serde_json::from_str(&text).expect("summary.json reads as a Summary");
    assert_eq!(serde_json::to_value(&typed).unwrap(), summary, "read back and written again, the summary is the same");
    // Nothing of the run is left: the launcher says so, and the file system agrees.
    assert_eq!(summary["shm_leftovers"], Value::Array(vec![]), "{text}");
    let left = reachline_wire::service::instance_files(instance).expect("list files");
    assert!(left.is_empty(), "iceoryx2 files left behind: {left:?}");
    for (name, exit) in summary["stage_exits"].as_object().expect("stage_exits") {
        assert_eq!(exit["code"], 0, "stage {name} did not exit cleanly: {exit}");
    }
    summary
}

const SUMMARY_SCHEMA: &str = "crates/report/schemas/summary.schema.json";

/// What the JSON Schema validator (the `jsonschema` crate, draft 2020-12) finds wrong with a
/// summary: one line per error, empty when it matches.
fn schema_errors(summary: &Value) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(SUMMARY_SCHEMA)).expect("the summary schema");
    let schema: Value = serde_json::from_str(&text).expect("the summary schema is JSON");
    let validator = jsonschema::draft202012::new(&schema).expect("the summary schema is a valid draft 2020-12 schema");
    validator.iter_errors(summary).map(|e| format!("{}: {e}", e.instance_path())).collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_default_pipeline_places_targets_at_the_true_points_and_shuts_down_cleanly() {
    let s = run(&root().join("pipelines/default.toml"), 90, &format!("t-default-{}", std::process::id()));
    assert_eq!(s["frames_captured"], 90, "{s:#}");
    // Every frame reached backproject: nothing was lost between the processes.
    assert_eq!(s["frames_processed"], 90, "{s:#}");
    assert!(s["detections"].as_u64().unwrap() >= 3 * 90, "{s:#}");
    assert!(s["targets_published"].as_u64().unwrap() > 0, "no reachable target: {s:#}");
    // The recorder runs at nice 10 (`nice = 10`), the stages that carry a frame as started.
    let sched = |stage: &str| s["stage_exits"][stage]["scheduling"].clone();
    assert_eq!(sched("record"), serde_json::json!({ "policy": "normal", "nice": 10 }), "{:#}", s["stage_exits"]);
    assert_eq!(sched("detect"), serde_json::json!({ "policy": "normal", "nice": 0 }), "{:#}", s["stage_exits"]);
    // The far side of the lap is out of the arm's reach (the UR10 of config/workspaces/
    // mobile_ur10.toml has no joint solution there), and counted as such.
    assert!(s["rejected"]["no_ik_solution"].as_u64().unwrap_or(0) > 0, "{s:#}");
    let acc = &s["accuracy"]["world_error_m"];
    assert!(acc["n"].as_u64().unwrap() >= 3 * 90, "{s:#}");
    // Depth noise is 1 mm + 1 mm/m^2 (about 3 mm at 1.5 m); the median window and edge pixels add a little.
    assert!(f(&acc["p50"]) < 0.005, "median world error {} m", acc["p50"]);
    assert!(f(&acc["p90"]) < 0.02, "p90 world error {} m", acc["p90"]);
    let e2e = &s["latency_us"]["e2e"];
    assert!(e2e["n"].as_u64().unwrap() > 0 && f(&e2e["p50"]) >= 8000.0, "the camera's 8 ms is part of e2e: {e2e}");
    // The stages' work on a target's path is part of its pipeline latency, never more.
    let (pipeline, work) = (&s["latency_us"]["pipeline"], &s["latency_us"]["pipeline_work"]);
    assert_eq!(work["n"], pipeline["n"], "a work sum for every published target: {work} {pipeline}");
    assert!(f(&work["p50"]) > 0.0 && f(&work["max"]) <= f(&pipeline["max"]), "work {work} within pipeline {pipeline}");
    for stage in ["ingest", "detect", "backproject", "reach"] {
        assert!(s["latency_us"]["stages"][stage]["n"].as_u64().unwrap_or(0) > 0, "no {stage} hop in the trails: {s:#}");
    }
    // The schema check in `run` can fail: this run's summary, spoiled, is refused.
    assert!(s["recording"].is_object(), "the default pipeline records: {s:#}");
    for (what, spoil) in [
        ("a count as a string", &(|s: &mut Value| s["frames_captured"] = "90".into()) as &dyn Fn(&mut Value)),
        ("a negative count", &|s| s["boundaries"][FRAMES.name()]["consumers"]["detect"]["lost"] = (-1).into()),
        ("a missing key", &|s| _ = s.as_object_mut().unwrap().remove("stage_exits")),
        ("an unknown key", &|s| s["latency_us"]["e2e"]["p75"] = 1.0.into()),
        ("a percentile that is not a number", &|s| s["accuracy"]["world_error_m"]["p50"] = "small".into()),
    ] {
        let mut bad = s.clone();
        spoil(&mut bad);
        assert_ne!(bad, s, "{what}: nothing changed");
        assert!(!schema_errors(&bad).is_empty(), "{what}: accepted");
    }
}

#[test]
fn capture_time_lookups_stay_accurate_on_a_moving_base_where_latest_lookups_do_not() {
    // A camera that delivers its frames 40 ms after capture (a USB camera with on-board
    // processing), so the newest robot state is 40 ms ahead of the image. One pipeline looks
    // X_WB up at the capture time, the other takes the newest sample; same frames, same noise.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lookup-policies");
    std::fs::create_dir_all(&dir).unwrap();
    let config = root().join("config");
    let ingest = std::fs::read_to_string(config.join("stages/ingest.toml"))
        .unwrap()
        .replace("camera_latency_ms = 8.0", "camera_latency_ms = 40.0")
        .replace("\"../worlds", &format!("\"{}/worlds", config.display()));
    std::fs::write(dir.join("ingest_slow_camera.toml"), ingest).unwrap();
    let text = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("../config/stages/ingest.toml", &dir.join("ingest_slow_camera.toml").display().to_string())
        .replace("\"../config", &format!("\"{}", config.display()));
    let capture_file = dir.join("capture_time.toml");
    let latest_file = dir.join("latest.toml");
    std::fs::write(&capture_file, &text).unwrap();
    std::fs::write(&latest_file, text.replace("stages/backproject.toml", "stages/backproject_latest.toml")).unwrap();
    let id = std::process::id();
    let capture = run(&capture_file, 60, &format!("t-capture-{id}"));
    let naive = run(&latest_file, 60, &format!("t-latest-{id}"));
    let (c, l) = (&capture["accuracy"]["world_error_m"], &naive["accuracy"]["world_error_m"]);
    eprintln!("world error p50: capture time {} m, latest {} m", c["p50"], l["p50"]);
    assert!(f(&c["p50"]) < 0.003, "{c}");
    // 40 ms at 0.6 m/s and 0.4 rad/s: millimetres of smear on every target.
    assert!(f(&l["p50"]) > 2.5 * f(&c["p50"]), "latest {l} vs capture time {c}");
    // Held 40 ms old, every target is also stale at the 20 ms gate: none reaches a controller.
    assert_eq!(naive["targets_published"], 0, "{naive:#}");
    assert!(naive["rejected"]["stale"].as_u64().unwrap_or(0) > 0, "{naive:#}");
}

#[test]
fn a_calibration_run_refines_the_extrinsic_and_the_targets_follow() {
    let s = run(&root().join("pipelines/calibration.toml"), 240, &format!("t-calib-{}", std::process::id()));
    let versions = s["calibration"]["extrinsics"].as_array().expect("extrinsics");
    assert!(versions.len() >= 2, "refine never published a refined extrinsic: {s:#}");
    let (first, last) = (&versions[0], &versions[versions.len() - 1]);
    assert_eq!(first["source"], "config");
    assert_eq!(last["source"], "refined");
    // The configured extrinsic is 27 mm and about 1.9 degrees off.
    assert!(f(&first["translation_error_mm"]) > 20.0, "{first}");
    assert!(f(&last["translation_error_mm"]) < 5.0, "{last}");
    assert!(f(&last["rotation_error_deg"]) < 0.3 * f(&first["rotation_error_deg"]), "{first} -> {last}");
    let by = s["accuracy"]["by_extrinsic"].as_object().expect("by_extrinsic");
    let before = f(&by["v1"]["p50"]);
    let after_key = format!("v{}", last["version"]);
    let after = f(&by.get(&after_key).unwrap_or_else(|| panic!("no targets placed with {after_key}: {s:#}"))["p50"]);
    eprintln!("world error p50: {before} m with the configured extrinsic, {after} m with {after_key}");
    assert!(after < 0.5 * before, "before {before} after {after}");
}

#[test]
fn validate_accepts_the_shipped_pipelines_and_names_what_is_wrong_in_a_bad_one() {
    // Every shipped pipeline file.
    let mut shipped: Vec<PathBuf> = std::fs::read_dir(root().join("pipelines"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        // tum.toml replays a folder a clean clone does not have: tests/tum.rs validates and runs
        // it against a fresh export, and checks the message when the folder is missing.
        .filter(|p| !p.ends_with("tum.toml"))
        // Likewise rosbag.toml and its bag (tests/rosbag.rs).
        .filter(|p| !p.ends_with("rosbag.toml"))
        // ros2.toml's bridge and ros2_live.toml's source need the `dds` feature; without it,
        // validate says so.
        .filter(|p| cfg!(feature = "dds") || !(p.ends_with("ros2.toml") || p.ends_with("ros2_live.toml")))
        // gstreamer.toml's webcam needs the `gstreamer` feature and v4l2src (GStreamer's
        // plugins-good): tests/gstreamer.rs validates it where it can; without the feature,
        // validate says so.
        .filter(|p| !p.ends_with("gstreamer.toml"))
        // calibration_images.toml's target stage needs the `apriltag` feature (libapriltag);
        // without it, validate says so.
        .filter(|p| cfg!(feature = "apriltag") || !p.ends_with("calibration_images.toml"))
        // live.toml's recorder serves a live view, which needs the `live` feature.
        .filter(|p| cfg!(feature = "live") || !p.ends_with("live.toml"))
        .collect();
    shipped.sort();
    assert!(shipped.len() >= 2, "{shipped:?}");
    let out = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("validate").args(&shipped).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(String::from_utf8_lossy(&out.stdout).matches(": ok").count(), shipped.len());
    // Each with the feature it needs, and whether this build has it.
    let needs = [
        ("ros2.toml", "the bridge stage", "dds", cfg!(feature = "dds")),
        ("ros2_live.toml", "the ingest (source = \"ros2\") stage", "dds", cfg!(feature = "dds")),
        ("gstreamer.toml", "the ingest (source = \"gstreamer\") stage", "gstreamer", cfg!(feature = "gstreamer")),
        ("calibration_images.toml", "the target stage", "apriltag", cfg!(feature = "apriltag")),
        ("live.toml", "the record ([live]) stage", "live", cfg!(feature = "live")),
    ];
    for (pipeline, what, feature, built) in needs {
        if !built {
            let out = Command::new(env!("CARGO_BIN_EXE_reachline"))
                .arg("validate")
                .arg(root().join("pipelines").join(pipeline))
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&out.stdout);
            let build = format!("--features {feature}");
            assert!(!out.status.success() && text.contains(what) && text.contains(&build), "{text}");
        }
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad-pipelines");
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", root().join("config").display()));
    for (name, from, to, expect) in [
        ("unknown_key", "frames = 300", "frame = 300", "unknown field `frame`"),
        ("misspelled_kind", "kind = \"detect\"", "kind = \"detector\"", "unknown stage kind \"detector\""),
        ("dangling_input", "outputs = [\"verdicts\"]", "outputs = [\"verdict\"]", "\"verdict\" is not a port"),
        ("missing_file", "publish.toml", "publsh.toml", "publsh.toml does not exist"),
        ("negative_budget", "latency_budget_ms = 20.0", "latency_budget_ms = -1.0", "latency_budget_ms"),
        ("bad_stage_config", "colour_blobs.toml", "../stages/reach.toml", "stage \"detect\""),
        ("zero_stage_budget", "budget_ms = 1.0", "budget_ms = 0.0", "key `budget_ms`"),
    ] {
        assert!(good.contains(from), "{name}: {from}");
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, good.replacen(from, to, 1)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("validate").arg(&path).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{name} was accepted");
        assert!(text.contains(expect), "{name}: {text}");
    }
}

/// Copies `config/` to `dir`, applies `change` (file under config/, from, to) and validates the
/// default pipeline against the copy.
fn validate_with(dir: &Path, change: (&str, &str, &str)) -> (bool, String) {
    let _ = std::fs::remove_dir_all(dir);
    copy_dir(&root().join("config"), &dir.join("config"));
    let (file, from, to) = change;
    let path = dir.join("config").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{file}: {from}");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    let pipeline = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", dir.join("config").display()));
    std::fs::write(dir.join("pipeline.toml"), pipeline).unwrap();
    let out =
        Command::new(env!("CARGO_BIN_EXE_reachline")).arg("validate").arg(dir.join("pipeline.toml")).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).to_string())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn validate_names_the_file_and_key_of_each_bad_config_before_anything_starts() {
    let frames = "workspaces/mobile_manipulator_frames.toml";
    let arm_base = "child = \"arm_base\"\ntranslation_m = [0.1, 0.0, 0.45]\nrpy_deg = [0.0, 0.0, 0.0]";
    let cycle = "[[static]]\nparent = \"arm_base\"\nchild = \"base_link\"\ntranslation_m = [0.0, 0.0, 0.0]\nrpy_deg = [0.0, 0.0, 0.0]\n\n[[dynamic]]";
    let sheared = "child = \"arm_base\"\ntranslation_m = [0.1, 0.0, 0.45]\nrotation_matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.1, 1.0]]";
    // Publish re-checking against the repository's workspace while reach uses the copy's.
    let other_reach = format!("reach = \"{}\"", root().join("config/stages/reach.toml").display());
    type Case<'a> = (&'a str, (&'a str, &'a str, &'a str), &'a [&'a str]);
    let cases: [Case; 7] = [
        (
            "a gate that re-checks targets against another workspace than reach's",
            ("stages/publish.toml", "reach = \"reach.toml\"", &other_reach),
            &[
                "stage \"publish\" re-checks targets against workspace",
                "but stage \"reach\" places them in",
                "name the reach stage's config in publish's `reach`",
            ],
        ),
        (
            "a camera file whose resolution disagrees with the frames",
            ("stages/backproject.toml", "realsense_d435i_ir_left.yaml", "rational_polynomial_example.yaml"),
            &[
                "stage \"backproject\": camera file",
                "rational_polynomial_example.yaml is 1280x720 but the frames are 640x480",
                "worlds/default.toml",
            ],
        ),
        (
            "a rotation that is not orthonormal",
            (frames, arm_base, sheared),
            &[
                "mobile_manipulator_frames.toml: static[0] (base_link -> arm_base) key `rotation_matrix`: rotation matrix is not orthonormal",
            ],
        ),
        (
            "a cycle in the frame tree",
            (frames, "[[dynamic]]", cycle),
            &["static[1] (arm_base -> base_link)", "would create a cycle"],
        ),
        (
            "a missing link in the frame tree",
            (frames, "child = \"arm_base\"", "child = \"arm_mount\""),
            &["reach.toml: reach key `frames`", "no base_link -> arm_base transform: unknown frame 'arm_base'"],
        ),
        (
            "a workspace mesh that is not closed",
            ("workspaces/meshes/mobile_base_chassis.obj", "f ", "# f "),
            &["obstacle[0] \"chassis\" key `file`", "mobile_base_chassis.obj: the mesh is open"],
        ),
        (
            "a mount angle that is not a number",
            ("worlds/default.toml", "link_rpy_deg = [0.0, 25.0, 0.0]", "link_rpy_deg = [0.0, 25.0, \"x\"]"),
            &["worlds/default.toml", "line 24", "invalid type: string \"x\", expected f64"],
        ),
    ];
    for (k, (what, change, expect)) in cases.into_iter().enumerate() {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("bad-config-{k}"));
        let (ok, text) = validate_with(&dir, change);
        assert!(!ok, "{what}: accepted\n{text}");
        for e in expect {
            assert!(text.contains(e), "{what}: expected {e:?} in\n{text}");
        }
        println!("{what}:\n  {}", text.trim());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn ctrl_c_stops_the_run_cleanly_and_drains_what_was_captured() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let instance = format!("t-sigint-{}", std::process::id());
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pipeline-runs").join(&instance);
    let _ = std::fs::remove_dir_all(&out);
    // Unbounded: only the interrupt ends it.
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--duration", "600", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(root().join("pipelines/default.toml"))
        .spawn()
        .unwrap();
    // Wait until frames flow, then interrupt the launcher as a terminal's Ctrl-C would.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while !out.join("logs/ingest.log").exists() && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    std::thread::sleep(std::time::Duration::from_secs(4));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written on Ctrl-C");
    let s: Value = serde_json::from_str(&text).unwrap();
    assert!(status.success(), "{status}: {text}");
    let captured = s["frames_captured"].as_u64().unwrap();
    assert!(captured > 10, "{s:#}");
    // Drained, not dropped: every captured frame was processed.
    assert_eq!(s["frames_processed"].as_u64().unwrap(), captured, "{s:#}");
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "{s:#}");
    assert!(reachline_wire::service::instance_files(&instance).unwrap().is_empty());
}
