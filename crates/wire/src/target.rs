//! `Target`: a verdict on one detection, and (when reachable) the pose a controller acts on.

use iceoryx2::prelude::ZeroCopySend;

use crate::covariance::validate_covariance;
use crate::error::finite;
use crate::pose::unit_quaternion;
use crate::{Detections, FrameName, Header, WireError};

/// What the reachability check and the publish gate said about a target ([`Target::verdict`]).
///
/// Codes 2 to 6 are `reachline-workspace`'s reason codes in its check order; 7 to 10 are the
/// pipeline's own gates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Verdict {
    /// Reachable: the only verdict the publish stage sends to controllers.
    Reachable = 1,
    /// The input could not be checked (non-finite point, bad normal or time).
    InvalidInput = 2,
    /// Inside a keep-out zone.
    KeepOut = 3,
    /// Inside an obstacle or closer to one than the minimum clearance.
    InCollision = 4,
    /// Outside the reach envelope.
    OutsideEnvelope = 5,
    /// The gripper's approach is blocked.
    ApproachBlocked = 6,
    /// The detection had no valid depth.
    InvalidDepth = 7,
    /// The transform to base or world was missing or stale at capture time.
    UnresolvedTransform = 8,
    /// Older than the latency budget when it reached the publish gate.
    Stale = 9,
    /// Inside the envelope and clear, but not by `k` standard deviations of its position along
    /// the worst direction (reach's `uncertainty_k`).
    Uncertain = 10,
    /// The arm has no joint solution with the tool on the approach.
    NoIkSolution = 11,
    /// The arm reaches the point only beyond a joint's limits.
    JointLimit = 12,
    /// At the arm's solution two of its links touch.
    SelfCollision = 13,
    /// At the arm's solution one of its links touches an obstacle or a keep-out zone.
    ArmCollision = 14,
}

impl Verdict {
    /// Every verdict, in code order.
    pub const ALL: [Verdict; 14] = [
        Verdict::Reachable,
        Verdict::InvalidInput,
        Verdict::KeepOut,
        Verdict::InCollision,
        Verdict::OutsideEnvelope,
        Verdict::ApproachBlocked,
        Verdict::InvalidDepth,
        Verdict::UnresolvedTransform,
        Verdict::Stale,
        Verdict::Uncertain,
        Verdict::NoIkSolution,
        Verdict::JointLimit,
        Verdict::SelfCollision,
        Verdict::ArmCollision,
    ];

    /// The code stored in [`Target::verdict`].
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The verdict for a code; `None` for an unknown one (0 is never a code).
    pub fn from_code(code: u32) -> Option<Verdict> {
        Self::ALL.into_iter().find(|v| v.code() == code)
    }

    /// What the verdict means, in a sentence (the failure labels of a run's evidence record).
    pub fn meaning(self) -> &'static str {
        match self {
            Verdict::Reachable => "reachable and fresh: published to the controllers",
            Verdict::InvalidInput => "the point could not be checked (non-finite point, bad normal or time)",
            Verdict::KeepOut => "inside a keep-out zone of the workspace",
            Verdict::InCollision => "inside an obstacle or closer to one than the minimum clearance",
            Verdict::OutsideEnvelope => "outside the arm's reach envelope",
            Verdict::ApproachBlocked => "the gripper's approach path is blocked",
            Verdict::InvalidDepth => "the detection's pixel had no valid depth",
            Verdict::UnresolvedTransform => "the transform to base or world was missing or stale at capture time",
            Verdict::Stale => "older than the latency budget when it reached the publish gate",
            Verdict::Uncertain => {
                "within k standard deviations of its position of the envelope, an obstacle or a keep-out zone"
            }
            Verdict::NoIkSolution => "the arm has no joint solution with the tool on the approach",
            Verdict::JointLimit => "the arm would reach it only beyond a joint's limits",
            Verdict::SelfCollision => "at the arm's solution two of its links touch",
            Verdict::ArmCollision => "at the arm's solution a link touches an obstacle or a keep-out zone",
        }
    }

    /// The snake_case name (`reachable`, `outside_envelope`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Reachable => "reachable",
            Verdict::InvalidInput => "invalid_input",
            Verdict::KeepOut => "keep_out",
            Verdict::InCollision => "in_collision",
            Verdict::OutsideEnvelope => "outside_envelope",
            Verdict::ApproachBlocked => "approach_blocked",
            Verdict::InvalidDepth => "invalid_depth",
            Verdict::UnresolvedTransform => "unresolved_transform",
            Verdict::Stale => "stale",
            Verdict::Uncertain => "uncertain",
            Verdict::NoIkSolution => "no_ik_solution",
            Verdict::JointLimit => "joint_limit",
            Verdict::SelfCollision => "self_collision",
            Verdict::ArmCollision => "arm_collision",
        }
    }
}

