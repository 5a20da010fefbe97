//! Runs the real `reachline` binary under a watchdog.
#![allow(dead_code)] // each test binary uses its own share of these
#![allow(non_snake_case)] // monogram names (X_WC, p_WT) are the point

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `reachline ARGS` from the repository root. A hang is killed after
/// two minutes and fails the test: a watchdog, not a timing assertion.
pub fn reachline(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn reachline");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("reachline {args:?} hung for two minutes");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A CSV file's rows as string cells, header first.
pub fn csv_cells(text: &str) -> Vec<Vec<String>> {
    text.lines().map(|l| l.split(',').map(str::to_owned).collect()).collect()
}

/// An exit status with both streams, for an assertion message.
pub fn show(o: &Output) -> String {
    format!("{}\nstdout:\n{}\nstderr:\n{}", o.status, stdout(o), stderr(o))
}

/// A venv under `CARGO_TARGET_TMPDIR` named `name`, with `tools/python/<requirements>` installed
/// (created on first use, reused after). The tests of one binary run in parallel threads, so the
/// creation is serialised: two `python3 -m venv` on one directory fail with "File exists".
pub fn venv_python(name: &str, requirements: &str) -> PathBuf {
    static CREATING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = CREATING.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let python = venv.join("bin/python");
    if !python.exists() {
        let o = Command::new("python3")
            .arg("-m")
            .arg("venv")
            .arg("--clear")
            .arg(&venv)
            .output()
            .expect("run python3 -m venv");
        assert!(o.status.success(), "python3 -m venv {} failed: {}", venv.display(), show(&o));
    }
    let requirements = repo().join("tools/python").join(requirements);
    let o = Command::new(&python)
        .args(["-m", "pip", "install", "--disable-pip-version-check", "-r"])
        .arg(&requirements)
        .output()
        .expect("run pip");
    assert!(o.status.success(), "pip install -r {} failed: {}", requirements.display(), show(&o));
    python
}

/// A `reachline run` under test: stopped (SIGTERM) if a check fails before it ends.
pub struct Running(pub std::process::Child);

impl Drop for Running {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            let _ = Command::new("kill").arg("-TERM").arg(self.0.id().to_string()).status();
            let _ = self.0.wait();
        }
    }
}

/// Starts `reachline run --instance INSTANCE --out OUT PIPELINE` and returns once every stage
/// is ready: the run, its log so far, and a thread that drains the rest of its stderr (so the
/// launcher never blocks on the pipe) and returns it. The launcher refuses to start beside a
/// live node of its instance, so a test joins only once the stages are ready.
pub fn start_run(instance: &str, out: &Path, pipeline: &Path) -> (Running, String, std::thread::JoinHandle<String>) {
    use std::io::{BufRead, BufReader};
    let mut run = Running(
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["run", "--instance", instance, "--out"])
            .arg(out)
            .arg(pipeline)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn reachline run"),
    );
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
    (run, log, drain)
}

