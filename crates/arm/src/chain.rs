//! The arm: the chain of joints from a base link down to a tool link, the tool pose and its
//! Jacobian. Every other moving joint of the robot (a gripper's fingers, say) is held at a fixed
//! value.

use nalgebra::{Isometry3, Matrix6xX, Unit, Vector3, Vector6};

use crate::robot::{JointId, JointKind, LinkId, Robot};

/// The most joints a chain may have: configurations live on the stack.
pub const MAX_CHAIN_JOINTS: usize = 12;

/// A chain configuration: one value per chain joint, base first. Copy, no heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joints {
    len: usize,
    values: [f64; MAX_CHAIN_JOINTS],
}

impl Joints {
    /// `len` zeros.
    pub fn zeros(len: usize) -> Joints {
        assert!(len <= MAX_CHAIN_JOINTS);
        Joints { len, values: [0.0; MAX_CHAIN_JOINTS] }
    }

    /// From a slice (at most [`MAX_CHAIN_JOINTS`] values).
    pub fn from_slice(q: &[f64]) -> Joints {
        let mut j = Joints::zeros(q.len());
        j.values[..q.len()].copy_from_slice(q);
        j
    }

    /// The values.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// The values, to change.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values[..self.len]
    }
}

/// Why a chain could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// A link name is not in the robot.
    #[error("no link named \"{0}\" in the robot")]
    UnknownLink(String),
    /// The tool link does not hang below the base link.
    #[error(
        "link \"{tool}\" is not below link \"{base}\" in the tree: the chain must run from the base down to the tool"
    )]
    NotBelow {
        /// The base link.
        base: String,
        /// The tool link.
        tool: String,
    },
    /// Too many moving joints.
    #[error("the chain has {0} moving joints; at most {MAX_CHAIN_JOINTS} are supported")]
    TooLong(usize),
    /// The chain does not move.
    #[error("no joint between \"{base}\" and \"{tool}\" moves")]
    Rigid {
        /// The base link.
        base: String,
        /// The tool link.
        tool: String,
    },
    /// A held joint value is unknown or out of its limits.
    #[error("joint \"{joint}\": {problem}")]
    Hold {
        /// The joint.
        joint: String,
        /// What is wrong.
        problem: String,
    },
}

/// A serial chain of a robot, from `base` to `tool`.
#[derive(Debug, Clone)]
pub struct Chain {
    /// The robot it belongs to.
    pub robot: Robot,
    /// The base link: the chain's poses are in its frame.
    pub base: LinkId,
    /// The tool link.
    pub tool: LinkId,
    /// Joints from base to tool, in order (fixed ones too).
    pub(crate) path: Vec<JointId>,
    /// The moving joints among them, base first: a [`Joints`] value each.
    pub(crate) moving: Vec<JointId>,
    /// The whole robot's configuration with every joint off the chain at its held value.
    pub(crate) hold: Vec<f64>,
}

impl Chain {
    /// The chain from `base` down to `tool`. Joints off the chain are held at `hold` values
    /// (by joint name), and otherwise at 0 clamped into their limits.
    pub fn new(robot: Robot, base: &str, tool: &str, hold: &[(String, f64)]) -> Result<Chain, ChainError> {
        let b = robot.link(base).ok_or_else(|| ChainError::UnknownLink(base.into()))?;
        let t = robot.link(tool).ok_or_else(|| ChainError::UnknownLink(tool.into()))?;
        let mut path = Vec::new();
        let mut at = t;
        while at != b {
            let Some(j) = robot.links[at].parent_joint else {
                return Err(ChainError::NotBelow { base: base.into(), tool: tool.into() });
            };
            path.push(j);
            at = robot.joints[j].parent;
        }
        path.reverse();
        let moving: Vec<JointId> = path.iter().copied().filter(|&j| robot.joints[j].kind != JointKind::Fixed).collect();
        if moving.len() > MAX_CHAIN_JOINTS {
            return Err(ChainError::TooLong(moving.len()));
        }
        if moving.is_empty() {
            return Err(ChainError::Rigid { base: base.into(), tool: tool.into() });
        }
        let mut q = vec![0.0; robot.dof()];
        for joint in robot.movable_joints() {
            if let (Some(i), Some(l)) = (joint.index, joint.limits) {
                q[i] = 0.0_f64.clamp(l.lower, l.upper);
            }
        }
        for (name, value) in hold {
            let j = robot
                .joint(name)
                .ok_or_else(|| ChainError::Hold { joint: name.clone(), problem: "no such joint".into() })?;
            let joint = &robot.joints[j];
            let i = joint.index.ok_or_else(|| ChainError::Hold {
                joint: name.clone(),
                problem: "a fixed joint has no value".into(),
            })?;
            if moving.contains(&j) {
                return Err(ChainError::Hold {
                    joint: name.clone(),
                    problem: "is on the chain: the solver moves it".into(),
                });
            }
            if !value.is_finite() || joint.limits.is_some_and(|l| !l.contains(*value, 0.0)) {
                return Err(ChainError::Hold {
                    joint: name.clone(),
                    problem: format!("{value} is outside its limits"),
                });
            }
            q[i] = *value;
        }
        Ok(Chain { robot, base: b, tool: t, path, moving, hold: q })
    }

