//! The refine stage: serves the camera extrinsic `X_BC` and, in a calibration run, refines it
//! from this run's hand-eye observations.
//!
//! At start it publishes the configured extrinsic as version 1 (the boundary keeps it as
//! history, so a stage that connects later still gets it). With `calibrate = true` it pairs each
//! calibration target observation `X_CT` with the body pose `X_WB` at the same capture time
//! (the body is the "gripper" of an eye-in-hand setup, the world its "base") and, once
//! `min_pairs` pairs exist and then after every `solve_every` new ones, solves with
//! `reachline-handeye`; a solve the diagnostics accept becomes the next version, and
//! backproject switches to it for the next frame.
//!
//! Config (`config/stages/refine.toml`):
//!
//! ```toml
//! initial_world = "../worlds/calibration.toml"   # the mounting a world file says is configured
//! # or: initial_translation_m = [0.25, 0.0, 0.6] and initial_quaternion_xyzw = [...] (of X_BC)
//! calibrate = true
//! min_pairs = 15
//! solve_every = 10
//! max_pairs = 300
//! max_offset_m = 0.05                # the camera is within 5 cm of its configured mount (hard bound)
//! accept_std_translation_m = 0.003   # publish a solve only when it is this certain
//! accept_std_rotation_deg = 0.3
//! ```
//!
//! A solve is published only when the hand-eye diagnostics determine every direction and its
//! uncertainty is below the acceptance: an early solve from a few poses about one axis can have
//! a translation off by kilometres with a plausible rotation, and backproject would act on it.
//!
//! From image points instead (a `target_points` input, from the target stage), each frame's
//! points and the body pose at its capture make a view, and the solve is `reachline-handeye`'s
//! reprojection bundle adjustment over every point of every view (`calibrate_images`), started
//! from the pose-pair method on the views' PnP poses. It needs the target file and the camera
//! the points were seen with; `min_pairs`, `solve_every` and `max_pairs` then count views:
//!
//! ```toml
//! target = "../targets/aprilgrid_6x6_80mm.yaml"
//! camera = "../cameras/realsense_d435i_ir_left.yaml"
//! ```

use std::collections::VecDeque;
use std::path::Path;

use nalgebra::Isometry3;
use reachline_camera::{Camera, Pixel};
use reachline_config::ConfigError;
use reachline_frames::tree::{FrameTree, Provenance};
use reachline_frames::{Stamp, Transform};
use reachline_handeye::{
    Board, Corner, ImageOptions, NoProgress, Options, PosePair, Setup, TranslationPrior, View, calibrate,
    calibrate_images,
};
use reachline_wire::service::{EXTRINSIC, OBSERVATIONS, STATE, TARGET_POINTS};
use reachline_wire::{Extrinsic, ExtrinsicSource, FrameName, Header, Observation, RobotState, StageId, TargetPoints};
use serde::Deserialize;

use crate::metric::{Counter, Group, Measure};

use crate::Checks;
use crate::math::{isometry, pose};
use crate::mount::{MountKeys, read_mount};
use crate::ports::{Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Clock, Kind, Ports, StageError, Stats};

/// The refine stage's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The configured extrinsic.
    pub initial: Isometry3<f64>,
    /// Whether to refine.
    pub calibrate: bool,
    /// Pairs needed before the first solve.
    pub min_pairs: usize,
    /// New pairs between solves.
    pub solve_every: usize,
    /// The most pairs kept (the oldest are dropped).
    pub max_pairs: usize,
    /// The camera sits within this distance of the configured mount (the mechanical drawing's
    /// tolerance): a hard bound on every solve (a second-order cone in clarabel), m.
    pub max_offset_m: f64,
    /// A solve is published only when its 1-sigma translation uncertainty is below this, m.
    pub accept_std_translation_m: f64,
    /// ... and its 1-sigma rotation uncertainty below this, degrees.
    pub accept_std_rotation_deg: f64,
    /// The target and the camera, to solve from image points.
    pub images: Option<(Board, Camera)>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    initial_world: Option<std::path::PathBuf>,
    initial_translation_m: Option<[f64; 3]>,
    initial_quaternion_xyzw: Option<[f64; 4]>,
    calibrate: Option<bool>,
    min_pairs: Option<usize>,
    solve_every: Option<usize>,
    max_pairs: Option<usize>,
    max_offset_m: Option<f64>,
    accept_std_translation_m: Option<f64>,
    accept_std_rotation_deg: Option<f64>,
    target: Option<std::path::PathBuf>,
    camera: Option<std::path::PathBuf>,
}

