//! The target stage: finds a calibration target (an AprilGrid) in the RGB frames and publishes
//! its points, each with its id on the target and its sub-pixel corner, for refine to solve the
//! hand-eye calibration from (`reachline-handeye`'s reprojection solve).
//!
//! Detection runs through the AprilTag 3 C library (`reachline-apriltag`, the `apriltag`
//! feature), in place on a grey copy of the loaned frame. It looks at every `every`-th frame
//! (by frame number; the next frame when that one was superseded): a calibration wants poses
//! that differ, not 30 of nearly the same pose a second, and detection takes milliseconds. A frame looked at always gets a message, with no
//! points when the target was not seen.
//!
//! Config (`config/stages/target.toml`):
//!
//! ```toml
//! target = "../targets/aprilgrid_6x6_80mm.yaml"   # Kalibr's target YAML (aprilgrid)
//! target_frame = "calibration_target"               # its frame name on the wire
//! every = 10                                        # look at frames 0, 10, 20, ...
//! quad_decimate = 2.0                               # search quads at half size (corners are refined at full size)
//! min_decision_margin = 25.0                        # weaker tags are not used
//! ```

use std::path::Path;

use reachline_config::ConfigError;
use reachline_handeye::{Board, Layout};
use reachline_wire::FrameName;
use serde::Deserialize;

use crate::ports::Wake;
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checks, Kind, Ports, StageError, Stats};

/// The target stage's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The target.
    pub board: Board,
    /// Its frame name.
    pub target_frame: FrameName,
    /// Every how many frames one is looked at.
    pub every: u64,
    /// The detector's quad decimation.
    pub quad_decimate: f32,
    /// Tags with a lower decision margin are left out.
    pub min_decision_margin: f32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    target: std::path::PathBuf,
    target_frame: Option<String>,
    every: Option<u64>,
    quad_decimate: Option<f32>,
    min_decision_margin: Option<f32>,
}

impl Config {
    /// Reads and checks the config and the target file it names.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "target", key, m));
        let file = path.parent().unwrap_or(Path::new(".")).join(&doc.target);
        let board = Board::load(&file).map_err(|e| bad("target", e.to_string()))?;
        if !matches!(board.layout(), Layout::AprilGrid { .. }) {
            return Err(bad("target", format!("{}: the target stage finds AprilGrids only", board.describe())));
        }
        let target_frame = FrameName::new(doc.target_frame.as_deref().unwrap_or("calibration_target"))
            .map_err(|e| bad("target_frame", e.to_string()))?;
        let every = doc.every.unwrap_or(10);
        if every == 0 {
            return Err(bad("every", "0: expected at least 1".into()));
        }
        let quad_decimate = doc.quad_decimate.unwrap_or(2.0);
        if !(1.0..=8.0).contains(&quad_decimate) {
            return Err(bad("quad_decimate", format!("{quad_decimate}: expected 1 to 8")));
        }
        let min_decision_margin = doc.min_decision_margin.unwrap_or(25.0);
        if !(min_decision_margin.is_finite() && min_decision_margin >= 0.0) {
            return Err(bad("min_decision_margin", format!("{min_decision_margin}: expected 0 or more")));
        }
        if !cfg!(feature = "apriltag") {
            return Err(StageError::NotBuilt { kind: Kind::Target.as_str(), feature: "apriltag" });
        }
        Ok(Config { board, target_frame, every, quad_decimate, min_decision_margin })
    }
}

#[cfg(feature = "apriltag")]
pub use running::{Io, Target};

#[cfg(not(feature = "apriltag"))]
pub use unbuilt::{Io, Target};

#[cfg(feature = "apriltag")]
mod running {
    use reachline_apriltag::detector::{Detector, DetectorOptions};
    use reachline_apriltag::{Family, Gray, luma};
    use reachline_wire::service::{FRAMES, TARGET_POINTS};
    use reachline_wire::{Encoding, ImagePoint, StageId, TargetPoints};

    use super::*;
    use crate::metric::{Counter, Group, Measure};
    use crate::ports::{ImageInput, Output};

    /// The target stage.
    pub struct Target {
        config: Config,
        detector: Detector,
        grey: Vec<u8>,
        tags: Vec<(u32, [[f64; 2]; 4])>,
        next_due: u64,
    }

    /// Target's ports.
    pub struct Io {
        frames_in: ImageInput,
        points_out: Output<TargetPoints>,
    }

    impl Checks for Target {}

    impl Stage for Target {
        const KIND: Kind = Kind::Target;
        type Config = Config;
        type Io = Io;
        type Error = StageError;

