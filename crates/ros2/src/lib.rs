//! ROS 2 wire types without ROS: the messages a camera driver and a robot publish, decoded from
//! their CDR bytes, checked, and read from ROS 2 bags.
//!
//! - [`cdr`]: plain CDR (XCDR1) as every ROS 2 middleware writes it: [`cdr::Reader`] over
//!   borrowed bytes, [`cdr::Writer`] into a `Vec<u8>`.
//! - [`msg`]: what reachline reads, `sensor_msgs/msg/Image` (pixels borrowed, not copied),
//!   `CameraInfo`, `tf2_msgs/msg/TFMessage`, `nav_msgs/msg/Odometry`, and what it publishes,
//!   `geometry_msgs/msg/PoseStamped`, `PointStamped`, `PoseArray` and
//!   `visualization_msgs/msg/Marker`, `MarkerArray`; each with `decode` and `encode`.
//! - [`check`]: what a decoded message must satisfy before the pipeline uses it; every failure
//!   is a [`check::Refusal`] with a stable label to count it under.
//! - [`pixels`]: the per-frame copies from a message into the pipeline's tightly packed RGB and
//!   depth buffers, honouring `step`, channel order and byte order.
//! - [`bag`]: a ROS 2 bag directory with MCAP storage (or one `.mcap` file), streamed in file
//!   order through `reachline_record`'s crash-tolerant MCAP reader.
//!
//! # Why hand-rolled CDR
//!
//! The messages needed are a dozen fixed layouts. A DDS stack (`rustdds` with `ros2-client`) or
//! `r2r` would bring 80 to 100 crates, or a ROS install, to read them; the encoding itself is a
//! few hundred lines here. Its bytes are pinned against an independent implementation (rosbags,
//! `tests/data/make_fixtures.py`): every fixture decodes to the values the script wrote and
//! encodes back to the same bytes.
#![allow(non_snake_case)] // monogram names (X_PC) are the point

pub mod bag;
pub mod cdr;
pub mod check;
pub mod msg;
pub mod pixels;
