//! Synthetic calibration data from fixed seeds, with known answers.
//!
//! A camera on the gripper (eye-in-hand) looks at a fixed target from poses
//! spread over a cap above it, with rotations well spread about all three
//! axes. Noise is added to both sides, the robot's `X_BG` and the detector's
//! `X_CT`; a share of pairs can be gross outliers: a detection swapped with
//! another pose's, or a target mis-detected (flipped 180° about its normal
//! and shifted, as symmetric boards are).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use reachline_frames::Transform;

use crate::PosePair;
use crate::rng::SplitMix64;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Number of pose pairs.
    pub pairs: usize,
    /// Rotation noise per axis on each side, degrees.
    pub rot_noise_deg: f64,
    /// Translation noise per axis on each side, metres.
    pub trans_noise_m: f64,
    /// Share of pairs that are gross outliers, 0..1.
    pub outlier_fraction: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Self { pairs: 20, rot_noise_deg: 0.1, trans_noise_m: 0.001, outlier_fraction: 0.0 }
    }
}

/// Generated pairs and the truth.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The pairs, ids "0", "1", ...
    pub pairs: Vec<PosePair>,
    /// The true `X_GC`.
    pub X_true: Isometry3<f64>,
    /// The true `X_BT`.
    pub Z_true: Isometry3<f64>,
    /// Which pairs were made gross outliers.
    pub outliers: Vec<bool>,
}

fn random_rotation(rng: &mut SplitMix64, max_angle: f64) -> UnitQuaternion<f64> {
    let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
    UnitQuaternion::from_scaled_axis(axis * rng.range(-max_angle, max_angle))
}

fn noise(rng: &mut SplitMix64, rot_sigma: f64, trans_sigma: f64) -> Isometry3<f64> {
    let w = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * rot_sigma;
    let t = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * trans_sigma;
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(w))
}

/// Generates a dataset for `scenario` from `seed` (the same seed gives the same data).
pub fn generate(scenario: &Scenario, seed: u64) -> Dataset {
    let mut rng = SplitMix64::new(seed);
    // A camera about 10 cm off the flange, looking along the tool axis, tilted a little.
    let X_true = Isometry3::from_parts(
        Translation3::new(rng.range(-0.05, 0.05), rng.range(-0.08, 0.08), rng.range(0.05, 0.12)),
        UnitQuaternion::from_euler_angles(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-3.1, 3.1)),
    );
    // The target on the table in front of the robot.
    let Z_true = Isometry3::from_parts(
        Translation3::new(0.6, rng.range(-0.1, 0.1), 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, rng.range(-0.5, 0.5)),
    );
    let (rs, ts) = (scenario.rot_noise_deg.to_radians(), scenario.trans_noise_m);
    let mut pairs = Vec::with_capacity(scenario.pairs);
    for i in 0..scenario.pairs {
        // Camera 0.35 to 0.6 m above the target, looking down at it, rotated up to 35° about random axes.
        let eye = Vector3::new(rng.range(-0.15, 0.15), rng.range(-0.15, 0.15), rng.range(0.35, 0.6));
        let look_down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, rng.range(-3.1, 3.1));
        let X_TC = Isometry3::from_parts(Translation3::from(eye), random_rotation(&mut rng, 0.6) * look_down);
        let X_BG = Z_true * X_TC * X_true.inverse();
        let X_CT = X_TC.inverse();
        let X_BG_meas = X_BG * noise(&mut rng, rs, ts);
        let X_CT_meas = X_CT * noise(&mut rng, rs, ts);
        pairs.push((i, X_BG_meas, X_CT_meas));
    }
    let n_out = (scenario.outlier_fraction * scenario.pairs as f64).round() as usize;
    let mut outliers = vec![false; scenario.pairs];
    let chosen = rng.sample(scenario.pairs, n_out.min(scenario.pairs));
    for (k, &i) in chosen.iter().enumerate() {
        outliers[i] = true;
        if k % 2 == 0 {
            // A detection that belongs to another pose.
            let j = (i + 1 + rng.below(scenario.pairs - 1)) % scenario.pairs;
            pairs[i].2 = pairs[j].2;
        } else {
            // The board seen flipped about its normal and 2 to 5 cm off.
            let flip = Isometry3::from_parts(
                Translation3::new(rng.range(0.02, 0.05), rng.range(-0.05, 0.05), 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
            );
            pairs[i].2 *= flip;
        }
    }
    let pairs = pairs
        .into_iter()
        .map(|(i, bg, ct)| PosePair {
            id: i.to_string(),
            X_BG: Transform::from_isometry(bg),
            X_CT: Transform::from_isometry(ct),
        })
        .collect();
    Dataset { pairs, X_true, Z_true, outliers }
}
