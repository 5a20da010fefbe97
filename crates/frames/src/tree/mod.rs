//! The runtime frame tree: frames known only from config, like ROS tf2.
//!
//! Each frame has at most one parent. An edge stores `X_parent_child` (it
//! maps child coordinates into the parent), where it came from, the units
//! its source used, and either one static pose or a bounded buffer of
//! time-stamped samples. [`FrameTree::lookup`] walks both frames up to their
//! common ancestor, interpolating dynamic edges at the requested time, and
//! returns `X_target_source` together with the chain of edges it used.

mod buffer;
mod error;
pub mod file;

use std::collections::HashMap;

use nalgebra::Isometry3;

pub use buffer::PoseBuffer;
use buffer::Sampled;
pub use error::{LookupError, TreeError};

use crate::{Frame, Stamp, Transform};

/// The length unit an edge's source wrote its translation in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Metres (what the tree stores).
    Metre,
    /// Millimetres, converted to metres on load.
    Millimetre,
}

/// The angle unit an edge's source wrote its rotation in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleUnit {
    /// Radians (what the tree stores).
    Radian,
    /// Degrees, converted to radians on load.
    Degree,
    /// The source gave a quaternion or a matrix: no angle unit.
    Unitless,
}

/// Where an edge came from and in which units, so a lookup's chain can be audited.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// Free text naming the source: a file and entry, a driver, a calibration run.
    pub source: String,
    /// The translation unit the source used (stored in metres).
    pub length: LengthUnit,
    /// The rotation unit the source used (stored in radians).
    pub angle: AngleUnit,
}

impl Provenance {
    /// Provenance for a source that already speaks metres and radians.
    pub fn si(source: impl Into<String>) -> Self {
        Self { source: source.into(), length: LengthUnit::Metre, angle: AngleUnit::Radian }
    }
}

/// What an edge holds.
#[derive(Debug, Clone)]
pub enum EdgeData {
    /// One pose valid at all times (a mount, a calibrated extrinsic).
    Static {
        /// `X_parent_child`.
        pose: Isometry3<f64>,
        /// When it was measured, if known.
        stamp: Option<Stamp>,
    },
    /// A pose that changes over time (odometry, joint states).
    Dynamic(PoseBuffer),
}

/// One edge: `X_parent_child` with its provenance.
#[derive(Debug, Clone)]
pub struct Edge {
    /// The parent frame's index.
    parent: usize,
    /// Static pose or sample buffer.
    pub data: EdgeData,
    /// Source and units.
    pub provenance: Provenance,
}

/// One step of a lookup's chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainStep {
    /// The edge's parent frame.
    pub parent: String,
    /// The edge's child frame.
    pub child: String,
    /// True when the edge was walked child-to-parent (its pose used as stored),
    /// false when parent-to-child (its inverse used).
    pub upward: bool,
    /// `static`, or the sample time used for a dynamic edge.
    pub at: Option<Stamp>,
    /// True when the time fell outside the buffer within tolerance and the
    /// nearest end sample was held.
    pub held: bool,
    /// The edge's provenance.
    pub provenance: Provenance,
}

/// The result of a lookup: `X_target_source` and how it was obtained.
#[derive(Debug, Clone)]
pub struct Lookup {
    /// Maps source coordinates into the target frame.
    pub pose: Isometry3<f64>,
    /// The edges used, from the source up to the common ancestor and down to the target.
    pub chain: Vec<ChainStep>,
}

/// Named frames connected by parent-child edges.
#[derive(Debug, Clone)]
pub struct FrameTree {
    names: Vec<String>,
    index: HashMap<String, usize>,
    /// `edges[i]` is the edge from frame i up to its parent.
    edges: Vec<Option<Edge>>,
    tolerance_ns: i64,
}

impl Default for FrameTree {
    fn default() -> Self {
        Self::new(0)
    }
}

impl FrameTree {
    /// An empty tree. `tolerance_ns` is how far outside a dynamic edge's
    /// samples a lookup may ask and still get the nearest sample held; past
    /// it the lookup fails.
    pub fn new(tolerance_ns: i64) -> Self {
        Self { names: Vec::new(), index: HashMap::new(), edges: Vec::new(), tolerance_ns: tolerance_ns.max(0) }
    }

