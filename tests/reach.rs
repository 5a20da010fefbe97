//! `reachline reach` end to end: the real binary, the shipped workspace files.

mod support;

use support::{csv_cells, reachline, repo, scratch, stderr, stdout};

const TABLE_TOP: &str = "config/workspaces/table_top_arm.toml";
const MOBILE: &str = "config/workspaces/mobile_manipulator.toml";
const MOBILE_FRAMES: &str = "config/workspaces/mobile_manipulator_frames.toml";

fn f(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("'{s}' is not a number"))
}

#[test]
fn verdicts_for_each_reason_with_the_documented_header() {
    let dir = scratch("reach_verdicts");
    let input = dir.join("points.csv");
    let output = dir.join("verdicts.csv");
    std::fs::write(
        &input,
        "x,y,z,nx,ny,nz\n\
         0.5,0.0,0.3,,,\n\
         0.5,0.0,-0.01,,,\n\
         0.55,0.8,0.3,,,\n\
         1.5,0.0,0.3,,,\n\
         0.5,-0.32,0.15,,,\n\
         nan,0.0,0.3,,,\n\
         not,a,number,,,\n\
         0.5,0.0,0.3,0,0,0\n",
    )
    .unwrap();
    let out = reachline(&[
        "reach",
        "--workspace",
        TABLE_TOP,
        "--input",
        input.to_str().unwrap(),
        "--output",
        output.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "a skipped row makes the exit code 1: {}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("points.csv:8: skipped: column `x` = 'not' is not a number"), "{err}");
    assert!(err.contains("7 rows written, 1 ok, 1 skipped"), "{err}");
    assert!(err.contains("planning_error") && err.contains("perception_error"), "{err}");
    // Invalid rows are named by their line.
    assert!(err.contains("points.csv:7: invalid_input:") && err.contains("points.csv:9: invalid_input:"), "{err}");
    let rows = csv_cells(&std::fs::read_to_string(&output).unwrap());
    assert_eq!(rows[0].join(","), "x,y,z,reachable,reason,margin_m,clearance_m,obstacle");
    let cols = |r: &Vec<String>| (r[3].clone(), r[4].clone(), r[7].clone());
    let s = |a: &str, b: &str, c: &str| (a.to_owned(), b.to_owned(), c.to_owned());

    // 0.3 m above the table, 0.501 m from the shoulder at (0, 0, 0.333): the
    // inner sphere (0.25) is the nearest envelope boundary.
    assert_eq!(cols(&rows[1]), s("true", "", "table"));
    let margin = (0.5f64.powi(2) + 0.033f64.powi(2)).sqrt() - 0.25;
    assert!((f(&rows[1][5]) - margin).abs() < 1e-12, "{:?}", rows[1]);
    assert!((f(&rows[1][6]) - 0.3).abs() < 1e-12, "{:?}", rows[1]);
    // 1 cm into the table.
    assert_eq!(cols(&rows[2]), s("false", "in_collision", "table"));
    assert!((f(&rows[2][6]) + 0.01).abs() < 1e-12, "{:?}", rows[2]);
    assert_eq!(cols(&rows[3]), s("false", "keep_out", "operator_side"));
    assert_eq!(cols(&rows[4]), s("false", "outside_envelope", "table"));
    assert!(f(&rows[4][5]) < 0.0);
    // 2.2 cm beside the (turned) sensor box, below its top: the 4 cm capsule comes down onto it.
    assert_eq!(cols(&rows[5]), s("false", "approach_blocked", "sensor_box"));
    assert!((0.02..0.025).contains(&f(&rows[5][6])), "{:?}", rows[5]);
    // NaN is a verdict, not a skipped row; a zero normal too.
    assert_eq!(rows[6], ["NaN", "0", "0.3", "false", "invalid_input", "", "", ""]);
    assert_eq!(cols(&rows[7]), s("false", "invalid_input", ""));
    assert_eq!(rows.len(), 8);
}

#[test]
fn world_points_go_through_the_frame_tree_at_their_capture_time() {
    let dir = scratch("reach_world");
    let input = dir.join("world.csv");
    // At t = 2 s base_link is at (3, 1) facing +y; arm_base is 0.1 m ahead of
    // it and 0.45 m up, so arm_base (0.4, 0, 0.2) is world (3, 1.5, 0.65).
    // At t = 0 the base faced +x from (2, 1): the same world point is then
    // 0.9 m to the arm's left, out of reach. t = 9 s is past the odometry.
    std::fs::write(&input, "x,y,z,t_s\n3.0,1.5,0.65,2.0\n3.0,1.5,0.65,0.0\n3.0,1.5,0.65,9.0\n").unwrap();
    let args = ["reach", "--workspace", MOBILE, "--frames", MOBILE_FRAMES, "--input-frame", "world"];
    let out = reachline(&[&args[..], &["--input", input.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = csv_cells(&stdout(&out));
    assert_eq!(rows[1][..5], ["3", "1.5", "0.65", "true", ""], "{rows:?}");
    let direct = dir.join("direct.csv");
    std::fs::write(&direct, "x,y,z\n0.4,0,0.2\n").unwrap();
    let d = reachline(&["reach", "--workspace", MOBILE, "--input", direct.to_str().unwrap()]);
    let d = csv_cells(&stdout(&d));
    assert!((f(&rows[1][5]) - f(&d[1][5])).abs() < 1e-12, "{rows:?} vs {d:?}");
    assert_eq!(rows[2][4], "outside_envelope");
    assert_eq!(rows[3][4], "invalid_input");
    assert!(stderr(&out).contains("state_error"), "{}", stderr(&out));
    assert!(stderr(&out).contains("outside its samples"), "{}", stderr(&out));

    // No time for a dynamic chain: refused, not guessed.
    let timeless = dir.join("timeless.csv");
    std::fs::write(&timeless, "x,y,z\n3.0,1.5,0.65\n").unwrap();
    let out = reachline(&[&args[..], &["--input", timeless.to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("dynamic edge 'world' -> 'base_link'; give --at"), "{}", stderr(&out));
    let out = reachline(&[&args[..], &["--input", timeless.to_str().unwrap(), "--at", "2.0"]].concat());
    assert_eq!(csv_cells(&stdout(&out))[1][3], "true", "{}", stderr(&out));
    // An input frame the tree does not have.
    let out = reachline(&[
        "reach",
        "--workspace",
        MOBILE,
        "--frames",
        MOBILE_FRAMES,
        "--input-frame",
        "map",
        "--input",
        timeless.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("--input-frame 'map' is not in the frame tree"), "{}", stderr(&out));
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    (be(16), be(20))
}

#[test]
fn plots_both_shipped_workspaces() {
    let dir = scratch("reach_plot");
    for ws in [TABLE_TOP, MOBILE] {
        let png = dir.join("plot.png");
        let out = reachline(&["reach", "--workspace", ws, "--plot", png.to_str().unwrap()]);
        assert!(out.status.success(), "{ws}: {}", stderr(&out));
        assert!(stderr(&out).contains("plot written"));
        assert_eq!(png_size(&std::fs::read(&png).unwrap()), (1600, 900));
    }
    // With input points (drawn over the grid) and chosen slices.
    let input = dir.join("points.csv");
    std::fs::write(&input, "x,y,z\n0.5,0.0,0.3\n0.55,0.8,0.3\n").unwrap();
    let png = dir.join("with_points.png");
    let out = reachline(&[
        "reach",
        "--workspace",
        TABLE_TOP,
        "--input",
        input.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
        "--slice-z",
        "0.2",
        "--slice-y",
        "-0.45",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(csv_cells(&stdout(&out)).len(), 3);
    assert_eq!(png_size(&std::fs::read(&png).unwrap()), (1600, 900));
}

#[test]
fn a_bad_workspace_is_refused_naming_the_file_and_key() {
    let dir = scratch("reach_bad_workspace");
    let ws = dir.join("ws.toml");
    let text = std::fs::read_to_string(support::repo().join(TABLE_TOP)).unwrap();
    std::fs::write(&ws, text.replace("outer_radius_m = 0.855", "outer_radius_m = 0.2")).unwrap();
    let out = reachline(&["reach", "--workspace", ws.to_str().unwrap(), "--plot", "/dev/null"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("ws.toml: envelope.shell[0] \"arm\" key `outer_radius_m`: 0.2"), "{err}");
    std::fs::write(&ws, text.replace("min_clearance_m", "min_clearence_m")).unwrap();
    let err = stderr(&reachline(&["reach", "--workspace", ws.to_str().unwrap(), "--plot", "/dev/null"]));
    assert!(err.contains("ws.toml") && err.contains("min_clearence_m"), "{err}");
    // The mesh path is relative to the workspace file, which has none beside it.
    std::fs::write(&ws, &text).unwrap();
    let err = stderr(&reachline(&["reach", "--workspace", ws.to_str().unwrap(), "--plot", "/dev/null"]));
    assert!(err.contains("obstacle[3] \"sensor_box\" key `file`") && err.contains("meshes/cube.obj"), "{err}");
}

#[test]
fn needs_input_or_plot() {
    let out = reachline(&["reach", "--workspace", TABLE_TOP]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[test]
fn reach_map_builds_a_map_that_loads_and_logs_progress_a_line_at_a_time() {
    // The Panda cell with a 0.5 m map, so a debug build makes it in moments.
    let dir = scratch("reach_map");
    let cell = std::fs::read_to_string(repo().join("config/workspaces/table_top_panda.toml")).unwrap();
    let root = repo().join("config");
    let cell = cell
        .replace("\"../robots/", &format!("\"{}/robots/", root.display()))
        .replace("\"meshes/", &format!("\"{}/workspaces/meshes/", root.display()))
        .replace("file = \"maps/panda.reachmap\"", "file = \"coarse.reachmap\"")
        .replace("voxel_m = 0.1", "voxel_m = 0.5");
    let ws = dir.join("panda.toml");
    std::fs::write(&ws, cell).unwrap();
    let points = dir.join("points.csv");
    std::fs::write(&points, "x,y,z\n0.5,0.0,0.3\n").unwrap();
    let (ws, points) = (ws.to_str().unwrap(), points.to_str().unwrap());

    // Without its map the workspace is refused, saying how to build it.
    let out = reachline(&["reach", "--workspace", ws, "--input", points]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("reachline reach-map --workspace"), "{}", stderr(&out));

    let out = reachline(&["reach-map", "--workspace", ws]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    // Not a terminal: no carriage returns, at most a line per tenth, the last one at the total.
    // (The build is polled every 50 ms, so a build this small may log only its last line.)
    assert!(!err.contains('\r'), "{err:?}");
    let progress: Vec<&str> = err.lines().filter(|l| l.starts_with("reach-map: [")).collect();
    assert!((1..=11).contains(&progress.len()), "{err}");
    let last = progress.last().unwrap();
    let counts = last.split("] ").nth(1).unwrap().split(' ').next().unwrap();
    let (done, total) = counts.split_once('/').unwrap();
    assert_eq!(done, total, "{last}");
    assert!(err.contains("coarse.reachmap: ") && err.contains(" voxels of 0.5 m"), "{err}");

    let out = reachline(&["reach", "--workspace", ws, "--input", points]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(csv_cells(&stdout(&out)).len(), 2, "{}", stdout(&out));
}
