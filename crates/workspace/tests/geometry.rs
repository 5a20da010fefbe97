//! Verdicts against geometry computed by hand: points 1 mm inside and 1 mm
//! outside every surface of every primitive, a closed cube mesh against the
//! box primitive, keep-out precedence, and approach sweeps that graze an
//! obstacle's edge.
#![allow(non_snake_case)] // monogram names (X_WB, p_W)

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use reachline_frames::{Base, Point, Stamp, Vector};
use reachline_workspace::{Blocker, FailureLabel, Reason, ReasonCode, Verdict, Workspace, file};

const MM: f64 = 1e-3;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Parses a workspace as if it were a file in config/workspaces (for mesh paths).
fn ws(toml: &str) -> Workspace<Base> {
    file::parse(toml, &repo().join("config/workspaces/test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn at(ws: &Workspace<Base>, x: f64, y: f64, z: f64) -> Verdict<'_, Base> {
    ws.query(&Point::new(x, y, z))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

const BIG_ENVELOPE: &str = r#"
frame = "arm_base"
[[envelope.shell]]
center_m = [0.0, 0.0, 0.0]
inner_radius_m = 0.0
outer_radius_m = 20.0
"#;

fn primitives() -> Workspace<Base> {
    ws(&format!(
        r#"{BIG_ENVELOPE}
[[obstacle]]
name = "box"
shape = "box"
size_m = [0.4, 0.6, 0.8]
translation_m = [1.0, 0.0, 0.0]
[[obstacle]]
name = "ball"
shape = "sphere"
radius_m = 0.25
translation_m = [0.0, 2.0, 0.0]
[[obstacle]]
name = "capsule"
shape = "capsule"
radius_m = 0.1
length_m = 0.6
translation_m = [0.0, -2.0, 0.0]
[[obstacle]]
name = "cylinder"
shape = "cylinder"
radius_m = 0.2
length_m = 0.5
translation_m = [-2.0, 0.0, 0.0]
[[obstacle]]
name = "tilted"
shape = "box"
size_m = [0.2, 0.2, 0.2]
translation_m = [0.0, 0.0, 3.0]
rpy_deg = [0.0, 0.0, 45.0]
"#
    ))
}

/// A point `d` metres outside (negative: inside) a surface, given a surface
/// point and its outward unit normal.
fn off(surface: [f64; 3], normal: [f64; 3], d: f64) -> Point<Base> {
    Point::from_nalgebra(Point3::from(surface) + Vector3::from(normal).normalize() * d)
}

#[test]
fn every_primitive_surface_at_one_millimetre() {
    let ws = primitives();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    // (obstacle, a point on its surface, the outward normal there)
    let surfaces: &[(&str, [f64; 3], [f64; 3])] = &[
        ("box", [1.2, 0.1, 0.2], [1.0, 0.0, 0.0]),
        ("box", [0.8, -0.1, 0.0], [-1.0, 0.0, 0.0]),
        ("box", [1.0, 0.3, 0.1], [0.0, 1.0, 0.0]),
        ("box", [1.1, -0.3, 0.0], [0.0, -1.0, 0.0]),
        ("box", [1.0, 0.0, 0.4], [0.0, 0.0, 1.0]),
        ("box", [0.9, 0.2, -0.4], [0.0, 0.0, -1.0]),
        ("ball", [0.0, 2.25, 0.0], [0.0, 1.0, 0.0]),
        ("ball", [0.25 * s, 2.0, -0.25 * s], [s, 0.0, -s]),
        ("capsule", [0.1, -2.0, 0.2], [1.0, 0.0, 0.0]), // the side
        ("capsule", [0.0, -2.0, 0.4], [0.0, 0.0, 1.0]), // the top cap's pole
        ("capsule", [0.0, -2.0 - 0.1 * s, -0.3 - 0.1 * s], [0.0, -s, -s]), // on the bottom cap, 45 degrees
        ("cylinder", [-1.8, 0.0, 0.1], [1.0, 0.0, 0.0]), // the side
        ("cylinder", [-2.0, -0.2, -0.2], [0.0, -1.0, 0.0]),
        ("cylinder", [-2.05, 0.05, 0.25], [0.0, 0.0, 1.0]), // the top face
        ("cylinder", [-2.0, 0.1, -0.25], [0.0, 0.0, -1.0]), // the bottom face
        ("tilted", [0.1 * s, 0.1 * s, 3.0], [s, s, 0.0]),   // a face turned 45 degrees about z
        ("tilted", [0.0, 0.0, 3.1], [0.0, 0.0, 1.0]),
    ];
    for &(name, p, n) in surfaces {
        let inside = ws.query(&off(p, n, -MM));
        assert_eq!(inside.reason, Some(Reason::InCollision { obstacle: name }), "{name} {p:?} inside: {inside:?}");
        assert!(close(inside.clearance_m().unwrap(), -MM, 1e-12), "{name} {p:?}: {inside:?}");
        let outside = ws.query(&off(p, n, MM));
        assert!(outside.is_reachable(), "{name} {p:?} outside: {outside:?}");
        assert!(close(outside.clearance_m().unwrap(), MM, 1e-12), "{name} {p:?}: {outside:?}");
        assert_eq!(outside.obstacle(), Some(name));
    }
}

#[test]
fn the_surface_itself_is_contact() {
    let ws = primitives();
    let v = at(&ws, 1.2, 0.0, 0.0);
    assert_eq!(v.code(), Some(ReasonCode::InCollision));
    assert_eq!(v.clearance_m(), Some(0.0));
}

#[test]
fn shell_surfaces_at_one_millimetre() {
    let ws = ws(r#"
frame = "arm_base"
[[envelope.shell]]
center_m = [0.0, 0.0, 0.3]
inner_radius_m = 0.2
outer_radius_m = 0.8
z_min_m = 0.0
z_max_m = 0.9
cuts = [ { point_m = [-0.1, 0.0, 0.0], normal = [-2.0, 0.0, 0.0] } ]
"#);
    // (a point on the boundary, the outward normal of the envelope there)
    let boundaries: &[([f64; 3], [f64; 3])] = &[
        ([0.8, 0.0, 0.3], [1.0, 0.0, 0.0]),   // outer sphere
        ([0.0, -0.8, 0.3], [0.0, -1.0, 0.0]), // outer sphere
        ([0.2, 0.0, 0.3], [-1.0, 0.0, 0.0]),  // inner sphere, the envelope is outside it
        ([0.0, 0.0, 0.5], [0.0, 0.0, -1.0]),  // inner sphere from above
        ([-0.1, 0.5, 0.3], [-1.0, 0.0, 0.0]), // the cut
        ([0.5, 0.0, 0.0], [0.0, 0.0, -1.0]),  // the floor of the band
        ([0.3, 0.2, 0.9], [0.0, 0.0, 1.0]),   // the ceiling of the band
    ];
    for &(p, n) in boundaries {
        let inside = ws.query(&off(p, n, -MM));
        assert!(inside.is_reachable(), "{p:?}: {inside:?}");
        assert!(close(inside.margin_m.unwrap(), MM, 1e-12), "{p:?}: {inside:?}");
        let outside = ws.query(&off(p, n, MM));
        assert_eq!(outside.code(), Some(ReasonCode::OutsideEnvelope), "{p:?}");
        assert!(close(outside.margin_m.unwrap(), -MM, 1e-12), "{p:?}: {outside:?}");
        assert_eq!(outside.failure_label(), Some(FailureLabel::Planning));
        assert_eq!(outside.nearest, None, "no obstacles, no clearance");
    }
}

/// The signed distance to an axis-aligned box of half extents `h` centred on the origin.
fn box_sdf(p: Vector3<f64>, h: Vector3<f64>) -> f64 {
    let q = p.abs() - h;
    q.sup(&Vector3::zeros()).norm() + q.max().min(0.0)
}

/// Points near the 0.2 m cube's faces, edges and corners, and far away.
fn probes() -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                let c = |n: i32| -0.12 + 0.03 * n as f64;
                out.push(Vector3::new(c(i), c(j), c(k)));
            }
        }
    }
    for d in [-MM, MM] {
        out.push(Vector3::new(0.1 + d, 0.03, -0.02)); // a face
        out.push(Vector3::new(0.1 + d, 0.1 + d, 0.0)); // an edge
        out.push(Vector3::new(0.1 + d, -0.1 - d, 0.1 + d)); // a corner
    }
    out.push(Vector3::new(3.0, -2.0, 1.0));
    out
}

