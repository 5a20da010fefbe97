//! What a query answers: reachable with a margin and a clearance, or not
//! reachable with one reason, and the failure label the reason counts under.

use std::fmt;

use reachline_frames::{Frame, LookupError, Point};

use crate::arm::{ArmSolution, IkMiss};

/// Where in the pipeline a rejected result broke (the project's failure labels, DESIGN.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureLabel {
    /// The detection or its back-projected point is bad (NaN depth, a point at infinity).
    Perception,
    /// A transform was stale, missing or unknown, or the clock disagreed.
    State,
    /// The target is unreachable or its approach is blocked.
    Planning,
    /// The consumer missed its deadline.
    Control,
    /// Ground truth or a metric was missing.
    Evaluation,
}

impl FailureLabel {
    /// The label's snake_case name in logs and evidence records.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureLabel::Perception => "perception_error",
            FailureLabel::State => "state_error",
            FailureLabel::Planning => "planning_error",
            FailureLabel::Control => "control_error",
            FailureLabel::Evaluation => "evaluation_error",
        }
    }
}

impl fmt::Display for FailureLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The reason codes, without their details: for counting and for the CSV `reason` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ReasonCode {
    /// The input could not be checked.
    InvalidInput,
    /// The point is inside a keep-out zone.
    KeepOut,
    /// The point is inside an obstacle, or closer to one than the minimum clearance.
    InCollision,
    /// The point is outside the reach envelope.
    OutsideEnvelope,
    /// The gripper's approach to the point is blocked.
    ApproachBlocked,
    /// The arm has no joint solution with the tool on the approach.
    NoIkSolution,
    /// The arm would reach the point only beyond a joint's limits.
    JointLimit,
    /// At the solution two of the arm's links touch.
    SelfCollision,
    /// At the solution one of the arm's links touches an obstacle or enters a keep-out zone.
    ArmCollision,
}

impl ReasonCode {
    /// Every code, in the order the checks are made (the first that applies wins).
    pub const ALL: [ReasonCode; 9] = [
        ReasonCode::InvalidInput,
        ReasonCode::KeepOut,
        ReasonCode::InCollision,
        ReasonCode::OutsideEnvelope,
        ReasonCode::NoIkSolution,
        ReasonCode::JointLimit,
        ReasonCode::SelfCollision,
        ReasonCode::ArmCollision,
        ReasonCode::ApproachBlocked,
    ];

    /// The snake_case name: `invalid_input`, `keep_out`, `in_collision`, `outside_envelope`,
    /// `no_ik_solution`, `joint_limit`, `self_collision`, `arm_collision`, `approach_blocked`.
    pub fn as_str(self) -> &'static str {
        match self {
            ReasonCode::InvalidInput => "invalid_input",
            ReasonCode::KeepOut => "keep_out",
            ReasonCode::InCollision => "in_collision",
            ReasonCode::OutsideEnvelope => "outside_envelope",
            ReasonCode::ApproachBlocked => "approach_blocked",
            ReasonCode::NoIkSolution => "no_ik_solution",
            ReasonCode::JointLimit => "joint_limit",
            ReasonCode::SelfCollision => "self_collision",
            ReasonCode::ArmCollision => "arm_collision",
        }
    }

    /// Parses a snake_case name.
    pub fn parse(s: &str) -> Option<ReasonCode> {
        Self::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

impl fmt::Display for ReasonCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why an input could not be checked.
#[derive(Debug, Clone, PartialEq)]
pub enum InvalidInput {
    /// A coordinate was NaN or infinite (a perception error: bad depth upstream).
    NonFinitePoint,
    /// A surface normal was given but is non-finite or zero (a perception error).
    BadNormal,
    /// The capture time cannot be represented as a stamp (a state error).
    BadTime(f64),
    /// The point's frame could not be converted into the workspace frame (a state error).
    Frame(LookupError),
}

impl InvalidInput {
    /// The failure label this counts under.
    pub fn failure_label(&self) -> FailureLabel {
        match self {
            InvalidInput::NonFinitePoint | InvalidInput::BadNormal => FailureLabel::Perception,
            InvalidInput::BadTime(_) | InvalidInput::Frame(_) => FailureLabel::State,
        }
    }
}

impl fmt::Display for InvalidInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InvalidInput::NonFinitePoint => f.write_str("a coordinate is not finite"),
            InvalidInput::BadNormal => f.write_str("the surface normal is not finite or has zero length"),
            InvalidInput::BadTime(t) => write!(f, "capture time {t} s is not a representable time"),
            InvalidInput::Frame(e) => write!(f, "cannot convert into the workspace frame: {e}"),
        }
    }
}

