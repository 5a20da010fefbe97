//! The synthetic source of ingest: the ray-cast world as a camera, a robot state stream, a
//! calibration target detector and the ground truth.
//!
//! Frame `n` is captured at world time `n / frame_rate` and delivered `camera_latency_ms`
//! later, as a real camera's frames are (exposure, readout, USB transfer). It is rendered by ray
//! casting straight into loaned shared memory before its delivery time; at delivery ingest
//! publishes the robot state samples up to that moment (200 Hz, so a sample after the capture
//! time exists when the latency is at least one state period), then the RGB and depth frames
//! stamped with the capture time. Its trail hop's receive time is the delivery, so the
//! camera's latency shows as ingest's transit. When rendering cannot finish by a slot's delivery
//! time (a loaded machine, a large image), that slot is dropped, as a real camera drops frames:
//! `seq` has a gap and `dropped_frames` counts it, but no frame is ever delivered late.
//!
//! Config (`config/stages/ingest.toml`, with the keys every source takes, in [`super`]):
//!
//! ```toml
//! source = "synthetic"
//! world = "../worlds/default.toml"   # relative to this file
//! render_threads = 2                 # the synthetic camera's ray casting, in bands of rows
//! render_quiet_ms = 3.0              # after sending a frame, wait this long before rendering the next
//! render_nice = 10                   # the render threads' lowered priority (0 to 19): a stage woken
//!                                    # by a frame takes the core from them at once
//! [marker]                           # optional: a calibration target fixed in the world
//! translation_m = [0.0, 0.0, 0.5]    # X_WT
//! rpy_deg = [0.0, 0.0, 0.0]
//! rotation_noise_deg = 0.1           # 1-sigma per axis of each observation
//! translation_noise_m = 0.001
//! every = 3                          # one observation per N frames
//! print = "../targets/aprilgrid_6x6_80mm.yaml"  # optional: the target is this AprilGrid, printed on
//!                                    # a plate at X_WT (face along +z_T) that the camera renders
//! ```

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use reachline_camera::Pixel;
use reachline_config::ConfigError;
use reachline_frames::{CameraOptical, Point, Stamp};
use reachline_handeye::Board;
use reachline_wire::{Detections, FrameName, GroundTruth, Header, Observation, StageId, TruthPoint};
use reachline_world::{Plate, Surface, Texture, World};
use serde::Deserialize;

use super::{Io, Timing, non_negative_ms, send_state};
use crate::math::{pose, pose_of};
use crate::metric::{Counter, Group, Measure};
use crate::ports::{Input, Wake};
use crate::stage::{Context, Progress};
use crate::{Clock, Ports, StageError, Stats};

/// The synthetic source's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The world file.
    pub world: PathBuf,
    /// The simulated calibration target.
    pub marker: Option<Marker>,
    /// Threads the synthetic camera renders with.
    pub render_threads: usize,
    /// How long after sending a frame the next one starts rendering, ns.
    pub render_quiet_ns: i64,
    /// The render threads' nice level (0 to 19; ingest's own thread stays at its own).
    pub render_nice: u8,
    /// The world camera's image size, which every frame has.
    pub frame_size: (u32, u32),
}

/// A calibration target fixed in the world, observed with noise.
#[derive(Debug, Clone)]
pub struct Marker {
    /// The target in the world.
    pub X_WT: Isometry3<f64>,
    /// 1-sigma rotation noise per axis, rad.
    pub rotation_noise_rad: f64,
    /// 1-sigma translation noise per axis, m.
    pub translation_noise_m: f64,
    /// One observation every this many frames.
    pub every: u64,
    /// What is printed on it, when the world renders it.
    pub plate: Option<Plate>,
}

