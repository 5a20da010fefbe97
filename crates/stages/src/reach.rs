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
//! uncertainty_k = 3.0   # reachable only with k sigma to spare (default 3; 0: off)
//! ```
//!
//! **Uncertainty.** A point's position is known to its covariance (pixel and depth noise,
//! from backproject). With `uncertainty_k = k`, a point the workspace calls reachable is
//! `uncertain` instead unless, with `sigma` the standard deviation along its worst direction
//! (the covariance's largest eigenvalue, in the arm's frame), its envelope margin, its
//! clearance beyond the workspace's minimum and its distance to every keep-out zone all exceed
//! `k sigma`. The covariance holds the extrinsic's uncertainty when refine estimated it
//! (backproject adds it); the robot's pose carries none on the wire. Every placed target carries
//! `sigma_m` and its covariance in the body and world frames (`cov_p_BT`, `cov_p_WT`).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, SymmetricEigen};
use reachline_frames::tree::FrameTree;
use reachline_frames::{Base, Point, Stamp};
use reachline_wire::service::{POINTS, VERDICTS};
use reachline_wire::{FrameName, PointStatus, Points, StageId, Target, Verdict};
use reachline_workspace::{ReasonCode, Workspace};
use serde::Deserialize;

use crate::metric::{Counter, Group};

use crate::math::isometry;
use crate::ports::{Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checked, Checks, StageSpec};
use crate::{Kind, Ports, StageError, Stats};

/// The reach stage's config.
pub struct Config {
    /// The workspace file.
    pub workspace_file: PathBuf,
    /// The workspace, in `arm_base`.
    pub workspace: Workspace<Base>,
    /// `X_AB`: maps body (`base_link`) coordinates into `arm_base`.
    pub X_AB: Isometry3<f64>,
    /// A reachable point needs this many standard deviations to spare (0: the check is off).
    pub uncertainty_k: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    workspace: PathBuf,
    frames: PathBuf,
    uncertainty_k: Option<f64>,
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
        let uncertainty_k = doc.uncertainty_k.unwrap_or(DEFAULT_UNCERTAINTY_K);
        if !(uncertainty_k.is_finite() && (0.0..=10.0).contains(&uncertainty_k)) {
            let m = format!("{uncertainty_k}: expected 0 (off) to 10 standard deviations");
            return Err(reachline_config::ConfigError::value(path, "reach", "uncertainty_k", m).into());
        }
        Ok(Config { workspace_file, workspace, X_AB: lookup.pose, uncertainty_k })
    }
}

/// The default `uncertainty_k`: three standard deviations, so about one reachable verdict in
/// 700 of a Gaussian position error would lie beyond a limit along the worst direction.
pub const DEFAULT_UNCERTAINTY_K: f64 = 3.0;

/// What reach says about one point in the body frame with its covariance: the verdict, the
/// envelope margin, the obstacle clearance and the standard deviation along the covariance's
/// worst direction (m).
pub fn decide(config: &Config, p_B: [f64; 3], cov_B: &[f64; 9]) -> (Verdict, f64, f64, f64) {
    let p_A = config.X_AB * Point3::from(p_B);
    let verdict = config.workspace.query(&Point::new(p_A.x, p_A.y, p_A.z));
    let margin = verdict.margin_m.unwrap_or(0.0);
    let clearance = verdict.clearance_m().unwrap_or(1e9);
    let mut v = match verdict.code() {
        None => Verdict::Reachable,
        Some(ReasonCode::InvalidInput) => Verdict::InvalidInput,
        Some(ReasonCode::KeepOut) => Verdict::KeepOut,
        Some(ReasonCode::InCollision) => Verdict::InCollision,
        Some(ReasonCode::OutsideEnvelope) => Verdict::OutsideEnvelope,
        Some(ReasonCode::ApproachBlocked) => Verdict::ApproachBlocked,
        Some(ReasonCode::NoIkSolution) => Verdict::NoIkSolution,
        Some(ReasonCode::JointLimit) => Verdict::JointLimit,
        Some(ReasonCode::SelfCollision) => Verdict::SelfCollision,
        Some(ReasonCode::ArmCollision) => Verdict::ArmCollision,
    };
    if v == Verdict::Reachable && clearance < 0.0 {
        v = Verdict::InCollision;
    }
    // The largest eigenvalue: the same in every frame (the arm's is the body's, rotated).
    let worst = SymmetricEigen::new(Matrix3::from_row_slice(cov_B)).eigenvalues.max().max(0.0).sqrt();
    let k = config.uncertainty_k;
    if v == Verdict::Reachable && k > 0.0 {
        let spare = clearance - config.workspace.min_clearance_m();
        let zone = config.workspace.keep_out_distance_m(&Point::new(p_A.x, p_A.y, p_A.z)).unwrap_or(f64::INFINITY);
        if margin <= k * worst || spare <= k * worst || zone <= k * worst {
            v = Verdict::Uncertain;
        }
    }
    (v, margin, clearance, worst)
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

impl Checks for Reach {
    /// The workspace file, for publish's re-check.
    fn check(config: &Config, _: &StageSpec) -> Result<Checked, StageError> {
        Ok(Checked { workspace: Some(config.workspace_file.clone()), ..Checked::default() })
    }
}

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
                    cov_p_WT: [0.0; 9],
                    sigma_m: 0.0,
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
                        let p_W = X_WB * Point3::from(point.p);
                        target.p_BT = point.p;
                        target.p_WT = [p_W.x, p_W.y, p_W.z];
                        let q = X_WB.rotation.coords;
                        target.q_WT = [q.x, q.y, q.z, q.w];
                        target.cov_p_BT = point.covariance;
                        let R_WB = X_WB.rotation.to_rotation_matrix();
                        let cov_W =
                            R_WB.matrix() * Matrix3::from_row_slice(&point.covariance) * R_WB.matrix().transpose();
                        // Row-major, as cov_p_BT (nalgebra stores columns; the matrix is symmetric).
                        target.cov_p_WT.copy_from_slice(cov_W.transpose().as_slice());
                        let (verdict, margin, clearance, sigma) = decide(config, point.p, &point.covariance);
                        target.margin_m = margin;
                        target.clearance_m = clearance;
                        target.sigma_m = sigma;
                        verdict
                    }
                    Ok(PointStatus::UnresolvedTransform) => Verdict::UnresolvedTransform,
                    Ok(PointStatus::InvalidDepth) => Verdict::InvalidDepth,
                    _ => Verdict::InvalidInput,
                }
                .code();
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

