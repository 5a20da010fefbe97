//! A rogue process on a running pipeline's services: while the default pipeline runs, this
//! test joins its instance as a node of its own and publishes malformed messages into every
//! boundary a stage validates (points into reach, verdicts into publish, detections into
//! backproject and ingest, robot state into backproject and refine, an extrinsic into
//! backproject): NaN and infinite values, non-unit rotations, counts beyond capacity, unknown
//! codes, frame names without a terminator, timestamps going backwards, and well-formed verdicts:
//! one captured 5 s in the future (`clock_error`), one 50 m outside the arm's envelope
//! (`outside_workspace`), one whose trail goes backwards (`malformed_bad_trail`), one in a frame
//! the arm does not know (`wrong_frame`), and copies of
//! reach's real verdicts (`duplicate`). No stage may panic,
//! stop or be restarted; each must count what it refused under a failure label; and no target
//! built from a rogue message may reach a controller.
#![allow(non_snake_case)] // monogram names (X_PC)

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use reachline_stages::Ports;
use reachline_stages::metric::Counter;
use reachline_wire::service::{DETECTIONS, EXTRINSIC, POINTS, STATE, TARGETS, VERDICTS};
use reachline_wire::{
    CameraPoint, Detection, Detections, Extrinsic, FrameName, Header, Points, Pose, RobotState, StageId, Target,
};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Rogue messages carry sequence numbers from here up, so they can be told from real ones.
const ROGUE: u64 = 1 << 40;

fn header(seq: u64, capture_ns: i64, frame: &str) -> Header {
    Header::new(ROGUE + seq, capture_ns, FrameName::new(frame).unwrap())
}

fn target(h: Header) -> Target {
    Target {
        header: h,
        world_frame: FrameName::new("world").unwrap(),
        p_BT: [0.5, 0.0, 0.5],
        q_BT: [0.0, 0.0, 0.0, 1.0],
        p_WT: [0.5, 0.0, 0.5],
        q_WT: [0.0, 0.0, 0.0, 1.0],
        cov_p_BT: [1e-6, 0.0, 0.0, 0.0, 1e-6, 0.0, 0.0, 0.0, 1e-6],
        cov_p_WT: [1e-6, 0.0, 0.0, 0.0, 1e-6, 0.0, 0.0, 0.0, 1e-6],
        sigma_m: 0.0,
        margin_m: 0.1,
        clearance_m: 0.1,
        score: 0.9,
        class: 0,
        reserved: 0,
        verdict: 1, // "reachable"
        detection_index: 0,
        extrinsic_version: 1,
        reserved2: 0,
    }
}

