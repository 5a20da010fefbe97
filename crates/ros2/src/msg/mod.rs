//! The ROS 2 messages reachline reads, with their CDR layouts.
//!
//! Each top-level message has `TYPE` (its ROS name, as a bag's schema names it), `decode`
//! (a whole CDR message, header included) and `encode`. The `read` and `write` functions of
//! the nested types (`Header`, ...) are the same layouts for building larger messages.
//! Field names follow the `.msg` files; quaternions are `[x, y, z, w]` as in
//! `geometry_msgs/msg/Quaternion`.

mod camera_info;
mod image;
mod odometry;
mod tf;
mod time;

pub use camera_info::{CameraInfo, RegionOfInterest};
pub use image::Image;
pub use odometry::{Odometry, PoseWithCovariance, TwistWithCovariance};
pub use tf::{TfMessage, TransformStamped};
pub use time::{Header, Time, TimeError};
