//! The record stage: every boundary it subscribes to, written to one MCAP file in the run
//! directory (`reachline-record`), so a run can be opened in Foxglove, reported on and replayed.
//!
//! It is a process of its own, a subscriber like any other: the stages never wait for it. Its
//! queues are the boundaries' (iceoryx2 drops the oldest sample when a subscriber falls behind),
//! so a recorder that cannot keep up loses records, never stalls the pipeline; each boundary's
//! recorded count is in the stage's counters to compare with what its producer sent. On a
//! small machine its CPU is the pipeline's CPU, so it wakes in batches (`batch_ms`) rather than
//! for each of the few hundred messages a second, and records one RGB-D frame in `frames_every`.
//! It times those wake-ups to fall `after_frame_ms` after a frame was sent, once the pipeline is
//! through it, and not while the stages work on the next (`pace.rs`).
//! Each wake-up takes at most a queue's worth of frames, and when a small message's queue
//! filled to half its depth since the last one, the batch pause is skipped
//! (`batches_skipped_behind`): a burst costs frames, not the small messages.
//!
//! | channel | schema | from |
//! |---|---|---|
//! | `reachline/<instance>/depth` | `foxglove.RawImage` (16UC1, in the frame header's units) | every `frames_every`-th depth frame received |
//! | `reachline/<instance>/frames` | `foxglove.RawImage` (rgb8) | the RGB frames of the same `seq` |
//! | `reachline/<instance>/camera_info` | `foxglove.CameraCalibration` | with each recorded frame, when `camera` is set |
//! | `reachline/<instance>/state` | `foxglove.FrameTransforms` (`world` → `base_link`) | robot state |
//! | `reachline/<instance>/extrinsic` | `reachline.ExtrinsicUpdate` | refine's versions and re-sends |
//! | `reachline/<instance>/extrinsic/tf` | `foxglove.FrameTransforms` (`base_link` → `camera_optical`) | the same |
//! | `reachline/<instance>/detections` | `reachline.Detections` | |
//! | `reachline/<instance>/points` | `reachline.Points` | |
//! | `reachline/<instance>/verdicts` | `reachline.Verdict` | every verdict, reachable or not |
//! | `reachline/<instance>/targets` | `reachline.Verdict` | what controllers received |
//! | `reachline/<instance>/targets/latency` | `reachline.LatencyRecord` | each target's latency trail |
//! | `reachline/<instance>/gated/latency` | `reachline.LatencyRecord` | every verdict publish decided on, published or rejected, with the gate's verdict and its trail (what the report reads) |
//! | `reachline/<instance>/targets/scene` | `foxglove.SceneUpdate` | each target as a sphere in `world` |
//! | `reachline/<instance>/truth`, `…/observations` | `reachline.GroundTruth`, `reachline.Observation` | synthetic runs |
//! | `reachline/<instance>/log` | `foxglove.Log` | each line of every stage's log (`logs/<stage>.log` in the run directory), named after the stage |
//!
//! Times: the MCAP log time is when the recorder received a message and the publish time its
//! capture, both as Unix ns (so Foxglove shows dates); the JSON fields keep the wire's
//! `CLOCK_MONOTONIC` ns, and `reachline.recording` metadata holds the offset between the two.
//!
//! Config (`config/stages/record.toml`):
//!
//! ```toml
//! file = "recording.mcap"    # relative to the run directory
//! frames_every = 1           # record one RGB-D frame in N (the rest are counted, not written)
//! downscale = 1              # 1, 2 or 4: recorded frames (and camera_info) at 1/N of their size
//! chunk_ms = 1000.0          # a chunk closes after this long: what a crash can lose
//! batch_ms = 50.0            # wake at most this often (the queues hold the rest meanwhile)
//! after_frame_ms = 3.0       # and then this long after a frame was sent (0: whenever the batch is due)
//! compression = "lz4"        # or "none"
//! camera = "../cameras/realsense_d435i_ir_left.yaml"   # optional: a camera_info channel
//! logs = true                # record the stages' log lines (what a stage writes after the recorder ends is not)
//!
//! [live]                     # optional (feature `live`): serve these channels to Foxglove while the run goes
//! bind = "127.0.0.1:8765"    # port 0: any free port; the address is written to live.json in the run directory
//! downscale = 2              # 1, 2, 4 or 8: live images at 1/N of the camera's size
//! backlog = 256              # messages queued per client; a client that does not read loses the oldest
//! drain_ms = 300.0           # at the end, how long the clients get to take what is queued
//! ```

mod convert;
mod downscale;
mod live;
mod logs;
mod metadata;
mod pace;

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::time::Duration;

