//! The arm's body for collision checks: one convex parry shape per `<collision>`, and the link
//! pairs that can touch each other.
//!
//! A mesh link is checked as its mesh's convex hull. The hull holds the mesh, so "the hulls do
//! not touch" implies "the meshes do not touch": a collision-free verdict stays true of the real
//! links, at the price of calling a few near misses collisions. It also makes every test a
//! convex–convex one (GJK), which keeps a whole arm's check within the stage's budget.
//!
//! Pairs not checked against each other, as an SRDF's `disable_collisions` would say:
//! - adjacent links (a joint between them, skipping links without geometry, as MoveIt does);
//! - links that never move relative to each other (no chain joint between them);
//! - the pairs the SRDF or the workspace file disables.
//!
//! Links that never move relative to the base (the base itself, a pedestal) are not checked
//! against the workspace either: they are where the arm stands.

use nalgebra::Isometry3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Shape, SharedShape};

use crate::chain::Chain;
use crate::robot::{Geometry, JointKind, LinkId};

/// One convex piece of a link.
pub struct Piece {
    /// Its link.
    pub link: LinkId,
    /// The shape's pose in the link frame (parry's cylinders are along y: turned onto z here).
    pub X_LS: Pose,
    /// The convex shape.
    pub shape: SharedShape,
    /// Its bounding box in its own frame: moved with the piece (8 corners, O(1)) it prefilters
    /// every test, where the placed shape's own box would cost a pass over a hull's vertices.
    pub local_aabb: Aabb,
}

/// A piece placed: its pose and a box that holds it.
#[derive(Debug, Clone, Copy)]
pub struct Placed {
    /// The shape's pose.
    pub pose: Pose,
    /// A box around it (the local box moved, so a little larger than the tightest).
    pub aabb: Aabb,
}

/// Why a body could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// A mesh's convex hull could not be computed (fewer than four points off one plane).
    #[error("link \"{link}\": the convex hull of {file} could not be computed (is it flat?)")]
    Hull {
        /// The link.
        link: String,
        /// The mesh file.
        file: String,
    },
    /// A disabled pair names a link the robot does not have.
    #[error("disabled collision pair names link \"{0}\", which the robot does not have")]
    UnknownLink(String),
}

/// The arm's collision pieces and the pairs of them to check.
pub struct Body {
    /// Every piece, links in file order.
    pub pieces: Vec<Piece>,
    /// Pieces on links that move with the chain (checked against the workspace).
    pub moving: Vec<usize>,
    /// Piece pairs checked against each other.
    pub pairs: Vec<(usize, usize)>,
}

/// A nalgebra isometry as a parry pose.
pub fn pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.coords;
    Pose::from_parts(Vector::new(t.x, t.y, t.z), Rotation::from_xyzw(q.x, q.y, q.z, q.w))
}

