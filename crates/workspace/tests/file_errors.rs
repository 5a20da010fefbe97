//! Load-time validation: a bad workspace file is refused with a message
//! naming the file, the entry and the key (and, for meshes, the mesh file).

use std::path::{Path, PathBuf};

use reachline_frames::{Base, Body};
use reachline_workspace::{Workspace, file};

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("file_errors");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn error(toml: &str) -> String {
    let path = dir().join("bad.toml");
    match file::parse::<Base>(toml, &path) {
        Ok(ws) => panic!("accepted: {ws:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    assert!(msg.contains("bad.toml"), "no file name: {msg}");
    for p in parts {
        assert!(msg.contains(p), "'{p}' missing from: {msg}");
    }
}

const SHELL: &str = "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.3]\ninner_radius_m = 0.2\nouter_radius_m = 0.8\n";

#[test]
fn the_shipped_examples_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces");
    for name in ["table_top_arm.toml", "mobile_manipulator.toml"] {
        let ws: Workspace<Base> = file::load(&root.join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert!(ws.obstacle_names().count() >= 3 && ws.keep_out_names().count() >= 1, "{ws:?}");
        assert!(ws.approach_rule().is_some());
    }
}

#[test]
fn unknown_keys_are_refused() {
    assert_names(&error(&format!("{SHELL}outer_radus_m = 0.9\n")), &["outer_radus_m"]);
    assert_names(
        &error(&format!(
            "{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"box\"\nsize_m = [1.0, 1.0, 1.0]\ncolour = \"red\"\n"
        )),
        &["colour"],
    );
    assert_names(&error(&format!("{SHELL}gravity = 9.81\n")), &["gravity"]);
}

#[test]
fn inside_out_radii_and_bands_are_refused() {
    let msg = error(
        "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.3]\ninner_radius_m = 0.8\nouter_radius_m = 0.2\n",
    );
    assert_names(&msg, &["envelope.shell[0]", "outer_radius_m", "0.2", "inner_radius_m = 0.8", "inside-out"]);
    let msg = error(&format!("{SHELL}z_min_m = 1.0\nz_max_m = 0.5\n"));
    assert_names(&msg, &["z_max_m", "0.5", "z_min_m = 1", "inside-out"]);
    let msg = error(
        "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.3]\ninner_radius_m = -0.1\nouter_radius_m = 0.2\n",
    );
    assert_names(&msg, &["inner_radius_m", "-0.1"]);
}

#[test]
fn non_finite_numbers_are_refused() {
    let msg = error(
        "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, nan, 0.3]\ninner_radius_m = 0.2\nouter_radius_m = 0.8\n",
    );
    assert_names(&msg, &["envelope.shell[0]", "center_m", "NaN"]);
    let msg = error(
        "frame = \"arm_base\"\n[[envelope.shell]]\ncenter_m = [0.0, 0.0, 0.3]\ninner_radius_m = 0.2\nouter_radius_m = inf\n",
    );
    assert_names(&msg, &["outer_radius_m", "inf"]);
    let msg = error(&format!(
        "{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"sphere\"\nradius_m = 0.1\ntranslation_m = [1.0, -inf, 0.0]\n"
    ));
    assert_names(&msg, &["obstacle[0] \"t\"", "translation_m", "inf"]);
    let msg = error(&format!("min_clearance_m = nan\n{SHELL}"));
    assert_names(&msg, &["top level", "min_clearance_m", "NaN"]);
    let msg = error(&format!("{SHELL}cuts = [{{ point_m = [0.0, 0.0, 0.0], normal = [0.0, 0.0, 0.0] }}]\n"));
    assert_names(&msg, &["cuts.normal", "zero length"]);
}

#[test]
fn shapes_take_exactly_their_keys() {
    let msg = error(&format!(
        "{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"box\"\nsize_m = [1.0, 1.0, 1.0]\nradius_m = 0.1\n"
    ));
    assert_names(&msg, &["obstacle[0] \"t\"", "radius_m", "does not apply", "box"]);
    let msg = error(&format!("{SHELL}[[keep_out]]\nname = \"z\"\nshape = \"cylinder\"\nradius_m = 0.1\n"));
    assert_names(&msg, &["keep_out[0] \"z\"", "length_m", "missing"]);
    let msg = error(&format!("{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"cone\"\nradius_m = 0.1\n"));
    assert_names(&msg, &["shape", "cone"]);
    let msg = error(&format!("{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"box\"\nsize_m = [1.0, 0.0, 1.0]\n"));
    assert_names(&msg, &["size_m", "> 0"]);
    let msg = error(&format!(
        "{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"sphere\"\nradius_m = 0.1\nrpy_deg = [0.0, 0.0, 0.0]\nquaternion_xyzw = [0.0, 0.0, 0.0, 1.0]\n"
    ));
    assert_names(&msg, &["rotation", "at most one"]);
    let msg = error(&format!(
        "{SHELL}[[obstacle]]\nname = \"t\"\nshape = \"sphere\"\nradius_m = 0.1\nquaternion_xyzw = [0.0, 0.0, 0.0, 2.0]\n"
    ));
    assert_names(&msg, &["quaternion_xyzw", "norm"]);
}

#[test]
fn names_are_required_and_unique() {
    let obstacle = "[[obstacle]]\nname = \"table\"\nshape = \"sphere\"\nradius_m = 0.1\n";
    let zone = "[[keep_out]]\nname = \"table\"\nshape = \"sphere\"\nradius_m = 0.1\n";
    assert_names(&error(&format!("{SHELL}{obstacle}{zone}")), &["keep_out[0]", "name", "'table' is used twice"]);
    assert_names(
        &error(&format!("{SHELL}[[obstacle]]\nshape = \"sphere\"\nradius_m = 0.1\n")),
        &["obstacle[0]", "name", "missing"],
    );
}

#[test]
fn the_frame_must_be_the_one_loaded_for() {
    let msg = error(&SHELL.replace("arm_base", "base_link"));
    assert_names(&msg, &["frame", "'base_link'", "'arm_base'"]);
    // The same file loads for the frame it names.
    let path = dir().join("body.toml");
    let ws = file::parse::<Body>(&SHELL.replace("arm_base", "base_link"), &path).unwrap();
    assert_eq!(ws.frame_name(), "base_link");
    assert_names(&error("frame = \"arm_base\"\n"), &["envelope"]);
    assert_names(&error("frame = \"arm_base\"\n[envelope]\n"), &["envelope", "at least one"]);
}

#[test]
fn bad_meshes_are_refused_naming_both_files() {
    let d = dir();
    let cube =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces/meshes/cube.obj"))
            .unwrap();
    std::fs::write(d.join("open.obj"), cube.replace("f 4 1 5 8\n", "")).unwrap();
    let inverted: String = cube
        .lines()
        .map(|l| match l.strip_prefix("f ") {
            Some(f) => format!("f {}\n", f.split_whitespace().rev().collect::<Vec<_>>().join(" ")),
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(d.join("inverted.obj"), inverted).unwrap();
    std::fs::write(d.join("flipped_face.obj"), cube.replace("f 5 6 7 8", "f 8 7 6 5")).unwrap();
    std::fs::write(d.join("garbled.obj"), "v 0 0 0\nv 1 0 zero\n").unwrap();
    let mesh =
        |file: &str| format!("{SHELL}[[obstacle]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"{file}\"\nunits = \"m\"\n");
    assert_names(&error(&mesh("open.obj")), &["obstacle[0] \"m\"", "key `file`", "open.obj", "open", "4 such edges"]);
    assert_names(&error(&mesh("inverted.obj")), &["inverted.obj", "inside out", "-8.000000e-3"]);
    assert_names(&error(&mesh("flipped_face.obj")), &["flipped_face.obj", "not consistently oriented"]);
    assert_names(&error(&mesh("garbled.obj")), &["garbled.obj:2", "'zero' is not a number"]);
    assert_names(&error(&mesh("missing.obj")), &["missing.obj"]);
    assert_names(&error(&mesh("open.obj").replace("units = \"m\"", "units = \"inch\"")), &["units", "inch"]);
    // As an envelope part too.
    let env = "frame = \"arm_base\"\n[[envelope.mesh]]\nfile = \"open.obj\"\nunits = \"m\"\n";
    assert_names(&error(env), &["envelope.mesh[0]", "open.obj", "open"]);
    // The gripper must be convex.
    let gripper = format!(
        "{SHELL}[approach]\nstandoff_m = 0.1\ndirection = [0.0, 0.0, -1.0]\n[approach.gripper]\nshape = \"mesh\"\nfile = \"open.obj\"\nunits = \"m\"\n"
    );
    assert_names(&error(&gripper), &["approach.gripper", "convex"]);
    let standoff = format!(
        "{SHELL}[approach]\nstandoff_m = 0.0\ndirection = [0.0, 0.0, -1.0]\n[approach.gripper]\nshape = \"sphere\"\nradius_m = 0.01\n"
    );
    assert_names(&error(&standoff), &["approach", "standoff_m", "> 0"]);
}