use reachline_camera::Camera;
use reachline_config::ConfigError;
use reachline_record::foxglove::{
    CameraCalibration, FrameTransform, FrameTransforms, ImageEncoding, Log, Primitive, RawImage, SceneEntity,
    SceneUpdate,
};
use reachline_record::reachline::{
    DetectionsRecord, ExtrinsicUpdate, LatencyRecord, ObservationRecord, PointsRecord, TruthRecord, VerdictRecord,
};
use reachline_record::{ChannelId, Compression, Encode, FRAMES_METADATA, RecordError, RecordWriter, WriterOptions};
use reachline_wire::service::{
    DEPTH, DETECTIONS, EXTRINSIC, FRAMES, GATED, OBSERVATIONS, POINTS, STATE, TARGETS, TRUTH, VERDICTS,
    service_name_raw,
};
use reachline_wire::{
    Detections, Encoding, Extrinsic, GroundTruth, ImageHeader, Observation, Points, RobotState, Target,
};
use serde::Deserialize;

pub use live::{LiveAddress, LiveConfig};
pub use metadata::{normalize, run_metadata};

use crate::metric::{Counter, Group, Measure};
use crate::ports::{ImageInput, Input, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checked, Checks, StageSpec};
use crate::{Clock, Kind, Ports, StageError, Stats};

/// The record stage's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The MCAP file, relative to the run directory (or absolute).
    pub file: PathBuf,
    /// One RGB-D frame in this many is written.
    pub frames_every: u64,
    /// Recorded frames are 1/this of their size.
    pub downscale: u32,
    /// The longest a chunk stays open.
    pub chunk: Duration,
    /// Chunk compression.
    pub compression: Compression,
    /// The shortest time between two wake-ups.
    pub batch: Duration,
    /// How long after a frame's send a wake-up falls (zero: not aligned to frames).
    pub after_frame: Duration,
    /// The camera, for the `camera_info` channel.
    pub camera: Option<Camera>,
    /// The camera's file.
    pub camera_file: Option<PathBuf>,
    /// Record the stages' log lines.
    pub logs: bool,
    /// Serve the channels live (`[live]`).
    pub live: Option<LiveConfig>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    file: Option<PathBuf>,
    frames_every: Option<u64>,
    downscale: Option<u32>,
    chunk_ms: Option<f64>,
    batch_ms: Option<f64>,
    after_frame_ms: Option<f64>,
    compression: Option<String>,
    camera: Option<PathBuf>,
    logs: Option<bool>,
    live: Option<live::LiveDoc>,
}

impl Config {
    /// Reads and checks the config (and the camera file it names).
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "record", key, m));
        let frames_every = doc.frames_every.unwrap_or(1);
        if frames_every == 0 {
            return Err(bad("frames_every", "0: expected 1 (every frame) or more".into()));
        }
        let downscale = doc.downscale.unwrap_or(1);
        if ![1, 2, 4].contains(&downscale) {
            return Err(bad("downscale", format!("{downscale}: expected 1, 2 or 4")));
        }
        let chunk_ms = doc.chunk_ms.unwrap_or(1000.0);
        if !(chunk_ms.is_finite() && (10.0..=60_000.0).contains(&chunk_ms)) {
            return Err(bad("chunk_ms", format!("{chunk_ms}: expected 10 to 60000 ms")));
        }
        let batch_ms = doc.batch_ms.unwrap_or(50.0);
        if !(batch_ms.is_finite() && (0.0..=500.0).contains(&batch_ms)) {
            return Err(bad(
                "batch_ms",
                format!("{batch_ms}: expected 0 to 500 ms (the boundaries queue about 0.4 s)"),
            ));
        }
        let after_frame_ms = doc.after_frame_ms.unwrap_or(3.0);
        if !(after_frame_ms.is_finite() && (0.0..=1000.0).contains(&after_frame_ms)) {
            return Err(bad("after_frame_ms", format!("{after_frame_ms}: expected 0 to 1000 ms")));
        }
        let compression = match doc.compression.as_deref() {
            None | Some("lz4") => Compression::Lz4,
            Some("none") => Compression::None,
            Some(other) => return Err(bad("compression", format!("{other:?}: expected \"lz4\" or \"none\""))),
        };
        let file = doc.file.unwrap_or_else(|| PathBuf::from("recording.mcap"));
        if file.extension().is_none_or(|e| e != "mcap") {
            return Err(bad("file", format!("{}: expected a file name ending in .mcap", file.display())));
        }
        let camera_file = doc.camera.map(|c| path.parent().unwrap_or(Path::new(".")).join(c));
        let camera = match &camera_file {
            Some(file) => Some(reachline_camera::file::load(file, None)?.camera),
            None => None,
        };
        let live = doc.live.map(|l| l.check(path)).transpose()?;
        if live.is_some() && !cfg!(feature = "live") {
            return Err(StageError::NotBuilt { kind: "record ([live])", feature: "live" });
        }
        Ok(Config {
            file,
            frames_every,
            downscale,
            chunk: Duration::from_secs_f64(chunk_ms * 1e-3),
            compression,
            batch: Duration::from_secs_f64(batch_ms * 1e-3),
            after_frame: Duration::from_secs_f64(after_frame_ms * 1e-3),
            camera,
            camera_file,
            logs: doc.logs.unwrap_or(true),
            live,
        })
    }
}

