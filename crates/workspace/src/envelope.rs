//! The reach envelope: where the arm's tool centre point can go.
//!
//! The envelope is the union of its parts. A part is either a spherical
//! shell about the shoulder, cut by half-spaces and a height band, or a
//! closed triangle mesh. The *margin* of a point is its signed distance to
//! the envelope's boundary, positive inside:
//!
//! - one shell: the minimum of the distances to each of its boundaries
//!   (outer sphere, inner sphere, each cut plane, each band plane). Inside,
//!   that is exactly the distance to the boundary; outside, its magnitude
//!   is a lower bound on the distance to the envelope.
//! - one mesh: minus parry's signed distance to the surface (exact).
//! - a union: the largest margin of its parts. Outside, that is exactly
//!   minus the distance to the nearest part (when each part is exact);
//!   inside, it is a lower bound (overlapping parts can only add room), so
//!   a reported margin never overstates the room there is.

use nalgebra::{Point3, Unit, Vector3};
use parry3d_f64::math::Vector;

use crate::solid::Solid;

/// A half-space cut: everything beyond the plane through `point` along
/// `normal` is removed from a shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// A point on the plane, metres.
    pub point: Point3<f64>,
    /// The outward normal of what is kept (unit).
    pub normal: Unit<Vector3<f64>>,
}

/// A spherical shell about the shoulder, optionally cut by half-spaces and a height band.
#[derive(Debug, Clone, PartialEq)]
pub struct Shell {
    /// The shoulder: the centre of both spheres.
    pub center: Point3<f64>,
    /// Inner radius (0 for a solid ball), metres.
    pub inner_radius_m: f64,
    /// Outer radius, metres.
    pub outer_radius_m: f64,
    /// Half-spaces removed from the shell.
    pub cuts: Vec<Cut>,
    /// Lowest z kept, metres.
    pub z_min_m: Option<f64>,
    /// Highest z kept, metres.
    pub z_max_m: Option<f64>,
}

impl Shell {
    /// Signed distance to the shell's boundary, positive inside.
    #[inline]
    pub fn margin(&self, p: &Point3<f64>) -> f64 {
        let r = (p - self.center).norm();
        let mut m = self.outer_radius_m - r;
        if self.inner_radius_m > 0.0 {
            m = m.min(r - self.inner_radius_m);
        }
        for c in &self.cuts {
            m = m.min(-c.normal.dot(&(p - c.point)));
        }
        if let Some(z) = self.z_min_m {
            m = m.min(p.z - z);
        }
        if let Some(z) = self.z_max_m {
            m = m.min(z - p.z);
        }
        m
    }
}

/// One part of the envelope.
pub(crate) enum Part {
    Shell(Shell),
    Mesh(Solid),
}

/// A named envelope part.
pub(crate) struct NamedPart {
    pub(crate) name: String,
    pub(crate) part: Part,
}

/// The union of the envelope's parts.
pub(crate) struct Envelope {
    pub(crate) parts: Vec<NamedPart>,
}

impl Envelope {
    /// A box that holds the whole envelope (`min`, `max` corners): a shell's sphere clipped to
    /// its height band (its cuts left out), a mesh's bounding box. Never smaller than the
    /// envelope, so a point outside it is outside the envelope.
    pub(crate) fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for part in &self.parts {
            let (a, b) = match &part.part {
                Part::Shell(s) => {
                    let r = Vector3::repeat(s.outer_radius_m);
                    let (mut a, mut b) = (s.center - r, s.center + r);
                    a.z = a.z.max(s.z_min_m.unwrap_or(f64::NEG_INFINITY));
                    b.z = b.z.min(s.z_max_m.unwrap_or(f64::INFINITY));
                    (a, b)
                }
                Part::Mesh(solid) => solid.bounds(),
            };
            lo = lo.inf(&a);
            hi = hi.sup(&b);
        }
        (lo, hi)
    }

    /// The margin of `p` (see the module docs): positive inside.
    #[inline]
    pub(crate) fn margin(&self, p: &Point3<f64>, p_parry: Vector) -> f64 {
        let mut best = f64::NEG_INFINITY;
        for part in &self.parts {
            let m = match &part.part {
                Part::Shell(s) => s.margin(p),
                Part::Mesh(solid) => {
                    // Outside the box by more than the best margin so far: cannot beat it.
                    if best > f64::NEG_INFINITY && -solid.distance_lower_bound(p_parry) <= best {
                        continue;
                    }
                    -solid.signed_distance(p_parry)
                }
            };
            best = best.max(m);
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shell() -> Shell {
        Shell {
            center: Point3::new(0.0, 0.0, 0.3),
            inner_radius_m: 0.2,
            outer_radius_m: 0.8,
            cuts: vec![Cut {
                point: Point3::new(-0.1, 0.0, 0.0),
                normal: Unit::new_normalize(Vector3::new(-1.0, 0.0, 0.0)),
            }],
            z_min_m: Some(0.0),
            z_max_m: Some(1.0),
        }
    }

    #[test]
    fn margins_by_hand() {
        let s = shell();
        // 1 mm inside and outside the outer sphere, along +x from the shoulder.
        assert!((s.margin(&Point3::new(0.799, 0.0, 0.3)) - 0.001).abs() < 1e-12);
        assert!((s.margin(&Point3::new(0.801, 0.0, 0.3)) + 0.001).abs() < 1e-12);
        // The inner sphere.
        assert!((s.margin(&Point3::new(0.201, 0.0, 0.3)) - 0.001).abs() < 1e-12);
        assert!((s.margin(&Point3::new(0.199, 0.0, 0.3)) + 0.001).abs() < 1e-12);
        // The cut at x = -0.1 (kept: x >= -0.1), 0.5 m to the side.
        assert!((s.margin(&Point3::new(-0.099, 0.5, 0.3)) - 0.001).abs() < 1e-12);
        assert!((s.margin(&Point3::new(-0.101, 0.5, 0.3)) + 0.001).abs() < 1e-12);
        // The floor of the band.
        assert!((s.margin(&Point3::new(0.5, 0.0, 0.001)) - 0.001).abs() < 1e-12);
        assert!((s.margin(&Point3::new(0.5, 0.0, -0.001)) + 0.001).abs() < 1e-12);
    }
}
