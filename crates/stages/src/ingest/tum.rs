//! The TUM source of ingest: a recorded RGB-D sequence in the TUM RGB-D layout
//! ([`reachline_tum`]) replayed as a camera.
//!
//! Colour frames are paired with the closest depth frame (TUM's `associate.py` rule) and
//! replayed at the recorded pace (`speed` times it): pair `n` is captured at the monotonic time
//! `start + (t_n - t_0) / speed` and delivered `camera_latency_ms` later, decoded straight into
//! loaned shared memory. Replay never skips a frame; one that decodes past its delivery time is
//! delivered late and counted (`late_frames`).
//!
//! The body's trajectory comes from the sequence's `groundtruth.txt`, which gives the colour
//! camera in the world, `X_WC`. Through the configured mount, `X_WB = X_WC · X_BC⁻¹`, so with
//! refine serving the same mount every point lands where the recording's camera saw it. Its
//! samples are published as robot state up to each frame's delivery, so capture-time lookups
//! need a sample after the capture time by then: TUM's motion capture runs at 100 Hz, hence a
//! default camera latency of 30 ms (a Kinect v1's order). `pose = "static"` instead holds the
//! body at the world origin (for sequences without ground truth, or a fixed camera).
//!
//! There is no per-pixel ground truth, so the source has no `truth` (or `detections`) port.
//!
//! Config (`config/stages/ingest_tum.toml`, with the keys every source takes, in [`super`]):
//!
//! ```toml
//! source = "tum"
//! folder = "../../data/tum/rgbd_dataset_freiburg1_xyz"  # relative to this file
//! camera = "../cameras/tum_fr1_rgb.yaml"   # the frames must be its size (backproject uses it too)
//! max_difference_ms = 20.0                 # colour-depth pairing window
//! speed = 1.0                              # replay pace: 1 = as recorded, 0.5 = half speed
//! decode_quiet_ms = 3.0                    # after sending a frame, wait this long before decoding the next
//! pose = "groundtruth"                     # or "static"
//! mount_world = "../worlds/default.toml"   # X_BC: a world file's configured mounting, or
//! # mount_translation_m = [...] and mount_quaternion_xyzw = [...]
//! ```

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use reachline_config::ConfigError;
use reachline_tum::{DEPTH_UNITS_PER_M, Sequence, read_depth, read_rgb};
use reachline_wire::{FrameName, Header};
use serde::Deserialize;

use super::{Io, Timing, non_negative_ms, send_state};
use crate::metric::{Counter, Measure};
use crate::mount::{MountKeys, read_mount};
use crate::stage::{Context, Progress};
use crate::{Ports, StageError, StageSpec, Stats};

/// Where the body is while the sequence plays.
#[derive(Debug, Clone)]
pub enum BodyPose {
    /// From `groundtruth.txt` through the mount `X_BC`.
    GroundTruth {
        /// The camera's optical frame in the body.
        X_BC: Isometry3<f64>,
    },
    /// At the world origin throughout.
    Static,
}