        fn load(path: &Path) -> Result<Config, StageError> {
            Config::load(path)
        }

        fn open(config: Config, ports: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), StageError> {
            let options = DetectorOptions { quad_decimate: config.quad_decimate, ..DetectorOptions::default() };
            let detector = Detector::new(Family::Tag36h11, options)?;
            let io = Io { frames_in: ports.input(&FRAMES)?, points_out: ports.output(&TARGET_POINTS)? };
            Ok((Target { config, detector, grey: vec![], tags: vec![], next_due: 0 }, io))
        }

        fn inputs(io: &Io) -> Vec<&dyn Wake> {
            vec![&io.frames_in]
        }

        fn outputs(io: &Io) -> Vec<&dyn Ending> {
            vec![&io.points_out]
        }

        fn process(&mut self, io: &Io, cx: &Context<'_>, woke: i64, stats: &mut Stats) -> Result<Progress, StageError> {
            let clock = cx.clock;
            while let Some(sample) = io.frames_in.receive_newest()? {
                let image = sample.user_header();
                if let Err(e) = image.validate(sample.payload().len()) {
                    stats.label(Group::RejectedFrames, e.label());
                    continue;
                }
                if image.encoding() != Ok(Encoding::Rgb8) {
                    stats.label(Group::RejectedFrames, "not_rgb8");
                    continue;
                }
                stats.count(Counter::Frames, 1);
                // Frames 0, every, 2 every, ...; when one of them was superseded (the stage was
                // busy), the first frame after it.
                if image.header.seq < self.next_due {
                    continue;
                }
                self.next_due = (image.header.seq / self.config.every + 1) * self.config.every;
                let _span = tracing::info_span!("target", seq = image.header.seq).entered();
                let recv = clock.now_ns();
                let (w, h, stride) = (image.width, image.height, image.stride_bytes as usize);
                self.grey.clear();
                for row in sample.payload().chunks(stride).take(h as usize) {
                    self.grey.extend(row[..3 * w as usize].chunks_exact(3).map(luma));
                }
                let gray = Gray::new(w, h, w, &self.grey)?;
                let found = self.detector.detect(&gray);
                self.tags.clear();
                for d in &found {
                    if d.decision_margin >= self.config.min_decision_margin {
                        self.tags.push((d.id, d.corners));
                    } else {
                        stats.label(Group::RejectedTargetPoints, "weak_tag");
                    }
                }
                let (corners, unknown) = self.config.board.corners_of_tags(&self.tags);
                for _ in &unknown {
                    stats.label(Group::RejectedTargetPoints, "tag_not_on_target");
                }
                let mut out = TargetPoints::new(image.header, self.config.target_frame);
                for c in corners.iter().take(TargetPoints::CAPACITY) {
                    out.push(ImagePoint { u: c.px.u, v: c.px.v, point: c.point, reserved: 0 })?;
                }
                stats.count(Counter::TargetPoints, u64::from(out.count));
                stats.count(Counter::TargetSeen, u64::from(out.count > 0));
                let now = clock.now_ns();
                stats.sample(Measure::DetectTargetMs, (now - recv) as f64 * 1e-6);
                out.header.trail.push_woken_hop(StageId::TARGET, woke, recv, now)?;
                io.points_out.send(out)?;
            }
            Ok(Progress::Continue)
        }
    }
}

/// A build without AprilTag: the kind is known (a pipeline naming it is validated), its config
/// is refused when loaded.
#[cfg(not(feature = "apriltag"))]
mod unbuilt {
    use super::*;

    /// The target stage (not in this build).
    pub struct Target;
    /// Its ports (none in this build).
    pub struct Io;

    impl Checks for Target {}

    impl Stage for Target {
        const KIND: Kind = Kind::Target;
        type Config = Config;
        type Io = Io;
        type Error = StageError;

        fn load(path: &Path) -> Result<Config, StageError> {
            Config::load(path)
        }

        fn open(_: Config, _: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Target, Io), StageError> {
            Err(StageError::NotBuilt { kind: Kind::Target.as_str(), feature: "apriltag" })
        }

        fn inputs(_: &Io) -> Vec<&dyn Wake> {
            Vec::new()
        }

        fn outputs(_: &Io) -> Vec<&dyn Ending> {
            Vec::new()
        }

        fn process(&mut self, _: &Io, _: &Context<'_>, _: i64, _: &mut Stats) -> Result<Progress, StageError> {
            Ok(Progress::Continue)
        }
    }
}