    /// The extrapolation tolerance in nanoseconds.
    pub fn tolerance_ns(&self) -> i64 {
        self.tolerance_ns
    }

    /// All frame names, in insertion order.
    pub fn frames(&self) -> impl Iterator<Item = &str> {
        self.names.iter().map(String::as_str)
    }

    /// True when the frame is known.
    pub fn contains(&self, frame: &str) -> bool {
        self.index.contains_key(frame)
    }

    /// The parent of a frame, if it has one.
    pub fn parent(&self, frame: &str) -> Option<&str> {
        let i = *self.index.get(frame)?;
        self.edges[i].as_ref().map(|e| self.names[e.parent].as_str())
    }

    /// The edge from `child` up to its parent.
    pub fn edge(&self, child: &str) -> Option<&Edge> {
        self.edges[*self.index.get(child)?].as_ref()
    }

    fn intern(&mut self, name: &str) -> usize {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        self.names.push(name.to_owned());
        self.edges.push(None);
        self.index.insert(name.to_owned(), self.names.len() - 1);
        self.names.len() - 1
    }

    fn check_new_edge(&self, parent: &str, child: &str) -> Result<(), TreeError> {
        if parent == child {
            return Err(TreeError::SelfLoop(parent.to_owned()));
        }
        if let Some(existing) = self.parent(child)
            && existing != parent
        {
            return Err(TreeError::SecondParent {
                child: child.to_owned(),
                existing: existing.to_owned(),
                parent: parent.to_owned(),
            });
        }
        // A cycle appears if the child is an ancestor of (or is) the parent.
        if let (Some(&c), Some(&p)) = (self.index.get(child), self.index.get(parent))
            && self.ancestors(p).any(|a| a == c)
        {
            return Err(TreeError::Cycle { parent: parent.to_owned(), child: child.to_owned() });
        }
        Ok(())
    }

    /// Adds (or replaces) a static edge `X_parent_child`.
    pub fn set_static(
        &mut self,
        parent: &str,
        child: &str,
        X_parent_child: Isometry3<f64>,
        stamp: Option<Stamp>,
        provenance: Provenance,
    ) -> Result<(), TreeError> {
        self.check_new_edge(parent, child)?;
        if !is_finite(&X_parent_child) {
            return Err(TreeError::NonFinite { parent: parent.to_owned(), child: child.to_owned() });
        }
        let p = self.intern(parent);
        let c = self.intern(child);
        self.edges[c] = Some(Edge { parent: p, data: EdgeData::Static { pose: X_parent_child, stamp }, provenance });
        Ok(())
    }

    /// Adds a dynamic edge with an empty buffer of `capacity` samples.
    pub fn add_dynamic(
        &mut self,
        parent: &str,
        child: &str,
        capacity: usize,
        provenance: Provenance,
    ) -> Result<(), TreeError> {
        self.check_new_edge(parent, child)?;
        let p = self.intern(parent);
        let c = self.intern(child);
        self.edges[c] = Some(Edge { parent: p, data: EdgeData::Dynamic(PoseBuffer::new(capacity)), provenance });
        Ok(())
    }

    /// Adds a sample to the dynamic edge `parent -> child`. Returns `false`
    /// when the sample was older than everything in a full buffer.
    pub fn push_sample(
        &mut self,
        parent: &str,
        child: &str,
        stamp: Stamp,
        X_parent_child: Isometry3<f64>,
    ) -> Result<bool, TreeError> {
        let not_dynamic = || TreeError::NotDynamic { parent: parent.to_owned(), child: child.to_owned() };
        if !is_finite(&X_parent_child) {
            return Err(TreeError::NonFinite { parent: parent.to_owned(), child: child.to_owned() });
        }
        let c = *self.index.get(child).ok_or_else(not_dynamic)?;
        let edge = self.edges[c].as_mut().ok_or_else(not_dynamic)?;
        match (&mut edge.data, self.names[edge.parent] == parent) {
            (EdgeData::Dynamic(buffer), true) => Ok(buffer.insert(stamp, X_parent_child)),
            _ => Err(not_dynamic()),
        }
    }

