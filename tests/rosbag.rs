//! A ROS 2 bag written by software no one here wrote, through the real processes: the synthetic
//! world is exported in the TUM layout (`reachline export-tum`), the PyPI `rosbags` package
//! writes it as a ROS 2 bag in MCAP storage (`tools/python/write_rosbag.py`: CDR
//! `sensor_msgs/msg/Image` colour and depth, `CameraInfo`, `/tf` world → base_link and
//! `/tf_static`), and `pipelines/rosbag.toml` (ingest's `rosbag` source) replays it. The targets
//! are scored against the world as the TUM test scores them, to the same accuracy; the malformed
//! messages the script adds are each refused under their reason and counted.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

use reachline_world::World;
use serde_json::Value;
use support::{
    collect_targets, export_tum, mount_args, repo, scratch, show, start_run, surface_errors, venv_python,
    write_camera_json,
};

/// One pipeline at a time: two on 2 cores would make each other's targets stale.
static ONE_PIPELINE: Mutex<()> = Mutex::new(());

fn world_file() -> PathBuf {
    repo().join("config/worlds/default.toml")
}

/// Exports `frames` frames of the default world into `dir/seq`.
fn export(dir: &Path, frames: u64) -> PathBuf {
    export_tum(&world_file(), dir, frames)
}

/// `write_rosbag.py SEQ BAG` with the world's camera (its fx scaled by `fx_scale`) and its
/// configured mount, and `args`.
fn write_bag(seq: &Path, bag: &Path, fx_scale: f64, args: &[&str]) -> Output {
    let world = World::load(&world_file()).unwrap();
    let camera_json = bag.with_extension("camera.json");
    write_camera_json(&world, fx_scale, &camera_json);
    let python = venv_python("venv-rosbags", "requirements-rosbag.txt");
    Command::new(python)
        .arg(repo().join("tools/python/write_rosbag.py"))
        .arg(seq)
        .arg(bag)
        .arg("--camera-json")
        .arg(&camera_json)
        .arg("--mount")
        .args(mount_args(&world))
        .args(args)
        .output()
        .expect("run write_rosbag.py")
}

