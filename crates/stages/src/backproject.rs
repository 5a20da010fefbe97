//! The backproject stage: each detection's pixel and depth to a point with covariance in the
//! camera's optical frame, then into the body frame through the current extrinsic, with the
//! body's world pose `X_WB` looked up at the frame's capture time.
//!
//! The capture-time lookup is the point of the stage: a base moving at 0.6 m/s carries a
//! "latest pose" error of velocity times the camera's latency (5 mm per 8 ms) into every
//! target. `lookup = "latest"` exists to measure exactly that, not to be used.
//!
//! Detections wait for their frame's depth: ingest sends it first, so it is normally queued
//! already, but a depth frame delivered late must not turn a frame's points `invalid_depth`.
//! They wait until a depth frame of their `seq` or newer arrives, at most 100 ms or two frames
//! (`detections_waited_for_depth` and `depth_wait_expired` in the stage's exit counts).
//!
//! Config (`config/stages/backproject.toml`):
//!
//! ```toml
//! camera = "../cameras/realsense_d435i_ir_left.yaml"  # must match the frames' resolution
//! depth_range_m = [0.2, 8.0]
//! depth_window_px = 2              # median over a (2w+1)^2 window around the pixel
//! pixel_sigma_px = 0.5             # detection noise, for the covariance
//! depth_noise = { a_m = 0.001, b_per_m = 0.001 }
//! lookup = "capture_time"          # or "latest"
//! state_tolerance_ms = 0.0         # how far outside the state samples a lookup may hold
//! ```

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use iceoryx2::prelude::ipc;
use iceoryx2::sample::Sample;
use nalgebra::Isometry3;
use reachline_camera::covariance::{DepthNoise, NoiseModel};
use reachline_camera::depth::{DepthImage, DepthPixels};
use reachline_camera::{Camera, DepthRange, DepthScale, Pixel, UnprojectError};
use reachline_config::ConfigError;
use reachline_frames::Stamp;
use reachline_frames::tree::{FrameTree, Provenance};
use reachline_wire::service::{DEPTH, DETECTIONS, EXTRINSIC, POINTS, STATE};
use reachline_wire::{
    CameraPoint, Detections, Encoding, Extrinsic, FrameName, ImageHeader, PointStatus, Points, RobotState, StageId,
};
use serde::Deserialize;

use crate::metric::{Counter, Group};

use crate::math::{isometry, pose};
use crate::ports::{ImageInput, Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checked, Checks, StageSpec};
use crate::{Clock, Kind, Ports, StageError, Stats};

/// Which `X_WB` a frame's points are placed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lookup {
    /// Interpolated at the frame's capture time (the right answer).
    CaptureTime,
    /// The newest sample received (what a naive pipeline does).
    Latest,
}

/// The backproject stage's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file the camera came from.
    pub camera_file: PathBuf,
    /// The camera model.
    pub camera: Camera,
    /// Valid depths.
    pub depth_range: DepthRange,
    /// Half-width of the median window, px.
    pub window_half_px: u32,
    /// Pixel and depth noise.
    pub noise: NoiseModel,
    /// The lookup policy.
    pub lookup: Lookup,
    /// Extrapolation tolerance of the state buffer, ns.
    pub state_tolerance_ns: i64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    camera: PathBuf,
    depth_range_m: [f64; 2],
    depth_window_px: Option<u32>,
    pixel_sigma_px: Option<f64>,
    depth_noise: Option<NoiseDoc>,
    lookup: Option<String>,
    state_tolerance_ms: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseDoc {
    a_m: f64,
    b_per_m: f64,
}

impl Config {
    /// Reads and checks the config and the camera file it names.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let camera_file = path.parent().unwrap_or(Path::new(".")).join(&doc.camera);
        let camera = reachline_camera::file::load(&camera_file, None)?.camera;
        let bad = |key: &'static str, m: String| ConfigError::value(path, "backproject", key, m);
        let depth_range = DepthRange::new(doc.depth_range_m[0], doc.depth_range_m[1])
            .map_err(|e| bad("depth_range_m", format!("{:?}: {e}", doc.depth_range_m)))?;
        let window_half_px = doc.depth_window_px.unwrap_or(2);
        if window_half_px > 32 {
            return Err(bad("depth_window_px", format!("{window_half_px}: expected 0 to 32")).into());
        }
        let n = doc.depth_noise.unwrap_or(NoiseDoc { a_m: 0.001, b_per_m: 0.001 });
        let noise = NoiseModel::new(doc.pixel_sigma_px.unwrap_or(0.5), DepthNoise { a_m: n.a_m, b_per_m: n.b_per_m })
            .map_err(|e| bad("depth_noise", e.to_string()))?;
        let lookup = match doc.lookup.as_deref() {
            None | Some("capture_time") => Lookup::CaptureTime,
            Some("latest") => Lookup::Latest,
            Some(other) => return Err(bad("lookup", format!("{other:?} (accepted: capture_time, latest)")).into()),
        };
        let tol = doc.state_tolerance_ms.unwrap_or(0.0);
        if !(tol.is_finite() && (0.0..=1000.0).contains(&tol)) {
            return Err(bad("state_tolerance_ms", format!("{tol}: expected 0 to 1000 ms")).into());
        }
        Ok(Config {
            camera_file,
            camera,
            depth_range,
            window_half_px,
            noise,
            lookup,
            state_tolerance_ns: (tol * 1e6).round() as i64,
        })
    }
}