    fn ancestors(&self, start: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(Some(start), move |&i| self.edges[i].as_ref().map(|e| e.parent))
    }

    fn index_of(&self, frame: &str) -> Result<usize, LookupError> {
        self.index.get(frame).copied().ok_or_else(|| LookupError::UnknownFrame(frame.to_owned()))
    }

    /// `X_child_parent`'s inverse, i.e. `X_parent_child` of frame `child`'s edge at `t`.
    fn edge_pose(&self, child: usize, t: Stamp) -> Result<(Isometry3<f64>, ChainStep), LookupError> {
        let edge = self.edges[child].as_ref().expect("walked edges exist");
        let (parent, child_name) = (&self.names[edge.parent], &self.names[child]);
        let (pose, at, held) = match &edge.data {
            EdgeData::Static { pose, .. } => (*pose, None, false),
            EdgeData::Dynamic(buffer) => match buffer.sample(t) {
                Sampled::Inside(pose) => (pose, Some(t), false),
                Sampled::Outside { nearest, gap_ns } if gap_ns <= self.tolerance_ns => (nearest, Some(t), true),
                Sampled::Outside { gap_ns, .. } => {
                    let (oldest, newest) = buffer.span().expect("non-empty");
                    return Err(LookupError::OutsideBuffer {
                        parent: parent.clone(),
                        child: child_name.clone(),
                        at: t,
                        oldest,
                        newest,
                        gap_ms: gap_ns as f64 * 1e-6,
                        tolerance_ms: self.tolerance_ns as f64 * 1e-6,
                    });
                }
                Sampled::Empty => {
                    return Err(LookupError::NoSamples { parent: parent.clone(), child: child_name.clone() });
                }
            },
        };
        let step = ChainStep {
            parent: parent.clone(),
            child: child_name.clone(),
            upward: true,
            at,
            held,
            provenance: edge.provenance.clone(),
        };
        Ok((pose, step))
    }

    /// `X_target_source` at time `t`: maps source coordinates into the target frame.
    pub fn lookup(&self, target: &str, source: &str, t: Stamp) -> Result<Lookup, LookupError> {
        let (ti, si) = (self.index_of(target)?, self.index_of(source)?);
        let target_up: Vec<usize> = self.ancestors(ti).collect();
        let Some((source_len, common)) = self.ancestors(si).enumerate().find(|(_, a)| target_up.contains(a)) else {
            return Err(LookupError::Disconnected {
                target: target.to_owned(),
                source_frame: source.to_owned(),
                target_root: self.names[*target_up.last().expect("non-empty")].clone(),
                source_root: self.names[self.ancestors(si).last().expect("non-empty")].clone(),
            });
        };
        // X_common_source, walking up from the source.
        let mut X_common_source = Isometry3::identity();
        let mut chain = Vec::new();
        for i in self.ancestors(si).take(source_len) {
            let (X_parent_i, step) = self.edge_pose(i, t)?;
            X_common_source = X_parent_i * X_common_source;
            chain.push(step);
        }
        // X_common_target, walking up from the target; the chain lists it downward.
        let target_len = target_up.iter().position(|&a| a == common).expect("common is an ancestor");
        let mut X_common_target = Isometry3::identity();
        let mut down = Vec::new();
        for &i in &target_up[..target_len] {
            let (X_parent_i, mut step) = self.edge_pose(i, t)?;
            X_common_target = X_parent_i * X_common_target;
            step.upward = false;
            down.push(step);
        }
        chain.extend(down.into_iter().rev());
        Ok(Lookup { pose: X_common_target.inverse() * X_common_source, chain })
    }

    /// A typed lookup of `X_AB` by the frames' names.
    pub fn lookup_typed<A: Frame, B: Frame>(&self, t: Stamp) -> Result<Transform<A, B>, LookupError> {
        Ok(Transform::from_isometry(self.lookup(A::NAME, B::NAME, t)?.pose))
    }
}

