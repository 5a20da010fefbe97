//! The ROS 2 bridge against a DDS implementation no one here wrote: PyPI `cyclonedds`
//! (`tools/python/ros2_listen.py`, the ROS 2 messages as its IDL classes) subscribes to what
//! `pipelines/ros2.toml`'s bridge publishes over rustdds, on 127.0.0.1 with multicast off and a
//! domain of the test's own. Every target the pipeline published arrives as a PoseStamped at
//! exactly its position; `/tf_static` carries the configured extrinsic; the markers carry every
//! verdict under its reason; a subscriber asking for a QoS the bridge does not offer is reported.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use reachline_world::World;
use serde_json::Value;
use support::{
    assert_extrinsic_on_tf_static, bridge_latency_us, every_target, percentile, repo, scratch, start_ros2_listener,
    start_run, venv_python,
};

/// `pipelines/ros2.toml` for `frames` frames, the bridge on `domain` and waiting for its
/// subscriber, every path absolute, in `dir`.
fn pipeline_for(dir: &Path, domain: u16, frames: u32) -> PathBuf {
    let config = repo().join("config");
    let bridge = std::fs::read_to_string(config.join("stages/bridge.toml"))
        .unwrap()
        .replace("domain_id = 0 ", &format!("domain_id = {domain} "))
        .replace("\"../", &format!("\"{}/", config.display()));
    assert!(bridge.contains(&format!("domain_id = {domain}")), "{bridge}");
    std::fs::write(dir.join("bridge.toml"), format!("{bridge}wait_for_subscribers_ms = 10000\n")).unwrap();
    let pipeline = std::fs::read_to_string(repo().join("pipelines/ros2.toml"))
        .unwrap()
        .replace("\"../config/stages/bridge.toml\"", &format!("{:?}", dir.join("bridge.toml").display().to_string()))
        .replace("\"../config", &format!("\"{}", config.display()))
        .replacen("frames = 300", &format!("frames = {frames}"), 1);
    let path = dir.join("ros2.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

#[test]
fn a_cyclone_dds_peer_receives_every_target_the_extrinsic_and_the_markers() {
    let dir = scratch("ros2-bridge");
    let python = venv_python("venv-dds", "requirements-dds.txt");
    let listen = repo().join("tools/python/ros2_listen.py");
    let cyclone = dir.join("cyclone.xml");
    let o = Command::new(&python).arg(&listen).arg("--write-config").arg(&cyclone).output().unwrap();
    assert!(o.status.success(), "{}", support::show(&o));
    let domain = 100 + (std::process::id() % 100) as u16;

    // The ROS 2 side first, as a controller would be; it asks for /reachline/target a second
    // time as transient local, which the bridge does not offer.
    let (peer, peer_err) = start_ros2_listener(
        &python,
        &format!("file://{}", cyclone.display()),
        &["--domain", &domain.to_string(), "--namespace", "/reachline", "--mismatch", "--quiet-s", "3"],
    );

    let instance = format!("t-ros2-{}", std::process::id());
    let run_dir = dir.join("run");
    let (mut run, log, drain) = start_run(&instance, &run_dir, &pipeline_for(&dir, domain, 150));
    // Once the stages are ready (the launcher refuses a live node of its instance before),
    // ingest's start delay before the first capture.
    let done = Arc::new(AtomicBool::new(false));
    let iox = every_target(instance.clone(), done.clone());
    let status = run.0.wait().unwrap();
    done.store(true, Ordering::Release);
    let rest = drain.join().unwrap();
    let text = std::fs::read_to_string(run_dir.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run: {status}\n{log}{rest}\n{text}");
    let s: Value = serde_json::from_str(&text).unwrap();
    let iox = iox.join().unwrap();
    let heard = peer.wait_with_output().unwrap();
    let peer_err = peer_err.join().unwrap();
    let said: Value =
        serde_json::from_slice(&heard.stdout).unwrap_or_else(|e| panic!("{e}: {}\n{peer_err}", support::show(&heard)));

    // Every target, exactly where the pipeline put it, stamped with its capture time.
    let published = s["targets_published"].as_u64().unwrap();
    assert!(published > 50, "{s:#}");
    assert_eq!(iox.len() as u64, published);
    let dds = said["targets"].as_array().unwrap();
    assert_eq!(dds.len() as u64, published, "every target reached the Cyclone DDS peer");
    for (t, d) in iox.iter().zip(dds) {
        let p: Vec<f64> = (0..3).map(|i| d[i].as_f64().unwrap()).collect();
        assert_eq!(p, t.p_WT.to_vec(), "the same target, in order");
        assert_eq!(d[5], "world");
    }
    let bridge = &s["stages"]["bridge"];
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("stages/bridge.json")).unwrap()).unwrap();
    let offset_ns = report["extra"]["stamp_offset_ns"].as_i64().expect("the bridge records its clock offset");
    for (t, d) in iox.iter().zip(dds) {
        assert_eq!(d[3].as_i64().unwrap(), t.header.capture_ns + offset_ns, "the capture time, as a ROS stamp");
    }
    assert_eq!(said["array_poses"].as_u64(), Some(published), "each frame's targets as one PoseArray too");

    // The extrinsic the pipeline serves, on /tf_static (a transient-local late joiner gets it).
    let world = World::load(&repo().join("config/worlds/default.toml")).unwrap();
    assert_extrinsic_on_tf_static(&said, &world);

    // Every verdict as a sphere and its label, under its reason.
    let markers = said["markers"].as_object().unwrap();
    let total: u64 = markers.values().filter_map(Value::as_u64).sum();
    assert_eq!(markers.get("reachable").and_then(Value::as_u64), Some(2 * published), "{markers:?}");
    assert!(markers.len() >= 2, "rejected verdicts too: {markers:?}");
    assert_eq!(total % 2, 0);
    for label in said["marker_texts"].as_array().unwrap() {
        assert!(markers.contains_key(label.as_str().unwrap()), "{label}");
    }

    // The body's pose on /tf, the camera as camera_info.
    assert_eq!(said["tf"], s["stages"]["ingest"]["counters"]["states"], "every state sample on /tf");
    let info = &said["camera_info"];
    assert!(info["count"].as_u64().unwrap() >= 1, "{info}");
    assert_eq!(info["width"], world.camera().width());
    assert_eq!(info["k"][0].as_f64(), Some(world.camera().intrinsics().fx));

    // The subscriber that asked for what the bridge does not offer is told, and so is the bridge.
    assert!(said["incompatible_qos"].as_array().unwrap().iter().any(|t| t == "/reachline/target"), "{said:#}");
    assert!(bridge["labelled"].get("ros_unacknowledged").is_none(), "the peer acknowledged all: {bridge:#}");
    let reported = &bridge["labelled"]["ros_incompatible_qos"];
    assert!(reported["/reachline/target"].as_u64().unwrap_or(0) >= 1, "{bridge:#}");

    // The bridge's cost: capture to the Cyclone peer's receive, beside capture to publish.
    let mut latency_us: Vec<f64> =
        dds.iter().map(|d| (d[4].as_i64().unwrap() - d[3].as_i64().unwrap()) as f64 * 1e-3).collect();
    latency_us.sort_by(f64::total_cmp);
    let bridge_us = bridge_latency_us(&iox, dds, offset_ns);
    eprintln!(
        "iceoryx2 publish -> Cyclone DDS receive (the bridge's cost): p50 {:.0} us, p99 {:.0} us",
        percentile(&bridge_us, 0.5),
        percentile(&bridge_us, 0.99)
    );
    eprintln!(
        "capture -> Cyclone DDS receive: p50 {:.0} us, p99 {:.0} us over {} targets; capture -> iceoryx2 publish p50 {} us, p99 {} us; bridge receive -> DDS write p50 {} us",
        percentile(&latency_us, 0.5),
        percentile(&latency_us, 0.99),
        latency_us.len(),
        s["latency_us"]["e2e"]["p50"],
        s["latency_us"]["e2e"]["p99"],
        report["samples"]["bridge_us"]["summary"]["p50"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
