//! Objects of the world and their analytic ray intersections.
//!
//! Rays are `o + t d` in the world frame with `d = R_WC (x/z, y/z, 1)`:
//! the optical-frame direction scaled so its z is 1, which makes the ray
//! parameter `t` of a hit equal to its depth (z along the optical axis).

use nalgebra::{Point3, Vector3};

/// An RGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// The shape of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A sphere about the object's centre.
    Sphere {
        /// Radius, metres.
        radius_m: f64,
    },
    /// A box about the object's centre, upright (its edges along world z),
    /// rotated by `yaw_rad` about world z.
    Box {
        /// Half the edge lengths along the box's own x, y, z, metres.
        half_m: Vector3<f64>,
        /// Rotation about world z, radians.
        yaw_rad: f64,
    },
}

/// A named, coloured object.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// A unique name (what the ground truth calls it).
    pub name: String,
    /// Its colour.
    pub rgb: Rgb,
    /// The centre in the world, metres: the sphere's centre, the box's centroid.
    pub centre_m: Point3<f64>,
    /// Its shape.
    pub shape: Shape,
}

/// The ground plane `z_W = height_m`, optionally checkered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Height of the plane in the world, metres.
    pub height_m: f64,
    /// Its colour.
    pub rgb: Rgb,
    /// A second colour and the square size in metres, for a checkerboard.
    pub checker: Option<(Rgb, f64)>,
}

/// A ray's first hit: depth and unit surface normal in the world.
#[cfg(test)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hit {
    pub t: f64,
    pub normal: Vector3<f64>,
}

/// An object prepared for one camera position: everything that does not
/// depend on the ray is computed once per frame.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Prepared {
    Sphere {
        /// `o - c`.
        oc: Vector3<f64>,
        /// `|o - c|² - r²`.
        c: f64,
    },
    Box {
        /// `o - c` and `|o - c|² - R²` of the bounding sphere (a cheap reject).
        oc: Vector3<f64>,
        c: f64,
        /// The camera's position in the box frame.
        o_b: Vector3<f64>,
        /// `cos yaw`, `sin yaw`: world to box is a rotation by `-yaw` about z.
        cos: f64,
        sin: f64,
        half: Vector3<f64>,
    },
}

impl Prepared {
    /// Prepares an object for rays from `origin` (in the world).
    pub(crate) fn new(object: &Object, origin: &Point3<f64>) -> Self {
        let oc = origin - object.centre_m;
        match object.shape {
            Shape::Sphere { radius_m } => Self::Sphere { oc, c: oc.norm_squared() - radius_m * radius_m },
            Shape::Box { half_m, yaw_rad } => {
                let (sin, cos) = yaw_rad.sin_cos();
                let o_b = Vector3::new(cos * oc.x + sin * oc.y, -sin * oc.x + cos * oc.y, oc.z);
                // Rays that miss the bounding sphere miss the box; from inside it, always test.
                let r2 = half_m.norm_squared();
                let c = if oc.norm_squared() <= r2 { f64::NEG_INFINITY } else { oc.norm_squared() - r2 };
                Self::Box { oc, c, o_b, cos, sin, half: half_m }
            }
        }
    }

    /// The smallest positive ray parameter of a hit, if any (no normal).
    #[inline(always)]
    pub(crate) fn t(&self, d: &Vector3<f64>) -> Option<f64> {
        match *self {
            Self::Sphere { oc, c } => {
                let a = d.norm_squared();
                let b = oc.dot(d);
                let disc = b * b - a * c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let near = (-b - s) / a;
                if near > 0.0 {
                    return Some(near);
                }
                let far = (-b + s) / a; // the camera is inside the sphere
                (far > 0.0).then_some(far)
            }
            Self::Box { oc, c, o_b, cos, sin, half } => {
                let b = oc.dot(d);
                if b * b < d.norm_squared() * c {
                    return None;
                }
                let d_b = Vector3::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y, d.z);
                slab(&o_b, &d_b, &half).map(|(t, _)| t)
            }
        }
    }

    /// The unit outward normal (world) at the hit with parameter `t`.
    pub(crate) fn normal(&self, d: &Vector3<f64>, t: f64) -> Vector3<f64> {
        match *self {
            Self::Sphere { oc, .. } => (oc + d * t).normalize(),
            Self::Box { o_b, cos, sin, half, .. } => {
                let d_b = Vector3::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y, d.z);
                let axis = slab(&o_b, &d_b, &half).map_or(2, |(_, axis)| axis);
                let p = o_b + d_b * t;
                let mut n_b = Vector3::zeros();
                n_b[axis] = p[axis].signum();
                // Box to world: rotation by +yaw about z.
                Vector3::new(cos * n_b.x - sin * n_b.y, sin * n_b.x + cos * n_b.y, n_b.z)
            }
        }
    }

    /// The hit with its normal.
    #[cfg(test)]
    pub(crate) fn hit(&self, d: &Vector3<f64>) -> Option<Hit> {
        self.t(d).map(|t| Hit { t, normal: self.normal(d, t) })
    }
}

