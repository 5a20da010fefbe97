//! The `reachline` binary end to end: real processes, real files.

mod support;

use support::{csv_cells, reachline, repo, scratch, stderr, stdout};

/// Reads a fixture's `u,v,depth` columns into an input CSV, runs
/// `reachline unproject`, and returns the worst distance to OpenCV's point.
fn unproject_against_opencv(camera: &str, extra: &[&str]) -> f64 {
    let fixture = std::fs::read_to_string(repo().join(format!("tests/data/opencv/{camera}_unproject.csv"))).unwrap();
    let rows = csv_cells(&fixture);
    assert_eq!(rows[0], ["u", "v", "depth", "x", "y", "z"]);
    let dir = scratch(&format!("unproject_{camera}"));
    let input = dir.join("pixels.csv");
    let output = dir.join("points.csv");
    let mut text = String::from("u,v,depth\n");
    for r in &rows[1..] {
        text.push_str(&format!("{},{},{}\n", r[0], r[1], r[2]));
    }
    std::fs::write(&input, text).unwrap();
    let cam = format!("config/cameras/{camera}.yaml");
    let mut args =
        vec!["unproject", "--camera", &cam, "--input", input.to_str().unwrap(), "--output", output.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = reachline(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let result = csv_cells(&std::fs::read_to_string(&output).unwrap());
    assert_eq!(result[0].join(","), "u,v,depth,x,y,z,rx,ry,rz,status");
    assert_eq!(result.len(), rows.len());
    let mut worst = 0.0f64;
    for (want, got) in rows[1..].iter().zip(&result[1..]) {
        assert_eq!(got[9], "ok", "{got:?}");
        let f = |s: &String| s.parse::<f64>().unwrap();
        let d = (0..3).map(|i| (f(&got[3 + i]) - f(&want[3 + i])).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(d);
        // The ray is a unit vector along the point.
        let ray: Vec<f64> = (6..9).map(|i| f(&got[i])).collect();
        assert!((ray.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    }
    worst
}

#[test]
fn unproject_agrees_with_opencv_on_strong_distortion() {
    for camera in ["tum_fr1_rgb", "tum_fr2_rgb_opencv", "rational_polynomial_example"] {
        let worst = unproject_against_opencv(camera, &[]);
        assert!(worst < 1e-6, "{camera}: {worst:e} m");
    }
}

#[test]
fn unproject_agrees_with_opencv_fisheye() {
    let worst = unproject_against_opencv("fisheye_image_pipeline_ost", &["--model", "equidistant"]);
    assert!(worst < 1e-6, "{worst:e} m");
}

#[test]
fn unproject_reports_bad_rows_and_goes_on() {
    let dir = scratch("bad_rows");
    let input = dir.join("pixels.csv");
    std::fs::write(&input, "u,v,depth\n380,210,2.0\nnot,a,number\n100,100,\n320,240,0\n-5,3,1\n320,240,nan\n1,2,3,4\n")
        .unwrap();
    let out = reachline(&[
        "unproject",
        "--camera",
        "config/cameras/realsense_d435i_ir_left.yaml",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "skipped rows make the exit code 1");
    let err = stderr(&out);
    assert!(err.contains("pixels.csv:3: skipped: column `u` = 'not' is not a number"), "{err}");
    assert!(err.contains("pixels.csv:8: skipped"), "{err}");
    assert!(err.contains("5 rows written, 2 ok, 2 skipped"), "{err}");
    let rows = csv_cells(&stdout(&out));
    let status: Vec<&str> = rows[1..].iter().map(|r| r[9].as_str()).collect();
    assert_eq!(status, ["ok", "ok", "invalid_depth", "outside_image", "invalid_depth"]);
    // A ray-only row has a ray and no point.
    assert!(rows[2][3].is_empty() && !rows[2][6].is_empty());
}

#[test]
fn project_round_trips_unproject() {
    let dir = scratch("project");
    let input = dir.join("points.csv");
    std::fs::write(&input, "x,y,z\n0.2,-0.1,2.0\n0,0,-1\n5,0,1\n").unwrap();
    let out =
        reachline(&["project", "--camera", "config/cameras/tum_fr1_rgb.yaml", "--input", input.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = csv_cells(&stdout(&out));
    assert_eq!(rows[0].join(","), "x,y,z,u,v,status");
    assert_eq!(rows[1][5], "ok");
    assert_eq!(rows[2][5], "behind_camera");
    assert_ne!(rows[3][5], "ok", "5 m to the side at 1 m is far outside the image: {:?}", rows[3]);
    // Back again through unproject.
    let px = dir.join("px.csv");
    std::fs::write(&px, format!("u,v,depth\n{},{},2.0\n", rows[1][3], rows[1][4])).unwrap();
    let back =
        reachline(&["unproject", "--camera", "config/cameras/tum_fr1_rgb.yaml", "--input", px.to_str().unwrap()]);
    let b = csv_cells(&stdout(&back));
    let f = |s: &str| s.parse::<f64>().unwrap();
    assert!((f(&b[1][3]) - 0.2).abs() < 1e-9 && (f(&b[1][4]) + 0.1).abs() < 1e-9, "{:?}", b[1]);
}

#[test]
fn depth_scale_reads_raw_sensor_units() {
    let dir = scratch("depth_scale");
    let input = dir.join("pixels.csv");
    std::fs::write(&input, "u,v,depth\n318.64304,255.313989,10000\n").unwrap();
    let out = reachline(&[
        "unproject",
        "--camera",
        "config/cameras/tum_fr1_rgb.yaml",
        "--input",
        input.to_str().unwrap(),
        "--depth-scale",
        "5000",
        "--max-depth",
        "1.5",
    ]);
    let rows = csv_cells(&stdout(&out));
    assert_eq!(rows[1][9], "invalid_depth", "2 m is beyond --max-depth 1.5");
    let out = reachline(&[
        "unproject",
        "--camera",
        "config/cameras/tum_fr1_rgb.yaml",
        "--input",
        input.to_str().unwrap(),
        "--depth-scale",
        "5000",
    ]);
    let rows = csv_cells(&stdout(&out));
    assert_eq!(rows[1][5], "2", "{:?}", rows[1]);
}

#[test]
fn bad_camera_files_give_one_clear_error() {
    let dir = scratch("bad_camera");
    let input = dir.join("pixels.csv");
    std::fs::write(&input, "u,v,depth\n1,1,1\n").unwrap();
    let cam = dir.join("cam.yaml");
    let text = std::fs::read_to_string(repo().join("config/cameras/tum_fr1_rgb.yaml")).unwrap();
    std::fs::write(&cam, text.replace("data: [517.306408", "data: [0.0")).unwrap();
    let out = reachline(&["unproject", "--camera", cam.to_str().unwrap(), "--input", input.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("cam.yaml") && err.contains("camera_matrix (fx)") && err.contains("= 0"), "{err}");
    assert!(stdout(&out).is_empty());

    // The mislabelled fisheye sample: refused, with the fix in the message.
    let out = reachline(&[
        "unproject",
        "--camera",
        "config/cameras/fisheye_image_pipeline_ost.yaml",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("--model equidistant"), "{}", stderr(&out));
    // Stated, it loads and says what it assumed.
    let out = reachline(&[
        "unproject",
        "--camera",
        "config/cameras/fisheye_image_pipeline_ost.yaml",
        "--model",
        "equidistant",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(
        stderr(&out).contains("note: the file says distortion model plumb_bob; using equidistant"),
        "{}",
        stderr(&out)
    );

    // A missing input and a header without the columns.
    let out = reachline(&["unproject", "--camera", "config/cameras/tum_fr1_rgb.yaml", "--input", "no/such.csv"]);
    assert!(stderr(&out).contains("cannot open no/such.csv"), "{}", stderr(&out));
    std::fs::write(&input, "a,b\n1,2\n").unwrap();
    let out =
        reachline(&["unproject", "--camera", "config/cameras/tum_fr1_rgb.yaml", "--input", input.to_str().unwrap()]);
    assert!(stderr(&out).contains("header has no column `u`"), "{}", stderr(&out));
}

#[test]
fn tf_prints_the_chain_and_refuses_to_guess() {
    let out = reachline(&["tf", "--frames", "config/frames/worked_example.toml", "world", "imu", "--at", "0"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = stdout(&out);
    assert!(s.contains("X_world_imu at t = 0 s"), "{s}");
    assert!(s.contains("translation (m):          [2.043301270189222, 1.025, 0.1]"), "{s}");
    assert!(s.contains("X_base_link_imu (used as stored): static"), "{s}");
    assert!(s.contains("X_world_base_link (used as stored): dynamic, interpolated"), "{s}");
    assert!(s.contains("roll, pitch, yaw (deg):   [0, 0, 119.99999999999999]"), "{s}");

    // Halfway between the odometry samples: interpolated (2.25, 1.1, 0), yaw 35 deg.
    let out = reachline(&["tf", "--frames", "config/frames/worked_example.toml", "world", "base_link", "--at", "0.5"]);
    assert!(stdout(&out).contains("translation (m):          [2.25, 1.1, 0]"), "{}", stdout(&out));

    // The inverse direction walks the edges the other way.
    let out = reachline(&["tf", "--frames", "config/frames/worked_example.toml", "camera_optical", "base_link"]);
    assert!(stdout(&out).contains("X_camera_link_camera_optical (inverted)"), "{}", stdout(&out));

    for (args, expect) in [
        (vec!["world", "imu"], "give --at T"),
        (vec!["world", "imu", "--at", "2"], "outside its samples"),
        (vec!["world", "gripper"], "unknown frame 'gripper'"),
    ] {
        let mut a = vec!["tf", "--frames", "config/frames/worked_example.toml"];
        a.extend(args);
        let out = reachline(&a);
        assert_eq!(out.status.code(), Some(1));
        assert!(stderr(&out).contains(expect), "{a:?}: {}", stderr(&out));
    }
}

#[test]
fn tf_rejects_a_non_orthonormal_rotation_from_a_file() {
    let dir = scratch("tf_bad");
    let frames = dir.join("frames.toml");
    std::fs::write(
        &frames,
        "[[static]]\nparent = \"base_link\"\nchild = \"camera_link\"\ntranslation_m = [0.0, 0.0, 0.0]\nrotation_matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.01]]\n",
    )
    .unwrap();
    let out = reachline(&["tf", "--frames", frames.to_str().unwrap(), "base_link", "camera_link"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("frames.toml: static[0] (base_link -> camera_link) key `rotation_matrix`: rotation matrix is not orthonormal"), "{err}");
}

#[test]
fn demo_shows_both_body_points() {
    let out = reachline(&["demo"]);
    assert!(out.status.success());
    let s = stdout(&out);
    assert!(s.contains("(0.2, -0.1, 2)"), "{s}");
    assert!(s.contains("camera origin + p_C:                 (0.5, -0.1, 2.8)"), "{s}");
    assert!(s.contains("optical rotation explicit:             (2.3, -0.2, 0.9)"), "{s}");
    assert!(s.contains("p_B = X_BI * p_I:   (0.05, 1, 0.1)"), "{s}");
    assert!(s.contains("p_W = X_WI * p_I:   (1.543301, 1.891025, 0.1)"), "{s}");
}

#[test]
fn usage_errors_exit_2() {
    let out = reachline(&["unproject", "--camera"]);
    assert_eq!(out.status.code(), Some(2));
    let out = reachline(&["unproject", "--camera", "x.yaml", "--model", "pinhole_magic", "--input", "y.csv"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("accepted: plumb_bob"), "{}", stderr(&out));
}

#[test]
fn run_refuses_a_duration_it_cannot_read_and_names_the_forms_it_takes() {
    let out = reachline(&["run", "pipelines/default.toml", "--duration", "12x"]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(e.contains("\"12x\"") && e.contains("500ms, 12s, 2m"), "{e}");
}

/// A split pipeline's refusals, before anything starts: a host the file does not name, `--host`
/// on a file without hosts, a build without the link, and a bad host or clock offset in the
/// environment the launcher hands its stages.
#[test]
fn a_bad_host_a_bad_clock_offset_and_a_missing_link_are_refused_by_name() {
    let failed = |args: &[&str], env: &[(&str, &str)], says: &str| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_reachline"));
        cmd.args(args).current_dir(repo());
        for (k, v) in env {
            cmd.env(k, v);
        }
        let out = cmd.output().unwrap();
        assert!(!out.status.success(), "{args:?} {env:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?} {env:?}: {err}");
    };
    failed(&["run", "pipelines/two_hosts.toml", "--host", "gpu", "--frames", "1"], &[], "accepted: camera, arm");
    failed(&["run", "pipelines/default.toml", "--host", "arm", "--frames", "1"], &[], "names no [[host]]");
    if cfg!(not(feature = "link")) {
        failed(&["run", "pipelines/two_hosts.toml", "--host", "arm", "--frames", "1"], &[], "--features link");
    }
    failed(
        &["validate", "pipelines/default.toml"],
        &[("REACHLINE_CLOCK_OFFSET_NS", "soon")],
        "REACHLINE_CLOCK_OFFSET_NS=\"soon\"",
    );
    failed(
        &["run", "pipelines/default.toml", "--frames", "1", "--instance", "t-bad-host"],
        &[("REACHLINE_HOST", "Not A Host")],
        "REACHLINE_HOST=\"Not A Host\"",
    );
}
