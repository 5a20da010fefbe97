//! The shipped reference data sets: OpenCV's regression fixture and camodocal's real recording.

use std::path::{Path, PathBuf};

use reachline_handeye::{Method, NoProgress, Options, Setup, calibrate, io, pose_error};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/handeye").join(p)
}

fn expected_opencv() -> nalgebra::Isometry3<f64> {
    // tests/data/handeye/opencv_regression_24871/expected_T_gripper_camera.csv
    let r = nalgebra::Matrix3::new(0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.1, 0.2, 0.3),
        nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r)),
    )
}

#[test]
fn opencv_regression_24871_is_reproduced_by_every_method() {
    let pairs = io::load(&data("opencv_regression_24871/pairs.csv")).unwrap();
    assert!(pairs.skipped.is_empty());
    assert_eq!(pairs.pairs.len(), 4);
    for method in Method::ALL {
        let options = Options { method, ..Options::default() };
        let cal = calibrate(&pairs.pairs, Setup::EyeInHand, &options, &mut NoProgress)
            .unwrap_or_else(|e| panic!("{method}: {e}"));
        let (r, t) = pose_error(&cal.X, &expected_opencv());
        println!("{method}: rotation error {:.3e} deg, translation error {t:.3e} m", r);
        assert!(r.to_radians() < 1e-9 && t < 1e-9, "{method}: {r:e} deg, {t:e} m");
        // Noise-free: every pair predicts the same target pose.
        assert!(cal.rotation_rms_deg < 1e-7 && cal.translation_rms_m < 1e-9, "{method}");
        assert!(cal.residuals.iter().all(|r| !r.outlier), "{method}");
    }
}

#[test]
fn camodocal_real_eye_to_hand_data_reports_sensible_residuals() {
    let csv = io::load(&data("camodocal_example/pairs.csv")).unwrap();
    let yml = io::load(&data("camodocal_example/TransformPairsOutput.yml")).unwrap();
    assert_eq!(csv.pairs.len(), 42);
    assert_eq!(yml.pairs.len(), 42);
    assert!(csv.skipped.is_empty() && yml.skipped.is_empty());
    // The two files hold the same poses.
    for (a, b) in csv.pairs.iter().zip(&yml.pairs) {
        let (r, t) = pose_error(a.X_BG.isometry(), b.X_BG.isometry());
        assert!(r < 1e-6 && t < 1e-9, "pair {}: {r} {t}", a.id);
    }
    let cal = calibrate(&csv.pairs, Setup::EyeToHand, &Options::default(), &mut NoProgress).unwrap();
    println!(
        "camodocal: rms {:.3} deg / {:.2} mm, noise {:.3} deg / {:.2} mm per axis, {} outliers, warnings {:?}, std {:?}",
        cal.rotation_rms_deg,
        cal.translation_rms_m * 1e3,
        cal.diagnostics.noise_detector_rotation_deg,
        cal.diagnostics.noise_translation_m * 1e3,
        cal.diagnostics.outliers,
        cal.warnings,
        cal.uncertainty.as_ref().map(|u| (u.rotation_std_deg, u.translation_std_m)),
    );
    // Noisy real data: residuals of about a degree and some millimetres, not zero and not wild.
    assert!(cal.rotation_rms_deg > 0.1 && cal.rotation_rms_deg < 5.0, "{}", cal.rotation_rms_deg);
    assert!(cal.translation_rms_m > 1e-4 && cal.translation_rms_m < 0.05, "{}", cal.translation_rms_m);
    let u = cal.uncertainty.as_ref().expect("42 well spread poses determine the answer");
    assert!(u.translation_std_m.iter().all(|s| *s < 0.01), "{:?}", u.translation_std_m);
    // The marker in the gripper (Z) should be near camodocal's own (noisy) answer.
    let theirs = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.0078462443596179, 0.08353158849603298, -0.008718469363330185),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            0.045757401150281145,
            -0.08691018594639738,
            -0.6731313102557008,
            -0.7329714312114616,
        )),
    );
    // camodocal's answer is not ground truth (it came from a noisy solve):
    // judge both by how consistently they predict the fixed camera,
    // X_BC_i = X_BG_i X_GT X_CT_i⁻¹, over the same pairs.
    let spread = |x_gt: &nalgebra::Isometry3<f64>| {
        let used: Vec<_> = csv.pairs.iter().zip(&cal.residuals).filter(|(_, r)| r.used).map(|(p, _)| p).collect();
        let t: Vec<_> =
            used.iter().map(|p| (p.X_BG.isometry() * x_gt * p.X_CT.isometry().inverse()).translation.vector).collect();
        let mean = t.iter().sum::<nalgebra::Vector3<f64>>() / t.len() as f64;
        (t.iter().map(|v| (v - mean).norm_squared()).sum::<f64>() / t.len() as f64).sqrt()
    };
    let (ours, theirs_spread) = (spread(&cal.Z), spread(&theirs));
    let (r, t) = pose_error(&cal.Z, &theirs);
    println!(
        "camodocal: camera position spread {:.2} mm with our X_GT, {:.2} mm with camodocal's; they differ by {r:.2} deg, {:.1} mm",
        ours * 1e3,
        theirs_spread * 1e3,
        t * 1e3
    );
    assert!(ours < theirs_spread / 2.0, "{ours} vs {theirs_spread}");
    // The eye-in-hand model does not fit camera-fixed data: residuals explode.
    let wrong = calibrate(
        &csv.pairs,
        Setup::EyeInHand,
        &Options { method: Method::Linear, ..Options::default() },
        &mut NoProgress,
    );
    if let Ok(w) = wrong {
        assert!(
            w.translation_rms_m > 10.0 * cal.translation_rms_m,
            "{} vs {}",
            w.translation_rms_m,
            cal.translation_rms_m
        );
    }
}
