//! A live ROS 2 camera and robot written by no one here, through the real processes and back
//! out over DDS. `tools/python/ros2_publish.py` (PyPI `cyclonedds`, the ROS 2 messages as its
//! IDL classes) publishes the exported synthetic world as a RealSense driver and a robot would:
//! colour and registered depth `Image`s, `CameraInfo`, `/tf` and `/tf_static`, stamped live,
//! after one of each malformed message. `pipelines/ros2_live.toml` subscribes to it (ingest's
//! `ros2` source over rustdds) and its bridge publishes the targets to
//! `tools/python/ros2_listen.py` (Cyclone again). All on 127.0.0.1, multicast off, on a domain
//! of the test's own.
//!
//! Every frame published goes through in order; the targets lie on the world's surfaces to the
//! TUM test's accuracy; `/tf_static` carries the configured extrinsic; each bad message is
//! refused under its reason and nothing else is.

mod support;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use reachline_wire::Target;
use reachline_world::World;
use serde_json::Value;
use support::{
    assert_extrinsic_on_tf_static, bridge_latency_us, every_target, export_tum, mount_args, percentile, repo, scratch,
    show, start_ros2_listener, start_run, surface_errors, venv_python, write_camera_json,
};

fn world_file() -> PathBuf {
    repo().join("config/worlds/default.toml")
}

/// `pipelines/ros2_live.toml` with ingest and the bridge on `domain`, ingest ending once no
/// image came for 2 s, images reliable as the publisher sends them, the pose from `/odom` if
/// `odometry`, every path absolute, in `dir`.
fn pipeline_for(dir: &Path, domain: u16, odometry: bool) -> PathBuf {
    let config = repo().join("config");
    let absolute = |text: String| text.replace("\"../", &format!("\"{}/", config.display()));
    let set = |text: String, from: &str, to: &str| {
        assert!(text.contains(from), "{from} in {text}");
        text.replace(from, to)
    };
    let read = |name: &str| std::fs::read_to_string(config.join("stages").join(name)).unwrap();
    let ingest = set(read("ingest_ros2.toml"), "domain_id = 0 ", &format!("domain_id = {domain} "));
    let ingest = set(ingest, "end_after_idle_ms = 0.0 ", "end_after_idle_ms = 2000.0 ");
    let ingest = set(ingest, "image_qos = \"sensor_data\"", "image_qos = \"reliable\"");
    let ingest = if odometry { set(ingest, "tf_topic = \"/tf\"", "odometry_topic = \"/odom\"") } else { ingest };
    std::fs::write(dir.join("ingest_ros2.toml"), absolute(ingest)).unwrap();
    let bridge = set(read("bridge.toml"), "domain_id = 0 ", &format!("domain_id = {domain} "));
    std::fs::write(dir.join("bridge.toml"), format!("{}wait_for_subscribers_ms = 10000\n", absolute(bridge))).unwrap();
    let stage = |name: &str| format!("{:?}", dir.join(name).display().to_string());
    let pipeline = std::fs::read_to_string(repo().join("pipelines/ros2_live.toml")).unwrap();
    let pipeline = set(pipeline, "\"../config/stages/ingest_ros2.toml\"", &stage("ingest_ros2.toml"));
    let pipeline = set(pipeline, "\"../config/stages/bridge.toml\"", &stage("bridge.toml"));
    // Every frame's targets are scored against the world here: the shell envelope accepts the
    // whole near side, where the UR10 refuses what its links cannot reach past the chassis.
    // Publish re-checks every target against the workspace reach placed it in.
    let publish = set(
        read("publish.toml"),
        "\"reach.toml\"",
        &format!("{:?}", config.join("stages/reach_envelope.toml").display().to_string()),
    );
    std::fs::write(dir.join("publish.toml"), publish).unwrap();
    let pipeline = set(pipeline, "\"../config/stages/reach.toml\"", "\"../config/stages/reach_envelope.toml\"");
    let pipeline = set(pipeline, "\"../config/stages/publish.toml\"", &stage("publish.toml"));
    let path = dir.join("ros2_live.toml");
    std::fs::write(&path, pipeline.replace("\"../config", &format!("\"{}", config.display()))).unwrap();
    path
}

