//! A sample recording: every Foxglove builder and project message on its own channel.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use reachline_record::foxglove::{
    CameraCalibration, FrameTransform, FrameTransforms, ImageEncoding, Log, LogLevel, Primitive, RawImage, SceneEntity,
    SceneUpdate,
};
use reachline_record::reachline::{
    DetectionRecord, DetectionsRecord, ExtrinsicUpdate, HopRecord, LatencyRecord, ObservationRecord, PointRecord,
    PointsRecord, PoseRecord, TruthPointRecord, TruthRecord, VerdictRecord,
};
use reachline_record::{Encode, RecordWriter, RunMetadata, WriterOptions};

/// A fresh path in cargo's per-test scratch directory (kept after the run, for inspection and
/// for `tools/python/check_mcap.py`).
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reachline-record");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

pub fn run_metadata() -> RunMetadata {
    let configs = BTreeMap::from([
        ("config/camera.toml".to_string(), "[camera]\nfx = 600.0\n".to_string()),
        ("config/arm.yaml".to_string(), "reach_m: 1.3\n".to_string()),
    ]);
    RunMetadata::new("pipelines/default.toml", "[pipeline]\nframes = 300\n", configs, 42)
}

pub fn recording_metadata() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("frames.subsample".to_string(), "3".to_string()),
        ("depth.downscale".to_string(), "2".to_string()),
    ])
}

/// What was written, to compare with what is read.
#[derive(Debug, Default)]
pub struct Written {
    /// (topic, log time, bytes), in write order.
    pub messages: Vec<(String, u64, Vec<u8>)>,
    /// Topic -> schema name.
    pub schemas: BTreeMap<String, String>,
}

impl Written {
    pub fn count(&self, topic: &str) -> usize {
        self.messages.iter().filter(|m| m.0 == topic).count()
    }
}

fn encoded(m: &impl Encode) -> Vec<u8> {
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    buf
}

