//! The ROS 2 messages reachline reads, and those it publishes, with their CDR layouts.
//!
//! Each top-level message has `TYPE` (its ROS name, as a bag's schema names it), `decode`
//! (a whole CDR message, header included) and `encode`. The `read` and `write` functions of
//! the nested types (`Header`, `Pose`, ...) are the same layouts for building larger messages.
//! Field names follow the `.msg` files (`Marker::type_` for `type`, a Rust keyword), type names
//! Rust's casing (`TfMessage`, `ColorRgba`). `TransformStamped` flattens its `Transform` into
//! `translation` and `rotation_xyzw` arrays, `[x, y, z, w]` as in `geometry_msgs/msg/Quaternion`;
//! the other messages nest [`Point`], [`Vector3`] and [`Quaternion`] as the `.msg` files do.

mod camera_info;
mod color;
mod compressed_image;
mod geometry;
mod image;
mod marker;
mod odometry;
mod pose;
mod tf;
mod time;

pub use camera_info::{CameraInfo, RegionOfInterest};
pub use color::ColorRgba;
pub use compressed_image::CompressedImage;
pub use geometry::{Point, Pose, Quaternion, Twist, Vector3};
pub use image::Image;
pub use marker::{Marker, MarkerArray, MeshFile, UvCoordinate};
pub use odometry::{Odometry, PoseWithCovariance, TwistWithCovariance};
pub use pose::{PointStamped, PoseArray, PoseStamped};
pub use tf::{TfMessage, TransformStamped};
pub use time::{Duration, Header, Time, TimeError};