/// The writer and the channels of the boundaries being recorded.
struct Recorder {
    writer: RecordWriter<std::io::BufWriter<std::fs::File>>,
    channels: BTreeMap<String, ChannelId>,
    /// Unix ns minus `CLOCK_MONOTONIC` ns at start.
    offset_ns: i64,
    failed: Option<RecordError>,
    scratch: Vec<u8>,
    live: Option<live::Live>,
}

/// Where a message goes: the file and the live view, or one of them (an image downscaled for
/// the view differs from the recorded one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum To {
    Both,
    File,
    Live,
}

impl Recorder {
    fn channel<M: Encode>(&mut self, topic: String) -> Result<(), StageError> {
        let id = self.writer.add_typed_channel::<M>(&topic)?;
        if let Some(live) = &mut self.live {
            live.add(&topic, M::schema())?;
        }
        self.channels.insert(topic, id);
        Ok(())
    }

    fn unix(&self, monotonic_ns: i64) -> u64 {
        u64::try_from(monotonic_ns.saturating_add(self.offset_ns)).unwrap_or(0)
    }

    /// Writes one message to the file and the live view.
    fn write<M: Encode>(&mut self, topic: &str, recv_ns: i64, capture_ns: i64, message: &M, stats: &mut Stats) {
        self.write_to(To::Both, topic, recv_ns, capture_ns, message, stats);
    }

    /// Whether the live view has a client for `topic`.
    fn live_wants(&self, topic: &str) -> bool {
        self.live.as_ref().is_some_and(|l| l.wanted(topic))
    }

    /// Writes one message to `to`, encoded once. After a write error the recorder only counts
    /// what it cannot write to the file; the live view goes on.
    fn write_to<M: Encode>(
        &mut self,
        to: To,
        topic: &str,
        recv_ns: i64,
        capture_ns: i64,
        message: &M,
        stats: &mut Stats,
    ) {
        let to_file = to != To::Live;
        let to_live = to != To::File && self.live_wants(topic);
        if to_file && self.failed.is_some() {
            stats.label(Group::NotRecorded, topic_tail(topic));
        }
        let to_file = to_file && self.failed.is_none();
        if !to_file && !to_live {
            return;
        }
        let Some(&id) = self.channels.get(topic) else { return };
        self.scratch.clear();
        let encoded = message.encode(&mut self.scratch);
        if encoded.is_ok()
            && to_live
            && let Some(live) = &self.live
            && live.send(topic, &self.scratch, self.unix(recv_ns))
        {
            stats.label(Group::Live, topic_tail(topic));
        }
        if !to_file {
            return;
        }
        let result =
            encoded.and_then(|()| self.writer.write(id, self.unix(recv_ns), self.unix(capture_ns), &self.scratch));
        match result {
            Ok(()) => stats.label(Group::Recorded, topic_tail(topic)),
            // A message the schema refuses is counted and skipped; the file stays valid.
            Err(RecordError::InvalidMessage { .. }) => stats.label(Group::Unrecordable, topic_tail(topic)),
            Err(e) => {
                eprintln!("record: {e}; recording stops, the rest of the run is counted as not recorded");
                stats.label(Group::NotRecorded, topic_tail(topic));
                self.failed = Some(e);
            }
        }
    }
}

fn topic_tail(topic: &str) -> &str {
    topic.splitn(3, '/').nth(2).unwrap_or(topic)
}

/// The record stage.
pub struct Record {
    config: Config,
    rec: Recorder,
    topics: Topics,
    logs: Option<logs::LogTail>,
    lines: Vec<(String, String)>,
    /// Which frames are recorded: decided by whichever of a frame's RGB and depth images comes
    /// first, and looked up by its seq for the other, so both halves of a frame are kept or
    /// neither, whichever queue the recorder drains first.
    images_seen: u64,
    decided: VecDeque<(u64, bool)>,
    /// A downscaled frame, reused (and one for the live view).
    small: Vec<u8>,
    live_small: Vec<u8>,
    wrote_frames_metadata: bool,
    pace: pace::Pace,
    /// Each input's received count before the wake-up.
    received_before: Vec<u64>,
}