const WORLD: &str = "world";
const BODY: &str = "base_link";
const OPTICAL: &str = "camera_optical";

/// Detections wait for their frame's depth at most this long (ingest sends depth first, so
/// normally they wait not at all; the bound keeps a lost depth frame from stalling targets).
const DEPTH_WAIT_NS: i64 = 100_000_000;
/// Frames of detections that may wait for depth at once; the oldest goes on without it.
const MAX_WAITING: usize = 2;

/// Whether detections of frame `seq`, received `waited_ns` ago with `waiting` frames queued,
/// go on now: their depth came (`depth_seen`, the newest depth frame received, valid or not,
/// is at least `seq`: if it is not held, it never will be), the depth stream ended, or the
/// wait is over.
fn depth_settled(seq: u64, depth_seen: Option<u64>, depth_ended: bool, waiting: usize, waited_ns: i64) -> bool {
    depth_seen.is_some_and(|s| s >= seq) || depth_ended || waiting > MAX_WAITING || waited_ns >= DEPTH_WAIT_NS
}

/// Detections received, waiting for their frame's depth.
struct Waiting {
    detections: Detections,
    woke_ns: i64,
    received_ns: i64,
}

/// The backproject stage.
pub struct Backproject {
    config: Config,
    frames: Frames,
    waiting: VecDeque<Waiting>,
}

/// Backproject's ports.
pub struct Io {
    depth_in: ImageInput,
    detections_in: Input<Detections>,
    state_in: Input<RobotState>,
    extrinsic_in: Input<Extrinsic>,
    points_out: Output<Points>,
}

impl Checks for Backproject {
    /// The camera file's image size, which the frames must have.
    fn check(config: &Config, _: &StageSpec) -> Result<Checked, StageError> {
        let size = (config.camera.width(), config.camera.height());
        Ok(Checked { camera: Some((size, config.camera_file.clone())), ..Checked::default() })
    }
}

