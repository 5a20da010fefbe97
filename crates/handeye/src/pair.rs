//! Pose pairs and the two setups.

use std::fmt;
use std::str::FromStr;

use nalgebra::Isometry3;
use reachline_frames::{Base, CameraOptical, Gripper, Target, Transform};

use crate::model::Obs;

/// One robot pose and what the camera saw there.
#[derive(Debug, Clone)]
pub struct PosePair {
    /// The pair's id, as given in the input (used in every report).
    pub id: String,
    /// `X_BG`: the gripper in the robot base, from forward kinematics.
    pub X_BG: Transform<Base, Gripper>,
    /// `X_CT`: the calibration target in the camera, from the target detector.
    pub X_CT: Transform<CameraOptical, Target>,
}

/// Where the camera is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setup {
    /// Camera on the gripper, target fixed: solves `X_GC` (OpenCV's `cam2gripper`).
    EyeInHand,
    /// Camera fixed, target on the gripper: solves `X_BC`.
    EyeToHand,
}

impl Setup {
    /// The extrinsic's parent frame name.
    pub fn parent(self) -> &'static str {
        match self {
            Self::EyeInHand => "gripper",
            Self::EyeToHand => "base",
        }
    }

    /// The frame the target is fixed in (Z's parent).
    pub fn target_parent(self) -> &'static str {
        match self {
            Self::EyeInHand => "base",
            Self::EyeToHand => "gripper",
        }
    }

    /// `A_i` and `B_i` of `Z = A_i X B_i` for one pair.
    pub(crate) fn obs(self, p: &PosePair) -> Obs {
        let a: Isometry3<f64> = match self {
            Self::EyeInHand => *p.X_BG.isometry(),
            Self::EyeToHand => p.X_BG.isometry().inverse(),
        };
        Obs { a, b: *p.X_CT.isometry(), robot_noise_right: self == Self::EyeInHand }
    }
}

impl fmt::Display for Setup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::EyeInHand => "eye-in-hand",
            Self::EyeToHand => "eye-to-hand",
        })
    }
}

impl FromStr for Setup {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "eye-in-hand" => Ok(Self::EyeInHand),
            "eye-to-hand" => Ok(Self::EyeToHand),
            other => Err(format!("unknown setup '{other}' (accepted: eye-in-hand, eye-to-hand)")),
        }
    }
}