/// Why the publish gate refused a well-formed verdict before weighing it: a failure label of
/// its own (`rejected.<label>` in the summary), and its trail never enters the latency
/// histograms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Refusal {
    /// Captured, or passed through a stage, later than the gate's clock allows.
    ClockError,
    /// Its latency trail goes backwards once the gate's hop is on it.
    BadTrail,
    /// A second verdict for a detection the gate already weighed (a copy).
    Duplicate,
    /// A reachable verdict whose point lies outside the bounds of the arm's reach envelope.
    OutsideWorkspace,
    /// A reachable verdict in other frames than the pipeline's body (`base_link`) and world.
    WrongFrame,
}

impl Refusal {
    /// Every refusal.
    pub const ALL: [Refusal; 5] =
        [Refusal::ClockError, Refusal::BadTrail, Refusal::Duplicate, Refusal::OutsideWorkspace, Refusal::WrongFrame];

    /// The failure label.
    pub fn as_str(self) -> &'static str {
        match self {
            Refusal::ClockError => "clock_error",
            Refusal::BadTrail => "bad_trail",
            Refusal::Duplicate => "duplicate",
            Refusal::OutsideWorkspace => "outside_workspace",
            Refusal::WrongFrame => "wrong_frame",
        }
    }

    /// What it means, in a sentence.
    pub fn meaning(self) -> &'static str {
        match self {
            Refusal::ClockError => {
                "captured, or passed through a stage, later than the publish gate's clock allows (another clock, or a forgery)"
            }
            Refusal::BadTrail => "its latency trail went backwards once the publish gate's hop was on it",
            Refusal::Duplicate => "a second verdict for a detection the publish gate already weighed (a copy)",
            Refusal::OutsideWorkspace => {
                "a reachable verdict whose point lies outside the bounds of the arm's reach envelope (re-checked at the gate)"
            }
            Refusal::WrongFrame => "a reachable verdict in other frames than the pipeline's body (base_link) and world",
        }
    }
}

/// One detection's target: pose in the base frame (the header's frame) and in the world frame,
/// position covariance, verdict and provenance. Monogram names: `p_BT` is the target T's
/// position in base B, `q_WT` its orientation in world W.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.Target.v3")]
#[repr(C)]
pub struct Target {
    /// The frame's sequence and capture time, the base frame (e.g. `base_link`), the trail.
    pub header: Header,
    /// The world frame `p_WT` and `q_WT` are in (e.g. `world`).
    pub world_frame: FrameName,
    /// Position in the base frame, m.
    pub p_BT: [f64; 3],
    /// Orientation (approach) in the base frame, unit quaternion `[x, y, z, w]`.
    pub q_BT: [f64; 4],
    /// Position in the world frame, m, using `X_WB` at capture time.
    pub p_WT: [f64; 3],
    /// Orientation in the world frame, unit quaternion `[x, y, z, w]`.
    pub q_WT: [f64; 4],
    /// Covariance of `p_BT`, row-major 3x3, m^2: pixel and depth noise, and the extrinsic's
    /// uncertainty when refine estimated it.
    pub cov_p_BT: [f64; 9],
    /// Covariance of `p_WT`, row-major 3x3, m^2 (`cov_p_BT` rotated by `X_WB`; the robot's pose
    /// carries no uncertainty of its own on the wire).
    pub cov_p_WT: [f64; 9],
    /// The standard deviation of the position along its worst direction (the square root of the
    /// covariance's largest eigenvalue), m: what reach required `uncertainty_k` times of the
    /// margins, and why an `uncertain` verdict is one.
    pub sigma_m: f64,
    /// How far inside the reach envelope, m (>= 0 when reachable).
    pub margin_m: f64,
    /// Distance to the nearest obstacle, m (finite: a large value when there is none).
    pub clearance_m: f64,
    /// The detection's score, 0 to 1.
    pub score: f32,
    /// The detection's class id.
    pub class: u16,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u16,
    /// A [`Verdict`] code.
    pub verdict: u32,
    /// Which entry of the frame's [`Detections`] this target comes from.
    pub detection_index: u32,
    /// The [`crate::Extrinsic::version`] the point was placed with.
    pub extrinsic_version: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved2: u32,
}

