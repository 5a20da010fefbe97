//! The image-based solve against the pose-pair methods on the same detections, and its refusals.
#![allow(non_snake_case)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use reachline_camera::{Camera, Intrinsics, ModelName, Pixel};
use reachline_frames::Transform;
use reachline_handeye::synthetic::{ViewScenario, generate_views};
use reachline_handeye::{
    Board, Corner, HandEyeError, ImageOptions, Layout, Method, NoProgress, Options, PosePair, Setup, View, calibrate,
    calibrate_images, pose_error,
};

fn camera() -> Camera {
    let k = Intrinsics::new(610.0, 608.0, 321.0, 238.5);
    let d = ModelName::PlumbBob.with_coefficients(&[-0.12, 0.08, 0.0007, -0.0004, 0.0]).unwrap();
    Camera::new(640, 480, k, d).unwrap()
}

fn board() -> Board {
    Board::new(Layout::AprilGrid { rows: 6, cols: 6, size_m: 0.04, spacing: 0.3 }).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn solve(views: &[View]) -> Result<reachline_handeye::ImageCalibration, HandEyeError> {
    calibrate_images(views, &board(), &camera(), Setup::EyeInHand, &ImageOptions::default(), &mut NoProgress)
}

#[test]
fn exact_points_give_the_truth() {
    let sc = ViewScenario { views: 12, pixel_sigma_px: 0.0, robot_rot_deg: 0.0, robot_trans_m: 0.0 };
    let d = generate_views(&sc, &board(), &camera(), 3);
    let cal = solve(&d.views).unwrap();
    let (r, t) = pose_error(&cal.X, &d.X_true);
    assert!(r < 1e-6 && t < 1e-7, "{r} deg {t} m");
    assert!(cal.rms_px < 1e-6 && cal.views.iter().all(|v| v.used), "{}", cal.rms_px);
}

/// The median error of the image-based solve and of the best pose-pair method (on the PnP
/// poses of the same detections) over `seeds` seeds, at 10, 20 and 30 views; prints the row and
/// returns the (rotation, translation) ratios per view count.
fn panel_rows(px: f64, rot_deg: f64, trans_m: f64, seeds: u64) -> Vec<(usize, f64, f64)> {
    let (cam, board) = (camera(), board());
    let mut rows = vec![];
    for n in [10, 20, 30] {
        let sc = ViewScenario { views: n, pixel_sigma_px: px, robot_rot_deg: rot_deg, robot_trans_m: trans_m };
        let mut image = (vec![], vec![]);
        let mut pairs_err: Vec<(Vec<f64>, Vec<f64>)> = vec![(vec![], vec![]); Method::ALL.len()];
        for seed in 0..seeds {
            let d = generate_views(&sc, &board, &cam, seed);
            let cal =
                calibrate_images(&d.views, &board, &cam, Setup::EyeInHand, &ImageOptions::default(), &mut NoProgress)
                    .unwrap();
            let (r, t) = pose_error(&cal.X, &d.X_true);
            image.0.push(r);
            image.1.push(t);
            let pairs: Vec<PosePair> = d
                .views
                .iter()
                .zip(&cal.views)
                .map(|(v, r)| PosePair { id: v.id.clone(), X_BG: v.X_BG, X_CT: Transform::from_isometry(r.pnp_X_CT) })
                .collect();
            for (k, m) in Method::ALL.iter().enumerate() {
                let c =
                    calibrate(&pairs, Setup::EyeInHand, &Options { method: *m, ..Options::default() }, &mut NoProgress)
                        .unwrap();
                let (r, t) = pose_error(&c.X, &d.X_true);
                pairs_err[k].0.push(r);
                pairs_err[k].1.push(t);
            }
        }
        let best_r = pairs_err.iter().map(|p| median(p.0.clone())).fold(f64::MAX, f64::min);
        let best_t = pairs_err.iter().map(|p| median(p.1.clone())).fold(f64::MAX, f64::min);
        let (r, t) = (median(image.0), median(image.1));
        println!(
            "{px} px | {rot_deg}°, {} mm | {n} | {r:.4}, {:.3} | {best_r:.4}, {:.3} | {:.2}, {:.2}",
            trans_m * 1e3,
            t * 1e3,
            best_t * 1e3,
            r / best_r,
            t / best_t
        );
        rows.push((n, r / best_r, t / best_t));
    }
    rows
}

const PANEL_HEADER: &str = "pixel σ | robot σ | views | image solve (°, mm) | best pose-pair (°, mm) | ratios";

/// Where the detector's noise dominates the robot's, the image solve must beat the best
/// pose-pair method by a margin (median of 15 seeds).
#[test]
fn beats_the_pose_pair_methods_where_the_detector_noise_dominates() {
    println!("{PANEL_HEADER}");
    for (px, rot_deg, trans_m) in [(0.3, 0.001, 0.00001), (1.0, 0.002, 0.00002)] {
        for (n, r, t) in panel_rows(px, rot_deg, trans_m, 15) {
            assert!(r < 0.8 && t < 0.8, "{px} px, {n} views: ratios {r:.2} (rotation) {t:.2} (translation)");
        }
    }
}

/// Where the robot's noise dominates, no method can recover what the robot did not measure: the
/// image solve only has to stay level with the best pose-pair method (median of 40 seeds; the
/// best of six methods per row is partly luck). Slow, so it is run for the record, not in CI:
/// `cargo test -p reachline-handeye --test images -- --ignored --nocapture`.
#[test]
#[ignore = "the record panel (about a minute); run with --ignored"]
fn keeps_level_with_the_pose_pair_methods_where_the_robot_noise_dominates() {
    println!("{PANEL_HEADER}");
    for (n, r, t) in panel_rows(0.3, 0.01, 0.0001, 40) {
        assert!(r < 1.5 && t < 1.5, "{n} views: ratios {r:.2} (rotation) {t:.2} (translation)");
    }
}

/// Every board point that lands on the image at `X_CT`, exactly where it projects.
fn seen(cam: &Camera, board: &Board, X_CT: &Isometry3<f64>) -> Vec<Corner> {
    board
        .points()
        .iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let q = cam
                .project(&reachline_frames::Point::<reachline_frames::CameraOptical>::from_nalgebra(X_CT * p))
                .ok()?;
            cam.contains(q).then_some(Corner { point: k as u32, px: q })
        })
        .collect()
}