#[test]
fn closed_cube_mesh_agrees_with_the_box_primitive() {
    // As obstacles, posed the same way (turned and moved), from the OBJ and as a box.
    let pose = "translation_m = [0.3, -0.2, 0.5]\nrpy_deg = [10.0, -20.0, 35.0]";
    let ws = ws(&format!(
        "{BIG_ENVELOPE}\n[[obstacle]]\nname = \"mesh\"\nshape = \"mesh\"\nfile = \"meshes/cube.obj\"\nunits = \"m\"\n{pose}\n"
    ));
    let boxed = self::ws(&format!(
        "{BIG_ENVELOPE}\n[[obstacle]]\nname = \"box\"\nshape = \"box\"\nsize_m = [0.2, 0.2, 0.2]\n{pose}\n"
    ));
    let X = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.3, -0.2, 0.5),
        reachline_frames::rotation::from_rpy(10f64.to_radians(), -20f64.to_radians(), 35f64.to_radians()).unwrap(),
    );
    for q in probes() {
        let p = Point::from_nalgebra(X * Point3::from(q));
        let (m, b) = (ws.query(&p), boxed.query(&p));
        let want = box_sdf(q, Vector3::repeat(0.1));
        assert!(close(m.clearance_m().unwrap(), want, 1e-12), "{q}: mesh {:?} want {want}", m.clearance_m());
        assert!(close(b.clearance_m().unwrap(), want, 1e-12), "{q}: box {:?} want {want}", b.clearance_m());
        assert_eq!(m.is_reachable(), b.is_reachable(), "{q}");
    }

    // As the envelope: the margin is minus the signed distance.
    let env = self::ws(
        "frame = \"arm_base\"\n[[envelope.mesh]]\nname = \"cube\"\nfile = \"meshes/cube.obj\"\nunits = \"m\"\n",
    );
    for q in probes() {
        let v = env.query(&Point::from_nalgebra(Point3::from(q)));
        let want = -box_sdf(q, Vector3::repeat(0.1));
        assert!(close(v.margin_m.unwrap(), want, 1e-12), "{q}: {v:?} want {want}");
        assert_eq!(v.is_reachable(), want >= 0.0, "{q}");
    }
}