/// The TUM source's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The folder.
    pub folder: PathBuf,
    /// The sequence, opened and checked.
    pub sequence: Sequence,
    /// The frames' size, from the camera file.
    pub width: u32,
    /// The frames' size, from the camera file.
    pub height: u32,
    /// Replay pace relative to the recording.
    pub speed: f64,
    /// How long after sending a frame the next one starts decoding, ns.
    pub decode_quiet_ns: i64,
    /// The body's trajectory.
    pub pose: BodyPose,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "tum", checked by `ingest::Config::load`
    camera_latency_ms: Option<f64>,
    start_delay_ms: Option<f64>,
    folder: PathBuf,
    camera: PathBuf,
    max_difference_ms: Option<f64>,
    speed: Option<f64>,
    decode_quiet_ms: Option<f64>,
    pose: Option<String>,
    mount_world: Option<PathBuf>,
    mount_translation_m: Option<[f64; 3]>,
    mount_quaternion_xyzw: Option<[f64; 4]>,
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`); the folder is opened and every
    /// frame file checked, so a broken sequence is refused before a process starts.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "ingest", key, m));
        let camera = reachline_camera::file::load(&dir.join(&doc.camera), None)?.camera;
        let max_difference_ns =
            non_negative_ms(path, "ingest", "max_difference_ms", doc.max_difference_ms.unwrap_or(20.0))?;
        let folder = dir.join(&doc.folder);
        let sequence = Sequence::open(&folder, max_difference_ns).map_err(|e| {
            let hint = if folder.exists() { "" } else { " (make one with `reachline export-tum WORLD --out FOLDER`)" };
            bad("folder", format!("{e}{hint}"))
        })?;
        let speed = doc.speed.unwrap_or(1.0);
        if !(speed.is_finite() && (0.01..=100.0).contains(&speed)) {
            return Err(bad("speed", format!("{speed}: expected 0.01 to 100 (1 = as recorded)")));
        }
        let keys =
            MountKeys { world: "mount_world", translation: "mount_translation_m", quaternion: "mount_quaternion_xyzw" };
        let pose = match doc.pose.as_deref() {
            None | Some("groundtruth") => {
                if sequence.trajectory.as_ref().is_none_or(|t| t.samples.is_empty()) {
                    return Err(bad(
                        "pose",
                        format!(
                            "\"groundtruth\", but {} has no ground truth poses: add groundtruth.txt, or set pose = \"static\"",
                            folder.display()
                        ),
                    ));
                }
                let X_BC = read_mount(
                    path,
                    "ingest",
                    &keys,
                    doc.mount_world.as_ref(),
                    doc.mount_translation_m,
                    doc.mount_quaternion_xyzw,
                )?;
                BodyPose::GroundTruth { X_BC }
            }
            Some("static") => {
                if doc.mount_world.is_some() || doc.mount_translation_m.is_some() || doc.mount_quaternion_xyzw.is_some()
                {
                    return Err(bad("mount_world", "a static pose needs no mount: remove the mount_* keys".into()));
                }
                BodyPose::Static
            }
            Some(other) => return Err(bad("pose", format!("{other:?}: expected \"groundtruth\" or \"static\""))),
        };
        let decode_quiet_ns = non_negative_ms(path, "ingest", "decode_quiet_ms", doc.decode_quiet_ms.unwrap_or(3.0))?;
        let config =
            Config { folder, sequence, width: camera.width(), height: camera.height(), speed, decode_quiet_ns, pose };
        Ok((config, Timing { camera_latency_ms: doc.camera_latency_ms, start_delay_ms: doc.start_delay_ms }))
    }
}

/// Refuses ports this source cannot serve (it has no ground truth to answer detections with).
pub(crate) fn check_ports(spec: &StageSpec) -> Result<(), StageError> {
    super::refuse_truth_ports(spec, "the tum source")
}

/// A TUM sequence, replaying.
pub struct Replay {
    config: Config,
    optical: FrameName,
    camera_latency_ns: i64,
    /// Pairs to replay.
    frames: usize,
    /// The first pair's recorded time, and when it is replayed on the clock.
    t0: i64,
    anchor: i64,
    /// The body's poses from a second before the first frame on, so its capture time has one
    /// either side.
    poses: Vec<(i64, Isometry3<f64>)>,
    next_pose: usize,
    /// The next pair.
    n: usize,
    last_send_ns: i64,
}

impl Replay {
    /// Opens the ports; the first capture is `start_delay_ns` from now.
    pub(crate) fn open(
        (camera_latency_ns, start_delay_ns): (i64, i64),
        config: Config,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Replay, Io), StageError> {
        check_ports(cx.spec)?;
        let io = Io::open(ports, config.width, config.height, false)?;
        let seq = &config.sequence;
        stats.count(Counter::UnpairedRgb, seq.unpaired_rgb as u64);
        let t0 = seq.pairs[0].rgb.time_ns;
        let poses = match (&config.pose, &seq.trajectory) {
            (BodyPose::GroundTruth { X_BC }, Some(t)) => {
                let X_CB = X_BC.inverse();
                t.samples
                    .iter()
                    .filter(|s| s.time_ns >= t0 - 1_000_000_000)
                    .map(|s| (s.time_ns, s.X_WC * X_CB))
                    .collect()
            }
            _ => Vec::new(),
        };
        let replay = Replay {
            optical: FrameName::new("camera_optical")?,
            camera_latency_ns,
            frames: cx.limits.frames.map_or(seq.pairs.len(), |f| (f as usize).min(seq.pairs.len())),
            t0,
            anchor: cx.clock.now_ns() + start_delay_ns,
            poses,
            next_pose: 0,
            n: 0,
            last_send_ns: 0,
            config,
        };
        Ok((replay, io))
    }

    /// The clock time a recorded time is replayed at.
    fn replay(&self, t_ns: i64) -> i64 {
        self.anchor + ((t_ns - self.t0) as f64 / self.config.speed).round() as i64
    }

    /// Decodes and delivers the next pair, with the body's poses up to its delivery.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        let (n, clock) = (self.n, cx.clock);
        let Some(pair) = self.config.sequence.pairs.get(n).filter(|_| n < self.frames) else {
            return Ok(Progress::Done);
        };
        let last_send_ns = self.last_send_ns;
        // Decoding a PNG takes a core for milliseconds: give the pipeline the previous frame first.
        clock.sleep_until(last_send_ns + self.config.decode_quiet_ns);
        let capture_ns = self.replay(pair.rgb.time_ns);
        let deliver_ns = capture_ns + self.camera_latency_ns;
        let (mut rgb, mut depth) =
            io.camera.loan(Header::new(n as u64, capture_ns, self.optical), DEPTH_UNITS_PER_M)?;
        let decode = tracing::info_span!("decode", seq = n).entered();
        let decode_start = clock.now_ns();
        read_rgb(&self.config.sequence.rgb_path(n), self.config.width, self.config.height, rgb.payload_mut())?;
        let depth_px: &mut [u16] =
            bytemuck::try_cast_slice_mut(depth.payload_mut()).map_err(|cast| StageError::DepthNotAligned { cast })?;
        read_depth(&self.config.sequence.depth_path(n), self.config.width, self.config.height, depth_px)?;
        stats.sample(Measure::DecodeMs, (clock.now_ns() - decode_start) as f64 * 1e-6);
        drop(decode);
        stats.count(Counter::ValidDepthPixels, depth_px.iter().filter(|&&d| d != 0).count() as u64);
        if clock.now_ns() > deliver_ns {
            stats.count(Counter::LateFrames, 1);
        }
        clock.sleep_until(deliver_ns);

        match &self.config.pose {
            BodyPose::GroundTruth { .. } => {
                while let Some(&(t, ref X_WB)) = self.poses.get(self.next_pose) {
                    let at = self.replay(t);
                    if at > deliver_ns {
                        break;
                    }
                    send_state(&io.state_out, self.next_pose as u64, at, X_WB, clock)?;
                    stats.count(Counter::States, 1);
                    self.next_pose += 1;
                }
            }
            BodyPose::Static => {
                send_state(&io.state_out, n as u64, capture_ns, &Isometry3::identity(), clock)?;
                stats.count(Counter::States, 1);
            }
        }
        {
            let _span = tracing::info_span!("ingest", seq = n).entered();
            io.camera.send(rgb, depth, clock.now_ns(), clock)?;
        }
        self.last_send_ns = clock.now_ns();
        self.n += 1;
        stats.count(Counter::Frames, 1);
        Ok(Progress::Continue)
    }
}
