//! The workspace and its query: one code path for a single point, a batch, a
//! point cloud or a plotting grid.

use std::fmt;
use std::marker::PhantomData;

use nalgebra::{Point3, Unit, Vector3};
use reachline_frames::{Base, Frame, FrameTree, Point, Stamp, Vector};

use reachline_arm::Joints;

use crate::approach::{Approach, ApproachRule};
use crate::arm::{Arm, ArmCheck, DecidedBy, IkMiss};
use crate::convert;
use crate::envelope::Envelope;
use crate::keep_out::{self, KeepOut};
use crate::obstacle::{self, Obstacle};
use crate::verdict::{ApproachHit, InvalidInput, Nearest, Reason, Verdict};

/// A robot workspace expressed in frame `F` (the arm's base by default):
/// reach envelope, obstacles, keep-out zones and the gripper's approach.
///
/// Build one with [`file::load`](crate::file::load). Queries take `&self`,
/// can run on many threads, and without an arm allocate nothing on the reachable path (an arm's
/// checks use a few small buffers).
pub struct Workspace<F: Frame = Base> {
    pub(crate) envelope: Envelope,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) zones: Vec<KeepOut>,
    pub(crate) approach: Option<Approach>,
    pub(crate) min_clearance_m: f64,
    /// The arm from its URDF, when the file has `[arm]`.
    pub(crate) arm: Option<Arm>,
    /// The envelope is the arm's sampled reach ball (the file has `[arm]` and no `[envelope]`):
    /// outside it the verdict is `no_ik_solution`, not `outside_envelope`.
    pub(crate) envelope_from_arm: bool,
    pub(crate) frame: PhantomData<F>,
}

impl<F: Frame> fmt::Debug for Workspace<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Workspace")
            .field("frame", &F::NAME)
            .field("envelope_parts", &self.envelope.parts.iter().map(|p| &p.name).collect::<Vec<_>>())
            .field("obstacles", &self.obstacle_names().collect::<Vec<_>>())
            .field("keep_out", &self.keep_out_names().collect::<Vec<_>>())
            .field("approach", &self.approach.as_ref().map(|a| a.rule))
            .field("min_clearance_m", &self.min_clearance_m)
            .field("arm", &self.arm.as_ref().map(Arm::robot_name))
            .finish()
    }
}

