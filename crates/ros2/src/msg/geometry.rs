//! The `geometry_msgs` building blocks: `Point`, `Vector3`, `Quaternion`, `Pose`, `Twist`.

use crate::cdr::{CdrError, Reader, Writer};

/// `geometry_msgs/msg/Point`: a position, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Point {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/Point";
    /// Bytes on the wire, padding before it aside: the bound on a lying element count.
    pub(crate) const CDR_BYTES: usize = 3 * 8;

    /// Reads the layout (`float64 x, y, z`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Point { x: r.f64()?, y: r.f64()?, z: r.f64()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.f64_array(&[self.x, self.y, self.z]);
    }
}

/// `geometry_msgs/msg/Vector3`: a direction and magnitude (a translation, a velocity, a
/// marker's scale); the same layout as [`Point`], a different meaning.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/Vector3";

    /// Reads the layout (`float64 x, y, z`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Vector3 { x: r.f64()?, y: r.f64()?, z: r.f64()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.f64_array(&[self.x, self.y, self.z]);
    }
}

/// `geometry_msgs/msg/Quaternion`: a rotation, `w` the scalar part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w, the scalar part.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity, as the `.msg` file's defaults (`float64 w 1`) make it: a default pose is
    /// then the origin, not a zero quaternion no consumer can use.
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

impl Quaternion {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/Quaternion";

    /// Reads the layout (`float64 x, y, z, w`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Quaternion { x: r.f64()?, y: r.f64()?, z: r.f64()?, w: r.f64()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.f64_array(&[self.x, self.y, self.z, self.w]);
    }
}

/// `geometry_msgs/msg/Pose`: a position and an orientation, of a body in some frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Where, metres.
    pub position: Point,
    /// Which way.
    pub orientation: Quaternion,
}

impl Pose {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/Pose";
    /// Bytes on the wire, padding before it aside: the bound on a lying element count.
    pub(crate) const CDR_BYTES: usize = 7 * 8;

    /// Reads the layout (`position`, `orientation`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Pose { position: Point::read(r)?, orientation: Quaternion::read(r)? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.position.write(w);
        self.orientation.write(w);
    }
}

/// `geometry_msgs/msg/Twist`: a velocity, linear and angular.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

impl Twist {
    /// The ROS name.
    pub const TYPE: &str = "geometry_msgs/msg/Twist";

    /// Reads the layout (`linear`, `angular`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Twist { linear: Vector3::read(r)?, angular: Vector3::read(r)? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.linear.write(w);
        self.angular.write(w);
    }
}
