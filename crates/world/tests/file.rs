//! World files: every shipped file loads and makes sense, and bad files are
//! refused naming the file, the entry, the key and the value.
#![allow(non_snake_case)] // monogram names (X_BC) are the point

use std::path::{Path, PathBuf};

use reachline_world::{Visibility, World, WorldFileError};

fn worlds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds")
}

const GOOD: &str = r#"
seed = 3
background_rgb = [0, 0, 0]
[camera]
resolution = [64, 48]
fx = 50.0
fy = 50.0
cx = 31.5
cy = 23.5
frame_rate_hz = 30.0
[robot]
state_rate_hz = 200.0
trajectory = { kind = "waypoints", waypoints = [{ t_s = 0.0, translation_m = [0.0, 0.0, 0.0] }, { t_s = 1.0, translation_m = [1.0, 0.0, 0.0], rpy_deg = [0.0, 0.0, 10.0] }] }
[mount]
translation_m = [0.0, 0.0, 0.5]
link_rpy_deg = [0.0, 10.0, 0.0]
[[object]]
name = "ball"
shape = "sphere"
centre_m = [3.0, 0.0, 0.5]
radius_m = 0.2
rgb = [255, 0, 0]
"#;

fn parse(text: &str) -> Result<World, WorldFileError> {
    World::parse(text, &worlds_dir().join("bad_world.toml"))
}

