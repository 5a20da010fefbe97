//! ROS 2 messages over DDS from this process, with no ROS install: `rustdds` carries the CDR
//! bytes that [`reachline_ros2::msg`] encodes and decodes, under ROS 2's topic and type names
//! (`/reachline/target` is the DDS topic `rt/reachline/target` of type
//! `geometry_msgs::msg::dds_::PoseStamped_`) and its QoS profiles ([`Qos`]).
//!
//! - [`Participant`]: one DDS participant on a domain; makes [`Writer`]s and [`Reader`]s.
//! - [`Writer::write_cdr`] and [`Reader::take_cdr`]: whole CDR messages, header included.
//! - [`Writer::status`] and [`Reader::status`]: matches and QoS refusals, as discovery sees them.
//! - [`Waiter`]: sleeps until one of several readers has a sample, with no polling.

mod cdr_body;
mod error;
mod names;
mod participant;
mod qos;
mod reader;
mod status;
mod waiter;
mod writer;

pub use error::DdsError;
pub use names::{dds_topic, dds_type};
pub use participant::{Network, Participant};
pub use qos::Qos;
pub use reader::Reader;
pub use status::{ReaderStatus, WriterStatus};
pub use waiter::Waiter;
pub use writer::Writer;
