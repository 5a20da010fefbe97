//! The ingest stage: the camera and the robot state of a pipeline, from one of four sources.
//!
//! - `synthetic` ([`synthetic`]): the ray-cast world of `config/worlds/`, with its robot state,
//!   an optional calibration target and the ground truth every run is scored against.
//! - `tum` ([`tum`]): a recorded RGB-D sequence in the TUM RGB-D folder layout, replayed at its
//!   recorded rate, with the body's trajectory from the sequence's `groundtruth.txt`.
//! - `rosbag` ([`rosbag`]): a ROS 2 bag in MCAP storage (CDR images, camera info and `/tf`),
//!   replayed at its recorded pace.
//! - `ros2` ([`ros2`], `--features dds`): a live ROS 2 camera driver and robot, subscribed
//!   over DDS.
//! - `gstreamer` ([`gstreamer`], `--features gstreamer`): any GStreamer pipeline (a webcam, a
//!   file, a stream) as the camera, its frames pulled from appsinks, the body fixed.
//! - `mcap` ([`mcap`]): a run's own recording, played back on its recorded clock
//!   (`reachline replay`).
//!
//! Either way frame `n` is published as an RGB frame on `frames` and a depth frame on `depth`
//! (same `seq`, same capture time, loaned from shared memory and written once), and the robot
//! state `X_WB` up to each frame's delivery is published on `state` before the frame.
//!
//! Config (`config/stages/ingest.toml`; the source's own keys are in its module):
//!
//! ```toml
//! source = "synthetic"               # or "tum", "rosbag", "ros2", "gstreamer", "mcap"
//! camera_latency_ms = 8.0            # capture to delivery, >= 0
//! start_delay_ms = 200.0             # from ready to the first capture (lets subscribers connect)
//! ```

pub mod gstreamer;
pub mod mcap;
// The ros2 source's (`dds`); its tests run in every build.
#[cfg_attr(not(feature = "dds"), allow(dead_code))]
mod pairing;
pub mod ros2;
mod ros_frames;
pub mod rosbag;
pub mod synthetic;
pub mod tum;

use std::path::Path;

use nalgebra::Isometry3;
use reachline_config::ConfigError;
use reachline_wire::service::{DEPTH, DETECTIONS, FRAMES, OBSERVATIONS, STATE, TRUTH};
use reachline_wire::{
    Detections, Encoding, FrameName, GroundTruth, Header, ImageHeader, Observation, RobotState, StageId,
};
use serde::Deserialize;

use crate::math::pose;
use crate::ports::{ImageLoan, ImageOutput, Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checked, Checks, StageSpec};
use crate::{Clock, Kind, Ports, StageError, Stats};

/// A loaned RGB or depth frame being written.
pub(crate) type Frame<'a> = ImageLoan<'a>;

/// The ingest stage's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where the frames come from.
    pub source: Source,
    /// Capture to delivery, ns.
    pub camera_latency_ns: i64,
    /// Ready to first capture, ns.
    pub start_delay_ns: i64,
}

/// A camera source and its settings.
#[derive(Debug, Clone)]
pub enum Source {
    /// The synthetic world.
    Synthetic(synthetic::Config),
    /// A TUM RGB-D folder.
    Tum(tum::Config),
    /// A ROS 2 bag.
    Rosbag(Box<rosbag::Config>),
    /// A live ROS 2 camera over DDS.
    Ros2(Box<ros2::Config>),
    /// A GStreamer pipeline.
    Gstreamer(Box<gstreamer::Config>),
    /// A run's MCAP recording (`reachline replay`).
    Mcap(Box<mcap::Config>),
}

