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
#![allow(non_snake_case)] // monogram names (X_WC, p_WT) are the point

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reachline_frames::{CameraOptical, Point};
use reachline_wire::Target;
use reachline_wire::service::{TARGETS, service_name};
use reachline_world::World;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Stops the pipeline if a check fails first.
struct Pipeline(Child);

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            let _ = Command::new("kill").arg("-TERM").arg(self.0.id().to_string()).status();
            let _ = self.0.wait();
        }
    }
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

/// Subscribes to the run's targets once the service exists and collects those of frames before
/// `until_seq`, then lets go (so the run's files can all be removed when it ends).
fn collect_targets(instance: &str, until_seq: u64) -> Vec<Target> {
    let node = reachline_wire::create_node(instance, "test_controller").expect("node");
    let name = service_name(instance, TARGETS).unwrap();
    let give_up = Instant::now() + Duration::from_secs(60);
    let service = loop {
        match node.service_builder(&name).publish_subscribe::<Target>().open() {
            Ok(s) => break s,
            Err(e) => {
                assert!(Instant::now() < give_up, "the targets service never appeared: {e:?}");
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    };
    let subscriber = service.subscriber_builder().create().expect("subscriber");
    let mut targets = Vec::new();
    while Instant::now() < give_up {
        match subscriber.receive().expect("receive") {
            Some(sample) => {
                let t = *sample.payload();
                t.validate().expect("a published target validates");
                if t.header.seq >= until_seq {
                    return targets;
                }
                targets.push(t);
            }
            None => std::thread::sleep(Duration::from_millis(2)),
        }
    }
    panic!("no target of frame {until_seq} or later within 60 s ({} collected)", targets.len());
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
    let mut run = Pipeline(
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "--instance", &instance, "--out"])
            .arg(&run_dir)
            .arg(&pipeline)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // The launcher refuses to start beside a live node of its instance, so the test joins only
    // once every stage is ready (ingest then waits `start_delay_ms` before its first frame).
    let mut stderr = BufReader::new(run.0.stderr.take().unwrap()).lines();
    let mut log = String::new();
    loop {
        let line = stderr.next().unwrap_or_else(|| panic!("the run ended before it was ready:\n{log}")).unwrap();
        log += &line;
        log.push('\n');
        if line.contains("stages ready") {
            break;
        }
    }
    let drain = std::thread::spawn(move || stderr.map_while(Result::ok).collect::<Vec<String>>().join("\n"));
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
    let mut errors: Vec<f64> = targets
        .iter()
        .map(|t| {
            let time = world.frame_time(t.header.seq);
            let X_WC = world.X_WC(time);
            let p_WT = nalgebra::Vector3::from(t.p_WT);
            let p_C = X_WC.isometry().inverse_transform_point(&p_WT.into());
            // A target the true camera cannot see, or with nothing behind it, is off by everything.
            let Ok(px) = world.camera().project(&Point::<CameraOptical>::new(p_C.x, p_C.y, p_C.z)) else {
                return f64::INFINITY;
            };
            world.cast(time, px).map_or(f64::INFINITY, |hit| (hit.p_W.coords().coords - p_WT).norm())
        })
        .collect();
    errors.sort_by(f64::total_cmp);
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
