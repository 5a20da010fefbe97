//! The MCAP source of ingest: a run's recording played back through the pipeline, so a failure
//! can be reproduced and a changed stage compared on the same input (`reachline replay`).
//!
//! It publishes what the recording holds of the source's boundaries, on the recorded clock
//! shifted to now (and divided by `speed`): every robot state at its capture time, each recorded
//! RGB-D frame (with the `seq` it had) `camera_latency_ms` after its capture, the calibration
//! observations with their frames, and, when the pipeline asks for `truth`, the recorded ground
//! truth in answer to each frame's detections, as the synthetic source does. The pixels, poses
//! and depth units are the recorded ones, bit for bit, so a deterministic pipeline places the
//! same targets. A recorder that kept one frame in N replays those frames only; one that
//! downscaled them cannot be replayed (the camera files no longer match), and says so.
//!
//! The recording is read into memory when the config is loaded. Each frame is copied into its
//! loaned shared memory well before its delivery time (3 ms after the previous frame's send), so
//! the copy (4.6 MB at 1280x720) no longer delays a delivery; `late_by_ms` in ingest's report says
//! by how much a delivery came after its time, `copy_ahead_ms` how early the copy finished.
//!
//! Config (written by `reachline replay`, with the keys every source takes, in [`super`]):
//!
//! ```toml
//! source = "mcap"
//! file = "runs/default/recording.mcap"   # relative to this file
//! speed = 1.0                            # 1 = as recorded, 0.5 = half speed
//! ```

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use reachline_config::ConfigError;
use reachline_record::foxglove::{ImageEncoding, RawImage, decode_frame_transforms};
use reachline_record::reachline::{DetectionsRecord, ObservationRecord, TruthRecord};
use reachline_record::{FRAMES_METADATA, RECORDING_METADATA, Recording};
use reachline_wire::service::{BoundaryId, DETECTIONS, OBSERVATIONS, TRUTH};
use reachline_wire::{Detections, FrameName, GroundTruth, Header, Observation, Pose, RobotState, StageId, TruthPoint};
use serde::Deserialize;
use serde::de::DeserializeOwned;

use super::{CameraOutputs, Frame, Io, Timing};
use crate::metric::{Counter, Group, Measure};
use crate::ports::{Input, Output, Wake};
use crate::stage::{Context, Progress};
use crate::{Clock, Ports, StageError, StageSpec, Stats};

/// The MCAP source's config: the recording, read and checked.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file.
    pub file: PathBuf,
    /// Replay pace relative to the recording.
    pub speed: f64,
    /// What it holds, in delivery order.
    pub plan: Plan,
}

/// One thing to publish, at a recorded time (monotonic ns of the recorded run).
#[derive(Debug, Clone)]
enum Item {
    /// A robot state sample.
    State(Pose),
    /// An RGB-D frame: the indexes of its two messages in the recording.
    Frame { seq: u64, rgb: usize, depth: usize },
    /// A calibration target observation (boxed: it carries a latency trail).
    Observation(Box<Observation>),
}

/// The recording's source boundaries, ready to play.
#[derive(Debug, Clone)]
pub struct Plan {
    recording: Recording,
    /// `(capture, item)`, in capture order.
    items: Vec<(i64, Item)>,
    /// Each frame's ground truth, by `seq`.
    truth: BTreeMap<u64, TruthRecord>,
    /// Frame size.
    pub(crate) width: u32,
    pub(crate) height: u32,
    depth_units_per_metre: f64,
    /// Frames whose `seq` had to be numbered in order (no detections or truth recorded for them).
    pub unnumbered_frames: usize,
}

impl Plan {
    /// Recorded RGB-D frames.
    pub fn frames(&self) -> usize {
        self.items.iter().filter(|(_, i)| matches!(i, Item::Frame { .. })).count()
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "mcap", checked by `ingest::Config::load`
    camera_latency_ms: Option<f64>,
    start_delay_ms: Option<f64>,
    file: PathBuf,
    speed: Option<f64>,
}

fn topic_ending<'a>(rec: &'a Recording, tail: &str) -> Option<&'a str> {
    rec.channels.values().map(|c| c.topic.as_str()).find(|t| t.ends_with(tail))
}