    /// How many joints the solver moves.
    pub fn dof(&self) -> usize {
        self.moving.len()
    }

    /// The chain's moving joints, base first.
    pub fn joints(&self) -> impl Iterator<Item = &crate::robot::Joint> {
        self.moving.iter().map(|&j| &self.robot.joints[j])
    }

    /// The whole robot's configuration for chain values `q` (the rest held).
    pub fn full_configuration(&self, q: &Joints) -> Vec<f64> {
        let mut full = self.hold.clone();
        self.write_full(q, &mut full);
        full
    }

    pub(crate) fn write_full(&self, q: &Joints, full: &mut [f64]) {
        for (k, &j) in self.moving.iter().enumerate() {
            if let Some(i) = self.robot.joints[j].index {
                full[i] = q.as_slice()[k];
            }
        }
    }

    /// `X_BT`: the tool link in the base frame at `q`.
    pub fn tool_pose(&self, q: &Joints) -> Isometry3<f64> {
        let mut X = Isometry3::identity();
        let mut k = 0;
        for &j in &self.path {
            let joint = &self.robot.joints[j];
            let value = if joint.kind == JointKind::Fixed {
                0.0
            } else {
                k += 1;
                q.as_slice()[k - 1]
            };
            X = X * joint.X_PJ * joint.motion(value);
        }
        X
    }

    /// `X_BT` and the geometric Jacobian at `q`, in the base frame: column k maps joint k's
    /// velocity to the tool point's linear velocity (rows 0–2) and angular velocity (rows 3–5).
    pub fn tool_pose_and_jacobian(&self, q: &Joints, J: &mut [Vector6<f64>; MAX_CHAIN_JOINTS]) -> Isometry3<f64> {
        // Joint frames' origins and axes, then the columns once the tool point is known.
        let mut axes = [(Vector3::zeros(), Vector3::zeros(), JointKind::Fixed); MAX_CHAIN_JOINTS];
        let mut X = Isometry3::identity();
        let mut k = 0;
        for &j in &self.path {
            let joint = &self.robot.joints[j];
            let X_BJ = X * joint.X_PJ;
            if joint.kind == JointKind::Fixed {
                X = X_BJ;
                continue;
            }
            axes[k] = (X_BJ.translation.vector, X_BJ.rotation * joint.axis.into_inner(), joint.kind);
            X = X_BJ * joint.motion(q.as_slice()[k]);
            k += 1;
        }
        let p = X.translation.vector;
        for (col, &(o, z, kind)) in J.iter_mut().zip(axes.iter()).take(k) {
            *col = match kind {
                JointKind::Prismatic => Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0),
                _ => {
                    let v = z.cross(&(p - o));
                    Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z)
                }
            };
        }
        X
    }

    /// Yoshikawa's manipulability at `q`: sqrt(det(J Jᵀ)), 0 at a singularity.
    pub fn manipulability(&self, q: &Joints) -> f64 {
        let mut J = [Vector6::zeros(); MAX_CHAIN_JOINTS];
        self.tool_pose_and_jacobian(q, &mut J);
        let m = Matrix6xX::from_columns(&J[..self.dof()]);
        // For fewer than 6 joints, det(JᵀJ) is the measure (the rank is at most n).
        let det = if self.dof() >= 6 { (&m * m.transpose()).determinant() } else { (m.transpose() * &m).determinant() };
        det.max(0.0).sqrt()
    }

    /// Every link's pose in the base frame at `q` (indexed by [`LinkId`]).
    pub fn link_poses_into(&self, q: &Joints, full: &mut [f64], out: &mut [Isometry3<f64>]) {
        self.write_full(q, full);
        self.robot.forward_into(full, out);
        let X_BR = out[self.base].inverse();
        for X in out.iter_mut() {
            *X = X_BR * *X;
        }
    }

    /// Whether `q` is within every chain joint's limits (`slack` beyond them allowed).
    pub fn within_limits(&self, q: &Joints, slack: f64) -> bool {
        self.joints().zip(q.as_slice()).all(|(j, &v)| j.limits.is_none_or(|l| l.contains(v, slack)))
    }

    /// The chain joint furthest outside its limits at `q`, with how far, if any is.
    pub fn worst_limit(&self, q: &Joints) -> Option<(usize, f64)> {
        self.joints()
            .zip(q.as_slice())
            .enumerate()
            .filter_map(|(k, (j, &v))| {
                let l = j.limits?;
                let over = (l.lower - v).max(v - l.upper);
                (over > 0.0).then_some((k, over))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The tool's axis `a_T` (unit, tool frame) in the base frame at pose `X_BT`.
    pub fn axis_in_base(X_BT: &Isometry3<f64>, a_T: &Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
        Unit::new_unchecked(X_BT.rotation * a_T.into_inner())
    }
}
