//! The approach: the gripper, as one convex shape, swept in a straight line
//! from the standoff point to the target with parry's shape cast.
//!
//! The gripper frame has its origin at the tool centre point (TCP, the point
//! that must arrive at the target) and its +z axis along the direction of
//! travel. Its shape is placed in that frame by the file (for example a
//! capsule behind the TCP). For a target at `p` approached along the unit
//! direction `d`, the gripper frame's rotation is the shortest rotation that
//! turns +z onto `d` (so the roll about the approach axis is fixed by `d`;
//! use a shape that is symmetric about z when the real roll is not known),
//! and the TCP travels from the standoff point `p - standoff_m * d` to `p`.
//!
//! The sweep is blocked when the moving gripper touches an obstacle or
//! enters a keep-out zone at any point of that segment, including at the
//! standoff point itself or on arrival, or when the standoff point lies
//! outside the envelope (the arm must reach it first). Only obstacles and
//! zones whose bounding boxes meet the swept box are cast against.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::query::{self, ShapeCastOptions};

use crate::convert;
use crate::keep_out::KeepOut;
use crate::obstacle::Obstacle;
use crate::solid::{ShapeSpec, Solid};
use crate::verdict::Blocker;

/// Where the approach direction comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachRule {
    /// The direction of travel into the target when no normal is given (unit, workspace frame).
    pub direction: Unit<Vector3<f64>>,
    /// When a target comes with a surface normal `n`, approach along `-n` instead.
    pub from_surface_normal: bool,
    /// Distance from the standoff point to the target, metres (> 0).
    pub standoff_m: f64,
}

/// The gripper and how it approaches.
pub(crate) struct Approach {
    pub(crate) rule: ApproachRule,
    /// The gripper's convex shape (its pose is relative to the gripper frame).
    gripper: Solid,
    /// `X_GS`: the shape's pose in the gripper frame (with the cylinder turn).
    X_GS: Isometry3<f64>,
}

/// A blocked sweep, in the workspace frame.
pub(crate) struct Hit<'w> {
    pub(crate) blocker: Blocker<'w>,
    pub(crate) travelled_m: f64,
    pub(crate) tcp: Point3<f64>,
    pub(crate) contact: Point3<f64>,
}

/// Rotation taking the gripper's +z onto `d`.
fn gripper_rotation(d: &Unit<Vector3<f64>>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), d)
        // Only `d = -z` has no unique shortest rotation: turn half way about x.
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

impl Approach {
    /// `spec` must be convex (not a mesh) and `X_GS` its pose in the gripper frame.
    pub(crate) fn new(rule: ApproachRule, spec: &ShapeSpec, X_GS: &Isometry3<f64>) -> Approach {
        assert!(!matches!(spec, ShapeSpec::Mesh(_)), "the gripper is a convex primitive");
        let gripper = Solid::new(spec, X_GS);
        // Solid turns cylinders onto z; keep the pose it chose.
        let X_GS = gripper.iso;
        Approach { rule, gripper, X_GS }
    }

    /// The direction of travel for a target with optional unit surface normal `n`.
    pub(crate) fn direction(&self, n: Option<&Unit<Vector3<f64>>>) -> Unit<Vector3<f64>> {
        match n {
            Some(n) if self.rule.from_surface_normal => -*n,
            _ => self.rule.direction,
        }
    }

    /// The standoff point for target `p` approached along `d`.
    pub(crate) fn standoff(&self, p: &Point3<f64>, d: &Unit<Vector3<f64>>) -> Point3<f64> {
        p - d.into_inner() * self.rule.standoff_m
    }

    /// Sweeps the gripper into `p` along `d`; the earliest contact, if any.
    pub(crate) fn sweep<'w>(
        &self,
        p: &Point3<f64>,
        d: &Unit<Vector3<f64>>,
        obstacles: &'w [Obstacle],
        zones: &'w [KeepOut],
    ) -> Option<Hit<'w>> {
        let R = gripper_rotation(d);
        let start = self.standoff(p, d);
        let X_FG_start = Isometry3::from_parts(Translation3::from(start.coords), R);
        let X_FS_start = X_FG_start * self.X_GS;
        let pose_start: Pose = convert::pose(&X_FS_start);
        let travel = d.into_inner() * self.rule.standoff_m;
        let vel = convert::vector(&travel);
        let shape = self.gripper.shape();
        let end = Pose::from_parts(pose_start.translation + vel, pose_start.rotation);
        let swept: Aabb = shape.compute_aabb(&pose_start).merged(&shape.compute_aabb(&end));
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: true,
        };
        let mut best: Option<(f64, Blocker<'w>, Point3<f64>)> = None;
        let candidates = obstacles
            .iter()
            .map(|o| (Blocker::Obstacle(o.name.as_str()), &o.solid))
            .chain(zones.iter().map(|z| (Blocker::KeepOut(z.name.as_str()), &z.solid)));
        for (blocker, solid) in candidates {
            if !solid.aabb.intersects(&swept) {
                continue;
            }
            let hit =
                query::cast_shapes(&pose_start, vel, shape, &solid.pose, Default::default(), solid.shape(), options)
                    .expect("parry casts every convex primitive against every workspace shape");
            if let Some(hit) = hit
                && best.as_ref().is_none_or(|(toi, _, _)| hit.time_of_impact < *toi)
            {
                // witness2 is in the obstacle's local frame.
                best = Some((hit.time_of_impact, blocker, convert::to_point(solid.pose * hit.witness2)));
            }
        }
        best.map(|(toi, blocker, contact)| Hit {
            blocker,
            travelled_m: toi * self.rule.standoff_m,
            tcp: start + travel * toi,
            contact,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gripper_z_turns_onto_the_direction() {
        for d in [Vector3::z(), -Vector3::z(), Vector3::x(), Vector3::new(1.0, -2.0, 0.5)] {
            let d = Unit::new_normalize(d);
            let v = gripper_rotation(&d) * Vector3::z();
            assert!((v - d.into_inner()).norm() < 1e-15, "{d:?}");
        }
    }
}
