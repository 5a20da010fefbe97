//! `geometry_msgs/msg/PoseStamped`, `PointStamped` and `PoseArray`: poses and points in a frame
//! at a time.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::{Header, Point, Pose};

/// `geometry_msgs/msg/PoseStamped`: a pose in `header.frame_id` at `header.stamp`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseStamped {
    /// When, and the frame of the pose.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl PoseStamped {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/PoseStamped";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let p = Self::read(&mut r)?;
        r.finish()?;
        Ok(p)
    }

    /// Reads the layout (`header`, `pose`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(PoseStamped { header: Header::read(r)?, pose: Pose::read(r)? })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(96);
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.pose.write(w);
    }
}

/// `geometry_msgs/msg/PointStamped`: a point in `header.frame_id` at `header.stamp`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointStamped {
    /// When, and the frame of the point.
    pub header: Header,
    /// The point.
    pub point: Point,
}

impl PointStamped {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/PointStamped";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let p = Self::read(&mut r)?;
        r.finish()?;
        Ok(p)
    }

    /// Reads the layout (`header`, `point`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(PointStamped { header: Header::read(r)?, point: Point::read(r)? })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(64);
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.point.write(w);
    }
}

/// `geometry_msgs/msg/PoseArray`: poses in one frame at one time (candidate grasps, a path).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseArray {
    /// When, and the frame of every pose.
    pub header: Header,
    /// The poses.
    pub poses: Vec<Pose>,
}

impl PoseArray {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/PoseArray";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let p = Self::read(&mut r)?;
        r.finish()?;
        Ok(p)
    }

    /// Reads the layout (`header`, `sequence<Pose> poses`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(PoseArray { header: Header::read(r)?, poses: r.seq(Pose::CDR_BYTES, Pose::read)? })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(40 + Pose::CDR_BYTES * self.poses.len());
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.seq(&self.poses, Pose::write);
    }
}
