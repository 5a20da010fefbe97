//! The reach stage: a verdict for every back-projected point against the arm's workspace.
//!
//! Points arrive in the body frame; the workspace is in the arm's base frame (`arm_base`), which
//! is bolted to the body (a static edge of the frame tree file). Every point becomes a
//! [`Target`] with its verdict, so publish can count each rejection by its failure label.
//!
//! Config (`config/stages/reach.toml`):
//!
//! ```toml
//! workspace = "../workspaces/mobile_manipulator.toml"
//! frames = "../workspaces/mobile_manipulator_frames.toml"   # must hold base_link -> arm_base
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3};
use reachline_frames::tree::FrameTree;
use reachline_frames::{Base, Point, Stamp};
use reachline_wire::service::{POINTS, VERDICTS};
use reachline_wire::{FrameName, PointStatus, Points, StageId, Target, Verdict};
use reachline_workspace::{ReasonCode, Workspace};
use serde::Deserialize;

use crate::metric::{Counter, Group};

use crate::Checks;
use crate::math::isometry;
use crate::ports::{Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Kind, Ports, StageError, Stats};

/// The reach stage's config.
pub struct Config {
    /// The workspace file.
    pub workspace_file: PathBuf,
    /// The workspace, in `arm_base`.
    pub workspace: Workspace<Base>,
    /// `X_AB`: maps body (`base_link`) coordinates into `arm_base`.
    pub X_AB: Isometry3<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    workspace: PathBuf,
    frames: PathBuf,
}

impl Config {
    /// Reads the config, the workspace and the frame tree, and looks up the static mount.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let workspace_file = dir.join(&doc.workspace);
        let workspace = reachline_workspace::file::load::<Base>(&workspace_file)?;
        let frames_file = dir.join(&doc.frames);
        let tree: FrameTree = reachline_frames::tree::file::load(&frames_file)?;
        let lookup = tree.lookup("arm_base", "base_link", Stamp::from_nanos(0)).map_err(|e| {
            reachline_config::ConfigError::value(
                path,
                "reach",
                "frames",
                format!("{}: no base_link -> arm_base transform: {e}", frames_file.display()),
            )
        })?;
        if lookup.chain.iter().any(|step| step.at.is_some()) {
            return Err(reachline_config::ConfigError::value(
                path,
                "reach",
                "frames",
                format!("{}: base_link -> arm_base must be static (the arm rides on the body)", frames_file.display()),
            )
            .into());
        }
        Ok(Config { workspace_file, workspace, X_AB: lookup.pose })
    }
}

/// The reach stage.
pub struct Reach {
    config: Config,
    world: FrameName,
}

/// Reach's ports.
pub struct Io {
    points_in: Input<Points>,
    verdicts_out: Output<Target>,
}

impl Checks for Reach {}

impl Stage for Reach {
    const KIND: Kind = Kind::Reach;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), StageError> {
        let io = Io { points_in: ports.input(&POINTS)?, verdicts_out: ports.output(&VERDICTS)? };
        Ok((Reach { config, world: FrameName::new("world")? }, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        vec![&io.points_in]
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        vec![&io.verdicts_out]
    }

    fn process(&mut self, io: &Io, cx: &Context<'_>, woke: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let (config, world, clock) = (&self.config, self.world, cx.clock);
        let Io { points_in, verdicts_out } = io;
        while let Some(sample) = points_in.receive()? {
            let _span = tracing::info_span!("reach", seq = sample.payload().header.seq).entered();
            let recv = clock.now_ns();
            let points = sample.payload();
            if let Err(e) = points.validate() {
                stats.label(Group::RejectedPoints, e.label());
                continue;
            }
            if points.header.frame.as_str() != Ok("base_link") {
                stats.label(Group::RejectedPoints, "not_in_base_link");
                continue;
            }
            let X_WB = isometry(&points.X_WB);
            for point in points.as_slice() {
                let mut target = Target {
                    header: points.header,
                    world_frame: world,
                    p_BT: [0.0; 3],
                    q_BT: [0.0, 0.0, 0.0, 1.0],
                    p_WT: [0.0; 3],
                    q_WT: [0.0, 0.0, 0.0, 1.0],
                    cov_p_BT: [0.0; 9],
                    margin_m: 0.0,
                    clearance_m: 0.0,
                    score: point.score,
                    class: point.class,
                    reserved: 0,
                    verdict: Verdict::InvalidInput.code(),
                    detection_index: point.detection_index,
                    extrinsic_version: points.extrinsic_version,
                    reserved2: 0,
                };
                target.verdict = match point.status() {
                    Ok(PointStatus::Ok) => {
                        let p_B = Point3::from(point.p);
                        let p_W = X_WB * p_B;
                        let p_A = config.X_AB * p_B;
                        target.p_BT = point.p;
                        target.p_WT = [p_W.x, p_W.y, p_W.z];
                        let q = X_WB.rotation.coords;
                        target.q_WT = [q.x, q.y, q.z, q.w];
                        target.cov_p_BT = point.covariance;
                        let verdict = config.workspace.query(&Point::new(p_A.x, p_A.y, p_A.z));
                        target.margin_m = verdict.margin_m.unwrap_or(0.0);
                        target.clearance_m = verdict.clearance_m().unwrap_or(1e9);
                        match verdict.code() {
                            None => Verdict::Reachable,
                            Some(ReasonCode::InvalidInput) => Verdict::InvalidInput,
                            Some(ReasonCode::KeepOut) => Verdict::KeepOut,
                            Some(ReasonCode::InCollision) => Verdict::InCollision,
                            Some(ReasonCode::OutsideEnvelope) => Verdict::OutsideEnvelope,
                            Some(ReasonCode::ApproachBlocked) => Verdict::ApproachBlocked,
                        }
                    }
                    Ok(PointStatus::UnresolvedTransform) => Verdict::UnresolvedTransform,
                    Ok(PointStatus::InvalidDepth) => Verdict::InvalidDepth,
                    _ => Verdict::InvalidInput,
                }
                .code();
                if target.verdict == Verdict::Reachable.code() && target.clearance_m < 0.0 {
                    target.verdict = Verdict::InCollision.code();
                }
                target.header.trail.push_woken_hop(StageId::REACH, woke, recv, clock.now_ns())?;
                verdicts_out.send_unnotified(target)?;
                stats.count(Counter::Verdicts, 1);
            }
            // One wake-up for the frame's verdicts: a notification after each would cost every
            // later verdict of the frame a system call.
            if points.count > 0 {
                verdicts_out.notify()?;
            }
        }
        Ok(Progress::Continue)
    }
}