/// The MCAP topic of each boundary (and of what the recorder derives from them).
struct Topics {
    frames: String,
    depth: String,
    info: String,
    state: String,
    extrinsic: String,
    extrinsic_tf: String,
    detections: String,
    points: String,
    verdicts: String,
    truth: String,
    observations: String,
    targets: String,
    latency: String,
    scene: String,
    gated: String,
    log: String,
}

/// The record stage's ports: any boundary its entry lists.
pub struct Io {
    frames_in: Option<ImageInput>,
    depth_in: Option<ImageInput>,
    state_in: Option<Input<RobotState>>,
    extrinsic_in: Option<Input<Extrinsic>>,
    detections_in: Option<Input<Detections>>,
    points_in: Option<Input<Points>>,
    verdicts_in: Option<Input<Target>>,
    targets_in: Option<Input<Target>>,
    gated_in: Option<Input<Target>>,
    truth_in: Option<Input<GroundTruth>>,
    observations_in: Option<Input<Observation>>,
}

impl Checks for Record {
    /// The camera file's image size, when it names one.
    fn check(config: &Config, _: &StageSpec) -> Result<Checked, StageError> {
        let camera = config.camera.as_ref().zip(config.camera_file.as_ref());
        let camera = camera.map(|(c, file)| ((c.width(), c.height()), file.clone()));
        Ok(Checked { camera, ..Checked::default() })
    }
}

