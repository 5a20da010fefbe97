//! `reachline calibrate` end to end: real files, the real binary.

mod support;

use support::{reachline, repo, scratch, stderr, stdout};

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn opencv_regression_fixture_to_1e9_with_every_method() {
    let dir = scratch("calibrate_opencv");
    for method in ["tsai", "park", "daniilidis", "linear", "huber", "reachline"] {
        let out_json = dir.join(format!("{method}.json"));
        let out = reachline(&[
            "calibrate",
            "--pairs",
            "tests/data/handeye/opencv_regression_24871/pairs.csv",
            "--setup",
            "eye-in-hand",
            "--method",
            method,
            "--json",
            out_json.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{method}: {}", stderr(&out));
        let j = json(&out_json);
        assert_eq!(j["setup"], "eye-in-hand");
        assert_eq!(j["method"], method);
        assert_eq!(j["transform"]["parent"], "gripper");
        assert_eq!(j["transform"]["child"], "camera");
        let t: Vec<f64> =
            j["transform"]["translation"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let q: Vec<f64> =
            j["transform"]["quaternion_xyzw"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        // expected_T_gripper_camera.csv: t = (0.1, 0.2, 0.3), q = (-0.5, -0.5, 0.5, 0.5)
        for (a, b) in t.iter().zip([0.1, 0.2, 0.3]) {
            assert!((a - b).abs() < 1e-9, "{method}: t {t:?}");
        }
        for (a, b) in q.iter().zip([-0.5, -0.5, 0.5, 0.5]) {
            assert!((a - b).abs() < 1e-9, "{method}: q {q:?}");
        }
        assert_eq!(j["residuals"].as_array().unwrap().len(), 4);
        assert!(j["rotation_rms_deg"].as_f64().unwrap() < 1e-6);
        assert!(j["transform_z"]["parent"] == "base");
    }
}

#[test]
fn camodocal_yaml_eye_to_hand_with_report() {
    let dir = scratch("calibrate_camodocal");
    let report = dir.join("report");
    let out_json = dir.join("cal.json");
    let out = reachline(&[
        "calibrate",
        "--pairs",
        "tests/data/handeye/camodocal_example/TransformPairsOutput.yml",
        "--setup",
        "eye-to-hand",
        "--json",
        out_json.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = stdout(&out);
    assert!(s.contains("X_base_camera") && s.contains("1-sigma") && s.contains("outlier"), "{s}");
    // Not on a terminal: no progress bar in stderr.
    assert!(stderr(&out).is_empty(), "{}", stderr(&out));
    let j = json(&out_json);
    assert_eq!(j["transform"]["parent"], "base");
    assert_eq!(j["transform_z"]["parent"], "gripper");
    assert_eq!(j["residuals"].as_array().unwrap().len(), 42);
    let rms = j["translation_rms_m"].as_f64().unwrap();
    assert!(rms > 1e-4 && rms < 0.02, "{rms}");
    assert!(j["uncertainty"]["translation_std_m"].is_array());
    let flagged: Vec<&str> = j["residuals"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["outlier"] == true)
        .map(|r| r["pair"].as_str().unwrap())
        .collect();
    assert!(flagged.contains(&"36"), "pair 36 misses by 23 degrees: {flagged:?}");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("![residuals per pair](residuals.png)") && md.contains("| 36 |"), "{md}");
    let png = std::fs::read(report.join("residuals.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bad_rows_are_reported_with_line_numbers_and_the_run_goes_on() {
    let dir = scratch("calibrate_bad_rows");
    let text = std::fs::read_to_string(repo().join("tests/data/handeye/camodocal_example/pairs.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    // Line 3: a quaternion of norm 2. Line 5: not a number.
    let mut f: Vec<String> = lines[2].split(',').map(str::to_owned).collect();
    for q in &mut f[4..8] {
        *q = (q.parse::<f64>().unwrap() * 1.3).to_string();
    }
    lines[2] = f.join(",");
    let fields: Vec<&str> = lines[4].split(',').collect();
    lines[4] = format!("{},oops,{}", fields[0], fields[2..].join(","));
    let pairs = dir.join("pairs.csv");
    std::fs::write(&pairs, lines.join("\n")).unwrap();
    let out = reachline(&["calibrate", "--pairs", pairs.to_str().unwrap(), "--setup", "eye-to-hand"]);
    assert_eq!(out.status.code(), Some(1), "skipped rows make the exit code 1");
    let err = stderr(&out);
    assert!(err.contains("pairs.csv: line 5: skipped: column `bg_tx` = 'oops' is not a number"), "{err}");
    assert!(err.contains("pairs.csv: line 3: skipped: bg (X_BG): quaternion norm is 1.3"), "{err}");
    assert!(stdout(&out).contains("X_base_camera"), "the other rows are still solved");
}

#[test]
fn clear_errors_for_bad_files_and_arguments() {
    let dir = scratch("calibrate_errors");
    let pairs = dir.join("pairs.csv");
    std::fs::write(&pairs, "pair,x,y\n0,1,2\n").unwrap();
    let out = reachline(&["calibrate", "--pairs", pairs.to_str().unwrap(), "--setup", "eye-in-hand"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("header must be exactly `pair,bg_tx"), "{}", stderr(&out));

    let out = reachline(&[
        "calibrate",
        "--pairs",
        "tests/data/handeye/opencv_regression_24871/pairs.csv",
        "--setup",
        "eye-on-head",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("eye-in-hand, eye-to-hand"), "{}", stderr(&out));

    let out = reachline(&[
        "calibrate",
        "--pairs",
        "tests/data/handeye/opencv_regression_24871/pairs.csv",
        "--setup",
        "eye-in-hand",
        "--method",
        "magic",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("tsai, park, daniilidis, linear, huber, reachline"), "{}", stderr(&out));

    // Three pairs of which two are identical: the motions cannot determine anything.
    let text = std::fs::read_to_string(repo().join("tests/data/handeye/opencv_regression_24871/pairs.csv")).unwrap();
    let l: Vec<&str> = text.lines().collect();
    std::fs::write(&pairs, format!("{}\n{}\n{}\n", l[0], l[1], l[2])).unwrap();
    let out = reachline(&["calibrate", "--pairs", pairs.to_str().unwrap(), "--setup", "eye-in-hand"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("2 pose pairs: hand-eye calibration needs at least 3"), "{}", stderr(&out));
}

/// Writes synthetic views as the corners and poses CSVs a detector and the robot would.
fn write_views(dir: &std::path::Path, views: &[reachline_handeye::View]) -> (std::path::PathBuf, std::path::PathBuf) {
    let (corners, poses) = reachline_handeye::corners::to_csv(views);
    let (c, p) = (dir.join("corners.csv"), dir.join("poses.csv"));
    std::fs::write(&c, corners).unwrap();
    std::fs::write(&p, poses).unwrap();
    (c, p)
}

#[test]
fn from_image_points_with_json_and_report() {
    use reachline_handeye::synthetic::{ViewScenario, generate_views};
    let dir = scratch("calibrate_corners");
    let camera = repo().join("config/cameras/realsense_d435i_ir_left.yaml");
    let target = repo().join("config/targets/aprilgrid_6x6_40mm.yaml");
    let cam = reachline_camera::file::load(&camera, None).unwrap().camera;
    let board = reachline_handeye::Board::load(&target).unwrap();
    let sc = ViewScenario { views: 15, pixel_sigma_px: 0.3, robot_rot_deg: 0.002, robot_trans_m: 0.00002 };
    let data = generate_views(&sc, &board, &cam, 11);
    let mut views = data.views.clone();
    views[4].corners[0].point = 5000; // not on a 6x6 grid: the view is skipped, and said so
    let (corners, poses) = write_views(&dir, &views);
    let (out_json, report) = (dir.join("cal.json"), dir.join("report"));
    let args = |extra: &[&str]| {
        let mut a = vec![
            "calibrate",
            "--corners",
            corners.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--camera",
            camera.to_str().unwrap(),
            "--target",
            target.to_str().unwrap(),
            "--setup",
            "eye-in-hand",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(str::to_owned).collect::<Vec<_>>()
    };
    let a = args(&["--json", out_json.to_str().unwrap(), "--report", report.to_str().unwrap()]);
    let out = reachline(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // A skipped view makes the exit status 1, as a skipped pair does.
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("view 4: skipped: point 5000 is not on the target"), "{}", stderr(&out));
    assert!(stdout(&out).contains("calibration from image points"), "{}", stdout(&out));
    let j = json(&out_json);
    assert_eq!(j["method"], "reprojection");
    assert_eq!(j["views"].as_array().unwrap().len(), 14);
    assert_eq!(j["skipped_views"][0]["view"], "4");
    let t: Vec<f64> = j["transform"]["translation"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let q: Vec<f64> =
        j["transform"]["quaternion_xyzw"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let x_gc = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(t[0], t[1], t[2]),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
    );
    let (r, d) = reachline_handeye::pose_error(&x_gc, &data.X_true);
    assert!(r < 0.1 && d < 0.002, "{r} deg {d} m from the truth");
    assert!(j["views"][0]["points"][0]["du"].is_f64() && j["initial"]["method"] == "reachline");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("Reprojection RMS") && md.contains("| 4 | | | | | skipped |"), "{md}");
    for png in ["reprojection.png", "views/0.png", "views/14.png"] {
        let bytes = std::fs::read(report.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png}");
    }

    // Bad input: a target file of another kind, and --corners without its companions.
    let bad = dir.join("circles.yaml");
    std::fs::write(&bad, "target_type: circlegrid\n").unwrap();
    let mut a = args(&[]);
    let k = a.iter().position(|s| s == "--target").unwrap();
    a[k + 1] = bad.to_str().unwrap().to_owned();
    let out = reachline(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!out.status.success() && stderr(&out).contains("target_type 'circlegrid'"), "{}", stderr(&out));
    let out = reachline(&["calibrate", "--corners", corners.to_str().unwrap(), "--setup", "eye-in-hand"]);
    assert!(!out.status.success() && stderr(&out).contains("--poses"), "{}", stderr(&out));
}
