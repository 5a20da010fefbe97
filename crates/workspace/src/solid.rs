//! A placed solid: one parry shape and its pose in the workspace frame, with
//! the signed distance every check is built on.

use nalgebra::Point3;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, Shape, TriMesh, TriMeshFlags};

use crate::convert;
use crate::mesh::Mesh;

/// A shape as a workspace file describes it, in its own frame (metres).
///
/// Capsules and cylinders have their axis along the shape frame's z; boxes,
/// spheres and capsules are centred on its origin, and so are cylinders.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ShapeSpec {
    /// A box with these full edge lengths along x, y, z.
    Box {
        /// Edge lengths.
        size_m: Vector3<f64>,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius_m: f64,
    },
    /// A capsule: a segment of `length_m` along z, swept by a ball of `radius_m`.
    Capsule {
        /// Radius.
        radius_m: f64,
        /// Distance between the two cap centres.
        length_m: f64,
    },
    /// A cylinder of `length_m` along z.
    Cylinder {
        /// Radius.
        radius_m: f64,
        /// Height.
        length_m: f64,
    },
    /// A closed, outward-oriented triangle mesh (checked by [`Mesh::check`]).
    Mesh(Mesh),
}

pub(crate) enum Geometry {
    Ball(Ball),
    Cuboid(Cuboid),
    Capsule(Capsule),
    Cylinder(Cylinder),
    Mesh(Box<TriMesh>),
}

/// A parry shape placed in the workspace frame.
pub(crate) struct Solid {
    pub(crate) geometry: Geometry,
    /// Pose of the parry shape in the workspace frame (for a cylinder this
    /// includes the turn from parry's y axis onto the file's z axis).
    pub(crate) pose: Pose,
    /// The same pose as an isometry.
    pub(crate) iso: Isometry3<f64>,
    /// Bounding box in the workspace frame.
    pub(crate) aabb: Aabb,
}

impl Solid {
    /// Places `spec` at `X_FS` (the shape frame in the workspace frame).
    /// The spec must already be valid (positive sizes, checked mesh).
    pub(crate) fn new(spec: &ShapeSpec, X_FS: &Isometry3<f64>) -> Solid {
        let mut iso = *X_FS;
        let geometry = match spec {
            ShapeSpec::Box { size_m } => Geometry::Cuboid(Cuboid::new(convert::vector(&(size_m * 0.5)))),
            ShapeSpec::Sphere { radius_m } => Geometry::Ball(Ball::new(*radius_m)),
            ShapeSpec::Capsule { radius_m, length_m } => Geometry::Capsule(Capsule::new_z(length_m * 0.5, *radius_m)),
            ShapeSpec::Cylinder { radius_m, length_m } => {
                // parry's cylinder stands on y; turn y onto z (Rx(+90°) maps y to z).
                iso *= UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
                Geometry::Cylinder(Cylinder::new(length_m * 0.5, *radius_m))
            }
            ShapeSpec::Mesh(mesh) => {
                let vertices = mesh.vertices.iter().map(convert::point).collect();
                let trimesh = TriMesh::with_flags(vertices, mesh.triangles.clone(), TriMeshFlags::ORIENTED)
                    .expect("a checked mesh has triangles");
                Geometry::Mesh(Box::new(trimesh))
            }
        };
        let pose = convert::pose(&iso);
        let mut solid = Solid { geometry, pose, iso, aabb: Aabb::new_invalid() };
        solid.aabb = solid.shape().compute_aabb(&pose);
        solid
    }

    /// The parry shape, for shape casts.
    pub(crate) fn shape(&self) -> &dyn Shape {
        match &self.geometry {
            Geometry::Ball(s) => s,
            Geometry::Cuboid(s) => s,
            Geometry::Capsule(s) => s,
            Geometry::Cylinder(s) => s,
            Geometry::Mesh(s) => s.as_ref(),
        }
    }