/// Writes `frames` frames at 30 Hz, starting at 1 s: per frame an RGB and a depth image
/// (`width` x `height`), a frame transform, a scene update, a latency record, detections, ground
/// truth, points and a verdict; a calibration and an extrinsic once, a log line every 10 frames
/// and a calibration-target observation every 5.
pub fn write_sample<W: std::io::Write + std::io::Seek>(
    writer: &mut RecordWriter<W>,
    frames: u64,
    width: u32,
    height: u32,
) -> Written {
    let mut written = Written::default();
    let mut add = |writer: &mut RecordWriter<W>, topic: &str, schema: reachline_record::Schema<'static>| {
        written.schemas.insert(topic.to_string(), schema.name.to_string());
        writer.add_channel(topic, &schema).unwrap()
    };
    let rgb = add(writer, "reachline/test/frames", RawImage::schema());
    let depth = add(writer, "reachline/test/depth", RawImage::schema());
    let calibration = add(writer, "reachline/test/camera_info", CameraCalibration::schema());
    let tf = add(writer, "reachline/test/tf", FrameTransforms::schema());
    let scene = add(writer, "reachline/test/scene", SceneUpdate::schema());
    let log = add(writer, "reachline/test/log", Log::schema());
    let latency = add(writer, "reachline/test/latency", LatencyRecord::schema());
    let points = add(writer, "reachline/test/points", PointsRecord::schema());
    let verdicts = add(writer, "reachline/test/verdicts", VerdictRecord::schema());
    let extrinsic = add(writer, "reachline/test/extrinsic", ExtrinsicUpdate::schema());
    let detections = add(writer, "reachline/test/detections", DetectionsRecord::schema());
    let truth = add(writer, "reachline/test/truth", TruthRecord::schema());
    let observations = add(writer, "reachline/test/observations", ObservationRecord::schema());
    writer.write_run(&run_metadata()).unwrap();
    writer.write_recording_metadata(&recording_metadata()).unwrap();

    let mut put = |writer: &mut RecordWriter<W>, channel, topic: &str, t: u64, bytes: Vec<u8>| {
        writer.write(channel, t, t, &bytes).unwrap();
        written.messages.push((topic.to_string(), t, bytes));
    };
    let calib =
        CameraCalibration::pinhole(1_000_000_000, "camera_optical", width, height, [600.0, 600.0, 320.0, 240.0]);
    put(writer, calibration, "reachline/test/camera_info", 1_000_000_000, encoded(&calib));
    let x = ExtrinsicUpdate {
        seq: 1,
        capture_ns: 1_000_000_000,
        frame: "base_link".into(),
        child: "camera_optical".into(),
        X_BC: PoseRecord { p: [0.3, 0.0, 0.8], q: [-0.5, 0.5, -0.5, 0.5] },
        version: 1,
        source: "config".into(),
        pairs: 0,
        std_rotation_deg: 0.0,
        std_translation_m: 0.0,
        rms_rotation_deg: 0.0,
        rms_translation_m: 0.0,
    };
    put(writer, extrinsic, "reachline/test/extrinsic", 1_000_000_000, encoded(&x));

    for i in 0..frames {
        let t = 1_000_000_000 + i * 33_333_333;
        let pixels: Vec<u8> = (0..width * height * 3).map(|p| (p as u64 + i) as u8).collect();
        let image = RawImage {
            timestamp_ns: t,
            frame_id: "camera_optical",
            width,
            height,
            encoding: ImageEncoding::Rgb8,
            step: width * 3,
            data: &pixels,
        };
        put(writer, rgb, "reachline/test/frames", t, encoded(&image));
        let mm: Vec<u8> =
            (0..width * height).flat_map(|p| (1000 + (p as u64 + i) % 3000).to_le_bytes()[..2].to_vec()).collect();
        let image = RawImage { encoding: ImageEncoding::Depth16, step: width * 2, data: &mm, ..image };
        put(writer, depth, "reachline/test/depth", t, encoded(&image));
        let yaw = i as f64 * 0.01;
        let transforms = [FrameTransform {
            timestamp_ns: t,
            parent_frame_id: "world",
            child_frame_id: "base_link",
            translation: [yaw.cos(), yaw.sin(), 0.0],
            rotation: [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()],
        }];
        put(writer, tf, "reachline/test/tf", t, encoded(&FrameTransforms { transforms: &transforms }));
        let spheres = [Primitive::at([0.5, -0.1, 0.3], [0.05; 3], [0.0, 1.0, 0.0, 1.0])];
        let cubes = [Primitive::at([0.0, 0.0, 0.5], [2.6, 2.6, 1.0], [0.0, 0.0, 1.0, 0.1])];
        let entities = [
            SceneEntity {
                timestamp_ns: t,
                frame_id: "base_link",
                id: "workspace",
                lifetime_ns: 0,
                frame_locked: true,
                metadata: &[],
                spheres: &[],
                cubes: &cubes,
            },
            SceneEntity {
                timestamp_ns: t,
                frame_id: "base_link",
                id: "target-0",
                lifetime_ns: 100_000_000,
                frame_locked: false,
                metadata: &[("verdict", "reachable"), ("margin_m", "0.2")],
                spheres: &spheres,
                cubes: &[],
            },
        ];
        put(writer, scene, "reachline/test/scene", t, encoded(&SceneUpdate { deletions: &[], entities: &entities }));
        let trail = LatencyRecord {
            boundary: "reachline/test/verdicts".into(),
            seq: i,
            capture_ns: t as i64,
            detection_index: 0,
            verdict: "reachable".into(),
            hops: vec![
                HopRecord { stage: 1, stage_name: "ingest".into(), recv_ns: t as i64, send_ns: t as i64 + 100 },
                HopRecord {
                    stage: 2,
                    stage_name: "detect".into(),
                    recv_ns: t as i64 + 200,
                    send_ns: t as i64 + 300_000,
                },
            ],
        };
        put(writer, latency, "reachline/test/latency", t + 400_000, encoded(&trail));
        let found = DetectionsRecord {
            seq: i,
            capture_ns: t as i64,
            frame: "camera_optical".into(),
            detections: (0..i % 3)
                .map(|d| DetectionRecord {
                    u: 20.0 + d as f64 * 10.0,
                    v: 24.5,
                    box_min_u: 15.0 + d as f64 * 10.0,
                    box_min_v: 20.0,
                    box_max_u: 25.0 + d as f64 * 10.0,
                    box_max_v: 29.0,
                    score: 0.9,
                    class: 2,
                })
                .collect(),
        };
        put(writer, detections, "reachline/test/detections", t + 300_000, encoded(&found));
        let real = TruthRecord {
            seq: i,
            capture_ns: t as i64,
            X_WB: PoseRecord { p: [yaw.cos(), yaw.sin(), 0.0], q: [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()] },
            X_WC: PoseRecord { p: [yaw.cos() + 0.3, yaw.sin(), 0.8], q: [-0.5, 0.5, -0.5, 0.5] },
            points: (0..i % 3)
                .map(|d| TruthPointRecord {
                    detection_index: d as u32,
                    p_W: [2.0, -0.1 + d as f64 * 0.1, if d == 1 { 0.0 } else { 0.4 }],
                    surface: [0, -1, -2][d as usize],
                })
                .collect(),
        };
        put(writer, truth, "reachline/test/truth", t + 1_000, encoded(&real));
        if i % 5 == 0 {
            let seen = ObservationRecord {
                seq: i,
                capture_ns: t as i64,
                frame: "camera_optical".into(),
                target: "calibration_target".into(),
                X_CT: PoseRecord { p: [0.05, -0.02, 0.6 + i as f64 * 1e-3], q: [1.0, 0.0, 0.0, 0.0] },
            };
            put(writer, observations, "reachline/test/observations", t + 200_000, encoded(&seen));
        }
        let pts = PointsRecord {
            seq: i,
            capture_ns: t as i64,
            frame: "camera_optical".into(),
            X_WB: PoseRecord { p: [yaw.cos(), yaw.sin(), 0.0], q: [0.0, 0.0, 0.0, 1.0] },
            extrinsic_version: 1,
            points: vec![PointRecord {
                p: [0.2, -0.1, 2.0],
                covariance: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 4e-4],
                status: "ok".into(),
                detection_index: 0,
                score: 0.9,
                class: 2,
            }],
        };
        put(writer, points, "reachline/test/points", t + 500_000, encoded(&pts));
        let verdict = VerdictRecord {
            seq: i,
            capture_ns: t as i64,
            frame: "base_link".into(),
            world_frame: "world".into(),
            detection_index: 0,
            class: 2,
            score: 0.9,
            verdict: if i % 2 == 0 { "reachable" } else { "outside_envelope" }.into(),
            p_BT: [0.5, -0.1, 0.3],
            q_BT: [0.0, 0.0, 0.0, 1.0],
            p_WT: [1.5, 2.0, 0.3],
            q_WT: [0.0, 0.0, 0.0, 1.0],
            cov_p_BT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            cov_p_WT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            sigma_m: 0.01,
            margin_m: 0.2,
            clearance_m: 0.1,
            extrinsic_version: 1,
        };
        put(writer, verdicts, "reachline/test/verdicts", t + 600_000, encoded(&verdict));
        if i % 10 == 0 {
            let line = format!("frame {i}");
            let entry = Log {
                timestamp_ns: t,
                level: LogLevel::Info,
                message: &line,
                name: "detect",
                file: "detect.rs",
                line: 10,
            };
            put(writer, log, "reachline/test/log", t, encoded(&entry));
        }
    }
    written
}