impl Config {
    /// Reads and checks the config (and the world file it names).
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let bad = |key: &'static str, m: String| ConfigError::value(path, "refine", key, m);
        let keys = MountKeys {
            world: "initial_world",
            translation: "initial_translation_m",
            quaternion: "initial_quaternion_xyzw",
        };
        let initial = read_mount(
            path,
            "refine",
            &keys,
            doc.initial_world.as_ref(),
            doc.initial_translation_m,
            doc.initial_quaternion_xyzw,
        )?;
        let min_pairs = doc.min_pairs.unwrap_or(15);
        if min_pairs < 4 {
            return Err(bad("min_pairs", format!("{min_pairs}: a hand-eye solve needs at least 4 pairs")).into());
        }
        let solve_every = doc.solve_every.unwrap_or(10).max(1);
        let max_pairs = doc.max_pairs.unwrap_or(300);
        if max_pairs < min_pairs {
            return Err(bad("max_pairs", format!("{max_pairs}: must be at least min_pairs ({min_pairs})")).into());
        }
        let positive = |key: &'static str, v: Option<f64>, default: f64| -> Result<f64, StageError> {
            let v = v.unwrap_or(default);
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, format!("{v}: expected a finite value > 0")).into())
            }
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let images = match (&doc.target, &doc.camera) {
            (None, None) => None,
            (Some(target), Some(camera)) => {
                let board = Board::load(&dir.join(target)).map_err(|e| bad("target", e.to_string()))?;
                let camera = reachline_camera::file::load(&dir.join(camera), None)?.camera;
                Some((board, camera))
            }
            (Some(_), None) => {
                return Err(bad("camera", "missing: image points need the camera they were seen with".into()).into());
            }
            (None, Some(_)) => return Err(bad("target", "missing: image points need the target file".into()).into()),
        };
        Ok(Config {
            images,
            initial,
            calibrate: doc.calibrate.unwrap_or(false),
            min_pairs,
            solve_every,
            max_pairs,
            max_offset_m: positive("max_offset_m", doc.max_offset_m, 0.05)?,
            accept_std_translation_m: positive("accept_std_translation_m", doc.accept_std_translation_m, 0.003)?,
            accept_std_rotation_deg: positive("accept_std_rotation_deg", doc.accept_std_rotation_deg, 0.3)?,
        })
    }
}

/// The extrinsic refine serves: the pose, where it came from, its quality (std rotation deg,
/// std translation m, rms rotation deg, rms translation m) and the pairs it was solved from.
type Served = (Isometry3<f64>, ExtrinsicSource, [f64; 4], usize);

/// The refine stage.
pub struct Refine {
    config: Config,
    body: FrameName,
    optical: FrameName,
    version: u32,
    current: Served,
    /// Every send, re-sends included (the recorder's denominator).
    sent: u64,
    last_sent: i64,
    published: Vec<serde_json::Value>,
    tree: FrameTree,
    waiting: VecDeque<Observation>,
    pairs: Vec<PosePair>,
    /// Frames' target points waiting for the body pose at their capture: seq, capture, points.
    waiting_points: VecDeque<(u64, i64, Vec<Corner>)>,
    views: Vec<View>,
    since_solve: usize,
}

/// Refine's ports.
pub struct Io {
    state_in: Input<RobotState>,
    observations_in: Option<Input<Observation>>,
    points_in: Option<Input<TargetPoints>>,
    extrinsic_out: Output<Extrinsic>,
}