impl<F: Frame> Workspace<F> {
    /// The frame every coordinate is in.
    pub fn frame_name(&self) -> &'static str {
        F::NAME
    }

    /// The envelope parts' names, in file order.
    pub fn envelope_part_names(&self) -> impl Iterator<Item = &str> {
        self.envelope.parts.iter().map(|p| p.name.as_str())
    }

    /// The obstacles' names, in file order.
    pub fn obstacle_names(&self) -> impl Iterator<Item = &str> {
        self.obstacles.iter().map(|o| o.name.as_str())
    }

    /// The keep-out zones' names, in file order.
    pub fn keep_out_names(&self) -> impl Iterator<Item = &str> {
        self.zones.iter().map(|z| z.name.as_str())
    }

    /// Targets closer than this to an obstacle count as in collision, metres.
    pub fn min_clearance_m(&self) -> f64 {
        self.min_clearance_m
    }

    /// The arm the verdicts come from, when the file describes one with `[arm]`.
    pub fn arm(&self) -> Option<&Arm> {
        self.arm.as_ref()
    }

    /// How targets are approached, if the workspace has a gripper.
    pub fn approach_rule(&self) -> Option<ApproachRule> {
        self.approach.as_ref().map(|a| a.rule)
    }

    /// The envelope margin of `p`: signed distance to the envelope boundary, positive inside.
    pub fn margin_m(&self, p: &Point<F>) -> f64 {
        let c = p.coords();
        self.envelope.margin(&c, convert::point(&c))
    }

    /// Whether `p` lies in a box that holds the whole reach envelope (the envelope's bounds,
    /// grown by `slack_m`): a check of a few comparisons, for a gate that re-checks a target it
    /// did not place. Inside the box does not mean inside the envelope.
    pub fn within_envelope_bounds(&self, p: &Point<F>, slack_m: f64) -> bool {
        let (lo, hi) = self.envelope.bounds();
        let c = p.coords();
        (0..3).all(|i| c[i] >= lo[i] - slack_m && c[i] <= hi[i] + slack_m)
    }

    /// The nearest obstacle and the signed clearance to it (negative inside).
    pub fn nearest_obstacle(&self, p: &Point<F>) -> Option<Nearest<'_>> {
        obstacle::nearest(&self.obstacles, convert::point(&p.coords()))
    }

    /// The signed distance from `p` to the nearest keep-out zone, metres (negative inside one);
    /// `None` for a workspace without zones.
    pub fn keep_out_distance_m(&self, p: &Point<F>) -> Option<f64> {
        let q = convert::point(&p.coords());
        self.zones.iter().map(|z| z.solid.signed_distance(q)).reduce(f64::min)
    }

    /// The keep-out zone containing `p`, if any (its boundary counts as inside).
    pub fn keep_out_zone(&self, p: &Point<F>) -> Option<&str> {
        keep_out::zone_containing(&self.zones, convert::point(&p.coords()))
    }

    /// The verdict for a target point approached along the configured direction.
    pub fn query(&self, p: &Point<F>) -> Verdict<'_, F> {
        self.query_with_normal(p, None)
    }

    /// The verdict for a target point with an optional surface normal
    /// (pointing out of the surface, towards where the gripper comes from;
    /// any non-zero length).
    ///
    /// The checks run in this order and the first that fails is the reason:
    /// `invalid_input` (non-finite point or normal), `keep_out` (no target
    /// may enter a zone, whatever else holds), `in_collision` (inside an
    /// obstacle or within `min_clearance_m` of one, surface included),
    /// `outside_envelope` (negative margin; the boundary itself is inside),
    /// then with an arm `no_ik_solution`, `joint_limit`, `self_collision`,
    /// `arm_collision` ([`crate::arm`]), and last
    /// `approach_blocked`. Margin and clearance are reported whatever the
    /// reason (except for invalid input); the sweep runs only for a point
    /// that passed every other check.
    pub fn query_with_normal(&self, p: &Point<F>, n: Option<&Vector<F>>) -> Verdict<'_, F> {
        if !p.is_finite() {
            return Verdict::invalid(InvalidInput::NonFinitePoint);
        }
        let normal = match n {
            None => None,
            Some(n) => match Unit::try_new(n.coords(), 1e-12) {
                Some(u) if u.iter().all(|c| c.is_finite()) => Some(u),
                _ => return Verdict::invalid(InvalidInput::BadNormal),
            },
        };
        let c = p.coords();
        let q = convert::point(&c);
        let nearest = obstacle::nearest(&self.obstacles, q);
        let margin = self.envelope.margin(&c, q);
        let verdict = |reason| Verdict { reason, margin_m: Some(margin), nearest, arm: None };
        if let Some(zone) = keep_out::zone_containing(&self.zones, q) {
            return verdict(Some(Reason::KeepOut { zone }));
        }
        if let Some(n) = nearest
            && n.clearance_m <= self.min_clearance_m
        {
            return verdict(Some(Reason::InCollision { obstacle: n.obstacle }));
        }
        if margin < 0.0 {
            if self.envelope_from_arm {
                let dof = self.arm.as_ref().map_or(0, |a| a.chain.dof());
                let miss = IkMiss::undecided(DecidedBy::BeyondReach, dof);
                return verdict(Some(Reason::NoIkSolution(miss)));
            }
            return verdict(Some(Reason::OutsideEnvelope));
        }
        let Some(arm) = &self.arm else {
            return verdict(self.approach_check(&c, normal.as_ref(), None).map(Reason::ApproachBlocked));
        };
        let approach = self.approach.as_ref().expect("a workspace with an arm has an approach (file.rs)");
        let d = approach.direction(normal.as_ref());
        let (reason, solution) = match arm.check(&c, &d, &self.obstacles, &self.zones) {
            ArmCheck::Miss(miss) => (Some(Reason::NoIkSolution(miss)), None),
            ArmCheck::JointLimit { joint, value, lower, upper, solution } => {
                (Some(Reason::JointLimit { joint, value, lower, upper }), Some(solution))
            }
            ArmCheck::SelfCollision { a, b, solution } => (Some(Reason::SelfCollision { a, b }), Some(solution)),
            ArmCheck::Collision { link, with, solution } => (Some(Reason::ArmCollision { link, with }), Some(solution)),
            ArmCheck::Clear(solution) => (
                self.approach_check(&c, normal.as_ref(), Some(&solution.q)).map(Reason::ApproachBlocked),
                Some(solution),
            ),
        };
        Verdict { reason, margin_m: Some(margin), nearest, arm: solution }
    }

    /// The gripper's sweep, and with an arm (`at_target`: its solution at the target) the arm at
    /// the standoff point.
    fn approach_check(
        &self,
        p: &Point3<f64>,
        n: Option<&Unit<Vector3<f64>>>,
        at_target: Option<&Joints>,
    ) -> Option<ApproachHit<'_, F>> {
        let approach = self.approach.as_ref()?;
        let d = approach.direction(n);
        let standoff = approach.standoff(p, &d);
        if let (Some(arm), Some(q)) = (&self.arm, at_target)
            && let Err(blocker) = arm.check_standoff(&standoff, &d, q, &self.obstacles, &self.zones)
        {
            let at = Point::from_nalgebra(standoff);
            let blocker = match blocker {
                None => crate::verdict::Blocker::StandoffUnreachable,
                Some(name) if self.zones.iter().any(|z| z.name == name) => crate::verdict::Blocker::KeepOut(name),
                Some(name) => crate::verdict::Blocker::Obstacle(name),
            };
            return Some(ApproachHit { blocker, travelled_m: 0.0, tcp: at, contact: at });
        }
        if self.envelope.margin(&standoff, convert::point(&standoff)) < 0.0 {
            let at = Point::from_nalgebra(standoff);
            return Some(ApproachHit {
                blocker: crate::verdict::Blocker::StandoffOutsideEnvelope,
                travelled_m: 0.0,
                tcp: at,
                contact: at,
            });
        }
        let hit = approach.sweep(p, &d, &self.obstacles, &self.zones)?;
        Some(ApproachHit {
            blocker: hit.blocker,
            travelled_m: hit.travelled_m,
            tcp: Point::from_nalgebra(hit.tcp),
            contact: Point::from_nalgebra(hit.contact),
        })
    }

    /// Verdicts for many points, in order (the same checks as [`query`](Self::query)).
    pub fn query_batch<'w>(&'w self, points: &[Point<F>]) -> Vec<Verdict<'w, F>> {
        points.iter().map(|p| self.query(p)).collect()
    }

    /// Moves a point (and optional normal) from frame `source` of `tree`
    /// into the workspace frame with `X_F_source` looked up at `t`.
    pub fn locate(
        &self,
        tree: &FrameTree,
        source: &str,
        t: Stamp,
        p_S: Point3<f64>,
        n_S: Option<Vector3<f64>>,
    ) -> Result<(Point<F>, Option<Vector<F>>), InvalidInput> {
        if !p_S.iter().all(|c| c.is_finite()) {
            return Err(InvalidInput::NonFinitePoint);
        }
        let X_FS = tree.lookup(F::NAME, source, t).map_err(InvalidInput::Frame)?.pose;
        Ok((Point::from_nalgebra(X_FS * p_S), n_S.map(|n| Vector::from_nalgebra(X_FS.rotation * n))))
    }

    /// The verdict for a point (and optional normal) expressed in frame
    /// `source` of `tree`, converted with `X_F_source` looked up at `t`
    /// ([`locate`](Self::locate)). An unknown frame or a transform
    /// unavailable at `t` is `invalid_input` (a state error).
    pub fn query_from(
        &self,
        tree: &FrameTree,
        source: &str,
        t: Stamp,
        p_S: Point3<f64>,
        n_S: Option<Vector3<f64>>,
    ) -> Verdict<'_, F> {
        match self.locate(tree, source, t, p_S, n_S) {
            Ok((p, n)) => self.query_with_normal(&p, n.as_ref()),
            Err(why) => Verdict::invalid(why),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_workspace_can_be_shared_between_threads() {
        fn shared<T: Send + Sync>() {}
        shared::<Workspace<Base>>();
    }
}
