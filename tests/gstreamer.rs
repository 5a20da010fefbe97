//! A GStreamer pipeline as the camera, through the real processes (`--features gstreamer`; the
//! system's GStreamer with gstreamer1.0-plugins-base). `pipelines/gstreamer.toml` runs with
//! `config/stages/ingest_gstreamer_test.toml` in place of its webcam: `videotestsrc`'s red ball
//! on black, 90 live frames at 30 Hz, found by `config/detectors/videotestsrc_ball.toml`, at a
//! fixed depth, through detect, backproject, reach and publish, and recorded.
//!
//! Every buffer the source made is accounted for, the ball is found in every frame the detector
//! processed, each frame's capture time is its buffer's PTS on `CLOCK_MONOTONIC`, and the graph
//! places targets. A pipeline that does not parse, one without its colour appsink, one whose
//! source cannot give the camera file's size, a `truth` port and an element failing mid-run are
//! each refused with the key, the port or the element named, and a depth branch is paired
//! frame by frame.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::Mutex;

use reachline_record::reachline::{DetectionsRecord, PointsRecord};
use serde_json::Value;
use support::{reachline, repo, scratch, show, stderr, stdout};

/// One pipeline at a time: two at 30 Hz on 2 cores would make each other's frames late.
static ONE_PIPELINE: Mutex<()> = Mutex::new(());

/// The ball source of `ingest_gstreamer_test.toml`.
fn test_config() -> String {
    std::fs::read_to_string(repo().join("config/stages/ingest_gstreamer_test.toml")).unwrap()
}

/// `pipelines/gstreamer.toml` in `dir` with `ingest` (an ingest config's text) as ingest's
/// config, the ball detector as detect's, and every path absolute.
fn pipeline_with(dir: &Path, ingest: &str) -> PathBuf {
    let config = repo().join("config");
    let absolute = |text: &str| text.replace("\"../", &format!("\"{}/", config.display()));
    std::fs::write(dir.join("ingest.toml"), absolute(ingest)).unwrap();
    let pipeline = std::fs::read_to_string(repo().join("pipelines/gstreamer.toml")).unwrap();
    for from in ["\"../config/stages/ingest_gstreamer.toml\"", "\"../config/detectors/colour_blobs.toml\""] {
        assert!(pipeline.contains(from), "{from} in pipelines/gstreamer.toml");
    }
    let pipeline = pipeline
        .replace(
            "\"../config/stages/ingest_gstreamer.toml\"",
            &format!("{:?}", dir.join("ingest.toml").display().to_string()),
        )
        .replace("\"../config/detectors/colour_blobs.toml\"", "\"../config/detectors/videotestsrc_ball.toml\"")
        .replace("\"../config", &format!("\"{}", config.display()));
    let path = dir.join("gstreamer.toml");
    std::fs::write(&path, pipeline).unwrap();
    path
}

/// `text` with its `pipeline = "..."` line set to `pipeline`.
fn with_pipeline(text: &str, pipeline: &str) -> String {
    let line = text.lines().find(|l| l.starts_with("pipeline = ")).expect("a pipeline line");
    text.replace(line, &format!("pipeline = {pipeline:?}"))
}