/// One pipeline at a time: two on 2 cores would make each other's targets stale.
static ONE_PIPELINE: Mutex<()> = Mutex::new(());

/// What a live run gave: the run's summary, ingest's and the bridge's reports, the targets on iceoryx2, what
/// the Cyclone listener heard and what the publisher said.
struct Live {
    summary: Value,
    ingest_report: Value,
    bridge_report: Value,
    targets: Vec<Target>,
    heard: Value,
    said: Value,
}

/// Exports `frames` frames of the default world, and runs `ros2_publish.py` on them with `args`
/// into `pipelines/ros2_live.toml` (the pose from `/odom` if `odometry`), with
/// `ros2_listen.py` subscribed to the bridge, on domain `100 + pid % 100 + domain_offset`.
fn run_live(name: &str, frames: u64, args: &[&str], odometry: bool, domain_offset: u16) -> Live {
    let dir = scratch(name);
    let world = World::load(&world_file()).unwrap();
    let seq = export_tum(&world_file(), &dir, frames);
    let camera_json = dir.join("camera.json");
    write_camera_json(&world, 1.0, &camera_json);
    let python = venv_python("venv-dds", "requirements-dds.txt");
    let tools = repo().join("tools/python");
    let cyclone = dir.join("cyclone.xml");
    let o =
        Command::new(&python).arg(tools.join("ros2_listen.py")).arg("--write-config").arg(&cyclone).output().unwrap();
    assert!(o.status.success(), "{}", show(&o));
    let cyclone_uri = format!("file://{}", cyclone.display());
    let domain = 100 + (std::process::id() % 100) as u16 + domain_offset;
    let _one = ONE_PIPELINE.lock().unwrap_or_else(|p| p.into_inner());

    // The controller's side first, listening for the bridge.
    let (listener, listener_err) = start_ros2_listener(
        &python,
        &cyclone_uri,
        &["--domain", &domain.to_string(), "--namespace", "/reachline", "--quiet-s", "4"],
    );

    let instance = format!("t-{name}-{}", std::process::id());
    let run_dir = dir.join("run");
    let (mut run, log, drain) = start_run(&instance, &run_dir, &pipeline_for(&dir, domain, odometry));
    let done = Arc::new(AtomicBool::new(false));
    let iox = every_target(instance.clone(), done.clone());

    // The camera and robot: they wait for ingest's readers, then publish.
    let published = Command::new(&python)
        .arg(tools.join("ros2_publish.py"))
        .arg(&seq)
        .arg("--camera-json")
        .arg(&camera_json)
        .arg("--mount")
        .args(mount_args(&world))
        .args(["--domain", &domain.to_string(), "--image-qos", "reliable", "--speed", "0.5"])
        .args(args)
        .env("CYCLONEDDS_URI", &cyclone_uri)
        .output()
        .expect("run ros2_publish.py");
    assert!(published.status.success(), "ros2_publish.py: {}", show(&published));
    let said: Value = serde_json::from_slice(&published.stdout).expect("ros2_publish.py prints its summary");
    assert_eq!(said["frames"], frames, "{said}");

    let status = run.0.wait().unwrap();
    done.store(true, Ordering::Release);
    let rest = drain.join().unwrap();
    let text = std::fs::read_to_string(run_dir.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run: {status}\n{log}{rest}\n{text}");
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["shm_leftovers"], Value::Array(vec![]), "{text}");
    let targets = iox.join().unwrap();
    let heard = listener.wait_with_output().unwrap();
    let listener_err = listener_err.join().unwrap();
    let heard: Value =
        serde_json::from_slice(&heard.stdout).unwrap_or_else(|e| panic!("{e}: {}\n{listener_err}", show(&heard)));
    let report = |stage: &str| {
        let path = run_dir.join("stages").join(format!("{stage}.json"));
        serde_json::from_str::<Value>(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let (ingest_report, bridge_report) = (report("ingest"), report("bridge"));

    // Every frame published went through, in order (a lost frame would shift every later
    // frame's number, and its targets off the surfaces), and every target reached Cyclone.
    assert_eq!(
        (summary["frames_captured"].as_u64(), summary["frames_processed"].as_u64()),
        (Some(frames), Some(frames)),
        "{summary:#}"
    );
    let ingest = &summary["stages"]["ingest"];
    assert_eq!(ingest["counters"]["unpaired_rgb"].as_u64().unwrap_or(0), 0, "{ingest:#}");
    let seqs: BTreeSet<u64> = targets.iter().map(|t| t.header.seq).collect();
    assert!(seqs.len() as u64 >= frames / 2, "targets from only {} of {frames} frames: {seqs:?}", seqs.len());
    assert!(seqs.range(frames - 10..).next().is_some(), "targets up to the last frames: {seqs:?}");
    assert_eq!(heard["targets"].as_array().unwrap().len(), targets.len(), "{heard:#}");

    // Where the world's surfaces are, to the TUM and bag tests' accuracy.
    let errors = surface_errors(&world, &targets);
    assert!(errors.len() >= 20, "{} targets", errors.len());
    let p50 = errors[errors.len() / 2];
    eprintln!(
        "{name}: {} targets from {} frames, distance to the surface along the ray: p50 {:.2} mm, max {:.2} mm",
        errors.len(),
        seqs.len(),
        p50 * 1e3,
        errors[errors.len() - 1] * 1e3
    );
    assert!(p50 < 0.005, "p50 {p50} m");
    let _ = std::fs::remove_dir_all(&dir);
    Live { summary, ingest_report, bridge_report, targets, heard, said }
}

#[test]
fn a_cyclone_dds_camera_and_robot_drive_the_pipeline_to_targets_on_the_world_surfaces() {
    const FRAMES: u64 = 60;
    let Live { summary: s, ingest_report: report, bridge_report: bridge, heard, said, targets } =
        run_live("ros2-source", FRAMES, &["--faults"], false, 1);
    let ingest = &s["stages"]["ingest"];

    // Each bad message was refused under its reason, and nothing else was.
    let refused = &ingest["labelled"]["rejected_ros"];
    let faults = said["faults"].as_object().unwrap();
    assert!(faults.len() >= 6, "{said}");
    for (label, n) in faults {
        assert_eq!(&refused[label], n, "{label}: {refused:#}");
    }
    assert_eq!(refused.as_object().map_or(0, |r| r.len()), faults.len(), "{refused:#}");

    // Back out: /tf_static carries the extrinsic (beside the publisher's own optical frame).
    assert_extrinsic_on_tf_static(&heard, &World::load(&world_file()).unwrap());

    // The input path (the later image of a pair taken from DDS to the frame sent on shared
    // memory), the pipeline, and the bridge's cost (publish's send to the Cyclone receive).
    let summary = |key: &str| report["samples"][key]["summary"].clone();
    let heard_targets = heard["targets"].as_array().unwrap();
    let bridge_offset_ns = bridge["extra"]["stamp_offset_ns"].as_i64().expect("the bridge's clock offset");
    let bridge_us = bridge_latency_us(&targets, heard_targets, bridge_offset_ns);
    eprintln!(
        "DDS take -> shared memory: p50 {} us, p99 {} us over {} frames; capture -> iceoryx2 publish p50 {} us, p99 {} us; \
         iceoryx2 publish -> Cyclone receive p50 {:.0} us, p99 {:.0} us",
        summary("dds_to_shm_us")["p50"],
        summary("dds_to_shm_us")["p99"],
        summary("dds_to_shm_us")["n"],
        s["latency_us"]["e2e"]["p50"],
        s["latency_us"]["e2e"]["p99"],
        percentile(&bridge_us, 0.5),
        percentile(&bridge_us, 0.99),
    );
    assert_eq!(summary("dds_to_shm_us")["n"].as_u64(), Some(FRAMES), "{report:#}");
}

#[test]
fn bgr8_colour_32fc1_depth_in_metres_and_the_pose_from_odometry_place_the_same_targets() {
    let live = run_live(
        "ros2-source-bgr8",
        30,
        &["--color-encoding", "bgr8", "--depth-encoding", "32FC1", "--odometry"],
        true,
        2,
    );
    let ingest = &live.summary["stages"]["ingest"];
    assert_eq!(ingest["counters"]["states"], 30, "a pose per frame, from /odom: {ingest:#}");
    assert!(!live.targets.is_empty());
}
