//! The image-based hand-eye solve against OpenCV (PyPI `opencv-python-headless`), which no one
//! here wrote, on the same detections: `tools/python/opencv_handeye.py` reads the corners and
//! poses CSVs, the Kalibr target YAML and a camera_info YAML, and returns `cv2.solvePnP`'s pose of
//! every view and `cv2.calibrateHandEye`'s X with each of its five methods.
//!
//! - Every view's PnP pose agrees with OpenCV's (both minimise the same reprojection error), which
//!   also checks our AprilGrid point numbering and camera model against an outside reading.
//! - Over a synthetic panel where the detector's noise dominates, the image solve's median error is
//!   below 0.8x the best OpenCV method's, in rotation and in translation.

#![allow(non_snake_case)] // monogram names (X_GC) are the convention

mod support;

use std::path::Path;
use std::process::Command;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use reachline_handeye::synthetic::{ViewScenario, generate_views};
use reachline_handeye::{Board, ImageOptions, NoProgress, Setup, View, calibrate_images, pose_error};
use serde_json::Value;
use support::{repo, scratch, show, venv_python};

const CAMERA: &str = "image_width: 640
image_height: 480
camera_name: plumb_bob_test
camera_matrix: {rows: 3, cols: 3, data: [610.0, 0.0, 321.0, 0.0, 608.0, 238.5, 0.0, 0.0, 1.0]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [-0.12, 0.08, 0.0007, -0.0004, 0.0]}
rectification_matrix: {rows: 3, cols: 3, data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]}
projection_matrix: {rows: 3, cols: 4, data: [610.0, 0.0, 321.0, 0.0, 0.0, 608.0, 238.5, 0.0, 0.0, 0.0, 1.0, 0.0]}
";

fn write_views(dir: &Path, views: &[View]) {
    std::fs::create_dir_all(dir).unwrap();
    let (corners, poses) = reachline_handeye::corners::to_csv(views);
    std::fs::write(dir.join("corners.csv"), corners).unwrap();
    std::fs::write(dir.join("poses.csv"), poses).unwrap();
}

fn pose(v: &Value) -> Isometry3<f64> {
    let r: Vec<f64> = v["R"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let t: Vec<f64> = v["t"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let m = Matrix3::from_row_slice(&r);
    Isometry3::from_parts(
        Translation3::from(Vector3::new(t[0], t[1], t[2])),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)),
    )
}

/// RMS reprojection error of a view at `X_CT`, through our camera model.
fn rms(camera: &reachline_camera::Camera, board: &Board, view: &View, X_CT: &Isometry3<f64>) -> f64 {
    let sum: f64 = view
        .corners
        .iter()
        .map(|c| {
            let p = X_CT * board.point(c.point).unwrap();
            let q =
                camera.project(&reachline_frames::Point::<reachline_frames::CameraOptical>::from_nalgebra(p)).unwrap();
            (q.u - c.px.u).powi(2) + (q.v - c.px.v).powi(2)
        })
        .sum();
    (sum / view.corners.len() as f64).sqrt()
}

