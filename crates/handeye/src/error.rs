//! Why a calibration was refused.

use thiserror::Error;

/// A refusal: the data cannot determine the answer, or a solver failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HandEyeError {
    /// Fewer than three pairs: two motions with non-parallel axes are the minimum.
    #[error("{0} pose pairs: hand-eye calibration needs at least 3 (10 or more with well spread rotations is better)")]
    TooFewPairs(usize),
    /// The motions leave part of the answer undetermined.
    #[error("degenerate data: {0}")]
    Degenerate(String),
    /// A numerical solve failed.
    #[error("the {0} solve failed: {1}")]
    SolverFailed(&'static str, String),
}
