//! Hand-eye calibration with honest diagnostics.
//!
//! The robot moves through poses and the camera observes a calibration
//! target; this crate estimates the camera extrinsic that every
//! back-projected pixel depends on, and says how much to trust it.
//!
//! - **Setups**: eye-in-hand (`X_GC`, OpenCV's `cam2gripper`) and eye-to-hand
//!   (`X_BC`). Every method also returns the target's pose Z (`X_BT` or
//!   `X_GT`), so each run is a robot-world/hand-eye solve `A_i X = Z B_i`.
//! - **Baselines** (hand-built): Tsai-Lenz, Park-Martin, Daniilidis.
//! - **Least squares** (faer): the linear Kronecker solve of X and Z, then
//!   Levenberg-Marquardt on SE(3) x SE(3) weighted by the estimated
//!   rotation and translation noise, and last the maximum-likelihood solve
//!   with every pair's true robot pose free as well (bundle adjustment of the
//!   pose pairs), which removes a second-order bias of the single residual.
//! - **Convex refinement** (clarabel): a Huber-robust fit, and a hard
//!   second-order-cone bound on X's translation from the mechanical drawing.
//! - **Diagnostics**: per-pair residuals as the target pose each pair
//!   predicts, outliers with the rule that flagged them, X's covariance,
//!   degeneracy refusals and warnings, and a hint of which poses to add.
//!
//! ```
//! use reachline_handeye::{calibrate, NoProgress, Options, Setup};
//! use reachline_handeye::synthetic::{Scenario, generate};
//!
//! let data = generate(&Scenario { pairs: 20, rot_noise_deg: 0.1, trans_noise_m: 0.001, ..Scenario::default() }, 7);
//! let cal = calibrate(&data.pairs, Setup::EyeInHand, &Options::default(), &mut NoProgress)?;
//! let (rot_err_deg, trans_err_m) = reachline_handeye::pose_error(&cal.X, &data.X_true);
//! assert!(rot_err_deg < 0.2 && trans_err_m < 0.003);
//! # Ok::<(), reachline_handeye::HandEyeError>(())
//! ```
#![allow(non_snake_case)] // monogram names (X_GC, X_BT) are the point

mod baseline;
pub mod board;
mod bundle;
mod convex;
pub mod corners;
mod diagnostics;
mod error;
mod images;
pub mod io;
mod linalg;
mod linear;
mod model;
mod pair;
pub mod panel;
mod pnp;
mod print;
mod refine;
mod reprojection;
pub mod rng;
mod robust;
mod rotation;
mod solve;
pub mod synthetic;
pub mod views;

pub use board::{Board, Layout};
pub use convex::{HUBER_M, TranslationPrior};
pub use diagnostics::Diagnostics;
pub use error::HandEyeError;
pub use images::{
    ImageCalibration, ImageOptions, PointResidual, RobotNoise, RobotPoses, ViewResidual, calibrate_images,
};
pub use pair::{PosePair, Setup};
pub use print::Print;
pub use reprojection::{CHI2_2_999, HUBER_SIGMAS};
pub use robust::CHI2_6_999;
pub use solve::{Calibration, Method, Options, PairResidual, Uncertainty, calibrate, pose_error};
pub use views::{Corner, SkippedView, View};

/// Progress of long stages (robust sampling, convex refinement), for a
/// terminal progress bar; the library never prints.
pub trait Progress {
    /// A stage of `total` steps begins.
    fn start(&mut self, stage: &str, total: u64);
    /// `n` more steps are done.
    fn advance(&mut self, n: u64);
    /// The stage ended (possibly early).
    fn finish(&mut self);
}

/// Progress that goes nowhere.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&mut self, _: &str, _: u64) {}
    fn advance(&mut self, _: u64) {}
    fn finish(&mut self) {}
}