/// Rotation (degrees) and translation (metres) errors, one per dataset.
type Errors = (Vec<f64>, Vec<f64>);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn image_solve_against_opencv_pnp_and_calibrate_hand_eye() {
    let python = venv_python("venv-opencv", "requirements-opencv.txt");
    let dir = scratch("opencv_handeye");
    let camera_path = dir.join("camera.yaml");
    std::fs::write(&camera_path, CAMERA).unwrap();
    let target = repo().join("config/targets/aprilgrid_6x6_40mm.yaml");
    let camera = reachline_camera::file::load(&camera_path, None).unwrap().camera;
    let board = Board::load(&target).unwrap();

    const SEEDS: u64 = 9;
    let cells: Vec<(f64, f64, f64, usize)> = [(0.3, 0.001, 0.00001), (1.0, 0.002, 0.00002)]
        .iter()
        .flat_map(|&(p, r, t)| [10, 20, 30].map(|n| (p, r, t, n)))
        .collect();
    let mut sets = Vec::new();
    for (c, &(px, rot, trans, n)) in cells.iter().enumerate() {
        let sc = ViewScenario { views: n, pixel_sigma_px: px, robot_rot_deg: rot, robot_trans_m: trans };
        for seed in 0..SEEDS {
            let d = generate_views(&sc, &board, &camera, 100 + seed);
            let at = dir.join(format!("cell{c}_seed{seed}"));
            write_views(&at, &d.views);
            sets.push((c, at, d));
        }
    }
    let out = dir.join("opencv.json");
    let o = Command::new(&python)
        .arg(repo().join("tools/python/opencv_handeye.py"))
        .arg("--target")
        .arg(&target)
        .arg("--camera")
        .arg(&camera_path)
        .arg("--out")
        .arg(&out)
        .args(sets.iter().map(|s| &s.1))
        .output()
        .expect("run opencv_handeye.py");
    assert!(o.status.success(), "opencv_handeye.py failed: {}", show(&o));
    let doc: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let datasets = doc["datasets"].as_array().unwrap();
    assert_eq!(datasets.len(), sets.len());

    let (mut worst_pnp_m, mut worst_pnp_deg, mut worst_fit) = (0.0_f64, 0.0_f64, f64::MIN);
    let mut ours: Vec<Errors> = vec![(vec![], vec![]); cells.len()];
    let mut theirs: Vec<std::collections::BTreeMap<String, Errors>> = vec![Default::default(); cells.len()];
    for ((c, _, d), cv) in sets.iter().zip(datasets) {
        let cal =
            calibrate_images(&d.views, &board, &camera, Setup::EyeInHand, &ImageOptions::default(), &mut NoProgress)
                .unwrap();
        for v in &cal.views {
            let theirs = pose(&cv["pnp"][&v.id]);
            let (r, t) = pose_error(&v.pnp_X_CT, &theirs);
            worst_pnp_deg = worst_pnp_deg.max(r);
            worst_pnp_m = worst_pnp_m.max(t);
            // Where the two differ, ours must fit the points no worse than OpenCV's.
            let view = d.views.iter().find(|w| w.id == v.id).unwrap();
            let rms_theirs = rms(&camera, &board, view, &theirs);
            worst_fit = worst_fit.max(v.pnp_rms_px - rms_theirs);
        }
        let (r, t) = pose_error(&cal.X, &d.X_true);
        ours[*c].0.push(r);
        ours[*c].1.push(t);
        for (name, m) in cv["methods"].as_object().unwrap() {
            let (r, t) = pose_error(&pose(m), &d.X_true);
            let e = theirs[*c].entry(name.clone()).or_default();
            e.0.push(r);
            e.1.push(t);
        }
    }
    println!("PnP against OpenCV's solvePnP: worst {worst_pnp_deg:.2e} deg, {worst_pnp_m:.2e} m ({})", doc["opencv"]);
    println!("our PnP's RMS minus OpenCV's at its pose, worst: {worst_fit:.2e} px");
    assert!(worst_pnp_deg < 1e-4 && worst_pnp_m < 1e-6, "PnP disagrees: {worst_pnp_deg} deg {worst_pnp_m} m");
    assert!(worst_fit < 1e-9, "our PnP fits worse than OpenCV's by {worst_fit} px RMS");
    println!("pixel σ | views | image solve (°, mm) | best OpenCV (°, mm) | ratio");
    for (c, &(px, _, _, n)) in cells.iter().enumerate() {
        let (r, t) = (median(ours[c].0.clone()), median(ours[c].1.clone()));
        let (br, bt) = theirs[c]
            .values()
            .fold((f64::MAX, f64::MAX), |(a, b), e| (a.min(median(e.0.clone())), b.min(median(e.1.clone()))));
        println!("{px} px | {n} | {r:.4}, {:.3} | {br:.4}, {:.3} | {:.2}, {:.2}", t * 1e3, bt * 1e3, r / br, t / bt);
        assert!(r < 0.8 * br && t < 0.8 * bt, "{px} px, {n} views: {r} deg {t} m against OpenCV's best {br} {bt}");
    }
}