/// White paper around a printed target's tags, m.
const PRINT_MARGIN_M: f64 = 0.03;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "synthetic", checked by `ingest::Config::load`
    world: PathBuf,
    camera_latency_ms: Option<f64>,
    start_delay_ms: Option<f64>,
    render_threads: Option<usize>,
    render_quiet_ms: Option<f64>,
    render_nice: Option<i64>,
    marker: Option<MarkerDoc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MarkerDoc {
    translation_m: [f64; 3],
    rpy_deg: [f64; 3],
    rotation_noise_deg: f64,
    translation_noise_m: f64,
    every: Option<u64>,
    print: Option<PathBuf>,
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`); the world file is loaded too, so
    /// its errors show here.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let world = path.parent().unwrap_or(Path::new(".")).join(&doc.world);
        let camera = World::load(&world)?.camera().clone();
        let frame_size = (camera.width(), camera.height());
        let marker = match doc.marker {
            None => None,
            Some(m) => {
                for (key, v) in
                    [("rotation_noise_deg", m.rotation_noise_deg), ("translation_noise_m", m.translation_noise_m)]
                {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(ConfigError::value(
                            path,
                            "marker",
                            key,
                            format!("{v}: expected a finite value >= 0"),
                        )
                        .into());
                    }
                }
                if m.translation_m.iter().chain(&m.rpy_deg).any(|v| !v.is_finite()) {
                    return Err(ConfigError::value(path, "marker", "translation_m", "values must be finite").into());
                }
                let every = m.every.unwrap_or(1);
                if every == 0 {
                    return Err(ConfigError::value(path, "marker", "every", "0: expected at least 1").into());
                }
                let [r, p, y] = m.rpy_deg.map(f64::to_radians);
                let X_WT = Isometry3::from_parts(
                    Translation3::from(Vector3::from(m.translation_m)),
                    UnitQuaternion::from_euler_angles(r, p, y),
                );
                let plate = match &m.print {
                    None => None,
                    Some(file) => {
                        let bad = |m: String| StageError::from(ConfigError::value(path, "marker", "print", m));
                        let file = path.parent().unwrap_or(Path::new(".")).join(file);
                        let board = Board::load(&file).map_err(|e| bad(e.to_string()))?;
                        let print = board.print(PRINT_MARGIN_M).map_err(|e| bad(format!("{}: {e}", file.display())))?;
                        let texture =
                            Texture::new(print.texel_m, print.origin_m, print.width, print.height, print.grey)
                                .map_err(|e| bad(e.to_string()))?;
                        Some(Plate { name: "calibration_target".into(), X_WT, texture, back_grey: 90 })
                    }
                };
                Some(Marker {
                    X_WT,
                    rotation_noise_rad: m.rotation_noise_deg.to_radians(),
                    translation_noise_m: m.translation_noise_m,
                    every,
                    plate,
                })
            }
        };
        let config = Config {
            world,
            frame_size,
            marker,
            render_threads: match doc.render_threads.unwrap_or(2) {
                n @ 1..=64 => n,
                n => {
                    return Err(
                        ConfigError::value(path, "ingest", "render_threads", format!("{n}: expected 1 to 64")).into()
                    );
                }
            },
            render_quiet_ns: non_negative_ms(path, "ingest", "render_quiet_ms", doc.render_quiet_ms.unwrap_or(3.0))?,
            render_nice: match doc.render_nice.unwrap_or(10) {
                n @ 0..=19 => n as u8,
                n => {
                    let m = format!("{n}: expected 0 to 19 (the render threads may only be lowered)");
                    return Err(ConfigError::value(path, "ingest", "render_nice", m).into());
                }
            },
        };
        Ok((config, Timing { camera_latency_ms: doc.camera_latency_ms, start_delay_ms: doc.start_delay_ms }))
    }
}

/// The synthetic camera, running.
pub struct Camera {
    config: Config,
    world: World,
    optical: FrameName,
    scale: f64,
    rng: Rng,
    camera_latency_ns: i64,
    /// Frames to capture (`None`: until a signal).
    frames: Option<u64>,
    /// The world's time zero on the clock.
    anchor: i64,
    next_state: u64,
    /// Frames whose detections are not yet answered.
    awaiting: VecDeque<u64>,
    /// The next frame slot, and the frames captured so far (slots skipped are dropped frames).
    n: u64,
    captured: u64,
    last_send_ns: i64,
    last_render_ns: i64,
}

impl Camera {
    /// Loads the world and opens the ports; the first capture is `start_delay_ns` from now.
    pub(crate) fn open(
        (camera_latency_ns, start_delay_ns): (i64, i64),
        config: Config,
        ports: &Ports,
        cx: &Context<'_>,
    ) -> Result<(Camera, Io), StageError> {
        let mut world = World::load(&config.world)?;
        if let Some(plate) = config.marker.as_ref().and_then(|m| m.plate.clone()) {
            world = world
                .with_plate(plate)
                .map_err(|e| StageError::from(ConfigError::value(&config.world, "marker", "print", e)))?;
        }
        let io = Io::open(ports, world.camera().width(), world.camera().height(), config.marker.is_some())?;
        let camera = Camera {
            optical: FrameName::new("camera_optical")?,
            scale: world.spec().depth_scale.units_per_metre(),
            rng: Rng(world.spec().seed ^ 0x9E37_79B9_7F4A_7C15),
            camera_latency_ns,
            frames: cx.limits.frames,
            anchor: cx.clock.now_ns() + start_delay_ns,
            next_state: 0,
            awaiting: VecDeque::new(),
            n: 0,
            captured: 0,
            last_send_ns: 0,
            last_render_ns: 0,
            world,
            config,
        };
        Ok((camera, io))
    }

    /// Renders and delivers the next frame, with the robot state up to its delivery, its
    /// observation of the calibration target and the truth for the detections come back.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        if self.frames.is_some_and(|f| self.captured >= f) {
            return Ok(Progress::Done);
        }
        let clock = cx.clock;
        let (anchor, mut n, mut next_state, mut last_send_ns, mut last_render_ns) =
            (self.anchor, self.n, self.next_state, self.last_send_ns, self.last_render_ns);
        // The synthetic camera costs CPU a real one does not: give the pipeline the previous
        // frame first, then render on every core while the stages sleep.
        clock.sleep_until(last_send_ns + self.config.render_quiet_ns);
        // Like a real camera it never falls behind: a slot whose frame could not be rendered
        // by its delivery time is skipped (a dropped frame, a gap in `seq`), not delivered late.
        let ready_at = clock.now_ns() + last_render_ns;
        while anchor + self.world.frame_time(n).nanos() + self.camera_latency_ns < ready_at {
            n += 1;
            stats.count(Counter::DroppedFrames, 1);
        }
        let t = self.world.frame_time(n);
        let capture_ns = anchor + t.nanos();
        let deliver_ns = capture_ns + self.camera_latency_ns;
        let header = Header::new(n, capture_ns, self.optical);

        let (mut rgb, mut depth) = io.camera.loan(header, self.scale)?;
        let depth_px: &mut [u16] =
            bytemuck::try_cast_slice_mut(depth.payload_mut()).map_err(|cast| StageError::DepthNotAligned { cast })?;
        let render = tracing::info_span!("render", seq = n).entered();
        let render_start = clock.now_ns();
        let (threads, nice) = (self.config.render_threads, self.config.render_nice);
        let valid = render_bands(&self.world, t, threads, nice, rgb.payload_mut(), depth_px)?;
        last_render_ns = clock.now_ns() - render_start;
        drop(render);
        stats.sample(Measure::RenderMs, last_render_ns as f64 * 1e-6);
        stats.count(Counter::ValidDepthPixels, valid as u64);

        if clock.now_ns() > deliver_ns {
            stats.count(Counter::LateFrames, 1); // rendering overran the delivery time
        }
        clock.sleep_until(deliver_ns);
        let until = Stamp::from_nanos(deliver_ns - anchor);
        loop {
            let ts = self.world.state_time(next_state);
            if ts > until {
                break;
            }
            send_state(&io.state_out, next_state, anchor + ts.nanos(), self.world.X_WB(ts).isometry(), clock)?;
            stats.count(Counter::States, 1);
            next_state += 1;
        }

        {
            let _span = tracing::info_span!("ingest", seq = n).entered();
            io.camera.send(rgb, depth, clock.now_ns(), clock)?;
        }
        last_send_ns = clock.now_ns();
        stats.count(Counter::Frames, 1);
        self.awaiting.push_back(n);
        while self.awaiting.len() > 256 {
            self.awaiting.pop_front();
            stats.count(Counter::TruthUnanswered, 1);
        }

        if let (Some(marker), Some(out)) = (&self.config.marker, &io.observations_out)
            && self.captured.is_multiple_of(marker.every)
            && let Some(X_CT) = observe(&self.world, t, marker, &mut self.rng)
        {
            let mut obs = Observation {
                header: Header::new(n, capture_ns, self.optical),
                target: FrameName::new("calibration_target")?,
                X_CT: pose(&X_CT),
            };
            let now = clock.now_ns();
            obs.header.trail.push_hop(StageId::INGEST, now, now)?;
            out.send(obs)?;
            stats.count(Counter::Observations, 1);
        }
        if let (Some(input), Some(out)) = (&io.detections_in, &io.truth_out) {
            answer(&self.world, anchor, input, out, &mut self.awaiting, clock, stats)?;
        }
        self.next_state = next_state;
        (self.n, self.last_send_ns, self.last_render_ns) = (n + 1, last_send_ns, last_render_ns);
        self.captured += 1;
        Ok(Progress::Continue)
    }

    /// The last frames' detections are still on their way: answers them (for up to 2 s) and
    /// reports the true mount.
    pub(crate) fn finish(mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        let clock = cx.clock;
        if let (Some(input), Some(out)) = (&io.detections_in, &io.truth_out) {
            let give_up = clock.now_ns() + 2_000_000_000;
            while !self.awaiting.is_empty() && clock.now_ns() < give_up && !input.ended() {
                input.wait_for(core::time::Duration::from_millis(50))?;
                crate::heartbeat::beat(); // this wait can outlast a heartbeat timeout
                answer(&self.world, self.anchor, input, out, &mut self.awaiting, clock, stats)?;
            }
            stats.count(Counter::TruthUnanswered, self.awaiting.len() as u64);
        }
        let X_BC = self.world.X_BC_true();
        stats.extra.insert("X_BC_true".into(), serde_json::to_value(pose_of(&X_BC).p).unwrap_or_default());
        stats.extra.insert("q_BC_true".into(), serde_json::to_value(pose_of(&X_BC).q).unwrap_or_default());
        Ok(())
    }
}

/// Lowers the calling thread to nice level `nice` (on Linux a thread has its own). The synthetic
/// camera's CPU is work a real camera's hardware does: a stage woken by the previous frame must
/// not wait for it. Best effort: a refusal leaves the thread as it was.
fn lower_this_thread(nice: u8) {
    if nice > 0 {
        let _ = rustix::process::setpriority_process(Some(rustix::thread::gettid()), i32::from(nice));
    }
}

/// Renders frame `t` in `threads` bands of rows at once, on threads at nice level `nice`;
/// returns the pixels with depth.
fn render_bands(
    world: &World,
    t: Stamp,
    threads: usize,
    nice: u8,
    rgb: &mut [u8],
    depth: &mut [u16],
) -> Result<usize, StageError> {
    let width = world.camera().width() as usize;
    let rows = depth.len() / width;
    let band = rows.div_ceil(threads.max(1));
    let results: Vec<Result<reachline_world::RenderStats, reachline_world::RenderError>> =
        std::thread::scope(|scope| {
            let jobs: Vec<_> = rgb
                .chunks_mut(band * width * 3)
                .zip(depth.chunks_mut(band * width))
                .enumerate()
                .map(|(k, (rgb, depth))| {
                    scope.spawn(move || {
                        lower_this_thread(nice);
                        world.render_rows(t, (k * band) as u32, rgb, depth)
                    })
                })
                .collect();
            jobs.into_iter().map(|j| j.join().expect("a render thread panicked")).collect()
        });
    let mut valid = 0;
    for r in results {
        valid += r?.valid_depth;
    }
    Ok(valid)
}

/// Publishes the ground truth for every queued detections message of a frame still awaited.
fn answer(
    world: &World,
    anchor: i64,
    input: &Input<Detections>,
    out: &crate::ports::Output<GroundTruth>,
    awaiting: &mut VecDeque<u64>,
    clock: &dyn Clock,
    stats: &mut Stats,
) -> Result<(), StageError> {
    input.take_events()?;
    while let Some(sample) = input.receive()? {
        let d = sample.payload();
        if let Err(e) = d.validate() {
            stats.label(Group::RejectedDetections, e.label());
            continue;
        }
        let Some(pos) = awaiting.iter().position(|&s| s == d.header.seq) else {
            stats.count(Counter::TruthUnknownFrame, 1); // a detector of another run, or an answered frame
            continue;
        };
        awaiting.remove(pos);
        let t = Stamp::from_nanos(d.header.capture_ns - anchor);
        if world.frame_time(d.header.seq) != t {
            stats.count(Counter::TruthMismatchedCaptureTime, 1);
            continue;
        }
        let world_frame = FrameName::new("world")?;
        let mut truth = GroundTruth::new(
            Header::new(d.header.seq, d.header.capture_ns, world_frame),
            pose_of(&world.X_WB(t)),
            pose_of(&world.X_WC(t)),
        );
        for (i, det) in d.as_slice().iter().enumerate() {
            let point = match world.cast(t, Pixel::new(det.u, det.v)) {
                Some(hit) => TruthPoint {
                    p_W: hit.p_W.coords().into(),
                    detection_index: i as u32,
                    surface: match hit.surface {
                        Surface::Object(k) => k as i32,
                        Surface::Ground | Surface::Plate(_) => -1,
                    },
                },
                None => TruthPoint { p_W: [0.0; 3], detection_index: i as u32, surface: -2 },
            };
            truth.push(point)?;
        }
        let now = clock.now_ns();
        truth.header.trail.push_hop(StageId::INGEST, now, now)?;
        out.send(truth)?;
        stats.count(Counter::Truth, 1);
    }
    Ok(())
}

/// The target in the camera at world time `t`, with noise, when the camera sees it.
fn observe(world: &World, t: Stamp, marker: &Marker, rng: &mut Rng) -> Option<Isometry3<f64>> {
    let X_CT = world.X_WC(t).isometry().inverse() * marker.X_WT;
    let origin: Point<CameraOptical> = Point::new(X_CT.translation.x, X_CT.translation.y, X_CT.translation.z);
    let px = world.camera().project(&origin).ok()?;
    if !world.camera().contains(px) || X_CT.translation.z < 0.2 {
        return None;
    }
    let dr = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * marker.rotation_noise_rad;
    let dt = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * marker.translation_noise_m;
    Some(Isometry3::from_parts(
        Translation3::from(X_CT.translation.vector + dt),
        X_CT.rotation * UnitQuaternion::from_scaled_axis(dr),
    ))
}

/// SplitMix64 and Box-Muller: reproducible observation noise from the world's seed.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let u1 = self.next_f64().max(1e-300);
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
    }
}
