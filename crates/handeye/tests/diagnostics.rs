//! Refusals, warnings, outlier flags and the translation prior.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use reachline_frames::Transform;
use reachline_handeye::synthetic::{Scenario, generate};
use reachline_handeye::{
    HandEyeError, Method, NoProgress, Options, PosePair, Setup, TranslationPrior, calibrate, pose_error,
};

/// A robot that only turns about the vertical axis and slides in the plane (a
/// planar base or a SCARA): the camera's height on the flange is unobservable.
fn planar_pairs(n: usize) -> (Vec<PosePair>, Isometry3<f64>) {
    let x_gc =
        Isometry3::from_parts(Translation3::new(0.03, -0.05, 0.08), UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3));
    let x_bt =
        Isometry3::from_parts(Translation3::new(0.8, 0.1, -0.3), UnitQuaternion::from_euler_angles(0.05, 0.1, 0.4));
    let pairs = (0..n)
        .map(|i| {
            let a = i as f64 * 0.7;
            let x_bg = Isometry3::from_parts(
                Translation3::new(0.3 * a.cos(), 0.3 * (1.3 * a).sin(), 0.4),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
            );
            let x_ct = (x_bg * x_gc).inverse() * x_bt;
            PosePair { id: i.to_string(), X_BG: Transform::from_isometry(x_bg), X_CT: Transform::from_isometry(x_ct) }
        })
        .collect();
    (pairs, x_gc)
}

#[test]
fn too_few_pairs_are_refused() {
    let d = generate(&Scenario { pairs: 2, ..Scenario::default() }, 1);
    assert_eq!(
        calibrate(&d.pairs, Setup::EyeInHand, &Options::default(), &mut NoProgress).unwrap_err(),
        HandEyeError::TooFewPairs(2)
    );
}

#[test]
fn planar_motion_is_refused_with_the_unobservable_direction() {
    let (pairs, _) = planar_pairs(12);
    let err = calibrate(&pairs, Setup::EyeInHand, &Options::default(), &mut NoProgress).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, HandEyeError::Degenerate(_)), "{msg}");
    assert!(msg.contains("translation along") && msg.contains("z axis"), "{msg}");
    assert!(msg.contains("--prior-translation"), "{msg}");
}

#[test]
fn a_translation_prior_keeps_a_weak_data_set_physical() {
    let (pairs, truth) = planar_pairs(12);
    // The drawing: the camera sits within 1 cm of (0.035, -0.045, 0.075).
    let prior = TranslationPrior { nominal_m: [0.035, -0.045, 0.075], radius_m: 0.01 };
    let cal =
        calibrate(&pairs, Setup::EyeInHand, &Options { prior: Some(prior), ..Options::default() }, &mut NoProgress)
            .unwrap();
    let off = (cal.X.translation.vector - Vector3::from(prior.nominal_m)).norm();
    assert!(off <= prior.radius_m * (1.0 + 1e-6), "{off} m from nominal");
    assert!(cal.warnings.iter().any(|w| w.contains("prior bounds it")), "{:?}", cal.warnings);
    // What the data do determine is still right: rotation, and x and y of the translation.
    let (r, _) = pose_error(&cal.X, &truth);
    assert!(r < 0.01, "rotation error {r} deg");
    let e = cal.X.translation.vector - truth.translation.vector;
    assert!(e.x.abs() < 1e-4 && e.y.abs() < 1e-4, "{e}");
    // The unobservable height settles at the drawing's value, not at a bound.
    assert!((cal.X.translation.z - 0.075).abs() < 1e-3, "{}", cal.X.translation.z);
}

#[test]
fn gross_outliers_are_flagged_by_id_with_the_rule() {
    let d = generate(&Scenario { pairs: 30, rot_noise_deg: 0.2, trans_noise_m: 0.002, outlier_fraction: 0.2 }, 11);
    let cal = calibrate(&d.pairs, Setup::EyeInHand, &Options::default(), &mut NoProgress).unwrap();
    let flagged: Vec<bool> = cal.residuals.iter().map(|r| r.outlier).collect();
    assert_eq!(flagged, d.outliers, "flagged vs planted");
    let r = cal.residuals.iter().find(|r| r.outlier).unwrap();
    assert!(!r.used && r.rule.as_ref().unwrap().contains("χ²"), "{r:?}");
    assert!(cal.warnings.iter().any(|w| w.contains("flagged as outliers")));
    let (rot, trans) = pose_error(&cal.X, &d.X_true);
    assert!(rot < 0.5 && trans < 0.01, "{rot} deg {trans} m");
}

#[test]
fn uncertainty_matches_the_actual_error() {
    // Over many seeds the reported standard deviations predict the RMS error.
    let (mut predicted, mut actual) = (0.0, 0.0);
    let seeds = 24;
    for seed in 0..seeds {
        let d = generate(
            &Scenario { pairs: 30, rot_noise_deg: 0.5, trans_noise_m: 0.003, outlier_fraction: 0.0 },
            500 + seed,
        );
        let cal = calibrate(&d.pairs, Setup::EyeInHand, &Options::default(), &mut NoProgress).unwrap();
        let u = cal.uncertainty.unwrap();
        predicted += u.translation_std_m.iter().map(|s| s * s).sum::<f64>();
        actual += (cal.X.translation.vector - d.X_true.translation.vector).norm_squared();
    }
    let ratio = (actual / predicted).sqrt();
    assert!((0.6..1.6).contains(&ratio), "actual / predicted RMS = {ratio}");
}

#[test]
fn warnings_for_small_rotations_and_few_pairs() {
    let (pairs, _) = planar_pairs(5);
    // Shrink every rotation: the same poses, rotated 0.5 degree at most.
    let small: Vec<PosePair> = pairs
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let x_gc = Isometry3::from_parts(Translation3::new(0.03, -0.05, 0.08), UnitQuaternion::identity());
            let x_bt = Isometry3::translation(0.8, 0.1, -0.3);
            let r = UnitQuaternion::from_euler_angles(0.002 * i as f64, -0.003 * i as f64, 0.004 * (i % 2) as f64);
            let x_bg = Isometry3::from_parts(p.X_BG.isometry().translation, r);
            let x_ct = (x_bg * x_gc).inverse() * x_bt;
            PosePair { id: p.id.clone(), X_BG: Transform::from_isometry(x_bg), X_CT: Transform::from_isometry(x_ct) }
        })
        .collect();
    match calibrate(&small, Setup::EyeInHand, &Options { method: Method::Park, ..Options::default() }, &mut NoProgress)
    {
        Ok(cal) => {
            assert!(cal.warnings.iter().any(|w| w.contains("rotations too small")), "{:?}", cal.warnings);
            assert!(cal.warnings.iter().any(|w| w.contains("only 5 pose pairs")), "{:?}", cal.warnings);
            assert!(!cal.hints.is_empty());
        }
        Err(e) => assert!(matches!(e, HandEyeError::Degenerate(_)), "{e}"),
    }
}