/// The default pipeline with every boundary the rogue publishes on opened to outside producers
/// (a closed boundary refuses a second publisher: `a_closed_boundary_refuses_an_outside_publisher`).
fn open_pipeline(dir: &std::path::Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("pipelines/default.toml"))
        .unwrap()
        .replace("\"../config", &format!("\"{}", root().join("config").display()))
        .replace(
            "frames = 300",
            "frames = 300\nexternal_inputs = [\"verdicts\", \"points\", \"detections\", \"state\", \"extrinsic\"]",
        );
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("open.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn malformed_messages_from_a_rogue_process_are_refused_and_never_published() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("adversarial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let instance = format!("t-rogue-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "5s", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(open_pipeline(&out))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap().contains("stages ready") {
            break;
        }
    }

    let ports = Ports::new(&instance, "rogue").expect("a rogue node joins the instance");
    let verdicts = ports.output(&VERDICTS).unwrap();
    // Reach's real verdicts, to send again: well formed, fresh, and each a copy.
    let real_verdicts = ports.input(&VERDICTS).unwrap();
    let points = ports.output(&POINTS).unwrap();
    let detections = ports.output(&DETECTIONS).unwrap();
    let state = ports.output(&STATE).unwrap();
    let extrinsic = ports.output(&EXTRINSIC).unwrap();
    let now = || reachline_wire::monotonic_ns();
    let mut sent = 0u64;
    let mut copies = 0u64;
    let mut copied = std::collections::BTreeSet::new();
    for k in 0..40u64 {
        // The rogue's own subscriber gets its copies back too: each real verdict is sent once.
        while let Some(real) = real_verdicts.receive().unwrap() {
            let v = *real.payload();
            drop(real);
            if v.header.seq < ROGUE && copied.insert((v.header.seq, v.detection_index)) {
                verdicts.send(v).unwrap();
                copies += 1;
            }
        }
        let t = now();
        // Verdicts that claim "reachable" but cannot be right.
        let mut nan = target(header(k, t, "base_link"));
        nan.p_WT[1] = f64::NAN;
        let mut code = target(header(k, t, "base_link"));
        code.verdict = 77;
        let mut rotation = target(header(k, t, "base_link"));
        rotation.q_WT = [0.0, 0.0, 0.0, 2.0];
        let mut unnamed = target(header(k, t, "base_link"));
        unnamed.header.frame = FrameName::default();
        let mut future = target(header(k, t + 3_600_000_000_000, "base_link"));
        future.score = f32::INFINITY;
        // Well formed in every field, but captured 5 s from now: a clock publish does not share.
        let ahead = target(header(k, t + 5_000_000_000, "base_link"));
        // Well formed, fresh and said to be reachable, 50 m from the arm.
        let mut far = target(header(k, t, "base_link"));
        (far.p_BT, far.p_WT) = ([50.5, 0.0, 0.5], [50.5, 0.0, 0.5]);
        // Received by a stage before it was captured.
        let mut backwards = target(header(k, t, "base_link"));
        backwards.header.trail.push_hop(StageId::EXTERNAL, t - 1_000_000, t).unwrap();
        // Reachable in a frame the arm does not know.
        let elsewhere = target(header(k, t, "odom"));
        for m in [nan, code, rotation, unnamed, future, ahead, far, backwards, elsewhere] {
            verdicts.send(m).unwrap();
            sent += 1;
        }
        // Points: more than fit, and a NaN point said to be fine.
        let mut many = Points::new(header(k, t, "base_link"));
        many.count = 1_000_000;
        let mut bad_point = Points::new(header(k, t, "base_link"));
        bad_point
            .push(CameraPoint { p: [f64::NAN, 0.0, 1.0], status: 1, detection_index: 0, ..CameraPoint::default() })
            .unwrap();
        for m in [many, bad_point] {
            points.send(m).unwrap();
            sent += 1;
        }
        // Detections: beyond capacity, and a pixel at infinity.
        let mut overfull = Detections::new(header(k, t, "camera_optical"));
        overfull.count = u32::MAX;
        let mut far = Detections::new(header(k, t, "camera_optical"));
        far.push(Detection { u: f64::INFINITY, v: 10.0, score: 0.5, ..Detection::default() }).unwrap();
        for m in [overfull, far] {
            detections.send(m).unwrap();
            sent += 1;
        }
        // Robot state: a non-unit rotation, a NaN position, and a time long past.
        let pose = |p: [f64; 3], q: [f64; 4]| Pose { p, q };
        let child_frame = FrameName::new("base_link").unwrap();
        for (X_PC, capture) in [
            (pose([0.0; 3], [0.0, 0.0, 0.3, 0.3]), t),
            (pose([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]), t),
            (pose([0.0; 3], [0.0, 0.0, 0.0, 1.0]), -5),
        ] {
            state.send(RobotState { header: header(k, capture, "world"), child: child_frame, X_PC }).unwrap();
            sent += 1;
        }
        // An extrinsic with a rotation that is not one, and version 0.
        let mut e = Extrinsic {
            header: header(k, t, "base_link"),
            child: FrameName::new("camera_optical").unwrap(),
            X_BC: pose([0.25, 0.0, 0.6], [1.0, 1.0, 0.0, 0.0]),
            version: 99,
            source: 1,
            ..Extrinsic::default()
        };
        extrinsic.send(e).unwrap();
        e.X_BC.q = [0.0, 0.0, 0.0, 1.0];
        e.version = 0;
        extrinsic.send(e).unwrap();
        sent += 2;
        std::thread::sleep(Duration::from_millis(25));
    }
    drop((verdicts, real_verdicts, points, detections, state, extrinsic, ports));
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let s: Value = serde_json::from_str(&text).unwrap();
    assert!(status.success(), "{status}\n{}\n{text}", rest.join("\n"));
    assert_eq!(sent, 40 * 18);

    // Each opened boundary says the rogue published there: its own stage's publisher and one more.
    for b in [VERDICTS.name(), POINTS.name(), DETECTIONS.name(), STATE.name(), EXTRINSIC.name()] {
        let boundary = &s["boundaries"][b];
        assert_eq!(boundary["open_to_outside"], true, "{b}: {boundary:#}");
        assert_eq!(boundary["publishers_seen"], 2, "{b}: {boundary:#}");
    }
    assert_eq!(s["boundaries"][TARGETS.name()]["publishers_seen"], 1, "{:#}", s["boundaries"][TARGETS.name()]);

    // No stage panicked, stopped or was restarted.
    for (name, e) in s["stage_exits"].as_object().unwrap() {
        assert_eq!(e["code"], 0, "{name}: {e}");
        assert_eq!(e["restarts"], Value::Array(vec![]), "{name}: {e}");
    }
    // Each refusal was counted under a label, by the stage that read it.
    let labelled = |stage: &str, group: &str| -> u64 {
        s["stages"][stage]["labelled"][group].as_object().map_or(0, |m| m.values().filter_map(Value::as_u64).sum())
    };
    let malformed: u64 = s["rejected"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| k.starts_with("malformed_"))
        .filter_map(|(_, v)| v.as_u64())
        .sum();
    assert!(malformed >= 40 * 5, "publish refused every rogue verdict: {:#}", s["rejected"]);
    assert_eq!(s["rejected"]["clock_error"], 40, "each verdict from the future: {:#}", s["rejected"]);
    assert_eq!(s["rejected"]["outside_workspace"], 40, "each verdict 50 m away: {:#}", s["rejected"]);
    assert_eq!(s["rejected"]["wrong_frame"], 40, "each verdict in odom: {:#}", s["rejected"]);
    assert!(s["rejected"]["malformed_bad_trail"].as_u64().is_some_and(|n| n >= 40), "{:#}", s["rejected"]);
    // Each copy is refused, whatever its verdict (or, when it came first, the real one it copied).
    assert!(copies > 0, "the rogue saw reach's verdicts");
    assert_eq!(s["rejected"]["duplicate"], copies, "{:#}", s["rejected"]);
    // The hop histograms hold one sample per real verdict, none of the rogue's.
    let real = s["stages"]["reach"]["counters"][Counter::Verdicts.name()].as_u64().unwrap();
    for (hop, p) in s["latency_us"]["hops"].as_object().unwrap() {
        assert_eq!(p["n"], real, "{hop}: {p}");
    }
    // A refused message never enters the latency histograms: every hop stays under a second
    // (a verdict from 5 s ahead would have put a transit of minus 5 s, or a wrapped one, there).
    for (hop, p) in s["latency_us"]["hops"].as_object().unwrap() {
        assert!(p["max"].as_f64().is_some_and(|us| us < 1e6), "{hop}: {p}");
    }
    assert!(labelled("reach", "rejected_points") >= 40 * 2, "{:#}", s["stages"]["reach"]);
    assert!(labelled("backproject", "rejected_detections") >= 40 * 2, "{:#}", s["stages"]["backproject"]);
    assert!(labelled("backproject", "rejected_state") >= 40 * 2, "{:#}", s["stages"]["backproject"]);
    assert!(labelled("backproject", "rejected_extrinsic") >= 40 * 2, "{:#}", s["stages"]["backproject"]);
    assert!(labelled("refine", "rejected_state") >= 40 * 2, "{:#}", s["stages"]["refine"]);

    // What each stage said (docs/reliability.md's table of bad inputs quotes it).
    for (stage, groups) in [
        ("publish", "labelled"),
        ("reach", "labelled"),
        ("backproject", "labelled"),
        ("refine", "labelled"),
        ("ingest", "labelled"),
        ("record", "labelled"),
    ] {
        println!("{stage}: {}", s["stages"][stage][groups]);
    }
    // The pipeline kept working, and nothing of the rogue's reached a controller.
    assert!(s["targets_published"].as_u64().unwrap() > 20, "{text}");
    let rec = reachline_record::read(out.join("recording.mcap")).unwrap();
    let topic = format!("reachline/{instance}/targets");
    let mut n = 0;
    let mut detections = std::collections::BTreeSet::new();
    for m in rec.messages_on(&topic) {
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        assert!(v["seq"].as_u64().unwrap() < ROGUE, "a rogue target was published: {v}");
        let detection = (v["seq"].as_u64(), v["detection_index"].as_u64());
        assert!(detections.insert(detection), "a detection was published twice: {v}");
        assert_eq!(v["verdict"], "reachable");
        // With k sigma to spare (config/stages/reach.toml: uncertainty_k = 3), sigma on the target.
        let (margin, sigma) = (v["margin_m"].as_f64().unwrap(), v["sigma_m"].as_f64().unwrap());
        assert!(sigma > 0.0 && margin > 3.0 * sigma, "margin {margin} m, sigma {sigma} m: {v}");
        assert!(v["p_WT"].as_array().unwrap().iter().all(|x| x.as_f64().is_some_and(f64::is_finite)), "{v}");
        n += 1;
    }
    assert_eq!(n, s["targets_published"].as_u64().unwrap());
    // The world error of the real targets is what it always is: the rogue moved nothing.
    let p50 = s["accuracy"]["world_error_m"]["p50"].as_f64().unwrap();
    assert!(p50 < 0.005, "world error p50 {p50} m");
    let _ = std::fs::remove_dir_all(&out);
}
