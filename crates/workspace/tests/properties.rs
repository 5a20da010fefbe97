//! Property: no point inside any obstacle or keep-out zone is ever
//! reachable, for random workspaces of every shape kind, random poses and
//! random points (many of them drawn inside the shapes on purpose).
//!
//! "Inside" is decided here by an independent analytic test per shape in
//! its own frame, not by the crate under test.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use reachline_frames::{Base, Point};
use reachline_workspace::{ReasonCode, Workspace, file};

#[derive(Debug, Clone)]
enum Kind {
    Box([f64; 3]),
    Sphere(f64),
    Capsule(f64, f64),
    Cylinder(f64, f64),
    /// config/workspaces/meshes/cube.obj: a 0.2 m cube.
    Cube,
}

#[derive(Debug, Clone)]
struct Shape {
    kind: Kind,
    t: [f64; 3],
    rpy_deg: [f64; 3],
}

impl Shape {
    fn pose(&self) -> Isometry3<f64> {
        let r = self.rpy_deg.map(f64::to_radians);
        Isometry3::from_parts(
            Translation3::from(Vector3::from(self.t)),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        )
    }

    /// Strictly inside, by more than `eps`, decided in the shape's frame.
    fn contains(&self, p: &Point3<f64>, eps: f64) -> bool {
        let q = self.pose().inverse() * p;
        match self.kind {
            Kind::Box(s) => (0..3).all(|i| q[i].abs() < s[i] / 2.0 - eps),
            Kind::Sphere(r) => q.coords.norm() < r - eps,
            Kind::Capsule(r, l) => {
                let z = q.z.clamp(-l / 2.0, l / 2.0);
                (q.coords - Vector3::new(0.0, 0.0, z)).norm() < r - eps
            }
            Kind::Cylinder(r, l) => q.x.hypot(q.y) < r - eps && q.z.abs() < l / 2.0 - eps,
            Kind::Cube => (0..3).all(|i| q[i].abs() < 0.1 - eps),
        }
    }

    /// A point in the shape's bounding box, from unit coordinates in [-1, 1]^3.
    fn sample(&self, u: [f64; 3]) -> Point3<f64> {
        let half = match self.kind {
            Kind::Box(s) => Vector3::from(s) / 2.0,
            Kind::Sphere(r) => Vector3::repeat(r),
            Kind::Capsule(r, l) => Vector3::new(r, r, r + l / 2.0),
            Kind::Cylinder(r, l) => Vector3::new(r, r, l / 2.0),
            Kind::Cube => Vector3::repeat(0.1),
        };
        self.pose() * Point3::from(half.component_mul(&Vector3::from(u)))
    }

    fn toml(&self, table: &str, name: &str) -> String {
        let keys = match self.kind {
            Kind::Box(s) => format!("shape = \"box\"\nsize_m = {s:?}"),
            Kind::Sphere(r) => format!("shape = \"sphere\"\nradius_m = {r:?}"),
            Kind::Capsule(r, l) => format!("shape = \"capsule\"\nradius_m = {r:?}\nlength_m = {l:?}"),
            Kind::Cylinder(r, l) => format!("shape = \"cylinder\"\nradius_m = {r:?}\nlength_m = {l:?}"),
            Kind::Cube => "shape = \"mesh\"\nfile = \"meshes/cube.obj\"\nunits = \"m\"".to_owned(),
        };
        format!("[[{table}]]\nname = \"{name}\"\n{keys}\ntranslation_m = {:?}\nrpy_deg = {:?}\n", self.t, self.rpy_deg)
    }
}

fn size() -> impl Strategy<Value = f64> {
    0.05..0.6f64
}

fn shape() -> impl Strategy<Value = Shape> {
    let kind = prop_oneof![
        [size(), size(), size()].prop_map(Kind::Box),
        size().prop_map(Kind::Sphere),
        (size(), size()).prop_map(|(r, l)| Kind::Capsule(r, l)),
        (size(), size()).prop_map(|(r, l)| Kind::Cylinder(r, l)),
        Just(Kind::Cube),
    ];
    (kind, [-1.0..1.0f64, -1.0..1.0f64, -0.5..1.5f64], [-180.0..180.0f64, -90.0..90.0f64, -180.0..180.0f64])
        .prop_map(|(kind, t, rpy_deg)| Shape { kind, t, rpy_deg })
}

fn repo_workspaces() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces")
}

fn workspace(obstacles: &[Shape], zones: &[Shape], approach: bool, min_clearance: f64) -> Workspace<Base> {
    let mut toml = format!(
        "frame = \"arm_base\"\nmin_clearance_m = {min_clearance:?}\n\
         [[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.3]\ninner_radius_m = 0.1\nouter_radius_m = 2.0\n"
    );
    for (i, s) in obstacles.iter().enumerate() {
        toml.push_str(&s.toml("obstacle", &format!("obstacle_{i}")));
    }
    for (i, s) in zones.iter().enumerate() {
        toml.push_str(&s.toml("keep_out", &format!("zone_{i}")));
    }
    if approach {
        toml.push_str(
            "[approach]\nstandoff_m = 0.1\ndirection = [0.3, 0.0, -1.0]\n\
             [approach.gripper]\nshape = \"capsule\"\nradius_m = 0.02\nlength_m = 0.05\n",
        );
    }
    file::parse(&toml, &repo_workspaces().join("property.toml")).unwrap_or_else(|e| panic!("{e}\n{toml}"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn no_point_inside_an_obstacle_or_zone_is_reachable(
        obstacles in prop::collection::vec(shape(), 1..5),
        zones in prop::collection::vec(shape(), 0..3),
        approach in any::<bool>(),
        min_clearance in prop_oneof![Just(0.0), Just(0.01)],
        picks in prop::collection::vec((any::<prop::sample::Index>(), [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]), 40),
        free in prop::collection::vec([-2.0..2.0f64, -2.0..2.0f64, -1.5..2.5f64], 40),
    ) {
        let ws = workspace(&obstacles, &zones, approach, min_clearance);
        let all: Vec<&Shape> = obstacles.iter().chain(&zones).collect();
        // Points drawn in the shapes' boxes (mostly inside them) and anywhere.
        let mut points: Vec<Point3<f64>> = picks.iter().map(|(i, u)| all[i.index(all.len())].sample(*u)).collect();
        points.extend(free.iter().map(|p| Point3::from(*p)));
        // Every shape's centre is inside it, so each case checks inside points.
        points.extend(all.iter().map(|s| Point3::from(s.t)));
        let mut inside = 0;
        for p in &points {
            let v = ws.query(&Point::<Base>::from_nalgebra(*p));
            let in_zone = zones.iter().any(|z| z.contains(p, 1e-9));
            let in_obstacle = obstacles.iter().any(|o| o.contains(p, 1e-9));
            if in_zone {
                prop_assert_eq!(v.code(), Some(ReasonCode::KeepOut), "{:?} in a zone: {:?}", p, v);
            }
            if in_obstacle {
                inside += 1;
                prop_assert!(
                    matches!(v.code(), Some(ReasonCode::KeepOut | ReasonCode::InCollision)),
                    "{:?} in an obstacle: {:?}", p, v
                );
                prop_assert!(v.clearance_m().unwrap() < 0.0, "{:?}: {:?}", p, v);
            }
            if in_zone || in_obstacle {
                prop_assert!(!v.is_reachable());
            }
        }
        prop_assert!(inside >= 1, "the obstacles' centres are inside them");
    }
}