impl Stage for Record {
    const KIND: Kind = Kind::Record;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, cx: &Context<'_>, stats: &mut Stats) -> Result<(Self, Io), StageError> {
        let (spec, limits, clock) = (cx.spec, cx.limits, cx.clock);
        let io = Io {
            frames_in: ports.optional_input(&FRAMES)?,
            depth_in: ports.optional_input(&DEPTH)?,
            state_in: ports.optional_input(&STATE)?,
            extrinsic_in: ports.optional_input(&EXTRINSIC)?,
            detections_in: ports.optional_input(&DETECTIONS)?,
            points_in: ports.optional_input(&POINTS)?,
            verdicts_in: ports.optional_input(&VERDICTS)?,
            targets_in: ports.optional_input(&TARGETS)?,
            gated_in: ports.optional_input(&GATED)?,
            truth_in: ports.optional_input(&TRUTH)?,
            observations_in: ports.optional_input(&OBSERVATIONS)?,
        };
        if Record::inputs(&io).is_empty() {
            return Err(StageError::NoInputs { stage: spec.name.clone() });
        }
        // A boundary listed but not opened above would be lost from the recording unsaid.
        let recorded = [
            FRAMES.id(),
            DEPTH.id(),
            STATE.id(),
            EXTRINSIC.id(),
            DETECTIONS.id(),
            POINTS.id(),
            VERDICTS.id(),
            TARGETS.id(),
            GATED.id(),
            TRUTH.id(),
            OBSERVATIONS.id(),
        ];
        if let Some(b) = spec.inputs.iter().find(|b| !recorded.contains(*b)) {
            return Err(StageError::Port {
                stage: spec.name.clone(),
                boundary: *b,
                reason: "the recorder has no MCAP channel for it yet".into(),
                fix: "remove it from the record stage's inputs",
            });
        }
        let instance = ports.instance().to_string();
        let topic =
            |b: &str| -> Result<String, StageError> { Ok(service_name_raw(&instance, b)?.as_str().to_string()) };
        // A restarted recorder starts a file of its own (`recording.1.mcap`, ...): the one its
        // predecessor left is readable up to its last whole chunk and must not be written over.
        let file = match limits.incarnation {
            0 => config.file.clone(),
            n => config.file.with_extension(format!("{n}.mcap")),
        };
        let path = limits.out_dir.join(&file);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|source| StageError::Io { what: format!("create {}", dir.display()), source })?;
        }
        let options = WriterOptions {
            compression: config.compression,
            max_chunk_duration: config.chunk,
            ..WriterOptions::default()
        };
        let writer = RecordWriter::create(&path, options)?;
        let unix_now = reachline_wire::unix_ns();
        let mut rec = Recorder {
            writer,
            channels: BTreeMap::new(),
            offset_ns: unix_now - clock.now_ns(),
            failed: None,
            scratch: Vec::new(),
            live: match &config.live {
                Some(l) => Some(live::Live::start(l, &instance)?),
                None => None,
            },
        };
        if let Some(live) = &rec.live {
            // Where to connect, for the user (the stage's log) and for tools (`live.json`).
            let address = live.address();
            let json = serde_json::to_string_pretty(address).expect("an address serializes");
            let at = limits.out_dir.join("live.json");
            std::fs::write(&at, json + "\n")
                .map_err(|source| StageError::Io { what: format!("write {}", at.display()), source })?;
            eprintln!("record: live view on {} (Foxglove: Open connection, Foxglove WebSocket)", address.url);
            stats.extra.insert("live_url".into(), serde_json::Value::String(address.url.clone()));
        }
        rec.writer.write_run(&run_metadata(&limits.pipeline)?)?;
        let mut recording = BTreeMap::new();
        recording.insert(
            "clock".to_string(),
            "log and publish times: Unix ns; JSON *_ns fields: CLOCK_MONOTONIC ns".to_string(),
        );
        recording.insert("monotonic_to_unix_ns".to_string(), rec.offset_ns.to_string());
        recording.insert("frames.subsample".to_string(), config.frames_every.to_string());
        recording.insert("frames.downscale".to_string(), config.downscale.to_string());
        recording.insert("boundaries".to_string(), spec.inputs.iter().map(|b| b.name()).collect::<Vec<_>>().join(","));
        rec.writer.write_recording_metadata(&recording)?;
        let topics = Topics {
            frames: topic(FRAMES.name())?,
            depth: topic(DEPTH.name())?,
            info: topic("camera_info")?,
            state: topic(STATE.name())?,
            extrinsic: topic(EXTRINSIC.name())?,
            extrinsic_tf: format!("{}/tf", topic(EXTRINSIC.name())?),
            detections: topic(DETECTIONS.name())?,
            points: topic(POINTS.name())?,
            verdicts: topic(VERDICTS.name())?,
            truth: topic(TRUTH.name())?,
            observations: topic(OBSERVATIONS.name())?,
            targets: topic(TARGETS.name())?,
            latency: format!("{}/latency", topic(TARGETS.name())?),
            scene: format!("{}/scene", topic(TARGETS.name())?),
            gated: format!("{}/latency", topic(GATED.name())?),
            log: topic("log")?,
        };
        let t = &topics;
        if io.frames_in.is_some() {
            rec.channel::<RawImage<'_>>(t.frames.clone())?;
            if config.camera.is_some() {
                rec.channel::<CameraCalibration<'_>>(t.info.clone())?;
            }
        }
        if io.depth_in.is_some() {
            rec.channel::<RawImage<'_>>(t.depth.clone())?;
        }
        if io.state_in.is_some() {
            rec.channel::<FrameTransforms<'_>>(t.state.clone())?;
        }
        if io.extrinsic_in.is_some() {
            rec.channel::<ExtrinsicUpdate>(t.extrinsic.clone())?;
            rec.channel::<FrameTransforms<'_>>(t.extrinsic_tf.clone())?;
        }
        if io.detections_in.is_some() {
            rec.channel::<DetectionsRecord>(t.detections.clone())?;
        }
        if io.points_in.is_some() {
            rec.channel::<PointsRecord>(t.points.clone())?;
        }
        if io.verdicts_in.is_some() {
            rec.channel::<VerdictRecord>(t.verdicts.clone())?;
        }
        if io.targets_in.is_some() {
            rec.channel::<VerdictRecord>(t.targets.clone())?;
            rec.channel::<LatencyRecord>(t.latency.clone())?;
            rec.channel::<SceneUpdate<'_>>(t.scene.clone())?;
        }
        if io.gated_in.is_some() {
            rec.channel::<LatencyRecord>(t.gated.clone())?;
        }
        if io.truth_in.is_some() {
            rec.channel::<TruthRecord>(t.truth.clone())?;
        }
        if io.observations_in.is_some() {
            rec.channel::<ObservationRecord>(t.observations.clone())?;
        }
        let logs = config.logs.then(|| logs::LogTail::new(&limits.out_dir.join("logs")));
        if logs.is_some() {
            rec.channel::<Log<'_>>(t.log.clone())?;
        }
        stats.extra.insert("file".into(), serde_json::Value::String(path.display().to_string()));
        let record = Record {
            config,
            rec,
            topics,
            logs,
            lines: Vec::new(),
            images_seen: 0,
            decided: VecDeque::new(),
            small: Vec::new(),
            live_small: Vec::new(),
            wrote_frames_metadata: false,
            pace: pace::Pace::default(),
            received_before: Vec::new(),
        };
        Ok((record, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        let mut inputs: Vec<&dyn Wake> = Vec::new();
        for i in [&io.frames_in, &io.depth_in].into_iter().flatten() {
            inputs.push(i);
        }
        macro_rules! wake {
            ($($i:ident),*) => { $( if let Some(i) = &io.$i { inputs.push(i); } )* };
        }
        wake!(
            state_in,
            extrinsic_in,
            detections_in,
            points_in,
            verdicts_in,
            targets_in,
            gated_in,
            truth_in,
            observations_in
        );
        inputs
    }

    fn outputs(_: &Io) -> Vec<&dyn Ending> {
        Vec::new()
    }

    fn process(&mut self, io: &Io, cx: &Context<'_>, _: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let clock = cx.clock;
        self.received_before = Record::inputs(io).iter().map(|i| i.received()).collect();
        let Record {
            config, rec, topics, images_seen, decided, small, live_small, wrote_frames_metadata, pace, ..
        } = self;
        let Topics {
            frames: frames_t,
            depth: depth_t,
            info: info_t,
            state: state_t,
            extrinsic: extrinsic_t,
            extrinsic_tf: extrinsic_tf_t,
            detections: detections_t,
            points: points_t,
            verdicts: verdicts_t,
            truth: truth_t,
            observations: observations_t,
            targets: targets_t,
            latency: latency_t,
            scene: scene_t,
            gated: gated_t,
            log: _,
        } = &*topics;
        // Depth first: ingest sends each frame's depth before its RGB, so the choice of which
        // frames to keep is made on depth and the RGB frame of the same `seq` follows it.
        for (input, topic, encoding) in
            [(&io.depth_in, &depth_t, ImageEncoding::Depth16), (&io.frames_in, &frames_t, ImageEncoding::Rgb8)]
        {
            let Some(input) = input else { continue };
            // At most a queue's worth per wake-up: behind a fast camera, draining until the
            // queue is empty would never end, and every small message would wait (and overflow).
            for _ in 0..input.boundary().qos().buffer {
                let Some(sample) = input.receive()? else { break };
                let recv = clock.now_ns();
                let h: &ImageHeader = sample.user_header();
                let expected = match encoding {
                    ImageEncoding::Rgb8 => Encoding::Rgb8,
                    _ => Encoding::DepthU16,
                };
                if let Err(e) = h.validate(sample.payload().len()) {
                    stats.label(Group::Rejected, e.label());
                    continue;
                }
                if h.encoding() != Ok(expected) {
                    stats.label(Group::Rejected, "unexpected_encoding");
                    continue;
                }
                if let Some(sent) = h.header.trail.last_send_ns() {
                    pace.frame(sent);
                    // How long after its send the recorder took the frame: `after_frame_ms` plus
                    // whole periods when its wake-ups are timed to the frames.
                    stats.sample(Measure::FrameTakenAfterSendMs, (recv - sent) as f64 * 1e-6);
                }
                let seq = h.header.seq;
                let keep = match decided.iter().find(|(s, _)| *s == seq) {
                    Some(&(_, keep)) => keep,
                    None => {
                        let keep = images_seen.is_multiple_of(config.frames_every);
                        *images_seen += 1;
                        decided.push_back((seq, keep));
                        while decided.len() > 32 {
                            decided.pop_front();
                        }
                        keep
                    }
                };
                if !keep {
                    stats.label(Group::Subsampled, topic_tail(topic));
                    continue;
                }
                let capture = h.header.capture_ns;
                if encoding == ImageEncoding::Depth16 && !*wrote_frames_metadata {
                    // What a replay needs that RawImage does not carry, written before the first frame.
                    let mut m = BTreeMap::new();
                    m.insert("depth_units_per_metre".to_string(), h.depth_units_per_metre.to_string());
                    if let Err(e) = rec.writer.write_metadata(FRAMES_METADATA, &m) {
                        eprintln!("record: {e}");
                    }
                    *wrote_frames_metadata = true;
                }
                let data = &sample.payload()[..h.payload_len()];
                // The file's image, and the live view's when a client wants it at another size.
                let live_scale =
                    rec.live.as_ref().filter(|l| l.wanted(topic) || l.wanted(info_t)).map(|l| l.downscale());
                let mut sizes =
                    vec![(config.downscale, if live_scale == Some(config.downscale) { To::Both } else { To::File })];
                if let Some(f) = live_scale.filter(|f| *f != config.downscale) {
                    sizes.push((f, To::Live));
                }
                for (f, to) in sizes {
                    let out = if to == To::Live { &mut *live_small } else { &mut *small };
                    let (width, height, step, data) = if f > 1 {
                        let bpp = encoding.bytes_per_pixel() as usize;
                        let geometry = (h.width, h.height, h.stride_bytes);
                        let (dw, dh) = downscale::downscale(data, geometry, bpp, f, out);
                        (dw, dh, dw * bpp as u32, &out[..])
                    } else {
                        (h.width, h.height, h.stride_bytes, data)
                    };
                    let frame = RawImage {
                        timestamp_ns: rec.unix(capture),
                        frame_id: "camera_optical",
                        width,
                        height,
                        encoding,
                        step,
                        data,
                    };
                    rec.write_to(to, topic, recv, capture, &frame, stats);
                    if encoding == ImageEncoding::Rgb8
                        && let Some(c) = &config.camera
                    {
                        let k = c.intrinsics();
                        let info = CameraCalibration::pinhole(
                            rec.unix(capture),
                            "camera_optical",
                            c.width() / f,
                            c.height() / f,
                            downscale::scale_intrinsics([k.fx, k.fy, k.cx, k.cy], f),
                        );
                        rec.write_to(to, info_t, recv, capture, &info, stats);
                    }
                }
            }
        }
        if let Some(input) = &io.state_in {
            while let Some(sample) = input.receive()? {
                let s = sample.payload();
                if let Err(e) = s.validate() {
                    stats.label(Group::Rejected, e.label());
                    continue;
                }
                let tf = [FrameTransform {
                    timestamp_ns: rec.unix(s.header.capture_ns),
                    parent_frame_id: s.header.frame.as_str().unwrap_or("world"),
                    child_frame_id: s.child.as_str().unwrap_or("base_link"),
                    translation: s.X_PC.p,
                    rotation: s.X_PC.q,
                }];
                rec.write(state_t, clock.now_ns(), s.header.capture_ns, &FrameTransforms { transforms: &tf }, stats);
            }
        }
        if let Some(input) = &io.extrinsic_in {
            while let Some(sample) = input.receive()? {
                let e = sample.payload();
                if let Err(err) = e.validate() {
                    stats.label(Group::Rejected, err.label());
                    continue;
                }
                let recv = clock.now_ns();
                rec.write(extrinsic_t, recv, e.header.capture_ns, &convert::extrinsic(e), stats);
                let tf = [FrameTransform {
                    timestamp_ns: rec.unix(e.header.capture_ns),
                    parent_frame_id: e.header.frame.as_str().unwrap_or("base_link"),
                    child_frame_id: e.child.as_str().unwrap_or("camera_optical"),
                    translation: e.X_BC.p,
                    rotation: e.X_BC.q,
                }];
                rec.write(extrinsic_tf_t, recv, e.header.capture_ns, &FrameTransforms { transforms: &tf }, stats);
            }
        }
        drain(&io.detections_in, detections_t, clock, rec, stats, |d| {
            d.validate().map(|()| (d.header.capture_ns, convert::detections(d)))
        })?;
        drain(&io.points_in, points_t, clock, rec, stats, |p| {
            p.validate().map(|()| (p.header.capture_ns, convert::points(p)))
        })?;
        drain(&io.verdicts_in, verdicts_t, clock, rec, stats, |v| {
            v.validate().map(|()| (v.header.capture_ns, convert::verdict(v)))
        })?;
        drain(&io.gated_in, gated_t, clock, rec, stats, |g| {
            g.validate().map(|()| (g.header.capture_ns, convert::latency(GATED.name(), g)))
        })?;
        drain(&io.truth_in, truth_t, clock, rec, stats, |g| {
            g.validate().map(|()| (g.header.capture_ns, convert::truth(g)))
        })?;
        drain(&io.observations_in, observations_t, clock, rec, stats, |o| {
            o.validate().map(|()| (o.header.capture_ns, convert::observation(o)))
        })?;
        if let Some(input) = &io.targets_in {
            while let Some(sample) = input.receive()? {
                let target = sample.payload();
                if let Err(e) = target.validate() {
                    stats.label(Group::Rejected, e.label());
                    continue;
                }
                let (recv, capture) = (clock.now_ns(), target.header.capture_ns);
                rec.write(targets_t, recv, capture, &convert::verdict(target), stats);
                rec.write(latency_t, recv, capture, &convert::latency(TARGETS.name(), target), stats);
                let id = format!("{}-{}", target.header.seq, target.detection_index);
                let spheres = [Primitive::at(target.p_WT, [0.05; 3], [0.1, 0.9, 0.2, 0.9])];
                let entity = SceneEntity {
                    timestamp_ns: rec.unix(capture),
                    frame_id: target.world_frame.as_str().unwrap_or("world"),
                    id: &id,
                    lifetime_ns: 500_000_000,
                    frame_locked: false,
                    metadata: &[],
                    spheres: &spheres,
                    cubes: &[],
                };
                rec.write(scene_t, recv, capture, &SceneUpdate { deletions: &[], entities: &[entity] }, stats);
            }
        }
        Ok(Progress::Continue)
    }

    /// The logs, the file's chunks, and when to wake next: all after the wake-up's records.
    fn postprocess(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        let clock = cx.clock;
        self.record_logs(clock, stats);
        let rec = &mut self.rec;
        if rec.failed.is_none()
            && let Err(e) = rec.writer.flush_if_due()
        {
            eprintln!("record: {e}; recording stops");
            rec.failed = Some(e);
        }
        // A small message's queue that filled to half its depth since the last wake-up would
        // overflow during another batch: wake again at once (on the next notification) rather
        // than lose them. Frames are left out: their queues are short on purpose, a recorder
        // behind the camera loses frames, and chasing them would take a core from the pipeline.
        let behind = Record::inputs(io).iter().zip(&self.received_before).any(|(input, before)| {
            let boundary = input.boundary_id();
            let depth = boundary.qos().buffer as u64;
            boundary != FRAMES.id() && boundary != DEPTH.id() && (input.received() - before) * 2 >= depth
        });
        if behind {
            stats.count(Counter::BatchesSkippedBehind, 1);
        } else {
            let earliest = clock.now_ns() + self.config.batch.as_nanos() as i64;
            clock.sleep_until(self.pace.wake_at(earliest, self.config.after_frame.as_nanos() as i64));
        }
        Ok(())
    }

    fn finish(mut self, _: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        self.record_logs(cx.clock, stats);
        if let Some(live) = self.rec.live.take() {
            live.finish();
        }
        stats.count(Counter::Chunks, self.rec.writer.chunks_written());
        if let Some(e) = self.rec.failed {
            return Err(StageError::Record(e));
        }
        self.rec.writer.finish()?;
        Ok(())
    }
}

