//! Keep-out zones: named regions (where people stand) that no target may
//! enter, whatever its clearance, and that no approach may pass through.

use parry3d_f64::math::Vector;

use crate::solid::Solid;

/// A named keep-out zone.
pub(crate) struct KeepOut {
    pub(crate) name: String,
    pub(crate) solid: Solid,
}

/// The first zone (in file order) that contains `p`; its boundary counts as inside.
#[inline]
pub(crate) fn zone_containing(zones: &[KeepOut], p: Vector) -> Option<&str> {
    zones.iter().find(|z| z.solid.may_contain(p) && z.solid.signed_distance(p) <= 0.0).map(|z| z.name.as_str())
}
