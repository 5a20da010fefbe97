//! `nav_msgs/msg/Odometry` and its `PoseWithCovariance` and `TwistWithCovariance`.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::{Header, Pose, Twist};

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance of (x, y, z, rotation about x, y, z).
    pub covariance: [f64; 36],
}

impl PoseWithCovariance {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/PoseWithCovariance";

    /// Reads the layout (`pose`, `float64[36] covariance`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(PoseWithCovariance { pose: Pose::read(r)?, covariance: r.f64_array()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.pose.write(w);
        w.f64_array(&self.covariance);
    }
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, PartialEq)]
pub struct TwistWithCovariance {
    /// The velocity.
    pub twist: Twist,
    /// Row-major 6x6 covariance of (linear, angular).
    pub covariance: [f64; 36],
}

impl TwistWithCovariance {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/TwistWithCovariance";

    /// Reads the layout (`twist`, `float64[36] covariance`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(TwistWithCovariance { twist: Twist::read(r)?, covariance: r.f64_array()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.twist.write(w);
        w.f64_array(&self.covariance);
    }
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
        let odometry = Self::read(&mut r)?;
        r.finish()?;
        Ok(odometry)
    }

    /// Reads the layout.
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Odometry {
            header: Header::read(r)?,
            child_frame_id: r.string()?.to_owned(),
            pose: PoseWithCovariance::read(r)?,
            twist: TwistWithCovariance::read(r)?,
        })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(720);
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.child_frame_id);
        self.pose.write(w);
        self.twist.write(w);
    }
}