#[cfg(test)]
mod tests {
    use nalgebra::{Rotation3, Vector3};
    use proptest::prelude::*;

    use super::*;

    fn shipped() -> Config {
        Config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/stages/reach.toml")).unwrap()
    }

    /// A covariance with standard deviations `s` along the axes of `R`, row-major.
    fn covariance(R: &Rotation3<f64>, s: [f64; 3]) -> [f64; 9] {
        let c = R.matrix() * Matrix3::from_diagonal(&Vector3::from(s.map(|s| s * s))) * R.matrix().transpose();
        let mut out = [0.0; 9];
        for (i, v) in out.iter_mut().enumerate() {
            *v = c[(i / 3, i % 3)];
        }
        out
    }

    #[test]
    fn a_point_deep_inside_is_reachable_and_uncertain_once_its_sigma_is_large() {
        let config = shipped();
        let p = [0.92, -0.36, 0.15]; // a reachable target of the default run
        let tight = covariance(&Rotation3::identity(), [0.002; 3]);
        assert_eq!(decide(&config, p, &tight).0, Verdict::Reachable);
        let loose = covariance(&Rotation3::identity(), [0.002, 0.002, 0.05]);
        assert_eq!(decide(&config, p, &loose).0, Verdict::Uncertain, "3 x 5 cm is more than its margin");
        let off = Config { uncertainty_k: 0.0, ..shipped() };
        assert_eq!(decide(&off, p, &loose).0, Verdict::Reachable, "k = 0 turns the check off");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// No reachable verdict lies within k sigma of a limit along its worst direction: every
        /// point up to k sigma from it that way (in the arm's frame) is inside the envelope, clear
        /// of every obstacle by the minimum clearance and outside every keep-out zone.
        #[test]
        fn a_reachable_point_clears_every_limit_by_k_sigma_along_its_worst_direction(
            x in 0.0..1.4f64, y in -1.0..1.0f64, z in 0.0..1.4f64,
            s in [0.0005..0.06f64, 0.0005..0.06f64, 0.0005..0.06f64],
            (roll, pitch, yaw) in (-3.2..3.2f64, -1.6..1.6f64, -3.2..3.2f64),
        ) {
            let config = shipped();
            let cov = covariance(&Rotation3::from_euler_angles(roll, pitch, yaw), s);
            let (verdict, _, _, _) = decide(&config, [x, y, z], &cov);
            // 400 reachable cases, whatever share of the box is out of reach (proptest fails if
            // it cannot find them within its limit of rejected cases).
            prop_assume!(verdict == Verdict::Reachable);
            let R = config.X_AB.rotation.to_rotation_matrix();
            let eigen = SymmetricEigen::new(R.matrix() * Matrix3::from_row_slice(&cov) * R.matrix().transpose());
            let worst = eigen.eigenvalues.imax();
            let (sigma, axis) = (eigen.eigenvalues[worst].sqrt(), eigen.eigenvectors.column(worst).into_owned());
            let p_A = config.X_AB * Point3::new(x, y, z);
            for t in [-1.0, -0.5, 0.5, 1.0] {
                let q = p_A + axis * (t * config.uncertainty_k * sigma);
                let v = config.workspace.query(&Point::new(q.x, q.y, q.z));
                let limit = matches!(v.code(), Some(ReasonCode::KeepOut | ReasonCode::InCollision | ReasonCode::OutsideEnvelope));
                prop_assert!(!limit, "{t} k sigma from a reachable point: {:?}", v.code());
            }
        }
    }
}