/// What stopped the gripper on its way from the standoff point to the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Blocker<'w> {
    /// The gripper touches this obstacle.
    Obstacle(&'w str),
    /// The gripper enters this keep-out zone.
    KeepOut(&'w str),
    /// The standoff point itself is outside the reach envelope.
    StandoffOutsideEnvelope,
    /// The arm has no joint solution at the standoff point.
    StandoffUnreachable,
}

impl<'w> Blocker<'w> {
    /// The obstacle or zone name, if the blocker has one.
    pub fn name(&self) -> Option<&'w str> {
        match *self {
            Blocker::Obstacle(n) | Blocker::KeepOut(n) => Some(n),
            Blocker::StandoffOutsideEnvelope | Blocker::StandoffUnreachable => None,
        }
    }
}

/// Where a blocked approach is blocked.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproachHit<'w, F: Frame> {
    /// What blocks it.
    pub blocker: Blocker<'w>,
    /// How far the gripper travels from the standoff point before it touches, metres
    /// (0 when it already touches at the standoff point).
    pub travelled_m: f64,
    /// Where the tool centre point is at first contact (the standoff point when the envelope blocks).
    pub tcp: Point<F>,
    /// The first point of contact on the obstacle or zone (the standoff point when the envelope blocks).
    pub contact: Point<F>,
}

/// Why a point is not reachable.
#[derive(Debug, Clone, PartialEq)]
pub enum Reason<'w, F: Frame> {
    /// The input could not be checked.
    InvalidInput(InvalidInput),
    /// The point is inside (or on the boundary of) this keep-out zone.
    KeepOut {
        /// The zone.
        zone: &'w str,
    },
    /// The point is inside this obstacle or within the minimum clearance of it.
    InCollision {
        /// The obstacle.
        obstacle: &'w str,
    },
    /// The point is outside the reach envelope.
    OutsideEnvelope,
    /// The gripper cannot get from the standoff point to the target.
    ApproachBlocked(ApproachHit<'w, F>),
    /// The arm has no joint solution with the tool on the approach.
    NoIkSolution(IkMiss),
    /// The arm reaches the point only with `joint` beyond its limits.
    JointLimit {
        /// The joint furthest outside its limits in the unlimited solution.
        joint: &'w str,
        /// Its value there (radians or metres).
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// At the solution links `a` and `b` touch.
    SelfCollision {
        /// One link.
        a: &'w str,
        /// The other.
        b: &'w str,
    },
    /// At the solution `link` touches the obstacle or keep-out zone `with`.
    ArmCollision {
        /// The arm's link.
        link: &'w str,
        /// The obstacle or zone.
        with: &'w str,
    },
}

impl<F: Frame> Reason<'_, F> {
    /// The reason's code.
    pub fn code(&self) -> ReasonCode {
        match self {
            Reason::InvalidInput(_) => ReasonCode::InvalidInput,
            Reason::KeepOut { .. } => ReasonCode::KeepOut,
            Reason::InCollision { .. } => ReasonCode::InCollision,
            Reason::OutsideEnvelope => ReasonCode::OutsideEnvelope,
            Reason::ApproachBlocked(_) => ReasonCode::ApproachBlocked,
            Reason::NoIkSolution(_) => ReasonCode::NoIkSolution,
            Reason::JointLimit { .. } => ReasonCode::JointLimit,
            Reason::SelfCollision { .. } => ReasonCode::SelfCollision,
            Reason::ArmCollision { .. } => ReasonCode::ArmCollision,
        }
    }

    /// The failure label: a planning error, except bad input, which is a
    /// perception error (non-finite point or normal) or a state error (frames).
    pub fn failure_label(&self) -> FailureLabel {
        match self {
            Reason::InvalidInput(i) => i.failure_label(),
            _ => FailureLabel::Planning,
        }
    }
}