/// `pipelines/rosbag.toml` and its ingest config, copied to `dir` with the bag set to `bag`, the
/// body's pose from `/odom` instead of `/tf` if `odometry`, and every other path made absolute.
fn pipeline_for(bag: &Path, dir: &Path, odometry: bool) -> PathBuf {
    let config = repo().join("config");
    let ingest = std::fs::read_to_string(config.join("stages/ingest_rosbag.toml"))
        .unwrap()
        .replace("\"../../runs/rosbag_default\"", &format!("{:?}", bag.display().to_string()))
        .replace("\"../", &format!("\"{}/", config.display()));
    let tf = "tf_topic = \"/tf\"";
    assert!(ingest.contains(tf), "{ingest}");
    let ingest = if odometry { ingest.replace(tf, "odometry_topic = \"/odom\"") } else { ingest };
    std::fs::write(dir.join("ingest_rosbag.toml"), ingest).unwrap();
    // Publish re-checks every target against the workspace reach placed it in.
    let publish = std::fs::read_to_string(config.join("stages/publish.toml"))
        .unwrap()
        .replace("\"reach.toml\"", &format!("{:?}", config.join("stages/reach_envelope.toml").display().to_string()));
    std::fs::write(dir.join("publish.toml"), publish).unwrap();
    let pipeline = std::fs::read_to_string(repo().join("pipelines/rosbag.toml"))
        .unwrap()
        .replace(
            "\"../config/stages/ingest_rosbag.toml\"",
            &format!("{:?}", dir.join("ingest_rosbag.toml").display().to_string()),
        )
        // The bag's geometry is what is scored here, on every target of the near side: the shell
        // envelope accepts all of them, where the UR10 refuses those its links cannot reach past
        // the chassis.
        .replace("\"../config/stages/reach.toml\"", "\"../config/stages/reach_envelope.toml\"")
        .replace("\"../config/stages/publish.toml\"", &format!("{:?}", dir.join("publish.toml").display().to_string()))
        .replace("\"../config", &format!("\"{}", config.display()));
    let path = dir.join("rosbag.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

/// Runs the bag through the pipeline; returns the summary and the targets of frames before
/// `until_seq`, scored against the world (p50 of the distance to the surface, m).
fn replay(name: &str, dir: &Path, bag: &Path, odometry: bool, until_seq: u64) -> (Value, f64) {
    let _one = ONE_PIPELINE.lock().unwrap_or_else(|p| p.into_inner());
    let pipeline = pipeline_for(bag, dir, odometry);
    let instance = format!("t-bag-{name}-{}", std::process::id());
    let run_dir = dir.join("run");
    let (mut run, log, drain) = start_run(&instance, &run_dir, &pipeline);
    let targets = collect_targets(&instance, until_seq);
    let status = run.0.wait().unwrap();
    let rest = drain.join().unwrap();
    let text = std::fs::read_to_string(run_dir.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run: {status}\n{log}{rest}\n{text}");
    let s: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "{text}");

    let errors = surface_errors(&World::load(&world_file()).unwrap(), &targets);
    assert!(errors.len() >= 20, "only {} targets from the first {until_seq} frames", errors.len());
    let p50 = errors[errors.len() / 2];
    eprintln!(
        "{name}: {} targets, distance to the surface along the ray: p50 {:.2} mm, max {:.2} mm",
        errors.len(),
        p50 * 1e3,
        errors[errors.len() - 1] * 1e3
    );
    (s, p50)
}

#[test]
fn a_rosbags_bag_of_the_synthetic_world_replays_to_targets_on_its_surfaces_and_refuses_bad_messages() {
    let dir = scratch("rosbag-rgb8");
    let seq = export(&dir, 60);
    let bag = dir.join("bag");
    let o = write_bag(&seq, &bag, 1.0, &["--faults"]);
    assert!(o.status.success(), "write_rosbag.py: {}", show(&o));
    let said: Value = serde_json::from_slice(&o.stdout).expect("write_rosbag.py prints its summary");
    assert_eq!(said["frames"], 60, "{said}");

    let (s, p50) = replay("rgb8", &dir, &bag, false, 45);
    // Every pair of the bag (60: the pipeline's 300 is more than there are) went through.
    assert_eq!((s["frames_captured"].as_u64(), s["frames_processed"].as_u64()), (Some(60), Some(60)), "{s:#}");
    assert!(p50 < 0.005, "p50 {p50} m");
    // Each bad message the script wrote is refused under its reason, and nothing else is.
    let refused = &s["stages"]["ingest"]["labelled"]["rejected_ros"];
    let faults = said["faults"].as_object().unwrap();
    assert!(faults.len() >= 6, "{said}");
    for (label, n) in faults {
        assert_eq!(&refused[label], n, "{label}: {refused:#}");
    }
    assert_eq!(refused.as_object().map_or(0, |r| r.len()), faults.len(), "{refused:#}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bgr8_colour_32fc1_depth_in_metres_and_the_pose_from_odometry_place_the_same_targets() {
    let dir = scratch("rosbag-bgr8");
    let seq = export(&dir, 45);
    let bag = dir.join("bag");
    let o = write_bag(&seq, &bag, 1.0, &["--color-encoding", "bgr8", "--depth-encoding", "32FC1", "--odometry"]);
    assert!(o.status.success(), "write_rosbag.py: {}", show(&o));
    let (s, p50) = replay("bgr8", &dir, &bag, true, 40);
    assert_eq!(s["frames_processed"], 45, "{s:#}");
    assert!(p50 < 0.005, "p50 {p50} m");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bag_whose_camera_is_not_the_camera_file_is_refused_naming_the_value() {
    let dir = scratch("rosbag-camera");
    let seq = export(&dir, 3);
    let bag = dir.join("bag");
    let o = write_bag(&seq, &bag, 1.01, &[]);
    assert!(o.status.success(), "write_rosbag.py: {}", show(&o));
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("validate")
        .arg(pipeline_for(&bag, &dir, false))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{}", show(&o));
    assert!(text.contains("key `camera`") && text.contains("fx "), "{}", show(&o));

    // A missing bag names the key and says how to make one.
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("validate")
        .arg(pipeline_for(&dir.join("no_such_bag"), &dir, false))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success() && text.contains("key `bag`") && text.contains("write_rosbag.py"), "{}", show(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
