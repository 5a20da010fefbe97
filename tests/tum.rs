//! A recorded RGB-D sequence through the real processes: the synthetic world is exported in the
//! TUM RGB-D layout (`reachline export-tum`), replayed by `pipelines/tum.toml` (ingest's `tum`
//! source), and the targets the pipeline publishes are scored against the world the folder came
//! from.
//!
//! A recording has no per-pixel ground truth, so the pipeline cannot score itself; this test
//! subscribes to the targets service like a controller and checks each target against the
//! world: seen from the true camera at its frame's time, the surface along the ray through it
//! must be where the target is. A wrong body pose (a mount applied the wrong way round, poses
//! out of step with frames) moves targets off the surfaces by centimetres or more.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use reachline_world::World;
use serde_json::Value;
use support::{collect_targets, start_run, surface_errors};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `pipelines/tum.toml` and its ingest config, copied to `dir` with the folder set to `seq` and
/// every other path made absolute.
fn pipeline_for(seq: &Path, dir: &Path) -> PathBuf {
    let config = root().join("config");
    let ingest = std::fs::read_to_string(config.join("stages/ingest_tum.toml"))
        .unwrap()
        .replace("\"../../runs/tum_default\"", &format!("{:?}", seq.display().to_string()))
        .replace("\"../", &format!("\"{}/", config.display()));
    std::fs::write(dir.join("ingest_tum.toml"), ingest).unwrap();
    let pipeline = std::fs::read_to_string(root().join("pipelines/tum.toml"))
        .unwrap()
        .replace(
            "\"../config/stages/ingest_tum.toml\"",
            &format!("{:?}", dir.join("ingest_tum.toml").display().to_string()),
        )
        .replace("\"../config", &format!("\"{}", config.display()));
    let path = dir.join("tum.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

#[test]
fn the_shipped_tum_pipeline_says_how_to_make_its_folder_when_it_is_missing() {
    // `pipelines/tum.toml` replays `runs/tum_default`, which a clean clone does not have (the
    // test above validates and runs a copy pointed at its own export).
    let pipeline = dir_with_missing_folder();
    let out = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("validate").arg(&pipeline).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{text}");
    assert!(text.contains("key `folder`") && text.contains("reachline export-tum"), "{text}");
}

fn dir_with_missing_folder() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("tum-missing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    pipeline_for(&dir.join("no_such_sequence"), &dir)
}

#[test]
fn a_tum_folder_of_the_synthetic_world_replays_to_targets_on_its_surfaces() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("tum-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let world_file = root().join("config/worlds/default.toml");
    let seq = dir.join("seq");
    let out = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("export-tum")
        .arg(&world_file)
        .args(["--frames", "90", "--out"])
        .arg(&seq)
        .output()
        .unwrap();
    assert!(out.status.success(), "export-tum: {}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("90 frames (640x480)"));

    let pipeline = pipeline_for(&seq, &dir);
    let instance = format!("t-tum-{}", std::process::id());
    let run_dir = dir.join("run");
    let (mut run, log, drain) = start_run(&instance, &run_dir, &pipeline);
    let targets = collect_targets(&instance, 60);
    let status = run.0.wait().unwrap();
    let rest = drain.join().unwrap();
    let text = std::fs::read_to_string(run_dir.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run: {status}\n{log}{rest}\n{text}");
    let s: Value = serde_json::from_str(&text).unwrap();
    // Every pair of the folder (90: the pipeline's 300 is more than there are) went through.
    assert_eq!((s["frames_captured"].as_u64(), s["frames_processed"].as_u64()), (Some(90), Some(90)), "{s:#}");
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "{text}");
    assert!(reachline_wire::service::instance_files(&instance).unwrap().is_empty());
    assert_eq!(s["accuracy"]["world_error_m"]["n"], 0, "a recording has no ground truth to score: {s:#}");

    let world = World::load(&world_file).unwrap();
    let errors = surface_errors(&world, &targets);
    assert!(errors.len() >= 20, "only {} targets from the first 60 frames", errors.len());
    let p50 = errors[errors.len() / 2];
    eprintln!(
        "{} targets, distance to the surface along the ray: p50 {:.2} mm, max {:.2} mm",
        errors.len(),
        p50 * 1e3,
        errors[errors.len() - 1] * 1e3
    );
    assert!(p50 < 0.005, "p50 {p50} m");
    let _ = std::fs::remove_dir_all(&dir);
}
