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
