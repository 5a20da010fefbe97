//! `Observation`: a calibration target seen by the camera, the input of a hand-eye refinement.

use iceoryx2::prelude::ZeroCopySend;

use crate::{FrameName, Header, Pose, WireError};

/// `X_CT`: the calibration target's pose in the camera's optical frame (the header's frame) at
/// the frame's capture time, from a marker detector (or, in the synthetic world, from the world
/// with noise). Refine pairs it with `X_WB` at the same capture time.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.Observation.v3")]
#[repr(C)]
pub struct Observation {
    /// The frame's `seq` and `capture_ns`; `frame` is the camera's optical frame.
    pub header: Header,
    /// The target's frame name (e.g. `calibration_target`).
    pub target: FrameName,
    /// The target in the camera.
    pub X_CT: Pose,
}

impl Observation {
    /// Checks the header, the target's name and the pose.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.target.validate()?;
        self.X_CT.validate("observation.X_CT")
    }
}
