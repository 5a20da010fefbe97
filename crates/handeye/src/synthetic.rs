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

/// The true `X_GC` and `X_BT`: a camera about 10 cm off the flange, looking along the tool axis,
/// tilted a little; the target on the table in front of the robot.
fn truth(rng: &mut SplitMix64) -> (Isometry3<f64>, Isometry3<f64>) {
    let X_GC = Isometry3::from_parts(
        Translation3::new(rng.range(-0.05, 0.05), rng.range(-0.08, 0.08), rng.range(0.05, 0.12)),
        UnitQuaternion::from_euler_angles(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-3.1, 3.1)),
    );
    let X_BT = Isometry3::from_parts(
        Translation3::new(0.6, rng.range(-0.1, 0.1), 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, rng.range(-0.5, 0.5)),
    );
    (X_GC, X_BT)
}

/// Generates a dataset for `scenario` from `seed` (the same seed gives the same data).
pub fn generate(scenario: &Scenario, seed: u64) -> Dataset {
    let mut rng = SplitMix64::new(seed);
    let (X_true, Z_true) = truth(&mut rng);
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

/// What to generate for an image-based calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewScenario {
    /// Number of views.
    pub views: usize,
    /// Pixel noise per axis on every detected point, pixels.
    pub pixel_sigma_px: f64,
    /// The robot's rotation noise per axis, degrees.
    pub robot_rot_deg: f64,
    /// The robot's translation noise per axis, metres.
    pub robot_trans_m: f64,
}

/// Generated views and the truth.
#[derive(Debug, Clone)]
pub struct ViewDataset {
    /// The views, ids "0", "1", ...
    pub views: Vec<crate::View>,
    /// The true `X_GC`.
    pub X_true: Isometry3<f64>,
    /// The true `X_BT`.
    pub Z_true: Isometry3<f64>,
    /// The true `X_CT` of every view.
    pub X_CT_true: Vec<Isometry3<f64>>,
}

/// The rotation whose z axis points along `dir`, turned `roll` about it.
fn look_along(dir: &Vector3<f64>, roll: f64) -> UnitQuaternion<f64> {
    let z = dir.normalize();
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
    UnitQuaternion::from_rotation_matrix(&r) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll)
}

/// Eye-in-hand views of `board` through `camera` from `seed`: the camera 0.4 to 0.65 m from
/// the board's centre, up to 35° off its normal, looking at it (within 3 cm) at any roll. Only
/// points that project at least 2 px inside the image are kept, with Gaussian pixel noise.
pub fn generate_views(
    scenario: &ViewScenario,
    board: &crate::Board,
    camera: &reachline_camera::Camera,
    seed: u64,
) -> ViewDataset {
    let mut rng = SplitMix64::new(seed);
    let (X_true, Z_true) = truth(&mut rng);
    let (rs, ts) = (scenario.robot_rot_deg.to_radians(), scenario.robot_trans_m);
    let centre = board.centre().coords;
    let (w, h) = (f64::from(camera.width()), f64::from(camera.height()));
    let mut views = Vec::with_capacity(scenario.views);
    let mut X_CT_true = Vec::with_capacity(scenario.views);
    for i in 0..scenario.views {
        let (polar, azimuth, dist) =
            (rng.range(0.0, 0.61), rng.range(-std::f64::consts::PI, std::f64::consts::PI), rng.range(0.4, 0.65));
        let eye = centre + dist * Vector3::new(polar.sin() * azimuth.cos(), polar.sin() * azimuth.sin(), polar.cos());
        let aim = centre + Vector3::new(rng.range(-0.03, 0.03), rng.range(-0.03, 0.03), 0.0);
        let X_TC = Isometry3::from_parts(Translation3::from(eye), look_along(&(aim - eye), rng.range(-3.1, 3.1)));
        let X_CT = X_TC.inverse();
        let X_BG = Z_true * X_TC * X_true.inverse();
        let corners = board
            .points()
            .iter()
            .enumerate()
            .filter_map(|(id, p)| {
                let q = crate::pnp::project(camera, &X_CT, p)?;
                let inside = q.u >= 2.0 && q.v >= 2.0 && q.u <= w - 3.0 && q.v <= h - 3.0;
                inside.then_some((id, q))
            })
            .map(|(id, q)| crate::Corner {
                point: id as u32,
                px: reachline_camera::Pixel::new(
                    q.u + rng.normal() * scenario.pixel_sigma_px,
                    q.v + rng.normal() * scenario.pixel_sigma_px,
                ),
            })
            .collect();
        views.push(crate::View {
            id: i.to_string(),
            X_BG: Transform::from_isometry(X_BG * noise(&mut rng, rs, ts)),
            corners,
        });
        X_CT_true.push(X_CT);
    }
    ViewDataset { views, X_true, Z_true, X_CT_true }
}