/// Writes a whole sample file and returns its path and what went in.
pub fn sample_file(name: &str, frames: u64, width: u32, height: u32, options: WriterOptions) -> (PathBuf, Written) {
    let path = scratch(name);
    let mut writer = RecordWriter::create(&path, options).unwrap();
    let written = write_sample(&mut writer, frames, width, height);
    writer.finish().unwrap();
    (path, written)
}

/// A small file for exhaustive tests: `messages` log lines and latency records alternating on
/// two channels, 10 ms apart, after the run metadata, in chunks of about `chunk_bytes`.
pub fn small_file(name: &str, messages: u64, chunk_bytes: u64) -> PathBuf {
    let path = scratch(name);
    let options = WriterOptions { max_chunk_bytes: chunk_bytes, ..Default::default() };
    let mut writer = RecordWriter::create(&path, options).unwrap();
    let log = writer.add_typed_channel::<Log>("reachline/test/log").unwrap();
    let latency = writer.add_typed_channel::<LatencyRecord>("reachline/test/latency").unwrap();
    writer.write_run(&run_metadata()).unwrap();
    for i in 0..messages {
        let t = 1_000_000_000 + i * 10_000_000;
        if i % 2 == 0 {
            let line = format!("message {i}");
            let entry =
                Log { timestamp_ns: t, level: LogLevel::Debug, message: &line, name: "test", file: "", line: 0 };
            writer.write_message(log, t, &entry).unwrap();
        } else {
            let hops =
                vec![HopRecord { stage: 1, stage_name: "ingest".into(), recv_ns: t as i64, send_ns: t as i64 + 9 }];
            let trail = LatencyRecord {
                boundary: "reachline/test/frames".into(),
                seq: i,
                capture_ns: t as i64,
                detection_index: 0,
                verdict: String::new(),
                hops,
            };
            writer.write_message(latency, t, &trail).unwrap();
        }
    }
    writer.finish().unwrap();
    path
}