fn shifted(views: &[View], id: &str, f: impl Fn(&mut View)) -> Vec<View> {
    let mut v = views.to_vec();
    f(v.iter_mut().find(|v| v.id == id).unwrap());
    v
}

#[test]
fn refuses_degenerate_views_naming_what_was_wrong() {
    let sc = ViewScenario { views: 12, pixel_sigma_px: 0.2, robot_rot_deg: 0.001, robot_trans_m: 0.00001 };
    let d = generate_views(&sc, &board(), &camera(), 5);

    // One image.
    let e = solve(&d.views[..1]).unwrap_err().to_string();
    assert!(e.contains("1 of 1 views are usable") && e.contains("at least 3"), "{e}");

    // A point the target does not have (another family or layout than the file says), and too few points.
    let bad = shifted(&d.views, "2", |v| v.corners[0].point = 999);
    let cal = solve(&bad).unwrap();
    let s = cal.skipped.iter().find(|s| s.id == "2").expect("view 2 skipped");
    assert!(s.reason.contains("point 999 is not on the target (aprilgrid 6x6"), "{}", s.reason);
    let few = shifted(&d.views, "3", |v| v.corners.truncate(5));
    assert!(solve(&few).unwrap().skipped.iter().any(|s| s.id == "3" && s.reason.contains("5 points")));

    // The target seen edge-on: its points squeezed onto a near-line of the image.
    let edge = shifted(&d.views, "4", |v| {
        for c in &mut v.corners {
            c.px = Pixel::new(c.px.u, 240.0 + (c.px.v - 240.0) * 0.01);
        }
    });
    let s = solve(&edge).unwrap().skipped.into_iter().find(|s| s.id == "4").expect("view 4 skipped");
    assert!(s.reason.contains("edge-on") || s.reason.contains("% of the image"), "{}", s.reason);

    // Points all on one row of the board.
    let row = shifted(&d.views, "5", |v| v.corners.retain(|c| c.point < 12));
    let s = solve(&row).unwrap().skipped.into_iter().find(|s| s.id == "5").expect("view 5 skipped");
    assert!(s.reason.contains("one line"), "{}", s.reason);

    // Every pose about one axis: the pose-pair start's refusal comes through.
    let X_GC = d.X_true;
    let Z = d.Z_true;
    let cam = camera();
    let b = board();
    let about_z: Vec<View> = (0..8)
        .map(|i| {
            let X_TC = Isometry3::from_parts(
                Translation3::new(0.1 + 0.01 * i as f64, 0.1, 0.5),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4 * i as f64)
                    * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            );
            let X_CT = X_TC.inverse();
            let corners = seen(&cam, &b, &X_CT);
            View { id: i.to_string(), X_BG: Transform::from_isometry(Z * X_TC * X_GC.inverse()), corners }
        })
        .collect();
    let e = solve(&about_z).unwrap_err();
    assert!(matches!(e, HandEyeError::Degenerate(_)), "{e}");
    assert!(e.to_string().contains("axis"), "{e}");
}

