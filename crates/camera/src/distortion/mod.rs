//! Lens distortion models, in OpenCV's coefficient order.

mod brown_conrady;
mod equidistant;

use std::fmt;
use std::str::FromStr;

pub(crate) use brown_conrady::BrownConrady;
pub(crate) use equidistant::Equidistant;

/// A lens distortion model and its coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distortion {
    /// An ideal pinhole (a rectified image).
    None,
    /// OpenCV / ROS `plumb_bob`: `[k1, k2, p1, p2, k3]`.
    PlumbBob([f64; 5]),
    /// OpenCV / ROS `rational_polynomial`: `[k1, k2, p1, p2, k3, k4, k5, k6]`.
    RationalPolynomial([f64; 8]),
    /// Equidistant fisheye (Kannala-Brandt, OpenCV `cv::fisheye`, ROS `equidistant`): `[k1, k2, k3, k4]`.
    Equidistant([f64; 4]),
}

/// The name of a distortion model as files and the command line spell it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelName {
    /// `plumb_bob`
    PlumbBob,
    /// `rational_polynomial`
    RationalPolynomial,
    /// `equidistant` (also accepted: `fisheye`, `kannala_brandt`)
    Equidistant,
    /// `none` (an undistorted pinhole)
    None,
}

impl ModelName {
    /// The names accepted, for error messages.
    pub const ACCEPTED: &'static str = "plumb_bob, rational_polynomial, equidistant, none";

    /// How many coefficients the model takes.
    pub fn coefficient_count(self) -> usize {
        match self {
            Self::PlumbBob => 5,
            Self::RationalPolynomial => 8,
            Self::Equidistant => 4,
            Self::None => 0,
        }
    }

    /// The model with its coefficients, or `None` when the count is wrong.
    pub fn with_coefficients(self, c: &[f64]) -> Option<Distortion> {
        Some(match self {
            Self::PlumbBob => Distortion::PlumbBob(c.try_into().ok()?),
            Self::RationalPolynomial => Distortion::RationalPolynomial(c.try_into().ok()?),
            Self::Equidistant => Distortion::Equidistant(c.try_into().ok()?),
            Self::None if c.is_empty() => Distortion::None,
            Self::None => return None,
        })
    }
}

impl fmt::Display for ModelName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::PlumbBob => "plumb_bob",
            Self::RationalPolynomial => "rational_polynomial",
            Self::Equidistant => "equidistant",
            Self::None => "none",
        })
    }
}

impl FromStr for ModelName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plumb_bob" => Ok(Self::PlumbBob),
            "rational_polynomial" => Ok(Self::RationalPolynomial),
            "equidistant" | "fisheye" | "kannala_brandt" => Ok(Self::Equidistant),
            "none" => Ok(Self::None),
            other => Err(format!("unknown distortion model '{other}' (accepted: {})", Self::ACCEPTED)),
        }
    }
}

impl Distortion {
    /// The model's name.
    pub fn name(&self) -> ModelName {
        match self {
            Self::None => ModelName::None,
            Self::PlumbBob(_) => ModelName::PlumbBob,
            Self::RationalPolynomial(_) => ModelName::RationalPolynomial,
            Self::Equidistant(_) => ModelName::Equidistant,
        }
    }

    /// The coefficients with their names, in file order.
    pub fn coefficients(&self) -> Vec<(&'static str, f64)> {
        const PB: [&str; 8] = ["k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"];
        const KB: [&str; 4] = ["k1", "k2", "k3", "k4"];
        match self {
            Self::None => Vec::new(),
            Self::PlumbBob(c) => PB.iter().copied().zip(c.iter().copied()).collect(),
            Self::RationalPolynomial(c) => PB.iter().copied().zip(c.iter().copied()).collect(),
            Self::Equidistant(c) => KB.iter().copied().zip(c.iter().copied()).collect(),
        }
    }
}