#[test]
fn stl_and_millimetres_load_the_same_cube() {
    // The cube written as binary STL in millimetres, triangle corners unshared.
    let obj = reachline_workspace::Mesh::load(
        &repo().join("config/workspaces/meshes/cube.obj"),
        reachline_workspace::MeshUnits::Metre,
    )
    .unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("stl_cube");
    std::fs::create_dir_all(&dir).unwrap();
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&(obj.triangles.len() as u32).to_le_bytes());
    for t in &obj.triangles {
        stl.extend_from_slice(&[0u8; 12]);
        for &i in t {
            for c in obj.vertices[i as usize].iter() {
                stl.extend_from_slice(&((c * 1000.0) as f32).to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(dir.join("cube_mm.stl"), stl).unwrap();
    let toml = format!(
        "{BIG_ENVELOPE}\n[[obstacle]]\nname = \"stl\"\nshape = \"mesh\"\nfile = \"cube_mm.stl\"\nunits = \"mm\"\n"
    );
    let ws = file::parse::<Base>(&toml, &dir.join("ws.toml")).unwrap();
    for q in probes() {
        let v = ws.query(&Point::from_nalgebra(Point3::from(q)));
        assert!(close(v.clearance_m().unwrap(), box_sdf(q, Vector3::repeat(0.1)), 1e-12), "{q}");
    }
}

#[test]
fn keep_out_takes_precedence_over_every_other_reason() {
    let ws = ws(r#"
frame = "arm_base"
[[envelope.shell]]
center_m = [0.0, 0.0, 0.0]
inner_radius_m = 0.0
outer_radius_m = 1.0
[[obstacle]]
name = "pillar"
shape = "box"
size_m = [0.2, 0.2, 2.0]
translation_m = [1.0, 0.0, 0.0]
[[keep_out]]
name = "person"
shape = "cylinder"
radius_m = 0.3
length_m = 2.0
translation_m = [1.0, 0.0, 0.0]
[approach]
standoff_m = 0.2
direction = [1.0, 0.0, 0.0]   # towards the zone: every sweep into it is blocked
[approach.gripper]
shape = "sphere"
radius_m = 0.0005
"#);
    // Inside the zone and the obstacle, outside the envelope: keep_out.
    let v = at(&ws, 1.05, 0.0, 0.0);
    assert_eq!(v.reason, Some(Reason::KeepOut { zone: "person" }));
    assert_eq!(v.obstacle(), Some("person"));
    assert!(v.clearance_m().unwrap() < 0.0 && v.margin_m.unwrap() < 0.0, "both still reported: {v:?}");
    // In the zone with plenty of clearance, inside the envelope: still keep_out.
    let v = at(&ws, 0.75, 0.0, 0.0);
    assert!(v.margin_m.unwrap() > 0.2 && v.clearance_m().unwrap() > 0.05);
    assert_eq!(v.code(), Some(ReasonCode::KeepOut), "not approach_blocked, though the sweep enters the zone too");
    // 1 mm outside the zone's side (radius 0.3 about x = 1): the zone is no reason.
    let v = at(&ws, 0.699, 0.0, 0.0);
    assert!(v.is_reachable(), "{v:?}");
    let v = at(&ws, 0.701, 0.0, 0.0);
    assert_eq!(v.code(), Some(ReasonCode::KeepOut));
    // Inside the obstacle but not the zone is impossible here; outside the
    // zone, collision comes before the envelope.
    let v = at(&ws, 1.0, 0.0, 1.5);
    assert_eq!(v.code(), Some(ReasonCode::OutsideEnvelope), "above both, outside the envelope");
}

#[test]
fn collision_comes_before_the_envelope_and_the_envelope_before_the_approach() {
    let ws = ws(r#"
frame = "arm_base"
min_clearance_m = 0.01
[[envelope.shell]]
center_m = [0.0, 0.0, 0.0]
inner_radius_m = 0.0
outer_radius_m = 1.5
[[obstacle]]
name = "slab"
shape = "box"
size_m = [4.0, 4.0, 0.1]
translation_m = [0.0, 0.0, 0.95]
[approach]
standoff_m = 0.3
direction = [0.0, 0.0, -1.0]
[approach.gripper]
shape = "sphere"
radius_m = 0.02
"#);
    // Inside the slab (z 0.9..1.0) and outside the envelope: in_collision.
    assert_eq!(at(&ws, 1.4, 0.0, 0.95).code(), Some(ReasonCode::InCollision));
    // 9 mm below the slab: closer than min_clearance_m = 0.01.
    let v = at(&ws, 0.0, 0.0, 0.891);
    assert_eq!(v.reason, Some(Reason::InCollision { obstacle: "slab" }));
    assert!(close(v.clearance_m().unwrap(), 0.009, 1e-12));
    // 11 mm below: clear, inside the envelope, but the gripper comes down through the slab.
    let v = at(&ws, 0.0, 0.0, 0.889);
    match &v.reason {
        Some(Reason::ApproachBlocked(hit)) => {
            assert_eq!(hit.blocker, Blocker::Obstacle("slab"));
            // From z = 1.189 down until the ball (2 cm) sits on the slab's top z = 1.0.
            assert!(close(hit.travelled_m, 1.189 - 1.02, 1e-6), "{hit:?}");
        }
        other => panic!("{other:?}"),
    }
}

/// A ball gripper of radius 5 cm lowered 0.5 m past a ledge whose top edge runs along y at x = 0.5, z = 0.6.
fn ledge() -> Workspace<Base> {
    ws(&format!(
        r#"{BIG_ENVELOPE}
[[obstacle]]
name = "ledge"
shape = "box"
size_m = [0.2, 1.0, 0.2]
translation_m = [0.6, 0.0, 0.5]
[approach]
standoff_m = 0.5
direction = [0.0, 0.0, -1.0]
[approach.gripper]
shape = "sphere"
radius_m = 0.05
"#
    ))
}

#[test]
fn a_sweep_that_misses_an_edge_by_one_millimetre_is_free() {
    let ws = ledge();
    // The ball's centre passes 51 mm from the ledge's face x = 0.5.
    let v = at(&ws, 0.5 - 0.05 - MM, 0.0, 0.3);
    assert!(v.is_reachable(), "{v:?}");
    // Past the ledge's corner diagonally: 1 mm clear of the vertex (0.5, 0.5, 0.6).
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let r = 0.05 + MM;
    let v = at(&ws, 0.5 - r * s, 0.5 + r * s, 0.3);
    assert!(v.is_reachable(), "{v:?}");
}

#[test]
fn a_sweep_that_grazes_an_edge_by_one_millimetre_is_blocked_where_computed() {
    let ws = ledge();
    // The ball's centre comes down 49 mm from the edge line: it touches the
    // edge when the centre is sqrt(0.05^2 - 0.049^2) above it.
    let v = at(&ws, 0.5 - 0.05 + MM, 0.0, 0.3);
    let Some(Reason::ApproachBlocked(hit)) = &v.reason else { panic!("{v:?}") };
    assert_eq!(hit.blocker, Blocker::Obstacle("ledge"));
    let z_contact = 0.6 + (0.05f64.powi(2) - 0.049f64.powi(2)).sqrt();
    assert!(close(hit.tcp.coords().z, z_contact, 1e-6), "{hit:?} want z {z_contact}");
    assert!(close(hit.travelled_m, 0.8 - z_contact, 1e-6), "{hit:?}");
    assert!((hit.contact.coords() - Point3::new(0.5, 0.0, 0.6)).norm() < 1e-6, "{hit:?}");
    assert_eq!(v.obstacle(), Some("ledge"));
    assert_eq!(v.failure_label(), Some(FailureLabel::Planning));
    // And 1 mm inside the corner's reach diagonally.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let r = 0.05 - MM;
    let v = at(&ws, 0.5 - r * s, 0.5 + r * s, 0.3);
    let Some(Reason::ApproachBlocked(hit)) = &v.reason else { panic!("{v:?}") };
    assert!((hit.contact.coords() - Point3::new(0.5, 0.5, 0.6)).norm() < 1e-6, "{hit:?}");
}

#[test]
fn a_normal_turns_the_approach_and_a_turned_gripper_grazes_too() {
    // A capsule gripper behind the tool centre point, and a post whose
    // vertical edge at (x, y) = (0.6, 0.1) stands beside a horizontal approach.
    let ws = ws(&format!(
        r#"{BIG_ENVELOPE}
[[obstacle]]
name = "post"
shape = "box"
size_m = [0.1, 0.2, 2.0]
translation_m = [0.65, 0.2, 0.0]
[approach]
standoff_m = 0.3
direction = [0.0, 0.0, -1.0]
[approach.gripper]
shape = "capsule"
radius_m = 0.03
length_m = 0.1
translation_m = [0.0, 0.0, -0.08]   # segment from -0.13 to -0.03, so the front cap ends at the TCP
"#
    ));
    // A target on a surface facing -x is approached along +x, from x = 0.6 to 0.9.
    let n = Vector::<Base>::new(-2.0, 0.0, 0.0);
    // 31 mm from the post's side y = 0.1: the 30 mm capsule slides past.
    let v = ws.query_with_normal(&Point::new(0.9, 0.1 - 0.031, 0.0), Some(&n));
    assert!(v.is_reachable(), "{v:?}");
    // 29 mm: the front cap (centre 30 mm behind the TCP) meets the edge when
    // its centre is sqrt(0.03^2 - 0.029^2) short of x = 0.6.
    let v = ws.query_with_normal(&Point::new(0.9, 0.1 - 0.029, 0.0), Some(&n));
    let Some(Reason::ApproachBlocked(hit)) = &v.reason else { panic!("{v:?}") };
    let tcp_x = 0.6 - (0.03f64.powi(2) - 0.029f64.powi(2)).sqrt() + 0.03;
    assert!(close(hit.tcp.coords().x, tcp_x, 1e-6), "{hit:?} want x {tcp_x}");
    assert!(close(hit.travelled_m, tcp_x - 0.6, 1e-6), "{hit:?}");
    assert!(close(hit.contact.coords().x, 0.6, 1e-6) && close(hit.contact.coords().y, 0.1, 1e-6), "{hit:?}");
    // Without the normal the same target is approached from above, beside the post: free.
    assert!(at(&ws, 0.9, 0.1 - 0.029, 0.0).is_reachable());
    // A zero normal is bad input, a perception error.
    let v = ws.query_with_normal(&Point::new(0.5, 0.0, 0.0), Some(&Vector::new(0.0, 0.0, 0.0)));
    assert_eq!(v.code(), Some(ReasonCode::InvalidInput));
    assert_eq!(v.failure_label(), Some(FailureLabel::Perception));
}

#[test]
fn the_standoff_point_must_be_in_the_envelope_and_zones_block_sweeps() {
    let ws = ws(r#"
frame = "arm_base"
[[envelope.shell]]
center_m = [0.0, 0.0, 0.0]
inner_radius_m = 0.0
outer_radius_m = 1.0
[[keep_out]]
name = "hand"
shape = "sphere"
radius_m = 0.1
translation_m = [0.0, 0.0, 0.5]
[approach]
standoff_m = 0.5
direction = [0.0, 0.0, -1.0]
[approach.gripper]
shape = "sphere"
radius_m = 0.01
"#);
    // 0.6 m up: the standoff point at 1.1 m is out of reach.
    let v = at(&ws, 0.0, 0.3, 0.6);
    let Some(Reason::ApproachBlocked(hit)) = &v.reason else { panic!("{v:?}") };
    assert_eq!(hit.blocker, Blocker::StandoffOutsideEnvelope);
    assert_eq!(v.obstacle(), None);
    // Below the hand: the gripper would come down through it.
    let v = at(&ws, 0.0, 0.0, 0.25);
    let Some(Reason::ApproachBlocked(hit)) = &v.reason else { panic!("{v:?}") };
    assert_eq!(hit.blocker, Blocker::KeepOut("hand"));
    assert!(close(hit.tcp.coords().z, 0.5 + 0.1 + 0.01, 1e-6), "{hit:?}");
    assert!(close(hit.travelled_m, 0.75 - 0.61, 1e-6), "{hit:?}");
    assert_eq!(v.obstacle(), Some("hand"));
}

#[test]
fn invalid_input_and_frames() {
    let ws: Workspace<Base> = file::load(&repo().join("config/workspaces/mobile_manipulator.toml")).unwrap();
    let tree =
        reachline_frames::tree::file::load(&repo().join("config/workspaces/mobile_manipulator_frames.toml")).unwrap();
    assert_eq!(at(&ws, f64::NAN, 0.0, 0.0).code(), Some(ReasonCode::InvalidInput));
    assert_eq!(at(&ws, 0.0, f64::INFINITY, 0.0).failure_label(), Some(FailureLabel::Perception));
    // At t = 2 s base_link is at (3, 1) turned 90 degrees left, and arm_base
    // is 0.1 m ahead of it and 0.45 m up: a point 0.4 m ahead of the arm
    // base, 0.2 m up, is at world (3, 1 + 0.5, 0.65).
    let t = Stamp::from_secs_f64(2.0).unwrap();
    let from_world = ws.query_from(&tree, "world", t, Point3::new(3.0, 1.5, 0.65), None);
    let direct = at(&ws, 0.4, 0.0, 0.2);
    assert!(direct.is_reachable(), "{direct:?}");
    assert_eq!(from_world.code(), direct.code());
    assert!(close(from_world.margin_m.unwrap(), direct.margin_m.unwrap(), 1e-12));
    let (p, _) = ws.locate(&tree, "world", t, Point3::new(3.0, 1.5, 0.65), None).unwrap();
    assert!((p.coords() - Point3::new(0.4, 0.0, 0.2)).norm() < 1e-12, "{p:?}");
    // Unknown frames and times outside the odometry are state errors.
    let v = ws.query_from(&tree, "nowhere", t, Point3::origin(), None);
    assert_eq!((v.code(), v.failure_label()), (Some(ReasonCode::InvalidInput), Some(FailureLabel::State)));
    let late = Stamp::from_secs_f64(5.0).unwrap();
    let v = ws.query_from(&tree, "world", late, Point3::new(3.0, 1.5, 0.65), None);
    assert_eq!(v.failure_label(), Some(FailureLabel::State), "{v:?}");
}

#[test]
fn millimetres_survive_a_world_far_from_the_origin() {
    // A base 5 km from the world origin: the point is moved into arm_base in
    // f64 first, so 1 mm either side of an obstacle face is still resolved.
    let ws = primitives();
    let mut tree = reachline_frames::FrameTree::new(0);
    let X_world_base = nalgebra::Isometry3::translation(5000.0, -3000.0, 0.0);
    tree.set_static("world", "arm_base", X_world_base, None, reachline_frames::tree::Provenance::si("test")).unwrap();
    for (d, reachable) in [(MM, true), (-MM, false)] {
        let p_W = X_world_base * Point3::new(1.2 + d, 0.1, 0.2);
        let v = ws.query_from(&tree, "world", Stamp(0), p_W, None);
        assert_eq!(v.is_reachable(), reachable);
        assert!(close(v.clearance_m().unwrap(), d, 1e-9), "{v:?}");
    }
}

/// parry's `Ball::project_local_point` divides by the distance to the
/// centre, so the centre itself projects to NaN; a NaN clearance compares
/// as "not inside" and the centre of a sphere obstacle came out reachable
/// (found by the property test).
#[test]
fn regression_sphere_centre_and_capsule_axis_are_inside() {
    let ws = ws(&format!(
        r#"{BIG_ENVELOPE}
[[obstacle]]
name = "ball"
shape = "sphere"
radius_m = 0.05
translation_m = [1.0, 0.0, 0.0]
[[obstacle]]
name = "capsule"
shape = "capsule"
radius_m = 0.05
length_m = 0.4
translation_m = [-1.0, 0.0, 0.0]
[[keep_out]]
name = "zone"
shape = "sphere"
radius_m = 0.1
translation_m = [0.0, 1.0, 0.0]
"#
    ));
    let v = at(&ws, 1.0, 0.0, 0.0);
    assert_eq!(v.reason, Some(Reason::InCollision { obstacle: "ball" }));
    assert_eq!(v.clearance_m(), Some(-0.05));
    for z in [-0.2, 0.0, 0.13, 0.2] {
        let v = at(&ws, -1.0, 0.0, z);
        assert_eq!(v.reason, Some(Reason::InCollision { obstacle: "capsule" }), "z {z}");
        assert!(close(v.clearance_m().unwrap(), -0.05, 1e-12), "{v:?}");
    }
    assert_eq!(at(&ws, 0.0, 1.0, 0.0).reason, Some(Reason::KeepOut { zone: "zone" }));
}

/// The envelope's bounds hold every point the envelope holds (a grid over each shipped
/// workspace, the mesh envelope included), and a shell's bounds are its sphere cut to its band.
#[test]
fn every_point_inside_the_envelope_is_within_its_bounds() {
    let root = repo().join("config/workspaces");
    for name in ["table_top_arm.toml", "mobile_manipulator.toml", "mobile_long_reach.toml"] {
        let ws: Workspace<Base> = reachline_workspace::file::load(&root.join(name)).unwrap();
        let (mut inside, step) = (0, 0.05);
        for i in -40..=40 {
            for j in -40..=40 {
                for k in -20..=40 {
                    let p = Point::new(i as f64 * step, j as f64 * step, k as f64 * step);
                    if ws.margin_m(&p) >= 0.0 {
                        inside += 1;
                        assert!(ws.within_envelope_bounds(&p, 0.0), "{name}: {:?} is inside, not within", p.coords());
                    }
                }
            }
        }
        assert!(inside > 1000, "{name}: the grid saw the envelope ({inside} points)");
        assert!(!ws.within_envelope_bounds(&Point::new(50.0, 0.0, 0.5), 0.0), "{name}");
    }
    let shell = ws(
        "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.2]\ninner_radius_m = 0.2\nouter_radius_m = 1.0\nz_min_m = -0.3\n",
    );
    for (p, within) in [
        ([0.999, 0.0, 0.2], true),
        ([1.001, 0.0, 0.2], false),
        ([0.0, -0.999, 0.2], true),
        ([0.0, 0.0, 1.199], true),
        ([0.0, 0.0, 1.201], false),
        ([0.0, 0.0, -0.299], true),
        ([0.0, 0.0, -0.301], false),
    ] {
        assert_eq!(shell.within_envelope_bounds(&Point::new(p[0], p[1], p[2]), 0.0), within, "{p:?}");
    }
    assert!(shell.within_envelope_bounds(&Point::new(1.001, 0.0, 0.2), 0.002), "the slack grows the box");
}
