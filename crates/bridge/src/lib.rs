//! reachline's boundaries as ROS 2 messages, for a controller, RViz or Foxglove on ROS 2 to see
//! the pipeline with no plugin: each target as `geometry_msgs`, every verdict as a
//! `visualization_msgs/msg/MarkerArray` coloured by its reason, the body's pose and the camera
//! extrinsic as `/tf` and `/tf_static`, the camera as `sensor_msgs/msg/CameraInfo`.
//!
//! - [`clock`]: the pipeline's `CLOCK_MONOTONIC` stamps as ROS's wall-clock stamps.
//! - [`convert`]: the wire types to the ROS messages of [`reachline_ros2::msg`].
//! - [`topics`]: the topic naming scheme under a configurable namespace.
//! - `dds` (feature `dds`): the messages published and subscribed over DDS, as ROS 2 does.
#![allow(non_snake_case)] // monogram names (X_WB, p_WT) are the point

pub mod clock;
pub mod convert;
#[cfg(feature = "dds")]
pub mod dds;
pub mod topics;