/// The keys every source takes (each source's reader parses them with its own, so a key of
/// another source is an unknown key).
#[derive(Debug, Default)]
pub(crate) struct Timing {
    pub camera_latency_ms: Option<f64>,
    pub start_delay_ms: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct SourceKey {
    source: Option<String>,
}

/// Milliseconds from a config key as nanoseconds, 0 to 60 s.
pub(crate) fn non_negative_ms(path: &Path, entry: &str, key: &'static str, v: f64) -> Result<i64, ConfigError> {
    if (0.0..60_000.0).contains(&v) {
        Ok((v * 1e6).round() as i64)
    } else {
        Err(ConfigError::value(path, entry, key, format!("{v}: expected milliseconds, 0 to 60000")))
    }
}

impl Config {
    /// Reads and checks the config and everything it names (the world file, the TUM folder),
    /// so their errors show before a process starts.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let text = reachline_config::read(path)?;
        let key: SourceKey = reachline_config::from_toml(&text, path)?;
        let (source, timing, default_latency_ms) = match key.source.as_deref() {
            Some("synthetic") => {
                let (c, t) = synthetic::Config::load(path, &text)?;
                (Source::Synthetic(c), t, 8.0)
            }
            Some("tum") => {
                let (c, t) = tum::Config::load(path, &text)?;
                (Source::Tum(c), t, 0.0)
            }
            Some("rosbag") => {
                let (c, t) = rosbag::Config::load(path, &text)?;
                (Source::Rosbag(Box::new(c)), t, 0.0)
            }
            Some("ros2") => {
                let (c, t) = ros2::Config::load(path, &text)?;
                (Source::Ros2(Box::new(c)), t, 0.0)
            }
            Some("gstreamer") => {
                let (c, t) = gstreamer::Config::load(path, &text)?;
                (Source::Gstreamer(Box::new(c)), t, 0.0)
            }
            Some("mcap") => {
                let (c, t) = mcap::Config::load(path, &text)?;
                (Source::Mcap(Box::new(c)), t, 0.0)
            }
            other => {
                let m = format!(
                    "{other:?}: expected \"synthetic\", \"tum\", \"rosbag\", \"ros2\", \"gstreamer\" or \"mcap\""
                );
                return Err(ConfigError::value(path, "ingest", "source", m).into());
            }
        };
        let ms = |key, v: Option<f64>, default| non_negative_ms(path, "ingest", key, v.unwrap_or(default));
        Ok(Config {
            source,
            camera_latency_ns: ms("camera_latency_ms", timing.camera_latency_ms, default_latency_ms)?,
            start_delay_ns: ms("start_delay_ms", timing.start_delay_ms, 200.0)?,
        })
    }
}

impl Source {
    /// The width and height of every frame the source delivers, and where that size comes from.
    pub fn frame_size(&self) -> ((u32, u32), String) {
        match self {
            Source::Synthetic(s) => (s.frame_size, format!("the camera of {}", s.world.display())),
            Source::Tum(t) => {
                ((t.width, t.height), format!("the camera file ingest reads {} with", t.folder.display()))
            }
            Source::Rosbag(r) => {
                ((r.width, r.height), format!("the camera file ingest reads {} with", r.bag.display()))
            }
            Source::Ros2(r) => {
                (r.frame_size(), format!("the camera file {} the ros2 source checks against", r.camera_file.display()))
            }
            Source::Gstreamer(g) => (
                g.frame_size(),
                format!("the camera file {} the gstreamer source asks its pipeline for", g.camera_file.display()),
            ),
            Source::Mcap(m) => ((m.plan.width, m.plan.height), format!("the frames recorded in {}", m.file.display())),
        }
    }
}

/// The ingest stage: one of its sources, running.
pub enum Ingest {
    /// The synthetic camera.
    Synthetic(Box<synthetic::Camera>),
    /// A TUM RGB-D sequence, replayed.
    Tum(Box<tum::Replay>),
    /// A ROS 2 bag, replayed.
    Rosbag(Box<rosbag::Replay>),
    /// A live ROS 2 camera.
    Ros2(Box<ros2::Live>),
    /// A GStreamer pipeline, playing.
    Gstreamer(Box<gstreamer::Live>),
    /// A run's recording, replayed.
    Mcap(Box<mcap::Replay>),
}

/// Ingest's ports: the camera and the robot state always; the rest as the source can serve
/// them and the stage's entry lists them.
pub struct Io {
    pub(crate) camera: CameraOutputs,
    pub(crate) state_out: Output<RobotState>,
    pub(crate) truth_out: Option<Output<GroundTruth>>,
    pub(crate) observations_out: Option<Output<Observation>>,
    pub(crate) detections_in: Option<Input<Detections>>,
}

impl Io {
    /// The camera and state outputs, and the optional ports the entry lists; `observations`:
    /// whether the source has observations to send.
    pub(crate) fn open(ports: &Ports, width: u32, height: u32, observations: bool) -> Result<Io, StageError> {
        Ok(Io {
            camera: CameraOutputs::open(ports, width, height)?,
            state_out: ports.output(&STATE)?,
            truth_out: ports.optional_output(&TRUTH)?,
            observations_out: if observations { ports.optional_output(&OBSERVATIONS)? } else { None },
            detections_in: ports.optional_input(&DETECTIONS)?,
        })
    }
}