/// `reachline run` of `pipeline` into `out`, under a watchdog, one at a time.
fn run(pipeline: &Path, out: &Path, instance: &str, extra: &[&str]) -> Output {
    let _one = ONE_PIPELINE.lock().unwrap_or_else(|p| p.into_inner());
    let (out, pipeline) = (out.display().to_string(), pipeline.display().to_string());
    let mut args = vec!["run", "--instance", instance, "--out", &out];
    args.extend_from_slice(extra);
    args.push(&pipeline);
    reachline(&args)
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn n(v: &Value) -> u64 {
    v.as_u64().unwrap_or(0)
}

#[test]
fn a_live_test_source_drives_the_whole_graph_and_the_ball_is_found_in_every_frame() {
    let dir = scratch("gstreamer-ball");
    let pipeline = pipeline_with(&dir, &test_config());
    let instance = format!("t-gst-ball-{}", std::process::id());
    let run_dir = dir.join("run");
    let started_ns = reachline_wire::monotonic_ns();
    let o = run(&pipeline, &run_dir, &instance, &[]);
    let ended_ns = reachline_wire::monotonic_ns();
    assert!(o.status.success(), "{}", show(&o));
    let s = json(&run_dir.join("summary.json"));
    assert_eq!(s["shm_leftovers"], Value::Array(vec![]), "{s:#}");
    let ingest = json(&run_dir.join("stages/ingest.json"));
    let counter = |report: &Value, key: &str| n(&report["counters"][key]);

    // Every one of the source's 90 buffers is accounted for: sent, before the start (the
    // subscribers were connecting), lost in the appsink or too old; and almost all were sent.
    let frames = counter(&ingest, "frames");
    let accounted: u64 =
        ["frames", "frames_before_start", "dropped_frames", "late_frames"].iter().map(|k| counter(&ingest, k)).sum();
    assert_eq!(accounted, 90, "{:#}", ingest["counters"]);
    assert!(frames >= 70, "{frames} of 90 sent: {:#}", ingest["counters"]);
    assert_eq!(counter(&ingest, "states"), frames, "a pose with every frame");
    assert_eq!(ingest["extra"]["pipeline_live"], true, "{:#}", ingest["extra"]);
    assert_eq!(n(&s["frames_captured"]), frames, "{s:#}");
    for key in ["buffer_copy_us", "capture_to_delivery_us"] {
        assert_eq!(n(&ingest["samples"][key]["summary"]["n"]), frames, "{key}: {:#}", ingest["samples"]);
    }
    let summary = |key: &str| ingest["samples"][key]["summary"].clone();
    eprintln!(
        "{frames} frames at 640x480: buffer to loaned frames p50 {} us, p99 {} us; capture to delivery p50 {} us, \
         p99 {} us; capture to publish p50 {} us",
        summary("buffer_copy_us")["p50"],
        summary("buffer_copy_us")["p99"],
        summary("capture_to_delivery_us")["p50"],
        summary("capture_to_delivery_us")["p99"],
        s["latency_us"]["e2e"]["p50"],
    );

    // The detector processed the frames and found the ball, once, in every one it processed.
    let detect = json(&run_dir.join("stages/detect.json"));
    let processed = counter(&detect, "frames");
    assert!(processed >= frames - 3, "detect processed {processed} of {frames}");
    assert_eq!(counter(&detect, "detections"), processed, "{:#}", detect["counters"]);
    let rec = reachline_record::read(run_dir.join("recording.mcap")).expect("the recording reads");
    let topic = |b: &str| format!("reachline/{instance}/{b}");
    let detections: Vec<DetectionsRecord> = rec
        .messages
        .iter()
        .filter(|m| m.topic() == topic("detections"))
        .map(|m| serde_json::from_slice(&m.data).expect("a detections record"))
        .collect();
    assert_eq!(detections.len() as u64, processed);
    for d in &detections {
        assert_eq!(d.detections.len(), 1, "frame {}: {d:?}", d.seq);
        assert_eq!(d.detections[0].class, 1, "frame {}: {d:?}", d.seq);
    }
    // The ball moves: these are new images, not one frame repeated.
    let mut us: Vec<i64> = detections.iter().map(|d| d.detections[0].u.round() as i64).collect();
    us.sort();
    us.dedup();
    assert!(us.len() >= detections.len() / 2, "the ball at {} columns in {} frames", us.len(), detections.len());

    // Capture times: each buffer's PTS on CLOCK_MONOTONIC, during the run, a whole number of
    // 30 Hz periods apart.
    for d in &detections {
        assert!((started_ns..ended_ns).contains(&d.capture_ns), "frame {} at {} ns", d.seq, d.capture_ns);
    }
    for w in detections.windows(2) {
        let periods = (w[1].capture_ns - w[0].capture_ns) as f64 / (1e9 / 30.0);
        assert!(periods >= 0.99 && (periods - periods.round()).abs() < 0.01, "{periods} periods: {w:?}");
    }

    // Back-projected at the fixed depth, and on through reach and publish to targets.
    let points: Vec<PointsRecord> = rec
        .messages
        .iter()
        .filter(|m| m.topic() == topic("points"))
        .map(|m| serde_json::from_slice(&m.data).expect("a points record"))
        .collect();
    assert_eq!(points.len(), detections.len());
    assert!(points.iter().all(|p| p.points.len() == 1), "one point per frame");
    assert_eq!(n(&s["frames_processed"]), processed, "{s:#}");
    assert_eq!(n(&s["detections"]), processed, "a verdict per detection: {s:#}");
    assert!(n(&s["targets_published"]) > 0, "{s:#}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_depth_branch_is_paired_by_pts_and_the_frames_limit_ends_the_stream() {
    let dir = scratch("gstreamer-depth");
    // One source split by a tee: equal PTS on both appsinks; the ball's luminance as depth.
    let tee = "videotestsrc is-live=true pattern=ball foreground-color=0xffdc1e1e background-color=0xff000000 \
               num-buffers=1000 ! video/x-raw,format=RGB,framerate=30/1 ! tee name=t \
               t. ! queue ! videoconvert ! appsink name=color t. ! queue ! videoconvert ! appsink name=depth";
    let ingest = with_pipeline(&test_config(), tee).replace("fixed_depth_m = 0.8", "depth_units_per_m = 20000.0");
    let pipeline = pipeline_with(&dir, &ingest);
    let run_dir = dir.join("run");
    let o = run(&pipeline, &run_dir, &format!("t-gst-depth-{}", std::process::id()), &["--frames", "30"]);
    assert!(o.status.success(), "{}", show(&o));
    let ingest = json(&run_dir.join("stages/ingest.json"));
    let c = &ingest["counters"];
    assert_eq!(n(&c["frames"]), 30, "the run's frames limit ended the stream: {c:#}");
    assert_eq!(n(&c["unpaired_rgb"]) + n(&c["unpaired_depth"]), 0, "{c:#}");
    // The black background is no depth; the ball (about 1250 px) is.
    let valid_per_frame = n(&c["valid_depth_pixels"]) / 30;
    assert!((500..5000).contains(&valid_per_frame), "{valid_per_frame} px with depth per frame: {c:#}");
    let backproject = json(&run_dir.join("stages/backproject.json"));
    let detect = json(&run_dir.join("stages/detect.json"));
    let ok = n(&backproject["labelled"]["points"]["ok"]);
    assert!(ok > 0 && ok == n(&detect["counters"]["detections"]), "{backproject:#}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pipeline_that_does_not_parse_is_refused_naming_the_key_and_gstreamers_error() {
    let dir = scratch("gstreamer-parse");
    for (name, pipeline, expect) in [
        (
            "missing_element",
            "videotestsrc ! nosuchelement ! videoconvert ! appsink name=color",
            "no element \"nosuchelement\"",
        ),
        ("syntax", "videotestsrc ! ! appsink name=color", "GStreamer cannot parse it"),
        ("no_color_appsink", "videotestsrc ! videoconvert ! appsink name=rgb", "no `appsink name=color`"),
        ("color_not_an_appsink", "videotestsrc ! videoconvert ! fakesink name=color", "a fakesink, not an appsink"),
    ] {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let path = pipeline_with(&sub, &with_pipeline(&test_config(), pipeline));
        let o = reachline(&["validate", &path.display().to_string()]);
        let text = stdout(&o);
        assert!(!o.status.success(), "{name}: {}", show(&o));
        assert!(text.contains("ingest key `pipeline`") && text.contains(expect), "{name}: {text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_camera_has_no_ground_truth_to_serve() {
    let dir = scratch("gstreamer-truth");
    let path = pipeline_with(&dir, &test_config());
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text
        .replacen(
            "outputs = [\"frames\", \"depth\", \"state\"]",
            "outputs = [\"frames\", \"depth\", \"state\", \"truth\"]",
            1,
        )
        .replacen("inputs = [\"verdicts\"]", "inputs = [\"verdicts\", \"truth\"]", 1);
    std::fs::write(&path, text).unwrap();
    let o = reachline(&["validate", &path.display().to_string()]);
    let text = stdout(&o);
    assert!(!o.status.success(), "{}", show(&o));
    assert!(text.contains("the gstreamer source has no ground truth") && text.contains("`truth`"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_source_that_cannot_give_the_camera_files_size_fails_the_run_saying_what_the_file_asked_for() {
    let dir = scratch("gstreamer-caps");
    let small = "videotestsrc ! video/x-raw,width=320,height=240 ! videoconvert ! appsink name=color";
    let pipeline = pipeline_with(&dir, &with_pipeline(&test_config(), small));
    // It parses: only playing it shows the caps cannot be negotiated.
    let o = reachline(&["validate", &pipeline.display().to_string()]);
    assert!(o.status.success(), "{}", show(&o));
    let run_dir = dir.join("run");
    let o = run(&pipeline, &run_dir, &format!("t-gst-caps-{}", std::process::id()), &[]);
    assert!(!o.status.success(), "{}", show(&o));
    assert!(stderr(&o).contains("stage \"ingest\" exited"), "{}", show(&o));
    let log = std::fs::read_to_string(run_dir.join("logs/ingest.log")).unwrap();
    for expect in [
        "the pipeline cannot produce video/x-raw,format=RGB,width=640,height=480 (from the camera file",
        "realsense_d435i_ir_left.yaml",
        "not-negotiated",
    ] {
        assert!(log.contains(expect), "{expect}: {log}");
    }
    assert!(!log.contains("CRITICAL"), "the pipeline is stopped before it is dropped: {log}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_element_failing_mid_run_ends_the_run_naming_the_element() {
    let dir = scratch("gstreamer-element-error");
    let failing = "videotestsrc is-live=true num-buffers=300 ! video/x-raw,framerate=30/1 ! identity error-after=20 \
                   ! videoconvert ! appsink name=color";
    let pipeline = pipeline_with(&dir, &with_pipeline(&test_config(), failing));
    let run_dir = dir.join("run");
    let o = run(&pipeline, &run_dir, &format!("t-gst-fail-{}", std::process::id()), &[]);
    assert!(!o.status.success(), "{}", show(&o));
    let s = json(&run_dir.join("summary.json"));
    assert_eq!(s["stage_exits"]["ingest"]["code"], 1, "{:#}", s["stage_exits"]);
    let log = std::fs::read_to_string(run_dir.join("logs/ingest.log")).unwrap();
    assert!(log.contains("GStreamer element /GstPipeline:") && log.contains("GstIdentity:identity"), "{log}");
    assert!(log.contains("Failed after iterations as requested"), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_webcam_pipeline_validates_or_names_the_missing_v4l2src() {
    // v4l2src is in gstreamer1.0-plugins-good, which the tests do not need: where it is
    // missing, validate says so by name.
    let o = reachline(&["validate", "pipelines/gstreamer.toml"]);
    let text = stdout(&o);
    assert!(
        o.status.success() || (text.contains("key `pipeline`") && text.contains("no element \"v4l2src\"")),
        "{}",
        show(&o)
    );
}
