//! Verdicts from an arm's URDF, checked by code other than the verdict's own:
//! - every accepted solution by the whole robot's forward kinematics from the root (not the
//!   solver's chain product), within the joint limits, with the tool on the approach;
//! - no `reachable` verdict, in random workspaces with random targets, whose solution collides
//!   when each link is its exact collision mesh (the verdict used the meshes' convex hulls).
#![allow(non_snake_case)] // monogram names (X_FL) are the convention

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Cuboid, TriMesh};
use proptest::prelude::*;
use reachline_frames::{Base, Point};
use reachline_workspace::{ReasonCode, Workspace, file};

fn config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config")
}

fn panda_cell() -> Workspace<Base> {
    file::load(&config().join("workspaces/table_top_panda.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn pose(X: &Isometry3<f64>) -> Pose {
    let t = X.translation.vector;
    let q = X.rotation.coords;
    Pose::from_parts(Vector::new(t.x, t.y, t.z), Rotation::from_xyzw(q.x, q.y, q.z, q.w))
}

/// Every reachable verdict's solution re-checked by forward kinematics of the whole robot.
fn check_solution(ws: &Workspace<Base>, p: &Point<Base>, q: &reachline_arm::Joints) {
    let arm = ws.arm().unwrap();
    let chain = arm.chain();
    let opt = arm.ik_options();
    assert!(chain.within_limits(q, 0.0), "{p:?}: a solution outside the joint limits: {q:?}");
    let poses = chain.robot.forward(&chain.full_configuration(q));
    let X_FT = arm.X_FB() * poses[chain.base].inverse() * poses[chain.tool];
    let dp = (X_FT.translation.vector - p.coords().coords).norm();
    assert!(dp <= opt.position_tolerance_m + 1e-12, "{p:?}: FK puts the tool {dp} m from the target");
    let axis = X_FT.rotation * arm.tool_axis().into_inner();
    let d = ws.approach_rule().unwrap().direction.into_inner();
    let tilt = axis.angle(&d);
    assert!(tilt <= arm.cone_rad() + opt.angle_tolerance_rad + 1e-9, "{p:?}: the tool is tilted {tilt} rad");
}

#[test]
fn every_reachable_verdict_on_the_table_checks_out_by_forward_kinematics() {
    let ws = panda_cell();
    let (mut reachable, mut n) = (0, 0);
    for i in 0..12 {
        for j in 0..12 {
            for k in 0..3 {
                let p = Point::new(0.1 + 0.07 * i as f64, -0.45 + 0.08 * j as f64, 0.03 + 0.15 * k as f64);
                let v = ws.query(&p);
                n += 1;
                if v.is_reachable() {
                    reachable += 1;
                    check_solution(&ws, &p, &v.arm.expect("a reachable verdict with an arm carries its solution").q);
                }
            }
        }
    }
    // A grid over the table: most of its near half is reachable top-down, its far corners not.
    assert!(reachable > n / 4 && reachable < n, "{reachable} of {n} reachable");
}

/// Each link's exact collision meshes, placed at `q`, in the workspace frame.
fn link_meshes(ws: &Workspace<Base>, q: &reachline_arm::Joints) -> Vec<(String, Pose, TriMesh)> {
    let arm = ws.arm().unwrap();
    let chain = arm.chain();
    let X_FL = arm.link_poses(q);
    let mut out = Vec::new();
    for (l, link) in chain.robot.links.iter().enumerate() {
        for c in &link.collisions {
            if let reachline_arm::Geometry::Mesh { mesh, .. } = &c.geometry {
                let v: Vec<Vector> = mesh.vertices.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
                let t: Vec<[u32; 3]> = mesh.triangles.clone();
                out.push((link.name.clone(), pose(&(X_FL[l] * c.X_LG)), TriMesh::new(v, t).unwrap()));
            }
        }
    }
    out
}

fn random_cell(boxes: &[([f64; 3], [f64; 3])], dir: &Path) -> (Workspace<Base>, Vec<(Pose, Cuboid)>) {
    let robots = config().join("robots/example-robot-data");
    let mut toml = format!(
        r#"frame = "arm_base"
[arm]
urdf = "{r}/robots/panda_description/urdf/panda.urdf"
srdf = "{r}/robots/panda_description/srdf/panda.srdf"
packages = {{ example-robot-data = "{r}" }}
base_link = "panda_link0"
tool_link = "panda_hand_tcp"
cone_deg = 25.0
hold = {{ panda_finger_joint1 = 0.04, panda_finger_joint2 = 0.04 }}
[approach]
standoff_m = 0.1
direction = [0.0, 0.0, -1.0]
[approach.gripper]
shape = "sphere"
radius_m = 0.03
"#,
        r = robots.display()
    );
    let mut solids = Vec::new();
    for (i, (c, s)) in boxes.iter().enumerate() {
        toml.push_str(&format!(
            "[[obstacle]]\nname = \"box{i}\"\nshape = \"box\"\nsize_m = [{}, {}, {}]\ntranslation_m = [{}, {}, {}]\n",
            s[0], s[1], s[2], c[0], c[1], c[2]
        ));
        solids.push((
            Pose::from_translation(Vector::new(c[0], c[1], c[2])),
            Cuboid::new(Vector::new(s[0] / 2.0, s[1] / 2.0, s[2] / 2.0)),
        ));
    }
    let path = dir.join("cell.toml");
    (file::parse(&toml, &path).unwrap_or_else(|e| panic!("{e}")), solids)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn no_reachable_verdict_has_a_solution_that_collides(
        boxes in prop::collection::vec(
            ([0.2..0.8_f64, -0.6..0.6_f64, 0.0..0.8_f64], [0.05..0.4_f64, 0.05..0.4_f64, 0.05..0.4_f64]),
            1..4,
        ),
        targets in prop::collection::vec([0.1..0.85_f64, -0.7..0.7_f64, 0.0..0.9_f64], 30),
    ) {
        let dir = std::env::temp_dir();
        let (ws, solids) = random_cell(&boxes, &dir);
        let arm = ws.arm().unwrap();
        let links = arm.chain().robot.links.len();
        for t in &targets {
            let p = Point::new(t[0], t[1], t[2]);
            let v = ws.query(&p);
            if !v.is_reachable() {
                if v.code() == Some(ReasonCode::ArmCollision) || v.code() == Some(ReasonCode::SelfCollision) {
                    prop_assert!(v.arm.is_some(), "a collision verdict names the solution it was found at");
                }
                continue;
            }
            let q = v.arm.unwrap().q;
            check_solution(&ws, &p, &q);
            // Exact meshes of every link that moves with the chain against every box.
            for (name, at, mesh) in link_meshes(&ws, &q) {
                if name == "panda_link0" {
                    continue; // the base stands where it is
                }
                for (bp, b) in &solids {
                    let hit = query::intersection_test(&at, &mesh, bp, b).unwrap().intersecting;
                    prop_assert!(!hit, "target {t:?} reachable, but {name} meets a box at {q:?}");
                }
            }
            prop_assert!(links > 0);
        }
    }
}

#[test]
fn the_shipped_ur10_map_rules_out_no_point_the_arm_reaches() {
    // The default pipeline's map: 5 cm voxels. Tool points of random configurations are
    // reachable (with some axis); the map's O(1) rule-out must never refuse one.
    let ws: Workspace<Base> =
        file::load(&config().join("workspaces/mobile_ur10.toml")).unwrap_or_else(|e| panic!("{e}"));
    let arm = ws.arm().unwrap();
    let map = arm.map().expect("mobile_ur10.toml names a map");
    assert_eq!(map.grid().voxel_m, 0.05);
    let chain = arm.chain();
    let ruled_out = (0..20_000u64)
        .map(|i| {
            nalgebra::Point3::from(
                chain.tool_pose(&reachline_arm::ik::random_configuration(chain, 70_000 + i)).translation.vector,
            )
        })
        .filter(|p| map.lookup(p) == reachline_arm::map::MapAnswer::Unreachable)
        .inspect(|p| eprintln!("ruled out: {p}"))
        .count();
    assert_eq!(ruled_out, 0, "the map rules out {ruled_out} of 20000 reachable tool points");
}