/// Slab test of the ray `o + t d` against the box `|p_i| <= half_i`: the
/// entry parameter (or the exit one when `o` is inside) and the axis of that face.
#[inline(always)]
fn slab(o: &Vector3<f64>, d: &Vector3<f64>, half: &Vector3<f64>) -> Option<(f64, usize)> {
    let (mut t_near, mut t_far, mut near_axis, mut far_axis) = (f64::NEG_INFINITY, f64::INFINITY, 0, 0);
    for i in 0..3 {
        let inv = 1.0 / d[i]; // ±inf for a ray parallel to the slab: handled by the comparisons
        let (mut t0, mut t1) = ((-half[i] - o[i]) * inv, (half[i] - o[i]) * inv);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0.is_nan() || t1.is_nan() {
            // Parallel and exactly on the slab's plane: treat as inside the slab iff within it.
            if o[i].abs() > half[i] {
                return None;
            }
            continue;
        }
        if t0 > t_near {
            t_near = t0;
            near_axis = i;
        }
        if t1 < t_far {
            t_far = t1;
            far_axis = i;
        }
    }
    if t_near > t_far || t_far <= 0.0 {
        return None;
    }
    if t_near > 0.0 { Some((t_near, near_axis)) } else { Some((t_far, far_axis)) }
}

/// `x.floor() as i64` without the libm call `floor` is on baseline x86-64
/// (`as` truncates towards zero and saturates).
#[inline(always)]
fn floor(x: f64) -> i64 {
    let t = x as i64;
    t - ((t as f64) > x) as i64
}

impl Ground {
    /// The ray parameter of the plane hit from `origin`, if the ray goes towards it.
    #[inline(always)]
    pub(crate) fn t(&self, origin: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
        let t = (self.height_m - origin.z) / d.z;
        (t > 0.0 && t.is_finite()).then_some(t)
    }

    /// The colour at a point of the plane.
    #[inline(always)]
    pub(crate) fn colour_at(&self, p: &Point3<f64>) -> Rgb {
        match self.checker {
            None => self.rgb,
            Some((other, size)) => {
                let (i, j) = (floor(p.x / size), floor(p.y / size));
                if (i + j).rem_euclid(2) == 0 { self.rgb } else { other }
            }
        }
    }

    /// The plane's normal, facing a camera at `origin`.
    pub(crate) fn normal(&self, origin: &Point3<f64>) -> Vector3<f64> {
        if origin.z >= self.height_m { Vector3::z() } else { -Vector3::z() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(shape: Shape) -> Object {
        Object { name: "o".into(), rgb: [1, 2, 3], centre_m: Point3::new(3.0, 0.0, 0.0), shape }
    }

    #[test]
    fn sphere_hit_is_the_near_surface() {
        let p = Prepared::new(&object(Shape::Sphere { radius_m: 0.5 }), &Point3::origin());
        let h = p.hit(&Vector3::new(2.0, 0.0, 0.0)).unwrap(); // d scaled: t is in units of |d|
        assert!((h.t - 1.25).abs() < 1e-12);
        assert!((h.normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!(p.t(&Vector3::new(0.0, 1.0, 0.0)).is_none());
        assert!(p.t(&Vector3::new(-1.0, 0.0, 0.0)).is_none()); // behind
    }

    #[test]
    fn yawed_box_hits_its_rotated_face() {
        let b = object(Shape::Box { half_m: Vector3::new(0.5, 0.25, 0.25), yaw_rad: std::f64::consts::FRAC_PI_2 });
        let p = Prepared::new(&b, &Point3::origin());
        // Yawed 90 deg, the box's short half (0.25) faces the camera along world x.
        let h = p.hit(&Vector3::x()).unwrap();
        assert!((h.t - 2.75).abs() < 1e-12, "{}", h.t);
        assert!((h.normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12, "{}", h.normal);
        // Yawed, the long half (0.5) lies along world y: 0.4 m to the side still hits, 0.6 m misses.
        assert!(p.t(&Vector3::new(3.0, 0.4, 0.0)).is_some());
        assert!(p.t(&Vector3::new(3.0, 0.6, 0.0)).is_none());
        assert!(p.t(&Vector3::new(3.0, 0.0, 0.3)).is_none());
    }
}
