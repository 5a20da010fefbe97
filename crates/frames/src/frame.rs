//! Frames as zero-sized types, after sguaba and copper-rs `cu_transform`.

/// A coordinate frame known at compile time.
///
/// `NAME` is the frame's name in config files, logs and the runtime
/// [`FrameTree`](crate::FrameTree), so a typed lookup can find the edge.
pub trait Frame: Copy + Default + 'static {
    /// The frame's name where raw numbers escape the type system.
    const NAME: &'static str;
}

/// A camera optical frame: x right, y down, z forward (along the optical axis).
///
/// Camera models only project and back-project points in frames that carry
/// this marker, so a body-frame point cannot be projected by mistake.
pub trait OpticalFrame: Frame {}

macro_rules! frame {
    ($(#[$doc:meta])* $ty:ident, $name:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
        pub struct $ty;
        impl Frame for $ty {
            const NAME: &'static str = $name;
        }
    };
}

frame!(
    /// The fixed world frame (REP 105 `map`/`odom`-like): z up.
    World,
    "world"
);
frame!(
    /// The robot body frame (REP 103): x forward, y left, z up.
    Body,
    "base_link"
);
frame!(
    /// The robot arm's base frame, in which reachability is checked.
    Base,
    "arm_base"
);
frame!(
    /// The gripper (tool) frame at the end of the arm.
    Gripper,
    "gripper"
);
frame!(
    /// The camera body frame (REP 103 axes: x forward along the optical axis, y left, z up).
    CameraLink,
    "camera_link"
);
frame!(
    /// The camera optical frame: x right, y down, z forward.
    CameraOptical,
    "camera_optical"
);
frame!(
    /// An inertial measurement unit's frame.
    Imu,
    "imu"
);
frame!(
    /// A calibration target's frame.
    Target,
    "target"
);

impl OpticalFrame for CameraOptical {}