fn is_finite(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().chain(iso.rotation.coords.iter()).all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

    fn tr(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    fn sample_tree() -> FrameTree {
        let mut t = FrameTree::new(1_000_000);
        t.add_dynamic("world", "base_link", 10, Provenance::si("odom")).unwrap();
        t.push_sample("world", "base_link", Stamp(0), tr(0.0, 0.0, 0.0)).unwrap();
        t.push_sample("world", "base_link", Stamp(1_000_000_000), tr(1.0, 0.0, 0.0)).unwrap();
        t.set_static("base_link", "camera_link", tr(0.3, 0.0, 0.8), None, Provenance::si("cad")).unwrap();
        t.set_static("base_link", "imu", tr(0.05, 0.0, 0.1), None, Provenance::si("cad")).unwrap();
        t
    }

    #[test]
    fn lookup_across_branches() {
        let t = sample_tree();
        let l = t.lookup("imu", "camera_link", Stamp(0)).unwrap();
        let p = l.pose * Point3::origin();
        assert!((p.coords - Vector3::new(0.25, 0.0, 0.7)).norm() < 1e-15);
        assert_eq!(l.chain.len(), 2);
        assert!(l.chain[0].upward && !l.chain[1].upward);
        assert_eq!(l.chain[1].child, "imu");
    }

    #[test]
    fn lookup_interpolates_dynamic_edges() {
        let t = sample_tree();
        let l = t.lookup("world", "camera_link", Stamp(250_000_000)).unwrap();
        let p = l.pose * Point3::origin();
        assert!((p.x - 0.55).abs() < 1e-12, "{p}");
        assert_eq!(l.chain[1].at, Some(Stamp(250_000_000)));
    }

    #[test]
    fn errors_never_guess() {
        let mut t = sample_tree();
        assert_eq!(t.lookup("world", "nowhere", Stamp(0)).unwrap_err(), LookupError::UnknownFrame("nowhere".into()));
        // Beyond tolerance (1 ms) past the last sample.
        let err = t.lookup("world", "imu", Stamp(1_002_000_000)).unwrap_err();
        assert!(matches!(err, LookupError::OutsideBuffer { .. }), "{err}");
        // Within tolerance: the last sample is held and the chain says so.
        let l = t.lookup("world", "imu", Stamp(1_000_500_000)).unwrap();
        assert!(l.chain.iter().any(|s| s.held));
        // Disconnected.
        t.set_static("map", "dock", tr(0.0, 0.0, 0.0), None, Provenance::si("x")).unwrap();
        assert!(matches!(t.lookup("dock", "imu", Stamp(0)), Err(LookupError::Disconnected { .. })));
        // Cycles and second parents are refused when the edge is added.
        assert!(matches!(
            t.set_static("imu", "world", tr(0.0, 0.0, 0.0), None, Provenance::si("x")),
            Err(TreeError::Cycle { .. })
        ));
        assert!(matches!(
            t.set_static("map", "imu", tr(0.0, 0.0, 0.0), None, Provenance::si("x")),
            Err(TreeError::SecondParent { .. })
        ));
        assert!(matches!(
            t.set_static("imu", "imu", tr(0.0, 0.0, 0.0), None, Provenance::si("x")),
            Err(TreeError::SelfLoop(_))
        ));
        // An empty dynamic edge.
        t.add_dynamic("map", "robot2", 4, Provenance::si("odom2")).unwrap();
        assert!(matches!(t.lookup("map", "robot2", Stamp(0)), Err(LookupError::NoSamples { .. })));
        // Samples only go to dynamic edges.
        assert!(t.push_sample("base_link", "imu", Stamp(0), tr(0.0, 0.0, 0.0)).is_err());
    }

    #[test]
    fn lookup_of_a_frame_to_itself_is_identity() {
        let t = sample_tree();
        let l = t.lookup("imu", "imu", Stamp(0)).unwrap();
        assert_eq!(l.pose, Isometry3::identity());
        assert!(l.chain.is_empty());
    }
}