impl Stage for Backproject {
    const KIND: Kind = Kind::Backproject;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, cx: &Context<'_>, stats: &mut Stats) -> Result<(Self, Io), StageError> {
        let io = Io {
            depth_in: ports.input(&DEPTH)?,
            detections_in: ports.input(&DETECTIONS)?,
            state_in: ports.input(&STATE)?,
            extrinsic_in: ports.input(&EXTRINSIC)?,
            points_out: ports.output(&POINTS)?,
        };
        let mut frames = Frames::new(&config)?;
        // The extrinsic is needed for every point: wait (up to 10 s) for refine to serve one
        // before saying ready, so the first frames are not all unresolved.
        let deadline = cx.clock.now_ns() + 10_000_000_000;
        while frames.extrinsic_version == 0 && cx.clock.now_ns() < deadline {
            io.extrinsic_in.wait_for(core::time::Duration::from_millis(100))?;
            while let Some(sample) = io.extrinsic_in.receive()? {
                frames.apply_extrinsic(sample.payload(), stats)?;
            }
        }
        if frames.extrinsic_version == 0 {
            eprintln!("backproject: no extrinsic after 10 s; points stay unresolved until one arrives");
        }
        Ok((Backproject { config, frames, waiting: VecDeque::new() }, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        vec![&io.depth_in, &io.detections_in, &io.state_in, &io.extrinsic_in]
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        vec![&io.points_out]
    }

    fn process(&mut self, io: &Io, cx: &Context<'_>, woke_ns: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let Backproject { config, frames, waiting } = self;
        let clock = cx.clock;
        while let Some(sample) = io.extrinsic_in.receive()? {
            frames.apply_extrinsic(sample.payload(), stats)?;
        }
        while let Some(sample) = io.state_in.receive()? {
            frames.apply_state(sample.payload(), stats);
        }
        while let Some(sample) = io.depth_in.receive()? {
            frames.hold_depth(config, sample, clock.now_ns(), stats);
        }
        while let Some(sample) = io.detections_in.receive()? {
            let received_ns = clock.now_ns();
            match sample.payload().validate() {
                Ok(()) => waiting.push_back(Waiting { detections: *sample.payload(), woke_ns, received_ns }),
                Err(e) => stats.label(Group::RejectedDetections, e.label()),
            }
        }
        while let Some(w) = waiting.pop_front() {
            let waited_ns = clock.now_ns() - w.received_ns;
            let seq = w.detections.header.seq;
            if !depth_settled(seq, frames.depth_seen, io.depth_in.ended(), waiting.len() + 1, waited_ns) {
                waiting.push_front(w);
                break;
            }
            if frames.depth_seen.is_none_or(|s| s < seq) {
                stats.count(Counter::DepthWaitExpired, 1);
            } else if frames.depth_arrived_after(seq, w.received_ns) {
                stats.count(Counter::DetectionsWaitedForDepth, 1);
            }
            place_and_send(config, frames, w, io, clock, stats)?;
        }
        Ok(Progress::Continue)
    }

    /// A signal stops the loop with detections maybe still waiting: they go on with what there is.
    fn finish(mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        while let Some(w) = self.waiting.pop_front() {
            place_and_send(&self.config, &self.frames, w, io, cx.clock, stats)?;
        }
        Ok(())
    }
}

/// Places a frame's detections and sends its points. The hop's receive is when the work on the
/// frame starts: a wait for depth lies between the wake-up and the receive, apart from the work.
fn place_and_send(
    config: &Config,
    frames: &Frames,
    w: Waiting,
    io: &Io,
    clock: &dyn Clock,
    stats: &mut Stats,
) -> Result<(), StageError> {
    let _span = tracing::info_span!("backproject", seq = w.detections.header.seq).entered();
    let start_ns = clock.now_ns();
    let mut points = frames.place(config, &w.detections, stats)?;
    points.header.trail.push_woken_hop(StageId::BACKPROJECT, w.woke_ns, start_ns, clock.now_ns())?;
    io.points_out.send(points)?;
    stats.count(Counter::Frames, 1);
    // What the detector found, counted where it arrives: an outside detector has no report.
    stats.count(Counter::Detections, u64::from(w.detections.count));
    Ok(())
}

/// A depth frame borrowed from shared memory.
type DepthSample = Sample<ipc::Service, [u8], ImageHeader>;

/// What backproject knows between messages: the frame tree (robot state and extrinsic) and the
/// last few depth frames, borrowed from shared memory.
struct Frames {
    tree: FrameTree,
    body: FrameName,
    extrinsic_version: u32,
    /// The extrinsic's standard deviations, per axis: rotation (rad) and translation (m).
    extrinsic_std: ExtrinsicStd,
    latest_state: Option<i64>,
    /// The newest depth frames with the time each arrived.
    held: VecDeque<(DepthSample, i64)>,
    depth_seen: Option<u64>,
}

impl Frames {
    fn new(config: &Config) -> Result<Frames, StageError> {
        let mut tree = FrameTree::new(config.state_tolerance_ns);
        tree.add_dynamic(WORLD, BODY, 4096, Provenance::si("robot state stream"))?;
        Ok(Frames {
            tree,
            body: FrameName::new(BODY)?,
            extrinsic_version: 0,
            extrinsic_std: ExtrinsicStd::default(),
            latest_state: None,
            held: VecDeque::new(),
            depth_seen: None,
        })
    }

    fn apply_state(&mut self, s: &RobotState, stats: &mut Stats) {
        match s.validate() {
            Ok(()) if s.header.frame.as_str() == Ok(WORLD) && s.child.as_str() == Ok(BODY) => {
                let stamp = Stamp::from_nanos(s.header.capture_ns);
                match self.tree.push_sample(WORLD, BODY, stamp, isometry(&s.X_PC)) {
                    Ok(_) => self.latest_state = self.latest_state.max(Some(s.header.capture_ns)),
                    Err(_) => stats.label(Group::RejectedState, "not_finite"),
                }
            }
            Ok(()) => stats.label(Group::RejectedState, "wrong_frames"),
            Err(err) => stats.label(Group::RejectedState, err.label()),
        }
    }
    /// Holds a valid depth frame for the detections to come (the newest 3: the borrowed-sample
    /// limit is 4, and old frames are worth nothing), received at `clock` time `now_ns`.
    fn hold_depth(
        &mut self,
        config: &Config,
        sample: Sample<ipc::Service, [u8], ImageHeader>,
        now_ns: i64,
        stats: &mut Stats,
    ) {
        let image = sample.user_header();
        self.depth_seen = self.depth_seen.max(Some(image.header.seq));
        let ok = image.validate(sample.payload().len()).map_err(|e| e.label()).and_then(|()| {
            let packed = image.stride_bytes == image.width * 2;
            match image.encoding() {
                Ok(Encoding::DepthU16) if packed => Ok(()),
                Ok(Encoding::DepthU16) => Err("padded_rows"),
                _ => Err("not_depth_u16"),
            }
        });
        match ok {
            Ok(()) if image.width == config.camera.width() && image.height == config.camera.height() => {
                self.held.push_back((sample, now_ns));
                while self.held.len() > 3 {
                    self.held.pop_front();
                }
            }
            Ok(()) => stats.label(Group::RejectedDepth, "resolution_differs_from_camera_file"),
            Err(label) => stats.label(Group::RejectedDepth, label),
        }
    }

