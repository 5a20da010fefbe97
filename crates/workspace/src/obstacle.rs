//! Obstacles: named solids (the table, the robot's own body, walls) that a
//! target must keep clear of.

use parry3d_f64::math::Vector;

use crate::solid::Solid;
use crate::verdict::Nearest;

/// A named obstacle.
pub(crate) struct Obstacle {
    pub(crate) name: String,
    pub(crate) solid: Solid,
}

/// The obstacle with the smallest signed distance to `p` (the deepest one
/// when `p` is inside several), or `None` when there are none.
#[inline]
pub(crate) fn nearest(obstacles: &[Obstacle], p: Vector) -> Option<Nearest<'_>> {
    let mut best: Option<Nearest<'_>> = None;
    for o in obstacles {
        if let Some(b) = best
            && o.solid.distance_lower_bound(p) >= b.clearance_m
        {
            continue; // its bounding box is already further than the best surface
        }
        let d = o.solid.signed_distance(p);
        if best.is_none_or(|b| d < b.clearance_m) {
            best = Some(Nearest { obstacle: &o.name, clearance_m: d });
        }
    }
    best
}