/// Every JSON message on the channel ending in `tail` (none without such a channel).
fn json_on<T: DeserializeOwned>(rec: &Recording, tail: &str) -> Result<Vec<T>, String> {
    let Some(topic) = topic_ending(rec, tail) else { return Ok(Vec::new()) };
    rec.messages_on(topic)
        .enumerate()
        .map(|(k, m)| serde_json::from_slice(&m.data).map_err(|e| format!("{topic} message {k}: {e}")))
        .collect()
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`) and the whole recording it names.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad_key = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "ingest", key, m));
        let file = dir.join(&doc.file);
        let speed = doc.speed.unwrap_or(1.0);
        if !(speed.is_finite() && (0.01..=100.0).contains(&speed)) {
            return Err(bad_key("speed", format!("{speed}: expected 0.01 to 100 (1 = as recorded)")));
        }
        let recording = reachline_record::read(&file).map_err(|e| bad_key("file", e.to_string()))?;
        let plan = plan(recording).map_err(|m| bad_key("file", format!("{}: {m}", file.display())))?;
        let timing = Timing { camera_latency_ms: doc.camera_latency_ms, start_delay_ms: doc.start_delay_ms };
        Ok((Config { file, speed, plan }, timing))
    }
}

/// Everything the recording holds for the source, checked, in capture order.
fn plan(recording: Recording) -> Result<Plan, String> {
    let meta = recording
        .metadata_named(RECORDING_METADATA)
        .ok_or("no `reachline.recording` metadata: not a recording of `reachline run`")?;
    if let Some(d) = meta.get("frames.downscale").filter(|d| d.as_str() != "1") {
        return Err(format!(
            "its frames were recorded at 1/{d} size, which no camera file of the run matches: record with `downscale = 1` to replay"
        ));
    }
    let offset: i64 = meta
        .get("monotonic_to_unix_ns")
        .and_then(|v| v.parse().ok())
        .ok_or("no `monotonic_to_unix_ns` in `reachline.recording`")?;
    let detections: Vec<DetectionsRecord> = json_on(&recording, "/detections")?;
    let truths: Vec<TruthRecord> = json_on(&recording, "/truth")?;
    let observations: Vec<ObservationRecord> = json_on(&recording, "/observations")?;
    let seq_at: BTreeMap<i64, u64> =
        detections.iter().map(|d| (d.capture_ns, d.seq)).chain(truths.iter().map(|t| (t.capture_ns, t.seq))).collect();

    let mut items: Vec<(i64, Item)> = Vec::new();
    if let Some(topic) = topic_ending(&recording, "/state") {
        for m in recording.messages_on(topic) {
            for t in decode_frame_transforms(&m.data).map_err(|e| format!("{topic}: {e}"))? {
                let capture = i64::try_from(t.timestamp_ns).map_err(|_| "a state time beyond i64")? - offset;
                items.push((capture, Item::State(Pose { p: t.translation, q: t.rotation })));
            }
        }
    }
    // RGB and depth of one frame share a capture time; a frame needs both.
    let (rgb_topic, depth_topic) = (topic_ending(&recording, "/frames"), topic_ending(&recording, "/depth"));
    let (Some(rgb_topic), Some(depth_topic)) = (rgb_topic, depth_topic) else {
        return Err("no `…/frames` and `…/depth` channels: the run recorded no frames".into());
    };
    let mut depth_at: BTreeMap<u64, usize> = BTreeMap::new();
    let mut rgb_at: Vec<(u64, usize)> = Vec::new();
    let (mut width, mut height) = (0, 0);
    for (k, m) in recording.messages.iter().enumerate() {
        let topic = m.topic();
        if topic != rgb_topic && topic != depth_topic {
            continue;
        }
        let image = RawImage::decode(&m.data).map_err(|e| format!("{topic} message {}: {e}", m.sequence))?;
        let want = if topic == rgb_topic { ImageEncoding::Rgb8 } else { ImageEncoding::Depth16 };
        if image.encoding != want {
            return Err(format!("{topic}: encoding {}, expected {}", image.encoding.as_str(), want.as_str()));
        }
        if (width, height) == (0, 0) {
            (width, height) = (image.width, image.height);
        } else if (width, height) != (image.width, image.height) {
            return Err(format!("{topic}: a {}x{} frame among {width}x{height} ones", image.width, image.height));
        }
        if topic == depth_topic {
            depth_at.insert(image.timestamp_ns, k);
        } else {
            rgb_at.push((image.timestamp_ns, k));
        }
    }
    let mut unnumbered_frames = 0;
    let mut next_seq = 0u64;
    for (stamp, k) in rgb_at {
        let Some(&depth) = depth_at.get(&stamp) else { continue };
        let capture = i64::try_from(stamp).map_err(|_| "a frame time beyond i64")? - offset;
        let seq = match seq_at.get(&capture) {
            Some(&s) => s,
            None => {
                unnumbered_frames += 1;
                next_seq
            }
        };
        next_seq = seq + 1;
        items.push((capture, Item::Frame { seq, rgb: k, depth }));
    }
    for o in &observations {
        let header = Header::new(o.seq, o.capture_ns, FrameName::new(&o.frame).map_err(|e| e.to_string())?);
        let target = FrameName::new(&o.target).map_err(|e| e.to_string())?;
        items.push((
            o.capture_ns,
            Item::Observation(Box::new(Observation { header, target, X_CT: Pose { p: o.X_CT.p, q: o.X_CT.q } })),
        ));
    }
    items.sort_by_key(|(t, _)| *t);
    if !items.iter().any(|(_, i)| matches!(i, Item::Frame { .. })) {
        return Err("no frame with both its RGB and depth image".into());
    }
    let depth_units_per_metre = recording
        .metadata_named(FRAMES_METADATA)
        .and_then(|m| m.get("depth_units_per_metre"))
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or("no `reachline.frames` metadata with `depth_units_per_metre`: recorded by an older reachline, whose depth frames cannot be placed")?;
    let truth = truths.into_iter().map(|t| (t.seq, t)).collect();
    Ok(Plan { recording, items, truth, width, height, depth_units_per_metre, unnumbered_frames })
}

/// Refuses ports the recording cannot serve.
pub(crate) fn check_ports(spec: &StageSpec, plan: &Plan) -> Result<(), StageError> {
    let refuse = |boundary: BoundaryId, why: &str, fix: &'static str| {
        Err(StageError::Port { stage: spec.name.clone(), boundary, reason: format!("the recording {why}"), fix })
    };
    const REMOVE: &str = "remove it from the stage's ports";
    if spec.has_output(TRUTH) && plan.truth.is_empty() {
        return refuse(TRUTH.id(), "has no ground truth", REMOVE);
    }
    if spec.has_output(TRUTH) != spec.has_input(DETECTIONS) {
        return refuse(
            TRUTH.id(),
            "answers detections with truth only with both a `detections` input and a `truth` output",
            "list both or neither",
        );
    }
    if spec.has_output(OBSERVATIONS) && !plan.items.iter().any(|(_, i)| matches!(i, Item::Observation(_))) {
        return refuse(OBSERVATIONS.id(), "has no calibration observations", REMOVE);
    }
    Ok(())
}

/// A recording, replaying.
pub struct Replay {
    config: Config,
    /// Frames to send (`usize::MAX`: the whole recording).
    frames: usize,
    /// The first item's recorded time, and when it is replayed on the clock.
    t0: i64,
    anchor: i64,
    /// Delivery order: (delivery time, 0 state / 1 frame / 2 observation, item).
    order: Vec<(i64, u8, usize)>,
    /// The next entry of `order` to deliver.
    cursor: usize,
    /// The entries of `order` that are frames, and the next of them to copy.
    frame_at: Vec<usize>,
    next_frame: usize,
    answered: u64,
    sent_frames: usize,
    state_seq: u64,
    last_send_ns: i64,
    last_copy_ns: i64,
    world: FrameName,
    base: FrameName,
}

impl Replay {
    /// Opens the ports the recording can serve; the first capture is `start_delay_ns` from now.
    pub(crate) fn open(
        (camera_latency_ns, start_delay_ns): (i64, i64),
        config: Config,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Replay, Io), StageError> {
        let plan = &config.plan;
        check_ports(cx.spec, plan)?;
        let io = Io::open(ports, plan.width, plan.height, true)?;
        stats.count(Counter::UnnumberedFrames, plan.unnumbered_frames as u64);
        let t0 = plan.items[0].0;
        let anchor = cx.clock.now_ns() + start_delay_ns;
        let replay = |t: i64| anchor + ((t - t0) as f64 / config.speed).round() as i64;
        // Delivery order: a state when it is captured, a frame (and its observation) a camera
        // latency after, so the states up to a frame's delivery precede it, as from the camera.
        let mut order: Vec<(i64, u8, usize)> = plan
            .items
            .iter()
            .enumerate()
            .map(|(k, (capture, item))| match item {
                Item::State(_) => (replay(*capture), 0, k),
                Item::Frame { .. } => (replay(*capture) + camera_latency_ns, 1, k),
                Item::Observation(_) => (replay(*capture) + camera_latency_ns, 2, k),
            })
            .collect();
        order.sort_unstable();
        let frame_at: Vec<usize> = (0..order.len()).filter(|&i| order[i].1 == 1).collect();
        let replay = Replay {
            frames: cx.limits.frames.map_or(usize::MAX, |f| f as usize),
            t0,
            anchor,
            order,
            cursor: 0,
            frame_at,
            next_frame: 0,
            answered: 0,
            sent_frames: 0,
            state_seq: 0,
            last_send_ns: i64::MIN / 4,
            last_copy_ns: 0,
            world: FrameName::new("world")?,
            base: FrameName::new("base_link")?,
            config,
        };
        Ok((replay, io))
    }

    /// The clock time a recorded time is replayed at.
    fn replay(&self, t: i64) -> i64 {
        self.anchor + ((t - self.t0) as f64 / self.config.speed).round() as i64
    }

    /// Delivers the recording up to and including its next frame: the states and observations
    /// before it, and the truth for the detections come back.
    ///
    /// Frames are copied into shared memory ahead of their delivery, as the synthetic camera
    /// renders ahead: `COPY_QUIET_NS` after the previous frame's send, so the stages have that
    /// frame to themselves first, or sooner when the next delivery is nearer than twice the
    /// last copy took. Copied at their turn among the states instead, 1280x720 frames came late.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        let clock = cx.clock;
        // The frame copied ahead: loaned from the camera outputs, and sent within this call.
        let mut copied: Option<(usize, Frame<'_>, Frame<'_>)> = None;
        while let Some(&(deliver_ns, _, k)) = self.order.get(self.cursor) {
            if self.sent_frames >= self.frames {
                break;
            }
            self.cursor += 1;
            let plan = &self.config.plan;
            let mut sent_frame = false;
            if copied.is_none()
                && let Some(&at) = self.frame_at.get(self.next_frame)
            {
                let (frame_deliver_ns, _, frame_k) = self.order[at];
                let copy_at = (self.last_send_ns + COPY_QUIET_NS).min(frame_deliver_ns - 2 * self.last_copy_ns);
                if copy_at <= deliver_ns {
                    clock.sleep_until(copy_at);
                    let start = clock.now_ns();
                    copied = Some(copy_frame(plan, &io.camera, frame_k, self.replay(plan.items[frame_k].0))?);
                    self.last_copy_ns = clock.now_ns() - start;
                    stats.sample(Measure::CopyAheadMs, (frame_deliver_ns - clock.now_ns()) as f64 * 1e-6);
                    self.next_frame += 1;
                }
            }
            let (capture, item) = &plan.items[k];
            let capture_ns = self.replay(*capture);
            match item {
                Item::State(X_WB) => {
                    clock.sleep_until(deliver_ns);
                    let mut state = RobotState {
                        header: Header::new(self.state_seq, capture_ns, self.world),
                        child: self.base,
                        X_PC: *X_WB,
                    };
                    let now = clock.now_ns().max(capture_ns);
                    state.header.trail.push_hop(StageId::INGEST, now, now)?;
                    if let Err(e) = state.validate() {
                        stats.label(Group::RejectedStates, e.label());
                        continue;
                    }
                    io.state_out.send(state)?;
                    self.state_seq += 1;
                    stats.count(Counter::States, 1);
                }
                Item::Frame { seq, .. } => {
                    let (rgb_out, depth_out) = match copied.take() {
                        Some((copied_k, rgb, depth)) if copied_k == k => (rgb, depth),
                        _ => return Err(StageError::FrameNotCopied { seq: *seq }),
                    };
                    let late_ns = clock.now_ns() - deliver_ns;
                    if late_ns > 0 {
                        stats.count(Counter::LateFrames, 1);
                        stats.sample(Measure::LateByMs, late_ns as f64 * 1e-6);
                    }
                    clock.sleep_until(deliver_ns);
                    {
                        let _span = tracing::info_span!("ingest", seq = *seq).entered();
                        io.camera.send(rgb_out, depth_out, clock.now_ns(), clock)?;
                    }
                    self.last_send_ns = clock.now_ns();
                    self.sent_frames += 1;
                    sent_frame = true;
                    stats.count(Counter::Frames, 1);
                }
                Item::Observation(o) => {
                    let Some(out) = &io.observations_out else { continue };
                    clock.sleep_until(deliver_ns);
                    let mut obs = **o;
                    obs.header.capture_ns = capture_ns;
                    let now = clock.now_ns();
                    obs.header.trail.push_hop(StageId::INGEST, now, now)?;
                    out.send(obs)?;
                    stats.count(Counter::Observations, 1);
                }
            }
            if let (Some(input), Some(out)) = (&io.detections_in, &io.truth_out) {
                self.answered += answer(&self.config.plan, input, out, clock, stats)?;
            }
            if sent_frame {
                return Ok(Progress::Continue);
            }
        }
        Ok(Progress::Done)
    }

    /// The last frames' detections are still on their way: answers them (for up to 2 s).
    pub(crate) fn finish(mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        let clock = cx.clock;
        if let (Some(input), Some(out)) = (&io.detections_in, &io.truth_out) {
            let give_up = clock.now_ns() + 2_000_000_000;
            while self.answered < self.sent_frames as u64 && clock.now_ns() < give_up && !input.ended() {
                input.wait_for(core::time::Duration::from_millis(50))?;
                crate::heartbeat::beat(); // this wait can outlast a heartbeat timeout
                self.answered += answer(&self.config.plan, input, out, clock, stats)?;
            }
            stats.count(Counter::TruthUnanswered, (self.sent_frames as u64).saturating_sub(self.answered));
        }
        Ok(())
    }
}

/// How long after a frame's send the next frame's copy starts, unless its delivery is nearer.
const COPY_QUIET_NS: i64 = 3_000_000;

/// Loans frame `k` of the plan (an [`Item::Frame`]) captured at `capture_ns`, its recorded
/// pixels copied in.
fn copy_frame<'a>(
    plan: &Plan,
    camera: &'a CameraOutputs,
    k: usize,
    capture_ns: i64,
) -> Result<(usize, Frame<'a>, Frame<'a>), StageError> {
    let Item::Frame { seq, rgb, depth } = &plan.items[k].1 else {
        return Err(StageError::NotAFrame { item: k });
    };
    let (rgb_image, depth_image) =
        (image(&plan.recording.messages[*rgb].data)?, image(&plan.recording.messages[*depth].data)?);
    let header = Header::new(*seq, capture_ns, FrameName::new("camera_optical")?);
    let (rgb_out, depth_out) =
        camera.loan_copied(header, plan.depth_units_per_metre, &packed(&rgb_image)?, &packed(&depth_image)?)?;
    Ok((k, rgb_out, depth_out))
}

fn image(message: &[u8]) -> Result<RawImage<'_>, StageError> {
    Ok(RawImage::decode(message)?)
}

/// A recorded image's pixels without the padding at the end of each row (borrowed when it has none).
fn packed<'a>(image: &RawImage<'a>) -> Result<Cow<'a, [u8]>, StageError> {
    let row = (image.width * image.encoding.bytes_per_pixel()) as usize;
    let (step, rows) = (image.step as usize, image.height as usize);
    if step < row || image.data.len() < step * rows {
        return Err(StageError::RecordedImage {
            width: image.width,
            height: image.height,
            step,
            len: image.data.len(),
        });
    }
    if step == row {
        return Ok(Cow::Borrowed(&image.data[..row * rows]));
    }
    Ok(Cow::Owned(image.data.chunks(step).take(rows).flat_map(|r| &r[..row]).copied().collect()))
}

/// Answers every queued detections message with its frame's recorded truth; returns how many.
fn answer(
    plan: &Plan,
    input: &Input<Detections>,
    out: &Output<GroundTruth>,
    clock: &dyn Clock,
    stats: &mut Stats,
) -> Result<u64, StageError> {
    input.take_events()?;
    let mut n = 0;
    while let Some(sample) = input.receive()? {
        let d = sample.payload();
        if let Err(e) = d.validate() {
            stats.label(Group::RejectedDetections, e.label());
            continue;
        }
        n += 1;
        let Some(t) = plan.truth.get(&d.header.seq) else {
            stats.count(Counter::TruthUnknownFrame, 1);
            continue;
        };
        let header = Header::new(d.header.seq, d.header.capture_ns, FrameName::new("world")?);
        let mut truth = GroundTruth::new(header, Pose { p: t.X_WB.p, q: t.X_WB.q }, Pose { p: t.X_WC.p, q: t.X_WC.q });
        for p in t.points.iter().filter(|p| p.detection_index < d.count) {
            truth.push(TruthPoint { p_W: p.p_W, detection_index: p.detection_index, surface: p.surface })?;
        }
        let now = clock.now_ns();
        truth.header.trail.push_hop(StageId::INGEST, now, now)?;
        out.send(truth)?;
        stats.count(Counter::Truth, 1);
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use reachline_record::foxglove::ImageEncoding;

    fn image(width: u32, height: u32, step: u32, data: &[u8]) -> RawImage<'_> {
        RawImage {
            timestamp_ns: 0,
            frame_id: "camera_optical",
            width,
            height,
            encoding: ImageEncoding::Rgb8,
            step,
            data,
        }
    }

    #[test]
    fn packed_rows_are_borrowed_and_padded_rows_are_stripped() {
        let data: Vec<u8> = (0..24).collect();
        assert!(matches!(packed(&image(2, 4, 6, &data)).unwrap(), Cow::Borrowed(b) if b == &data[..]));
        // Two rows of one pixel (3 B) in 8 B steps.
        let rows = packed(&image(1, 2, 8, &data[..16])).unwrap();
        assert_eq!(&rows[..], [0, 1, 2, 8, 9, 10]);
    }

    #[test]
    fn an_image_shorter_than_its_rows_is_refused() {
        let data = [0u8; 10];
        let e = packed(&image(2, 2, 6, &data)).unwrap_err();
        assert!(matches!(e, StageError::RecordedImage { width: 2, height: 2, step: 6, len: 10 }), "{e:?}");
        assert_eq!(e.to_string(), "a recorded 2x2 image with 6 B rows in 10 B");
        let e = packed(&image(4, 1, 6, &data)).unwrap_err();
        assert!(matches!(e, StageError::RecordedImage { width: 4, step: 6, .. }), "{e:?}");
    }
}