/// Subscribes to a run's targets once the service exists and collects those of frames before
/// `until_seq`, then lets go (so the run's files can all be removed when it ends).
pub fn collect_targets(instance: &str, until_seq: u64) -> Vec<reachline_wire::Target> {
    with_targets(instance, |next| {
        let give_up = Instant::now() + Duration::from_secs(60);
        let mut targets = Vec::new();
        while Instant::now() < give_up {
            match next() {
                Some(t) => {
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
    })
}

/// Each target's distance to the world's surface along the ray the true camera sees it on, at
/// its frame's time, sorted (infinite for a target the true camera cannot see, or with nothing
/// behind it). A recording has no per-pixel truth; a wrong body pose (a mount applied the wrong
/// way round, poses out of step with frames) moves targets off the surfaces by centimetres.
pub fn surface_errors(world: &reachline_world::World, targets: &[reachline_wire::Target]) -> Vec<f64> {
    use reachline_frames::{CameraOptical, Point};
    let mut errors: Vec<f64> = targets
        .iter()
        .map(|t| {
            let time = world.frame_time(t.header.seq);
            let X_WC = world.X_WC(time);
            let p_WT = nalgebra::Vector3::from(t.p_WT);
            let p_C = X_WC.isometry().inverse_transform_point(&p_WT.into());
            let Ok(px) = world.camera().project(&Point::<CameraOptical>::new(p_C.x, p_C.y, p_C.z)) else {
                return f64::INFINITY;
            };
            world.cast(time, px).map_or(f64::INFINITY, |hit| (hit.p_W.coords().coords - p_WT).norm())
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    errors
}

/// Exports `frames` frames of `world_file` in the TUM layout into `dir/seq`.
pub fn export_tum(world_file: &Path, dir: &Path, frames: u64) -> PathBuf {
    let seq = dir.join("seq");
    let o = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .arg("export-tum")
        .arg(world_file)
        .args(["--frames", &frames.to_string(), "--out"])
        .arg(&seq)
        .output()
        .unwrap();
    assert!(o.status.success(), "export-tum: {}", show(&o));
    seq
}

/// The world's camera (its fx scaled by `fx_scale`) as the `--camera-json` file the ROS 2 scripts
/// (`write_rosbag.py`, `ros2_publish.py`) take, written to `path`.
pub fn write_camera_json(world: &reachline_world::World, fx_scale: f64, path: &Path) {
    let camera = world.camera();
    let k = camera.intrinsics();
    let d: Vec<f64> = camera.distortion().coefficients().into_iter().map(|(_, c)| c).collect();
    let json = serde_json::json!({
        "width": camera.width(), "height": camera.height(),
        "fx": k.fx * fx_scale, "fy": k.fy, "cx": k.cx, "cy": k.cy,
        "distortion_model": camera.distortion().name().to_string(), "d": d,
    });
    std::fs::write(path, json.to_string()).unwrap();
}

/// The world's configured mount `X_BC` (what refine serves) as the scripts' `--mount TX TY TZ QX
/// QY QZ QW`: the body then gets the pose that puts the camera where the export saw from.
pub fn mount_args(world: &reachline_world::World) -> Vec<String> {
    let X_BC = *world.X_BC_configured().isometry();
    let (t, q) = (X_BC.translation.vector, X_BC.rotation.quaternion());
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w].iter().map(|v| format!("{v:.17}")).collect()
}

/// Every target on the run's iceoryx2 service until `done` is set and the queue is empty.
pub fn every_target(
    instance: String,
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<Vec<reachline_wire::Target>> {
    std::thread::spawn(move || {
        with_targets(&instance, |next| {
            let mut targets = Vec::new();
            loop {
                match next() {
                    Some(t) => targets.push(t),
                    None if done.load(std::sync::atomic::Ordering::Acquire) => return targets,
                    None => std::thread::sleep(Duration::from_millis(1)),
                }
            }
        })
    })
}

/// Calls `f` with the next target of a run (`None`: none queued now), once the targets service
/// exists (within 60 s).
fn with_targets<R>(instance: &str, f: impl FnOnce(&dyn Fn() -> Option<reachline_wire::Target>) -> R) -> R {
    use reachline_wire::service::{TARGETS, service_name};
    let node = reachline_wire::create_node(instance, "test_controller").expect("node");
    let name = service_name(instance, TARGETS).unwrap();
    let give_up = Instant::now() + Duration::from_secs(60);
    let service = loop {
        match node.service_builder(&name).publish_subscribe::<reachline_wire::Target>().open() {
            Ok(s) => break s,
            Err(e) => {
                assert!(Instant::now() < give_up, "the targets service never appeared: {e:?}");
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    };
    let subscriber = service.subscriber_builder().create().expect("subscriber");
    f(&|| subscriber.receive().expect("receive").map(|sample| *sample.payload()))
}

/// The `q` quantile of sorted values (nearest rank).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// The bridge's cost per target, µs, sorted: its send on iceoryx2 (publish's hop) to its
/// receipt by the ROS 2 listener (`ros2_listen.py`'s `[x, y, z, stamp_ns, received_unix_ns,
/// ..]`, in the same order), on one host's clocks through the bridge's offset `offset_ns`.
pub fn bridge_latency_us(targets: &[reachline_wire::Target], heard: &[serde_json::Value], offset_ns: i64) -> Vec<f64> {
    let mut us: Vec<f64> = targets
        .iter()
        .zip(heard)
        .map(|(t, d)| {
            let sent_unix = t.header.trail.last_send_ns().expect("publish's hop") + offset_ns;
            (d[4].as_i64().unwrap() - sent_unix) as f64 * 1e-3
        })
        .collect();
    us.sort_by(f64::total_cmp);
    us
}

/// `tools/python/ros2_listen.py` with `args`, under `python`, with Cyclone configured by
/// `cyclone_uri`; returns once it listens, with a thread that collects the rest of its stderr.
pub fn start_ros2_listener(
    python: &Path,
    cyclone_uri: &str,
    args: &[&str],
) -> (std::process::Child, std::thread::JoinHandle<String>) {
    use std::io::{BufRead, BufReader};
    let mut listener = Command::new(python)
        .arg(repo().join("tools/python/ros2_listen.py"))
        .args(args)
        .env("CYCLONEDDS_URI", cyclone_uri)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start ros2_listen.py");
    let mut stderr = BufReader::new(listener.stderr.take().unwrap()).lines();
    assert!(stderr.any(|l| l.is_ok_and(|l| l.contains("listening"))), "ros2_listen.py never listened");
    (listener, std::thread::spawn(move || stderr.map_while(Result::ok).collect::<Vec<_>>().join("\n")))
}

/// Checks that the listener's `/tf_static` (`ros2_listen.py`'s `tf_static`) holds `base_link →
/// camera_optical` at the world's configured extrinsic `X_BC`, to 1e-9.
pub fn assert_extrinsic_on_tf_static(heard: &serde_json::Value, world: &reachline_world::World) {
    let tf_static = heard["tf_static"].as_array().unwrap();
    let e = tf_static.iter().find(|e| e["child"] == "camera_optical").unwrap_or_else(|| panic!("{heard:#}"));
    assert_eq!(e["parent"], "base_link", "{e}");
    let got: Vec<f64> = e["translation"]
        .as_array()
        .unwrap()
        .iter()
        .chain(e["rotation_xyzw"].as_array().unwrap())
        .map(|v| v.as_f64().unwrap())
        .collect();
    let X_BC = *world.X_BC_configured().isometry();
    let (t, q) = (X_BC.translation.vector, X_BC.rotation.quaternion());
    let want = [t.x, t.y, t.z, q.i, q.j, q.k, q.w];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-9, "{got:?} vs {want:?}");
    }
}
