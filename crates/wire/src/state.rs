//! `RobotState`: one sample of a moving frame's pose (`X_WB` from odometry or kinematics).

use iceoryx2::prelude::ZeroCopySend;

use crate::{FrameName, Header, Pose, WireError};

/// One pose sample of `child` in the header's frame, stamped at `header.capture_ns`: the robot
/// state stream (e.g. `X_WB`, world to `base_link`, at 200 Hz), which backproject buffers to look
/// the pose up at each frame's capture time.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.RobotState.v3")]
#[repr(C)]
pub struct RobotState {
    /// `seq`: the sample's index; `capture_ns`: when the pose held; `frame`: the parent (`world`).
    pub header: Header,
    /// The moving frame (`base_link`).
    pub child: FrameName,
    /// The child's pose in the parent.
    pub X_PC: Pose,
}

impl RobotState {
    /// Checks the header, the child's name and the pose.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.child.validate()?;
        self.X_PC.validate("state.X_PC")
    }
}