impl Checks for Ingest {
    /// The size of every frame the source delivers, and that it can serve the ports the
    /// pipeline gives it.
    fn check(config: &Config, spec: &StageSpec) -> Result<Checked, StageError> {
        match &config.source {
            Source::Tum(_) => tum::check_ports(spec)?,
            Source::Rosbag(_) => rosbag::check_ports(spec)?,
            Source::Ros2(_) => ros2::check_ports(spec)?,
            Source::Gstreamer(_) => gstreamer::check_ports(spec)?,
            Source::Mcap(m) => mcap::check_ports(spec, &m.plan)?,
            Source::Synthetic(_) => {}
        }
        Ok(Checked { frames: Some(config.source.frame_size()), ..Checked::default() })
    }
}

impl Stage for Ingest {
    const KIND: Kind = Kind::Ingest;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, cx: &Context<'_>, stats: &mut Stats) -> Result<(Self, Io), StageError> {
        let timing = (config.camera_latency_ns, config.start_delay_ns);
        Ok(match config.source {
            Source::Synthetic(s) => {
                let (camera, io) = synthetic::Camera::open(timing, s, ports, cx)?;
                (Ingest::Synthetic(Box::new(camera)), io)
            }
            Source::Tum(t) => {
                let (replay, io) = tum::Replay::open(timing, t, ports, cx, stats)?;
                (Ingest::Tum(Box::new(replay)), io)
            }
            Source::Rosbag(r) => {
                let (replay, io) = rosbag::Replay::open(timing, *r, ports, cx, stats)?;
                (Ingest::Rosbag(Box::new(replay)), io)
            }
            Source::Ros2(r) => {
                let (live, io) = ros2::Live::open(*r, ports, cx, stats)?;
                (Ingest::Ros2(Box::new(live)), io)
            }
            Source::Gstreamer(g) => {
                let (live, io) = gstreamer::Live::open(*g, config.start_delay_ns, ports, cx, stats)?;
                (Ingest::Gstreamer(Box::new(live)), io)
            }
            Source::Mcap(m) => {
                let (replay, io) = mcap::Replay::open(timing, *m, ports, cx, stats)?;
                (Ingest::Mcap(Box::new(replay)), io)
            }
        })
    }

    /// None: a source paces itself (it answers detections between frames without waking for
    /// them).
    fn inputs(_: &Io) -> Vec<&dyn Wake> {
        Vec::new()
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        let mut outputs: Vec<&dyn Ending> = vec![&io.camera.rgb, &io.camera.depth, &io.state_out];
        if let Some(out) = &io.truth_out {
            outputs.push(out);
        }
        if let Some(out) = &io.observations_out {
            outputs.push(out);
        }
        outputs
    }

    /// One frame, and the robot state, observations and truth due with it.
    fn process(&mut self, io: &Io, cx: &Context<'_>, _: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        match self {
            Ingest::Synthetic(c) => c.frame(io, cx, stats),
            Ingest::Tum(r) => r.frame(io, cx, stats),
            Ingest::Rosbag(r) => r.frame(io, cx, stats),
            Ingest::Ros2(r) => r.frame(io, cx, stats),
            Ingest::Gstreamer(g) => g.frame(io, cx, stats),
            Ingest::Mcap(r) => r.frame(io, cx, stats),
        }
    }

    fn finish(self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        match self {
            Ingest::Synthetic(c) => c.finish(io, cx, stats),
            Ingest::Tum(_) | Ingest::Rosbag(_) => Ok(()),
            Ingest::Ros2(r) => {
                r.finish(io, cx, stats);
                Ok(())
            }
            Ingest::Gstreamer(g) => {
                g.finish(stats);
                Ok(())
            }
            Ingest::Mcap(r) => r.finish(io, cx, stats),
        }
    }
}

/// The camera's two image outputs, `frames` (RGB8) and `depth` (u16).
pub(crate) struct CameraOutputs {
    rgb: ImageOutput,
    depth: ImageOutput,
    width: u32,
    height: u32,
}