/// Eye-to-hand: the camera fixed in the base, the target on the gripper. Exact points give the
/// truth, so the setup's `X_CT = (A X)⁻¹ Z` with `A = X_BG⁻¹` is the right one.
#[test]
fn eye_to_hand_exact_points_give_the_truth() {
    let (cam, b) = (camera(), board());
    let X_BC = Isometry3::from_parts(
        Translation3::new(0.9, 0.2, 0.8),
        UnitQuaternion::face_towards(&Vector3::new(-0.9, -0.2, -0.8), &Vector3::z()),
    );
    let X_GT =
        Isometry3::from_parts(Translation3::new(0.02, -0.01, 0.05), UnitQuaternion::from_euler_angles(0.1, -0.05, 0.3));
    let mut rng = reachline_handeye::rng::SplitMix64::new(9);
    let centre = b.centre().coords;
    let views: Vec<View> = (0..12)
        .map(|i| {
            // The board's centre 0.5 m in front of the camera, turned up to 30° about random axes.
            let mut axis = || Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize() * rng.range(-0.5, 0.5);
            let facing = UnitQuaternion::from_scaled_axis(axis())
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
            let X_CT = Isometry3::from_parts(Translation3::from(Vector3::new(0.0, 0.0, 0.5) - facing * centre), facing);
            let X_BG = X_BC * X_CT * X_GT.inverse();
            let corners = seen(&cam, &b, &X_CT);
            View { id: i.to_string(), X_BG: Transform::from_isometry(X_BG), corners }
        })
        .collect();
    let cal = calibrate_images(&views, &b, &cam, Setup::EyeToHand, &ImageOptions::default(), &mut NoProgress).unwrap();
    let (r, t) = pose_error(&cal.X, &X_BC);
    assert!(r < 1e-6 && t < 1e-7, "X_BC off by {r} deg {t} m");
    assert!(pose_error(&cal.Z, &X_GT).1 < 1e-7);
}

/// The reported covariance of X says how far X is from the truth: over 60 seeds the mean of the
/// error's squared Mahalanobis distance is near 6 (χ² with 6 degrees of freedom).
#[test]
fn the_covariance_of_x_matches_its_error() {
    let (cam, b) = (camera(), board());
    let sc = ViewScenario { views: 20, pixel_sigma_px: 0.5, robot_rot_deg: 0.002, robot_trans_m: 0.00002 };
    let mut d2 = Vec::new();
    for seed in 200..260 {
        let d = generate_views(&sc, &b, &cam, seed);
        let cal =
            calibrate_images(&d.views, &b, &cam, Setup::EyeInHand, &ImageOptions::default(), &mut NoProgress).unwrap();
        let u = cal.uncertainty.expect("well-posed");
        // The error in the covariance's parameters: rotation vector of a right perturbation, translation.
        let w = (d.X_true.rotation.inverse() * cal.X.rotation).scaled_axis();
        let t = cal.X.translation.vector - d.X_true.translation.vector;
        let e = nalgebra::Vector6::new(w.x, w.y, w.z, t.x, t.y, t.z);
        let c = nalgebra::Matrix6::from_fn(|i, j| u.covariance[i][j]);
        d2.push((e.transpose() * c.try_inverse().unwrap() * e)[0]);
    }
    let mean = d2.iter().sum::<f64>() / d2.len() as f64;
    println!("mean squared Mahalanobis distance of X's error: {mean:.2} (6 expected)");
    // The mean of 60 χ²(6) draws has a standard deviation of 0.45.
    assert!((4.5..8.0).contains(&mean), "{mean}");
}