impl Refine {
    fn send(&mut self, io: &Io, clock: &dyn Clock) -> Result<(), StageError> {
        self.sent += 1;
        let (X_BC, source, quality, pairs) = self.current;
        let now = clock.now_ns();
        let mut e = Extrinsic {
            header: Header::new(u64::from(self.version), now, self.body),
            child: self.optical,
            X_BC: pose(&X_BC),
            version: self.version,
            source: source as u32,
            pairs: pairs as u32,
            reserved: 0,
            std_rotation_deg: quality[0],
            std_translation_m: quality[1],
            rms_rotation_deg: quality[2],
            rms_translation_m: quality[3],
        };
        e.header.trail.push_hop(StageId::REFINE, now, now)?;
        io.extrinsic_out.send(e)?;
        self.last_sent = now;
        Ok(())
    }
}

impl Checks for Refine {}

impl Stage for Refine {
    const KIND: Kind = Kind::Refine;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, cx: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), StageError> {
        let io = Io {
            state_in: ports.input(&STATE)?,
            observations_in: if config.calibrate { ports.optional_input(&OBSERVATIONS)? } else { None },
            points_in: if config.calibrate { ports.optional_input(&TARGET_POINTS)? } else { None },
            extrinsic_out: ports.output(&EXTRINSIC)?,
        };
        let mut tree = FrameTree::new(0);
        tree.add_dynamic("world", "base_link", 4096, Provenance::si("robot state stream"))?;
        let mut refine = Refine {
            body: FrameName::new("base_link")?,
            optical: FrameName::new("camera_optical")?,
            version: 1,
            current: (config.initial, ExtrinsicSource::Config, [0.0; 4], 0),
            sent: 0,
            last_sent: 0,
            published: vec![extrinsic_json(&config.initial, 1, "config", 0)],
            tree,
            waiting: VecDeque::new(),
            pairs: Vec::new(),
            waiting_points: VecDeque::new(),
            views: Vec::new(),
            since_solve: 0,
            config,
        };
        if io.points_in.is_some() && refine.config.images.is_none() {
            return Err(StageError::Port {
                stage: "refine".into(),
                boundary: TARGET_POINTS.id(),
                reason: "its config names no target file and camera".into(),
                fix: "add `target` and `camera` to the refine config, or remove the input",
            });
        }
        refine.send(&io, cx.clock)?;
        Ok((refine, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        let mut inputs: Vec<&dyn Wake> = vec![&io.state_in];
        if let Some(o) = &io.observations_in {
            inputs.push(o);
        }
        if let Some(p) = &io.points_in {
            inputs.push(p);
        }
        inputs
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        vec![&io.extrinsic_out]
    }

    fn process(&mut self, io: &Io, cx: &Context<'_>, _: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let clock = cx.clock;
        // iceoryx2 delivers a sample only to the subscribers connected when it is sent, so the
        // current extrinsic is sent again every 100 ms (on the next wake-up): a backproject that
        // starts, or restarts, after a version was sent still gets it.
        if clock.now_ns() - self.last_sent >= 100_000_000 {
            self.send(io, clock)?;
        }
        while let Some(sample) = io.state_in.receive()? {
            let s = sample.payload();
            match s.validate() {
                Ok(()) => {
                    let _ = self.tree.push_sample(
                        "world",
                        "base_link",
                        Stamp::from_nanos(s.header.capture_ns),
                        isometry(&s.X_PC),
                    );
                }
                Err(e) => stats.label(Group::RejectedState, e.label()),
            }
        }
        if let Some(input) = &io.points_in {
            while let Some(sample) = input.receive()? {
                let m = sample.payload();
                match m.validate() {
                    // A frame without the target (or too little of it to solve a pose from).
                    Ok(()) if (m.count as usize) < reachline_handeye::views::MIN_POINTS => {
                        stats.label(Group::RejectedTargetPoints, "target_not_seen")
                    }
                    Ok(()) => {
                        let corners =
                            m.as_slice().iter().map(|p| Corner { point: p.point, px: Pixel::new(p.u, p.v) }).collect();
                        self.waiting_points.push_back((m.header.seq, m.header.capture_ns, corners));
                    }
                    Err(e) => stats.label(Group::RejectedTargetPoints, e.label()),
                }
            }
            self.view_and_solve(io, clock, stats)?;
        }
        let Some(input) = &io.observations_in else { return Ok(Progress::Continue) };
        while let Some(sample) = input.receive()? {
            match sample.payload().validate() {
                Ok(()) => self.waiting.push_back(*sample.payload()),
                Err(e) => stats.label(Group::RejectedObservations, e.label()),
            }
        }
        self.pair_and_solve(io, clock, stats)?;
        Ok(Progress::Continue)
    }

    fn finish(self, _: &Io, _: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        stats.count(Counter::ExtrinsicSent, self.sent);
        stats.extra.insert("extrinsics".into(), serde_json::Value::Array(self.published));
        Ok(())
    }
}

impl Refine {
    /// Pairs each waiting observation with the body's pose at its capture, and solves once
    /// enough new pairs have come; an accepted solve is served at once.
    fn pair_and_solve(&mut self, io: &Io, clock: &dyn Clock, stats: &mut Stats) -> Result<(), StageError> {
        while let Some(obs) = self.waiting.front() {
            match self.tree.lookup("world", "base_link", Stamp::from_nanos(obs.header.capture_ns)) {
                Ok(lookup) => {
                    self.pairs.push(PosePair {
                        id: obs.header.seq.to_string(),
                        X_BG: Transform::from_isometry(lookup.pose),
                        X_CT: Transform::from_isometry(isometry(&obs.X_CT)),
                    });
                    self.since_solve += 1;
                    stats.count(Counter::Pairs, 1);
                    self.waiting.pop_front();
                }
                // The state after the capture has not arrived yet: try again on the next wake-up,
                // unless the observation is older than the buffer could ever cover.
                Err(_) if clock.now_ns() - obs.header.capture_ns < 1_000_000_000 => break,
                Err(_) => {
                    stats.label(Group::RejectedObservations, "no_state_at_capture");
                    self.waiting.pop_front();
                }
            }
        }
        if self.pairs.len() > self.config.max_pairs {
            self.pairs.drain(..self.pairs.len() - self.config.max_pairs);
        }
        if self.pairs.len() >= self.config.min_pairs
            && self.since_solve >= self.config.solve_every.min(self.pairs.len())
        {
            self.since_solve = 0;
            let _span = tracing::info_span!("solve", pairs = self.pairs.len()).entered();
            let started = clock.now_ns();
            let solved = calibrate(&self.pairs, Setup::EyeInHand, &self.options(), &mut NoProgress)
                .map(|c| (c.X, quality(c.uncertainty.as_ref()), [c.rotation_rms_deg, c.translation_rms_m]));
            self.accept(io, clock, stats, solved, self.pairs.len(), "pairs", started)?;
        }
        Ok(())
    }

    /// Makes each waiting frame's points a view with the body's pose at its capture, and solves
    /// from the image points once enough new views have come.
    fn view_and_solve(&mut self, io: &Io, clock: &dyn Clock, stats: &mut Stats) -> Result<(), StageError> {
        while let Some((seq, capture_ns, _)) = self.waiting_points.front() {
            match self.tree.lookup("world", "base_link", Stamp::from_nanos(*capture_ns)) {
                Ok(lookup) => {
                    let id = seq.to_string();
                    let (_, _, corners) = self.waiting_points.pop_front().expect("a front");
                    self.views.push(View { id, X_BG: Transform::from_isometry(lookup.pose), corners });
                    self.since_solve += 1;
                    stats.count(Counter::Views, 1);
                }
                Err(_) if clock.now_ns() - capture_ns < 1_000_000_000 => break,
                Err(_) => {
                    stats.label(Group::RejectedTargetPoints, "no_state_at_capture");
                    self.waiting_points.pop_front();
                }
            }
        }
        if self.views.len() > self.config.max_pairs {
            self.views.drain(..self.views.len() - self.config.max_pairs);
        }
        let Some((board, camera)) = &self.config.images else { return Ok(()) };
        if self.views.len() >= self.config.min_pairs
            && self.since_solve >= self.config.solve_every.min(self.views.len())
        {
            self.since_solve = 0;
            let _span = tracing::info_span!("solve_images", views = self.views.len()).entered();
            let started = clock.now_ns();
            let options = ImageOptions { pairs: self.options(), ..ImageOptions::default() };
            let solved = calibrate_images(&self.views, board, camera, Setup::EyeInHand, &options, &mut NoProgress)
                // Its residuals are pixels (the summary's report has them); the wire's pose
                // residuals are the pose-pair start's.
                .map(|c| {
                    (c.X, quality(c.uncertainty.as_ref()), [c.initial.rotation_rms_deg, c.initial.translation_rms_m])
                });
            self.accept(io, clock, stats, solved, self.views.len(), "views", started)?;
        }
        Ok(())
    }

    /// The pose-pair options: the configured mount and its tolerance as a hard bound.
    fn options(&self) -> Options {
        let t0 = self.config.initial.translation.vector;
        Options {
            prior: Some(TranslationPrior { nominal_m: [t0.x, t0.y, t0.z], radius_m: self.config.max_offset_m }),
            ..Options::default()
        }
    }

    /// Serves a solve when it is determined and certain enough; says why not otherwise.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        io: &Io,
        clock: &dyn Clock,
        stats: &mut Stats,
        solved: Result<Solved, reachline_handeye::HandEyeError>,
        n: usize,
        what: &str,
        started: i64,
    ) -> Result<(), StageError> {
        match solved {
            Ok((_, None, _)) => stats.label(Group::SolvesRefused, "undetermined_direction"),
            Ok((_, Some((std_r, std_t)), _))
                if !(std_t <= self.config.accept_std_translation_m && std_r <= self.config.accept_std_rotation_deg) =>
            {
                // Not yet determined well enough to act on: wait for more (and more varied) poses.
                stats.label(Group::SolvesRefused, "uncertain");
                eprintln!(
                    "refine: {n} {what}: uncertainty {std_r:.3} deg / {:.1} mm is above the acceptance ({} deg / {} mm); waiting for more poses",
                    std_t * 1e3,
                    self.config.accept_std_rotation_deg,
                    self.config.accept_std_translation_m * 1e3
                );
            }
            Ok((X, Some((std_r, std_t)), [rms_r, rms_t])) => {
                self.version += 1;
                self.current = (X, ExtrinsicSource::Refined, [std_r, std_t, rms_r, rms_t], n);
                self.send(io, clock)?;
                self.published.push(extrinsic_json(&X, self.version, "refined", n));
                stats.count(Counter::Solves, 1);
                stats.sample(Measure::SolveMs, (clock.now_ns() - started) as f64 * 1e-6);
            }
            Err(e) => {
                stats.label(Group::SolvesRefused, "degenerate_or_failed");
                eprintln!("refine: {n} {what} not enough yet: {e}");
            }
        }
        Ok(())
    }
}

/// A solve: the extrinsic, its largest 1-sigma rotation (deg) and translation (m) uncertainty
/// when determined, and its rotation (deg) and translation (m) RMS residuals.
type Solved = (Isometry3<f64>, Option<(f64, f64)>, [f64; 2]);

/// The largest 1-sigma rotation (deg) and translation (m) uncertainty, when determined.
fn quality(u: Option<&reachline_handeye::Uncertainty>) -> Option<(f64, f64)> {
    u.map(|u| {
        let std_r = u.rotation_std_deg.iter().fold(0.0f64, |m, v| m.max(*v));
        let std_t = u.translation_std_m.iter().fold(0.0f64, |m, v| m.max(*v));
        (std_r, std_t)
    })
}

fn extrinsic_json(x: &Isometry3<f64>, version: u32, source: &str, pairs: usize) -> serde_json::Value {
    let p = pose(x);
    serde_json::json!({ "version": version, "source": source, "pairs": pairs, "p": p.p, "q": p.q })
}