impl CameraOutputs {
    pub(crate) fn open(ports: &Ports, width: u32, height: u32) -> Result<Self, StageError> {
        let px = width as usize * height as usize;
        Ok(CameraOutputs {
            rgb: ports.image_output(&FRAMES, px * 3)?,
            depth: ports.image_output(&DEPTH, px * 2)?,
            width,
            height,
        })
    }

    /// Loans the next RGB and depth frames from shared memory, headers written, pixels zeroed.
    pub(crate) fn loan(&self, header: Header, depth_units_per_m: f64) -> Result<(Frame<'_>, Frame<'_>), StageError> {
        let px = self.width as usize * self.height as usize;
        let rgb = self.rgb.loan_zeroed(px * 3)?;
        let depth = self.depth.loan_zeroed(px * 2)?;
        Ok(self.with_headers(rgb, depth, header, depth_units_per_m))
    }

    /// Loans the next RGB and depth frames, headers written, pixels copied from `rgb` and
    /// `depth` (packed rows): one write of each byte, where [`CameraOutputs::loan`] zeroes first.
    pub(crate) fn loan_copied(
        &self,
        header: Header,
        depth_units_per_m: f64,
        rgb: &[u8],
        depth: &[u8],
    ) -> Result<(Frame<'_>, Frame<'_>), StageError> {
        let px = self.width as usize * self.height as usize;
        for (bytes, per_px, what) in [(rgb, 3, "RGB"), (depth, 2, "depth")] {
            if bytes.len() != px * per_px {
                return Err(StageError::FrameSize { what, len: bytes.len(), width: self.width, height: self.height });
            }
        }
        let (rgb, depth) = (self.rgb.loan_copied(rgb)?, self.depth.loan_copied(depth)?);
        Ok(self.with_headers(rgb, depth, header, depth_units_per_m))
    }

    /// Loans the next RGB and depth frames, headers written, pixels copied from rows `stride`
    /// bytes apart (a GStreamer buffer's rows are padded to 4 bytes): one copy of each frame when
    /// its rows are packed, as [`CameraOutputs::loan_copied`]; a zeroed loan filled row by row
    /// when they are not (no single copy fits, and a loan is written only through safe slices).
    #[cfg_attr(not(feature = "gstreamer"), allow(dead_code))]
    pub(crate) fn loan_rows(
        &self,
        header: Header,
        depth_units_per_m: f64,
        rgb: Rows<'_>,
        depth: Rows<'_>,
    ) -> Result<(Frame<'_>, Frame<'_>), StageError> {
        let rgb = self.copy_rows(&self.rgb, rgb, 3, "RGB")?;
        let depth = self.copy_rows(&self.depth, depth, 2, "depth")?;
        Ok(self.with_headers(rgb, depth, header, depth_units_per_m))
    }

    #[cfg_attr(not(feature = "gstreamer"), allow(dead_code))]
    fn copy_rows<'a>(
        &self,
        out: &'a ImageOutput,
        rows: Rows<'_>,
        per_px: usize,
        what: &'static str,
    ) -> Result<Frame<'a>, StageError> {
        let (row_len, height) = (self.width as usize * per_px, self.height as usize);
        let needed = rows.stride * height.saturating_sub(1) + row_len;
        if rows.stride < row_len || rows.bytes.len() < needed {
            return Err(StageError::FrameSize { what, len: rows.bytes.len(), width: self.width, height: self.height });
        }
        if rows.stride == row_len {
            return Ok(out.loan_copied(&rows.bytes[..row_len * height])?);
        }
        let mut loan = out.loan_zeroed(row_len * height)?;
        for (to, from) in loan.payload_mut().chunks_exact_mut(row_len).zip(rows.bytes.chunks(rows.stride)) {
            to.copy_from_slice(&from[..row_len]);
        }
        Ok(loan)
    }

    fn with_headers<'a>(
        &self,
        mut rgb: Frame<'a>,
        mut depth: Frame<'a>,
        header: Header,
        depth_units_per_m: f64,
    ) -> (Frame<'a>, Frame<'a>) {
        *rgb.header_mut() = ImageHeader::packed(header, self.width, self.height, Encoding::Rgb8, 0.0);
        *depth.header_mut() =
            ImageHeader::packed(header, self.width, self.height, Encoding::DepthU16, depth_units_per_m);
        (rgb, depth)
    }

    /// Stamps ingest's hop (received at `recv_ns`, the delivery) and sends RGB, then depth: the
    /// detector, first on the frame's path, gets a core first, and backproject has the depth
    /// long before the detections (it waits for a frame's depth if they ever come first).
    pub(crate) fn send<'a>(
        &'a self,
        mut rgb: Frame<'a>,
        mut depth: Frame<'a>,
        recv_ns: i64,
        clock: &dyn Clock,
    ) -> Result<(), StageError> {
        for frame in [&mut rgb, &mut depth] {
            let capture = frame.header().header.capture_ns;
            frame.header_mut().header.trail.push_hop(
                StageId::INGEST,
                recv_ns.max(capture),
                clock.now_ns().max(recv_ns),
            )?;
        }
        rgb.send()?;
        Ok(depth.send()?)
    }
}