    /// True if frame `seq`'s depth is held and arrived after `ns`.
    fn depth_arrived_after(&self, seq: u64, ns: i64) -> bool {
        self.held.iter().any(|(s, at)| s.user_header().header.seq == seq && *at > ns)
    }

    /// Uses a new extrinsic version from refine (a re-send of the current one changes nothing).
    fn apply_extrinsic(&mut self, e: &Extrinsic, stats: &mut Stats) -> Result<(), StageError> {
        match e.validate() {
            Ok(()) if e.version == self.extrinsic_version => {}
            Ok(()) if e.header.frame.as_str() == Ok(BODY) && e.child.as_str() == Ok(OPTICAL) => {
                let provenance = Provenance::si(format!("extrinsic v{}", e.version));
                self.tree.set_static(BODY, OPTICAL, isometry(&e.X_BC), None, provenance)?;
                self.extrinsic_version = e.version;
                self.extrinsic_std =
                    ExtrinsicStd { rotation_rad: e.std_rotation_deg.to_radians(), translation_m: e.std_translation_m };
                stats.count(Counter::ExtrinsicUpdates, 1);
            }
            Ok(()) => stats.label(Group::RejectedExtrinsic, "wrong_frames"),
            Err(err) => stats.label(Group::RejectedExtrinsic, err.label()),
        }
        Ok(())
    }

    /// One frame's points in the body frame, from its (validated) detections.
    fn place(&self, config: &Config, d: &Detections, stats: &mut Stats) -> Result<Points, StageError> {
        let mut points = Points::new(d.header);
        points.header.frame = self.body;
        points.extrinsic_version = self.extrinsic_version;
        let capture = Stamp::from_nanos(d.header.capture_ns);
        let at = match config.lookup {
            Lookup::CaptureTime => Some(capture),
            Lookup::Latest => self.latest_state.map(Stamp::from_nanos),
        };
        let X_WB = at.and_then(|t| self.tree.lookup(WORLD, BODY, t).ok()).map(|l| l.pose);
        let X_BC = self.tree.lookup(BODY, OPTICAL, capture).ok().map(|l| l.pose);
        if let Some(X_WB) = &X_WB {
            points.X_WB = pose(X_WB);
        }
        let depth = self.held.iter().find(|(s, _)| s.user_header().header.seq == d.header.seq);
        let image = depth.and_then(|(s, _)| {
            let px: &[u16] = bytemuck::try_cast_slice(s.payload()).ok()?;
            let scale = DepthScale::new(s.user_header().depth_units_per_metre).ok()?;
            DepthImage::new(config.camera.width(), config.camera.height(), DepthPixels::U16(px, scale)).ok()
        });
        if image.is_none() {
            stats.count(Counter::FramesWithoutDepth, 1);
        }
        for (i, det) in d.as_slice().iter().enumerate() {
            let poses = X_WB.as_ref().zip(X_BC.as_ref());
            let status = place(config, image.as_ref(), det.u, det.v, poses, self.extrinsic_std);
            let point = match status {
                Ok((p, covariance)) => {
                    CameraPoint { p, covariance, status: PointStatus::Ok.code(), ..CameraPoint::default() }
                }
                Err(s) => CameraPoint { status: s.code(), ..CameraPoint::default() },
            };
            let point = CameraPoint { detection_index: i as u32, score: det.score, class: det.class, ..point };
            stats.label(Group::Points, status.map_or_else(PointStatus::as_str, |_| "ok"));
            points.push(point)?;
        }
        Ok(points)
    }
}

type Placed = ([f64; 3], [f64; 9]);

/// How well the extrinsic is known: refine's standard deviations, taken per axis (zero for one
/// from the config, which says nothing of its error).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct ExtrinsicStd {
    rotation_rad: f64,
    translation_m: f64,
}