/// The error message of `GOOD` with `from` replaced by `to`.
fn refused(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    match parse(&GOOD.replacen(from, to, 1)) {
        Ok(_) => panic!("accepted {to}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_good_file_loads() {
    let w = parse(GOOD).unwrap();
    assert_eq!(w.spec().objects.len(), 1);
    assert_eq!(w.spec().depth_scale.units_per_metre(), 1000.0);
    assert!((w.X_WB(reachline_frames::Stamp::from_nanos(500_000_000)).translation().coords().x - 0.5).abs() < 1e-12);
}

#[test]
fn bad_files_are_refused_naming_the_key() {
    let cases: &[(&str, &str, &[&str])] = &[
        // Unknown keys, at each level.
        ("radius_m = 0.2", "radius = 0.2", &["bad_world.toml", "radius"]),
        ("seed = 3", "seed = 3\nsede = 4", &["sede"]),
        ("frame_rate_hz = 30.0", "frame_rate_hz = 30.0\nfps = 30", &["fps"]),
        // Values, naming entry, key and value.
        ("radius_m = 0.2", "radius_m = -0.2", &["bad_world.toml", "object[0] (ball)", "radius_m", "-0.2"]),
        (
            "radius_m = 0.2",
            "radius_m = 0.2\nsize_m = [1.0, 1.0, 1.0]",
            &["object[0] (ball)", "size_m", "does not apply"],
        ),
        ("shape = \"sphere\"", "shape = \"cone\"", &["object[0] (ball)", "shape", "cone"]),
        ("frame_rate_hz = 30.0", "frame_rate_hz = 0.0", &["[camera]", "frame_rate_hz", "0"]),
        ("state_rate_hz = 200.0", "state_rate_hz = 10.0", &["[robot]", "state_rate_hz", "10"]),
        ("{ t_s = 1.0,", "{ t_s = 0.0,", &["[robot.trajectory]", "waypoints", "waypoints[1]", "later"]),
        ("kind = \"waypoints\"", "kind = \"spiral\"", &["[robot.trajectory]", "kind", "spiral"]),
        (
            "link_rpy_deg = [0.0, 10.0, 0.0]",
            "link_rpy_deg = [0.0, 10.0, 0.0]\nrpy_deg = [0.0, 0.0, 0.0]",
            &["[mount]", "rotation", "exactly one"],
        ),
        (
            "link_rpy_deg = [0.0, 10.0, 0.0]",
            "quaternion_xyzw = [0.0, 0.0, 0.0, 2.0]",
            &["[mount]", "quaternion_xyzw", "quaternion norm"],
        ),
        ("fx = 50.0", "fx = -50.0", &["[camera]", "fx", "-50"]),
        ("fx = 50.0", "", &["[camera]", "fx", "missing"]),
        (
            "frame_rate_hz = 30.0",
            "frame_rate_hz = 30.0\ndistortion = [0.1, 0.2]",
            &["[camera]", "distortion", "2 coefficients"],
        ),
        (
            "frame_rate_hz = 30.0",
            "frame_rate_hz = 30.0\ndepth_range_m = [0.1, 80.0]",
            &["[camera]", "depth_range_m", "65535"],
        ),
        (
            "frame_rate_hz = 30.0",
            "frame_rate_hz = 30.0\ndepth_noise = { a_m = -0.001, b_per_m = 0.0 }",
            &["[camera]", "depth_noise.a_m", "-0.001"],
        ),
        (
            "resolution = [64, 48]",
            "file = \"../cameras/realsense_d435i_ir_left.yaml\"\nresolution = [64, 48]",
            &["[camera]", "resolution", "does not apply"],
        ),
        ("rgb = [255, 0, 0]", "rgb = [256, 0, 0]", &["bad_world.toml", "rgb"]),
    ];
    for (from, to, needles) in cases {
        let msg = refused(from, to);
        for needle in *needles {
            assert!(msg.contains(needle), "{to:?}: message lacks {needle:?}: {msg}");
        }
    }
}

#[test]
fn a_missing_camera_file_names_it() {
    let text = GOOD.replace(
        "resolution = [64, 48]\nfx = 50.0\nfy = 50.0\ncx = 31.5\ncy = 23.5\n",
        "file = \"no_such_camera.yaml\"\n",
    );
    let msg = parse(&text).err().unwrap().to_string();
    assert!(msg.contains("bad_world.toml") && msg.contains("`file`") && msg.contains("no_such_camera.yaml"), "{msg}");
}

#[test]
fn duplicate_object_names_are_refused() {
    let text = format!(
        "{GOOD}\n[[object]]\nname = \"ball\"\nshape = \"sphere\"\ncentre_m = [1.0, 0.0, 0.0]\nradius_m = 0.1\nrgb = [0, 0, 255]\n"
    );
    let msg = parse(&text).err().unwrap().to_string();
    assert!(msg.contains("object[1] (ball)") && msg.contains("unique"), "{msg}");
}

#[test]
fn every_shipped_world_loads_and_keeps_objects_in_view() {
    let mut files: Vec<_> = std::fs::read_dir(worlds_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 2, "{files:?}");
    for path in &files {
        let world = World::load(path).unwrap_or_else(|e| panic!("{e}"));
        let spec = world.spec();
        assert_eq!((world.camera().width(), world.camera().height()), (640, 480), "{}", path.display());
        assert_eq!(spec.frame_rate_hz, 30.0);
        assert!(spec.state_rate_hz > spec.frame_rate_hz);
        assert!((3..=5).contains(&spec.objects.len()));
        // The image calibration world looks down at a target on the floor; its balls only
        // come into view now and then.
        if path.ends_with("calibration_board.toml") {
            continue;
        }
        // Over one lap (24 s), at least three objects are visible in every frame and
        // every object is visible in some frame.
        let mut seen = vec![false; spec.objects.len()];
        for n in (0..720).step_by(6) {
            let truth = world.truth(world.frame_time(n));
            let visible: Vec<_> = truth.objects.iter().filter(|o| o.view().is_some()).collect();
            assert!(visible.len() >= 3, "{} frame {n}: {} visible", path.display(), visible.len());
            for o in &truth.objects {
                seen[o.index] |= matches!(o.visibility, Visibility::Visible(_));
            }
        }
        assert!(seen.iter().all(|s| *s), "{}: {seen:?}", path.display());
    }
    // The calibration world is the default world with a wrong configured extrinsic.
    let default = World::load(&worlds_dir().join("default.toml")).unwrap();
    let calibration = World::load(&worlds_dir().join("calibration.toml")).unwrap();
    assert_eq!(default.X_BC_true().isometry(), default.X_BC_configured().isometry());
    assert_eq!(default.X_BC_true().isometry(), calibration.X_BC_true().isometry());
    let off = calibration.X_BC_true().inverse() * calibration.X_BC_configured();
    let moved = (calibration.X_BC_configured().translation() - calibration.X_BC_true().translation()).norm();
    assert!((moved - (0.02f64.powi(2) + 0.01f64.powi(2) + 0.015f64.powi(2)).sqrt()).abs() < 1e-12, "{moved}");
    assert!(off.rotation().angle() > 1f64.to_radians());
}

#[test]
fn the_default_camera_looks_forward_and_down() {
    let world = World::load(&worlds_dir().join("default.toml")).unwrap();
    let X_BC = world.X_BC_true();
    // Optical z (the viewing direction) in the body: forward, pitched 25 degrees down.
    let z = X_BC.rotation() * nalgebra::Vector3::z();
    let expected = nalgebra::Vector3::new(25f64.to_radians().cos(), 0.0, -25f64.to_radians().sin());
    assert!((z - expected).norm() < 1e-12, "{z}");
    // Optical x is to the right: body -y.
    let x = X_BC.rotation() * nalgebra::Vector3::x();
    assert!((x - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{x}");
}
