//! The kinematic tree a URDF describes: links, the joints between them, and forward kinematics
//! for every link.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// A link's index in [`Robot::links`].
pub type LinkId = usize;
/// A joint's index in [`Robot::joints`].
pub type JointId = usize;

/// How a joint moves its child (URDF `type`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// Rigid.
    Fixed,
    /// A rotation about the axis within limits, radians.
    Revolute,
    /// A rotation about the axis without limits, radians.
    Continuous,
    /// A translation along the axis within limits, metres.
    Prismatic,
}

impl JointKind {
    /// The URDF `type` name.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// A joint's range of motion (URDF `<limit lower upper>`), radians or metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The lowest value.
    pub lower: f64,
    /// The highest value (never below `lower`).
    pub upper: f64,
}

impl Limits {
    /// Whether `q` lies within the limits, `slack` beyond them allowed.
    pub fn contains(&self, q: f64, slack: f64) -> bool {
        q >= self.lower - slack && q <= self.upper + slack
    }
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its URDF name.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// The parent link.
    pub parent: LinkId,
    /// The child link.
    pub child: LinkId,
    /// `X_PJ`: the joint frame in the parent link's frame (URDF `<origin>`).
    pub X_PJ: Isometry3<f64>,
    /// The motion axis in the joint frame (unit; URDF `<axis>`, default x).
    pub axis: Unit<Vector3<f64>>,
    /// Limits of a revolute or prismatic joint; `None` for fixed and continuous ones.
    pub limits: Option<Limits>,
    /// The index of this joint's value in a configuration (`q`), for a joint that moves.
    pub index: Option<usize>,
}

impl Joint {
    /// `X_JC`: the child's frame in the joint frame at value `q` (the motion about or along the axis).
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute | JointKind::Continuous => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&self.axis, q))
            }
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * q), UnitQuaternion::identity())
            }
        }
    }
}

/// A collision shape in its link's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A box with these full edge lengths, centred on its origin.
    Box {
        /// Edge lengths along x, y, z.
        size_m: Vector3<f64>,
    },
    /// A cylinder along z, centred on its origin.
    Cylinder {
        /// Radius.
        radius_m: f64,
        /// Length.
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius_m: f64,
    },
    /// A closed mesh, scaled into metres.
    Mesh {
        /// The file it came from (resolved from the URDF's `filename`).
        file: std::path::PathBuf,
        /// The mesh.
        mesh: reachline_mesh::Mesh,
    },
}

/// One `<collision>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// `X_LG`: the geometry's frame in the link frame.
    pub X_LG: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// One link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its URDF name.
    pub name: String,
    /// Its collision shapes (none for a link that is only a frame, such as a tool point).
    pub collisions: Vec<Collision>,
    /// The joint whose child it is; `None` for the root.
    pub parent_joint: Option<JointId>,
}

/// A robot: a tree of links joined by joints, as a URDF describes it. Frames follow REP 103.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The URDF's `<robot name>`.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints, in file order.
    pub joints: Vec<Joint>,
    /// The root link (the one link that is no joint's child).
    pub root: LinkId,
    /// Joints ordered so that every joint comes after the joint that moves its parent.
    pub(crate) order: Vec<JointId>,
    /// The moving joints, by configuration index.
    pub(crate) movable: Vec<JointId>,
}

impl Robot {
    /// The link called `name`.
    pub fn link(&self, name: &str) -> Option<LinkId> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// How many values a configuration holds: one per revolute, continuous or prismatic joint.
    pub fn dof(&self) -> usize {
        self.movable.len()
    }

    /// The moving joints in configuration order (the file order of the joints that move).
    pub fn movable_joints(&self) -> impl Iterator<Item = &Joint> {
        self.movable.iter().map(|&j| &self.joints[j])
    }

    /// Forward kinematics: `X_RL` for every link L (indexed by [`LinkId`]) in the root link's
    /// frame R at configuration `q` (one value per moving joint, [`dof`](Self::dof)).
    ///
    /// # Panics
    /// If `q` or `out` have the wrong length.
    pub fn forward_into(&self, q: &[f64], out: &mut [Isometry3<f64>]) {
        assert_eq!(q.len(), self.dof(), "one value per moving joint");
        assert_eq!(out.len(), self.links.len(), "one pose per link");
        out[self.root] = Isometry3::identity();
        for &j in &self.order {
            let joint = &self.joints[j];
            let value = joint.index.map_or(0.0, |i| q[i]);
            out[joint.child] = out[joint.parent] * joint.X_PJ * joint.motion(value);
        }
    }

    /// [`forward_into`](Self::forward_into), allocating the result.
    pub fn forward(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut out = vec![Isometry3::identity(); self.links.len()];
        self.forward_into(q, &mut out);
        out
    }

    /// The links from the root down to `link`, root first.
    pub fn path_from_root(&self, link: LinkId) -> Vec<LinkId> {
        let mut path = vec![link];
        let mut at = link;
        while let Some(j) = self.links[at].parent_joint {
            at = self.joints[j].parent;
            path.push(at);
        }
        path.reverse();
        path
    }
}