/// The nearest obstacle and the signed distance to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest<'w> {
    /// The obstacle's name.
    pub obstacle: &'w str,
    /// Distance to its surface, metres; negative inside it (the penetration depth).
    pub clearance_m: f64,
}

/// The answer for one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict<'w, F: Frame> {
    /// `None` when the point is reachable, otherwise the first reason that applies.
    pub reason: Option<Reason<'w, F>>,
    /// Signed distance inside the envelope, metres (negative outside; see
    /// [`envelope`](crate::envelope) for when it is exact). `None` for invalid input.
    pub margin_m: Option<f64>,
    /// The nearest obstacle; `None` for invalid input or a workspace without obstacles.
    pub nearest: Option<Nearest<'w>>,
    /// With an arm: the joint solution the verdict was checked at (also for a collision or a
    /// blocked approach), `None` when there is none or the workspace has no arm.
    pub arm: Option<ArmSolution>,
}

impl<'w, F: Frame> Verdict<'w, F> {
    /// A verdict for input that could not be checked.
    pub fn invalid(why: InvalidInput) -> Self {
        Verdict { reason: Some(Reason::InvalidInput(why)), margin_m: None, nearest: None, arm: None }
    }

    /// True when the point is a target the arm can reach.
    pub fn is_reachable(&self) -> bool {
        self.reason.is_none()
    }

    /// The reason's code, `None` when reachable.
    pub fn code(&self) -> Option<ReasonCode> {
        self.reason.as_ref().map(Reason::code)
    }

    /// The failure label, `None` when reachable.
    pub fn failure_label(&self) -> Option<FailureLabel> {
        self.reason.as_ref().map(Reason::failure_label)
    }

    /// Signed clearance to the nearest obstacle, metres.
    pub fn clearance_m(&self) -> Option<f64> {
        self.nearest.map(|n| n.clearance_m)
    }

    /// The obstacle or zone the verdict is about: the zone entered, the
    /// obstacle hit or blocking, and otherwise the nearest obstacle.
    pub fn obstacle(&self) -> Option<&'w str> {
        match &self.reason {
            Some(Reason::KeepOut { zone }) => Some(zone),
            Some(Reason::InCollision { obstacle }) => Some(obstacle),
            Some(Reason::ApproachBlocked(hit)) => hit.blocker.name(),
            Some(Reason::ArmCollision { with, .. }) => Some(with),
            Some(Reason::InvalidInput(_)) => None,
            Some(
                Reason::OutsideEnvelope
                | Reason::NoIkSolution(_)
                | Reason::JointLimit { .. }
                | Reason::SelfCollision { .. },
            )
            | None => self.nearest.map(|n| n.obstacle),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reachline_frames::Base;

    #[test]
    fn codes_are_snake_case_and_map_to_labels() {
        let names: Vec<_> = ReasonCode::ALL.iter().map(|c| c.as_str()).collect();
        assert_eq!(
            names,
            [
                "invalid_input",
                "keep_out",
                "in_collision",
                "outside_envelope",
                "no_ik_solution",
                "joint_limit",
                "self_collision",
                "arm_collision",
                "approach_blocked"
            ]
        );
        for c in ReasonCode::ALL {
            assert_eq!(ReasonCode::parse(c.as_str()), Some(c));
        }
        let r: Reason<'_, Base> = Reason::OutsideEnvelope;
        assert_eq!(r.failure_label(), FailureLabel::Planning);
        let bad: Reason<'_, Base> = Reason::InvalidInput(InvalidInput::NonFinitePoint);
        assert_eq!(bad.failure_label().as_str(), "perception_error");
        let stale: Reason<'_, Base> = Reason::InvalidInput(InvalidInput::Frame(LookupError::UnknownFrame("x".into())));
        assert_eq!(stale.failure_label().as_str(), "state_error");
    }
}