/// An image's pixels as rows `stride` bytes apart, each at least a packed row long.
#[cfg_attr(not(feature = "gstreamer"), allow(dead_code))]
pub(crate) struct Rows<'a> {
    /// The pixels, from the first row's first byte.
    pub bytes: &'a [u8],
    /// Bytes from one row's start to the next's.
    pub stride: usize,
}

/// Refuses the ports a recorded source (`what`) cannot serve: it has no per-pixel ground truth
/// to answer detections with, and no calibration target.
pub(crate) fn refuse_truth_ports(spec: &StageSpec, what: &str) -> Result<(), StageError> {
    for (port, has) in [
        (TRUTH.id(), spec.has_output(TRUTH)),
        (OBSERVATIONS.id(), spec.has_output(OBSERVATIONS)),
        (DETECTIONS.id(), spec.has_input(DETECTIONS)),
    ] {
        if has {
            return Err(StageError::Port {
                stage: spec.name.clone(),
                boundary: port,
                reason: format!("{what} has no ground truth or calibration target"),
                fix: "remove it from the stage's ports",
            });
        }
    }
    Ok(())
}

/// Publishes the body's pose `X_WB` at `capture_ns` as robot state sample `seq`.
pub(crate) fn send_state(
    out: &Output<RobotState>,
    seq: u64,
    capture_ns: i64,
    X_WB: &Isometry3<f64>,
    clock: &dyn Clock,
) -> Result<(), StageError> {
    let mut state = RobotState {
        header: Header::new(seq, capture_ns, FrameName::new("world")?),
        child: FrameName::new("base_link")?,
        X_PC: pose(X_WB),
    };
    let now = clock.now_ns().max(capture_ns);
    state.header.trail.push_hop(StageId::INGEST, now, now)?;
    Ok(out.send(state)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(name: &str, text: &str) -> String {
        let dir = std::env::temp_dir().join(format!("reachline-ingest-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let e = Config::load(&path).err().map(|e| e.to_string()).unwrap_or_default();
        let _ = std::fs::remove_file(&path);
        e
    }

    #[test]
    fn each_source_takes_only_its_own_keys_and_names_what_is_accepted() {
        let e = load("unknown_source", "source = \"kinect\"\n");
        assert!(
            e.contains("key `source`")
                && e.contains("\"synthetic\", \"tum\", \"rosbag\", \"ros2\", \"gstreamer\" or \"mcap\""),
            "{e}"
        );
        let e = load("no_source", "world = \"w.toml\"\n");
        assert!(e.contains("key `source`"), "{e}");
        let e =
            load("tum_with_world_key", "source = \"tum\"\nfolder = \"x\"\ncamera = \"c.yaml\"\nrender_threads = 2\n");
        assert!(e.contains("unknown field `render_threads`"), "{e}");
        let e = load("synthetic_with_tum_key", "source = \"synthetic\"\nworld = \"w.toml\"\nspeed = 2.0\n");
        assert!(e.contains("unknown field `speed`"), "{e}");
    }

    /// The render threads may only be lowered, to at most nice 19; the key is named.
    #[test]
    fn render_nice_is_0_to_19() {
        let world = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml");
        let text =
            |n: i64| format!("source = \"synthetic\"\nworld = {:?}\nrender_nice = {n}\n", world.display().to_string());
        for n in [0, 10, 19] {
            assert_eq!(load(&format!("nice_{n}"), &text(n)), "", "render_nice = {n}");
        }
        for n in [-1, 20] {
            let e = load(&format!("nice_bad_{}", n + 1), &text(n));
            assert!(e.contains("key `render_nice`") && e.contains("0 to 19"), "{e}");
        }
    }
}