    /// Signed distance from `p` to the surface: negative inside, exact for
    /// every shape (a mesh's inside test uses its pseudo-normals).
    ///
    /// Balls and capsules are measured here in closed form: parry's
    /// projection onto a ball divides by the distance to its centre, so at
    /// the centre itself (or on a capsule's axis) it returns NaN, and a NaN
    /// distance would compare as "not inside".
    #[inline]
    pub(crate) fn signed_distance(&self, p: Vector) -> f64 {
        let proj = match &self.geometry {
            Geometry::Ball(s) => return self.pose.inverse_transform_point(p).length() - s.radius,
            Geometry::Capsule(s) => {
                let q = self.pose.inverse_transform_point(p);
                let (a, b) = (s.segment.a, s.segment.b);
                let ab = b - a;
                let t = ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                return (q - (a + ab * t)).length() - s.radius;
            }
            Geometry::Cuboid(s) => s.project_point(&self.pose, p, false),
            Geometry::Cylinder(s) => s.project_point(&self.pose, p, false),
            Geometry::Mesh(s) => s.project_point(&self.pose, p, false),
        };
        let d = (proj.point - p).length();
        if proj.is_inside { -d } else { d }
    }

    /// A lower bound on the distance from `p` to the solid (0 inside its box).
    #[inline]
    pub(crate) fn distance_lower_bound(&self, p: Vector) -> f64 {
        self.aabb.distance_to_local_point(p, true)
    }

    /// True when `p` lies in the solid's bounding box (a cheap pre-test).
    #[inline]
    pub(crate) fn may_contain(&self, p: Vector) -> bool {
        self.aabb.contains_local_point(p)
    }

    /// A triangulation of the surface in the workspace frame, for drawing.
    #[cfg(feature = "plot")]
    pub(crate) fn tessellate(&self) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let (vertices, triangles) = match &self.geometry {
            Geometry::Ball(s) => s.to_trimesh(24, 12),
            Geometry::Cuboid(s) => s.to_trimesh(),
            Geometry::Capsule(s) => s.to_trimesh(24, 6),
            Geometry::Cylinder(s) => s.to_trimesh(32),
            Geometry::Mesh(s) => (s.vertices().to_vec(), s.indices().to_vec()),
        };
        (vertices.into_iter().map(|v| convert::to_point(self.pose * v)).collect(), triangles)
    }

    /// The solid's bounding box in the workspace frame.
    pub(crate) fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        (convert::to_point(self.aabb.mins), convert::to_point(self.aabb.maxs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3};

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    #[test]
    fn cylinder_axis_is_z() {
        let c = Solid::new(&ShapeSpec::Cylinder { radius_m: 0.1, length_m: 1.0 }, &at(0.0, 0.0, 0.0));
        assert!((c.signed_distance(Vector::new(0.0, 0.0, 0.45)) + 0.05).abs() < 1e-12);
        assert!((c.signed_distance(Vector::new(0.0, 0.3, 0.0)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn mesh_cube_matches_the_box() {
        let half = Vector3::new(0.2, 0.3, 0.4);
        let pose =
            Isometry3::from_parts(Translation3::new(0.5, -0.1, 0.2), UnitQuaternion::from_euler_angles(0.2, 0.4, 0.6));
        let boxed = Solid::new(&ShapeSpec::Box { size_m: half * 2.0 }, &pose);
        let meshed = Solid::new(&ShapeSpec::Mesh(crate::mesh::cuboid(half)), &pose);
        for i in 0..2000 {
            let f = |k: u32| ((i * 7919 + k * 104729) % 1000) as f64 / 1000.0 - 0.5;
            let p = pose * Point3::new(f(1) * 1.2, f(2) * 1.5, f(3) * 1.9);
            let (a, b) = (boxed.signed_distance(convert::point(&p)), meshed.signed_distance(convert::point(&p)));
            assert!((a - b).abs() < 1e-12, "{p}: box {a}, mesh {b}");
        }
    }
}