impl Record {
    /// The stages' new log lines, as `foxglove.Log` messages.
    fn record_logs(&mut self, clock: &dyn Clock, stats: &mut Stats) {
        let Some(tail) = &mut self.logs else { return };
        tail.poll(&mut self.lines);
        let now = clock.now_ns();
        for (stage, line) in self.lines.drain(..) {
            let log = Log {
                timestamp_ns: self.rec.unix(now),
                level: logs::level(&line),
                message: &line,
                name: &stage,
                file: "",
                line: 0,
            };
            self.rec.write(&self.topics.log, now, now, &log, stats);
        }
    }
}

/// Records every queued message of a fixed-size boundary, validated and converted by `record`.
fn drain<T: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static, M: Encode>(
    input: &Option<Input<T>>,
    topic: &str,
    clock: &dyn Clock,
    rec: &mut Recorder,
    stats: &mut Stats,
    record: impl Fn(&T) -> Result<(i64, M), reachline_wire::WireError>,
) -> Result<(), StageError> {
    let Some(input) = input else { return Ok(()) };
    while let Some(sample) = input.receive()? {
        match record(sample.payload()) {
            Ok((capture, message)) => rec.write(topic, clock.now_ns(), capture, &message, stats),
            Err(e) => stats.label(Group::Rejected, e.label()),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Config, StageError> {
        let dir = std::env::temp_dir().join(format!("reachline_record_config_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let path = dir.join(format!("record_{}.toml", FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed)));
        std::fs::write(&path, text).unwrap();
        let config = Config::load(&path);
        let _ = std::fs::remove_file(&path);
        config
    }

    #[test]
    fn the_live_table_is_checked_and_needs_its_feature() {
        for (bad, key) in [
            ("bind = \"localhost\"", "bind"),
            ("downscale = 3", "downscale"),
            ("backlog = 0", "backlog"),
            ("drain_ms = -1.0", "drain_ms"),
            ("port = 8765", "port"),
        ] {
            let e = load(&format!("[live]\n{bad}")).unwrap_err().to_string();
            assert!(e.contains(key), "{bad}: {e}");
        }
        let live = load("[live]\nbind = \"127.0.0.1:0\"");
        if cfg!(feature = "live") {
            let live = live.unwrap().live.unwrap();
            assert_eq!((live.bind.port(), live.downscale, live.backlog), (0, 2, 256));
        } else {
            let e = live.unwrap_err().to_string();
            assert!(e.contains("--features live"), "{e}");
        }
        assert!(load("").unwrap().live.is_none());
    }

    #[test]
    fn wake_up_timing_keys_are_checked() {
        let c = load("").unwrap();
        assert_eq!((c.batch, c.after_frame), (Duration::from_millis(50), Duration::from_millis(3)));
        assert_eq!(load("after_frame_ms = 0.0").unwrap().after_frame, Duration::ZERO);
        for bad in ["after_frame_ms = -1.0", "after_frame_ms = 2000.0", "after_frame_ms = nan", "batch_ms = 600.0"] {
            let e = load(bad).unwrap_err().to_string();
            let key = bad.split(' ').next().unwrap();
            assert!(e.contains(key), "{bad}: {e}");
        }
    }
}
