//! `nav_msgs/msg/Odometry`.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::Header;

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseWithCovariance {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation, `[x, y, z, w]`.
    pub orientation_xyzw: [f64; 4],
    /// Row-major 6x6 covariance of (x, y, z, rotation about x, y, z).
    pub covariance: [f64; 36],
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, PartialEq)]
pub struct TwistWithCovariance {
    /// Linear velocity, m/s.
    pub linear: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular: [f64; 3],
    /// Row-major 6x6 covariance of (linear, angular).
    pub covariance: [f64; 36],
}

/// `nav_msgs/msg/Odometry`: the pose of `child_frame_id` in `header.frame_id` and its twist in
/// `child_frame_id`.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// When, and the frame of the pose.
    pub header: Header,
    /// The body frame (the frame of the twist).
    pub child_frame_id: String,
    /// The body's pose.
    pub pose: PoseWithCovariance,
    /// The body's velocity.
    pub twist: TwistWithCovariance,
}

impl Odometry {
    /// The ROS name.
    pub const TYPE: &str = "nav_msgs/msg/Odometry";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let odometry = Odometry {
            header: Header::read(&mut r)?,
            child_frame_id: r.string()?.to_owned(),
            pose: PoseWithCovariance {
                position: r.f64_array()?,
                orientation_xyzw: r.f64_array()?,
                covariance: r.f64_array()?,
            },
            twist: TwistWithCovariance { linear: r.f64_array()?, angular: r.f64_array()?, covariance: r.f64_array()? },
        };
        r.finish()?;
        Ok(odometry)
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(720);
        self.header.write(&mut w);
        w.string(&self.child_frame_id);
        w.f64_array(&self.pose.position);
        w.f64_array(&self.pose.orientation_xyzw);
        w.f64_array(&self.pose.covariance);
        w.f64_array(&self.twist.linear);
        w.f64_array(&self.twist.angular);
        w.f64_array(&self.twist.covariance);
        w.into_bytes()
    }
}