impl ExtrinsicStd {
    /// What the extrinsic's error adds to the covariance of a point at `r` from the camera,
    /// in the body frame: a rotation error `dtheta` moves it by `dtheta x r`, so
    /// `sigma_rot^2 (|r|^2 I - r r^T)`, and a translation error by itself, `sigma_t^2 I`.
    fn covariance(&self, r: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
        let (s_r, s_t) = (self.rotation_rad.powi(2), self.translation_m.powi(2));
        nalgebra::Matrix3::identity() * (s_r * r.norm_squared() + s_t) - r * r.transpose() * s_r
    }
}

/// One detection's point in the body frame with its covariance (pixel and depth noise, and the
/// extrinsic's), or why it has none.
fn place(
    config: &Config,
    image: Option<&DepthImage<'_>>,
    u: f64,
    v: f64,
    poses: Option<(&Isometry3<f64>, &Isometry3<f64>)>,
    extrinsic: ExtrinsicStd,
) -> Result<Placed, PointStatus> {
    let px = Pixel::new(u, v);
    if !config.camera.contains(px) {
        return Err(PointStatus::OutsideImage);
    }
    let image = image.ok_or(PointStatus::InvalidDepth)?;
    let depth =
        image.robust_depth(u, v, config.window_half_px, &config.depth_range).map_err(|_| PointStatus::InvalidDepth)?;
    let point = config
        .camera
        .unproject_with_covariance(px, depth.depth_m, &config.depth_range, &config.noise)
        .map_err(|e| match e {
            UnprojectError::NoConvergence { .. } => PointStatus::NoConvergence,
            UnprojectError::BehindCamera => PointStatus::BehindCamera,
            UnprojectError::OutsideFov => PointStatus::OutsideFov,
            UnprojectError::OutsideImage => PointStatus::OutsideImage,
            UnprojectError::InvalidDepth(_) => PointStatus::InvalidDepth,
        })?;
    let (_, X_BC) = poses.ok_or(PointStatus::UnresolvedTransform)?;
    let p_C = point.p_C.coords();
    let p_B = X_BC * p_C;
    let r = X_BC.rotation.to_rotation_matrix();
    let ray_B = r * p_C.coords;
    let cov = r.matrix() * point.covariance * r.matrix().transpose() + extrinsic.covariance(&ray_B);
    let mut c = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            c[3 * i + j] = 0.5 * (cov[(i, j)] + cov[(j, i)]);
        }
    }
    Ok(([p_B.x, p_B.y, p_B.z], c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point 2 m along the optical axis: a rotation error of 1 mrad per axis moves it 2 mm
    /// sideways (either way) and not along the ray; a translation error of 1 mm moves it 1 mm
    /// every way. Drawn by hand, against the formula.
    #[test]
    fn the_extrinsic_error_spreads_a_point_across_its_ray() {
        let std = ExtrinsicStd { rotation_rad: 1e-3, translation_m: 1e-3 };
        let cov = std.covariance(&nalgebra::Vector3::new(0.0, 0.0, 2.0));
        let expected = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(4e-6 + 1e-6, 4e-6 + 1e-6, 1e-6));
        assert!((cov - expected).norm() < 1e-18, "{cov}");
        assert_eq!(
            ExtrinsicStd::default().covariance(&nalgebra::Vector3::new(1.0, 2.0, 3.0)),
            nalgebra::Matrix3::zeros()
        );
    }

    #[test]
    fn detections_wait_for_their_depth_and_no_longer() {
        let ms = 1_000_000;
        // Depth of frame 5 not yet received: wait.
        assert!(!depth_settled(5, None, false, 1, 0));
        assert!(!depth_settled(5, Some(4), false, 1, 10 * ms));
        // Received (held or rejected), or a newer one received: go on.
        assert!(depth_settled(5, Some(5), false, 1, 0));
        assert!(depth_settled(5, Some(6), false, 1, 0));
        // The depth stream ended: nothing more will come.
        assert!(depth_settled(5, Some(4), true, 1, 0));
        // Too many frames waiting, or waited too long: go on without it.
        assert!(!depth_settled(5, Some(4), false, MAX_WAITING, 0));
        assert!(depth_settled(5, Some(4), false, MAX_WAITING + 1, 0));
        assert!(!depth_settled(5, Some(4), false, 1, DEPTH_WAIT_NS - 1));
        assert!(depth_settled(5, Some(4), false, 1, DEPTH_WAIT_NS));
    }
}