impl Body {
    /// The body of `chain`'s robot, with `disabled` link pairs (by name) not checked.
    pub fn new(chain: &Chain, disabled: &[(String, String)]) -> Result<Body, BodyError> {
        let robot = &chain.robot;
        let mut pieces = Vec::new();
        for (l, link) in robot.links.iter().enumerate() {
            for c in &link.collisions {
                let X_LG = pose(&c.X_LG);
                let (shape, X_LS) = match &c.geometry {
                    Geometry::Box { size_m } => {
                        (SharedShape::cuboid(size_m.x / 2.0, size_m.y / 2.0, size_m.z / 2.0), X_LG)
                    }
                    Geometry::Sphere { radius_m } => (SharedShape::ball(*radius_m), X_LG),
                    Geometry::Cylinder { radius_m, length_m } => {
                        let turn = Pose::from_rotation(Rotation::from_rotation_arc(Vector::Y, Vector::Z));
                        (SharedShape::cylinder(length_m / 2.0, *radius_m), X_LG * turn)
                    }
                    Geometry::Mesh { file, mesh } => {
                        let points: Vec<Vector> = mesh.vertices.iter().map(|v| Vector::new(v.x, v.y, v.z)).collect();
                        let hull = SharedShape::convex_hull(&points).ok_or_else(|| BodyError::Hull {
                            link: link.name.clone(),
                            file: file.display().to_string(),
                        })?;
                        (hull, X_LG)
                    }
                };
                let local_aabb = shape.compute_local_aabb();
                pieces.push(Piece { link: l, X_LS, shape, local_aabb });
            }
        }
        // A link moves with the chain when a chain joint lies on its path from the root.
        let on_chain: Vec<bool> = (0..robot.joints.len()).map(|j| chain.moving.contains(&j)).collect();
        let moves: Vec<bool> = (0..robot.links.len())
            .map(|l| robot.path_from_root(l).iter().filter_map(|&k| robot.links[k].parent_joint).any(|j| on_chain[j]))
            .collect();
        // The nearest ancestor with geometry: adjacent, as MoveIt counts it.
        let has_geometry: Vec<bool> = robot.links.iter().map(|l| !l.collisions.is_empty()).collect();
        let geometric_parent = |l: LinkId| -> Option<LinkId> {
            let mut at = l;
            while let Some(j) = robot.links[at].parent_joint {
                at = robot.joints[j].parent;
                if has_geometry[at] {
                    return Some(at);
                }
            }
            None
        };
        let mut off = Vec::new();
        for (a, b) in disabled {
            let la = robot.link(a).ok_or_else(|| BodyError::UnknownLink(a.clone()))?;
            let lb = robot.link(b).ok_or_else(|| BodyError::UnknownLink(b.clone()))?;
            off.push((la.min(lb), la.max(lb)));
        }
        // Two links move relative to each other only when a chain joint lies between them.
        let relative = |a: LinkId, b: LinkId| -> bool {
            let pa = robot.path_from_root(a);
            let pb = robot.path_from_root(b);
            let common = pa.iter().zip(&pb).take_while(|(x, y)| x == y).count();
            pa[common..]
                .iter()
                .chain(&pb[common..])
                .filter_map(|&k| robot.links[k].parent_joint)
                .any(|j| on_chain[j] && robot.joints[j].kind != JointKind::Fixed)
        };
        let mut pairs = Vec::new();
        for i in 0..pieces.len() {
            for k in i + 1..pieces.len() {
                let (a, b) = (pieces[i].link, pieces[k].link);
                if a == b || geometric_parent(a) == Some(b) || geometric_parent(b) == Some(a) {
                    continue;
                }
                if off.contains(&(a.min(b), a.max(b))) || !relative(a, b) {
                    continue;
                }
                pairs.push((i, k));
            }
        }
        let moving = (0..pieces.len()).filter(|&i| moves[pieces[i].link]).collect();
        Ok(Body { pieces, moving, pairs })
    }

    /// Each piece placed in the frame the link poses `X_FL` are in.
    pub fn place(&self, X_FL: &[Isometry3<f64>], out: &mut Vec<Placed>) {
        out.clear();
        out.extend(self.pieces.iter().map(|p| {
            let pose = pose(&X_FL[p.link]) * p.X_LS;
            Placed { pose, aabb: p.local_aabb.transform_by(&pose) }
        }));
    }

    /// The first pair of pieces that touch, by link, with the pieces placed at `placed`.
    pub fn self_collision(&self, placed: &[Placed]) -> Option<(LinkId, LinkId)> {
        self.pairs.iter().find_map(|&(i, k)| {
            let (a, b) = (&placed[i], &placed[k]);
            (a.aabb.intersects(&b.aabb) && touches(&a.pose, &*self.pieces[i].shape, &b.pose, &*self.pieces[k].shape))
                .then_some((self.pieces[i].link, self.pieces[k].link))
        })
    }
}

/// Whether two placed shapes touch (callers prefilter with bounding boxes). A pair parry cannot
/// test counts as touching: an unknown is never called clear.
pub fn touches(p1: &Pose, s1: &dyn Shape, p2: &Pose, s2: &dyn Shape) -> bool {
    query::intersection_test(p1, s1, p2, s2).map_or(true, |i| i.intersecting)
}