impl Target {
    /// The verdict, or the error for an unknown code.
    pub fn verdict(&self) -> Result<Verdict, WireError> {
        Verdict::from_code(self.verdict).ok_or(WireError::UnknownCode { field: "target.verdict", code: self.verdict })
    }

    /// Checks the header, the world frame's name, the verdict, the detection index and the
    /// score; for a reachable target also that the poses are finite, the quaternions of unit
    /// norm to 1e-6, both covariances valid and the margin, clearance and sigma finite and >= 0.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.world_frame.validate()?;
        let verdict = self.verdict()?;
        if self.detection_index as usize >= Detections::CAPACITY {
            return Err(WireError::OutOfRange {
                field: "target.detection_index",
                value: f64::from(self.detection_index),
                allowed: "below the detection capacity (128)",
            });
        }
        let score = finite("target.score", f64::from(self.score))?;
        if !(0.0..=1.0).contains(&score) {
            return Err(WireError::OutOfRange { field: "target.score", value: score, allowed: "0 to 1" });
        }
        if verdict != Verdict::Reachable {
            return Ok(());
        }
        for value in self.p_BT {
            finite("target.p_BT", value)?;
        }
        for value in self.p_WT {
            finite("target.p_WT", value)?;
        }
        unit_quaternion("target.q_BT", &self.q_BT)?;
        unit_quaternion("target.q_WT", &self.q_WT)?;
        validate_covariance("target.cov_p_BT", &self.cov_p_BT)?;
        validate_covariance("target.cov_p_WT", &self.cov_p_WT)?;
        for (field, value) in [
            ("target.margin_m", self.margin_m),
            ("target.clearance_m", self.clearance_m),
            ("target.sigma_m", self.sigma_m),
        ] {
            if finite(field, value)? < 0.0 {
                return Err(WireError::OutOfRange { field, value, allowed: ">= 0 for a reachable target" });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn reachable() -> Target {
        Target {
            header: Header::new(1, 10, FrameName::new("base_link").unwrap()),
            world_frame: FrameName::new("world").unwrap(),
            p_BT: [0.5, -0.1, 0.3],
            q_BT: [0.0, 0.0, 0.0, 1.0],
            p_WT: [1.5, 2.0, 0.3],
            q_WT: [0.0, 0.0, core::f64::consts::FRAC_1_SQRT_2, core::f64::consts::FRAC_1_SQRT_2],
            cov_p_BT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            cov_p_WT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
            sigma_m: 0.0,
            margin_m: 0.2,
            clearance_m: 0.1,
            score: 0.8,
            class: 2,
            reserved: 0,
            verdict: Verdict::Reachable.code(),
            detection_index: 0,
            extrinsic_version: 1,
            reserved2: 0,
        }
    }

    #[test]
    fn a_reachable_target_validates() {
        reachable().validate().unwrap();
        for v in Verdict::ALL {
            assert_eq!(Verdict::from_code(v.code()), Some(v));
        }
    }

    #[test]
    fn rejects_bad_poses_only_when_reachable() {
        let nan = Target { p_WT: [f64::NAN, 0.0, 0.0], ..reachable() };
        assert!(matches!(nan.validate(), Err(WireError::NonFinite { field: "target.p_WT", .. })));
        let rejected = Target { verdict: Verdict::InvalidDepth.code(), ..nan };
        rejected.validate().unwrap();
        let not_unit = Target { q_BT: [0.0, 0.0, 0.0, 1.001], ..reachable() };
        assert!(matches!(not_unit.validate(), Err(WireError::OutOfRange { field: "target.q_BT", .. })));
        let negative_margin = Target { margin_m: -0.1, ..reachable() };
        assert!(matches!(negative_margin.validate(), Err(WireError::OutOfRange { field: "target.margin_m", .. })));
        let unknown = Target { verdict: 0, ..reachable() };
        assert_eq!(unknown.validate(), Err(WireError::UnknownCode { field: "target.verdict", code: 0 }));
        let world = Target { world_frame: FrameName::default(), ..reachable() };
        assert!(matches!(world.validate(), Err(WireError::BadFrameName { .. })));
    }
}
