//! Typed rigid transforms and the runtime frame tree.
//!
//! Names follow Drake's monograms: `X_AB` is the pose of frame B measured and
//! expressed in frame A, so it maps B coordinates into A (`p_A = X_AB * p_B`)
//! and composition reads with the inner letters cancelling:
//! `X_AC = X_AB * X_BC`. The frame letters are types ([`Frame`]), so a wrong
//! composition or mixing points of two frames does not compile:
//!
//! ```
//! use reachline_frames::{Body, CameraOptical, Point, Transform, World};
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! let X_WB: Transform<World, Body> =
//!     Transform::from_parts(Vector3::new(2.0, 1.0, 0.0), UnitQuaternion::identity());
//! let X_BC: Transform<Body, CameraOptical> =
//!     Transform::from_parts(Vector3::new(0.3, 0.0, 0.8), UnitQuaternion::identity());
//! let X_WC: Transform<World, CameraOptical> = X_WB * X_BC;
//! let p_W: Point<World> = X_WC * Point::new(0.0, 0.0, 1.0);
//! assert!((p_W.coords().z - 1.8).abs() < 1e-12);
//! ```
//!
//! Composing in the wrong order is a type error:
//!
//! ```compile_fail
//! use reachline_frames::{Body, CameraOptical, Transform, World};
//! let X_WB = Transform::<World, Body>::identity();
//! let X_BC = Transform::<Body, CameraOptical>::identity();
//! let wrong = X_BC * X_WB; // inner frames CameraOptical / World do not cancel
//! ```
//!
//! So is adding a camera-frame point to a body-frame offset:
//!
//! ```compile_fail
//! use reachline_frames::{Body, CameraOptical, Point, Vector};
//! let p_C = Point::<CameraOptical>::new(0.2, -0.1, 2.0);
//! let offset_B = Vector::<Body>::new(0.3, 0.0, 0.8);
//! let wrong = p_C + offset_B;
//! ```
//!
//! and applying a transform to a point of the wrong frame:
//!
//! ```compile_fail
//! use reachline_frames::{Body, CameraOptical, Point, Transform, World};
//! let X_WB = Transform::<World, Body>::identity();
//! let p_C = Point::<CameraOptical>::new(0.2, -0.1, 2.0);
//! let wrong = X_WB * p_C;
//! ```
//!
//! Frames known only at run time (from config) live in a [`FrameTree`]
//! instead, with named frames, static and time-stamped edges and
//! interpolating lookups that refuse to guess.
#![allow(non_snake_case)] // monogram names (X_AB, p_C) are the point

mod frame;
mod point;
pub mod rotation;
mod stamp;
mod transform;
pub mod tree;

pub use frame::{Base, Body, CameraLink, CameraOptical, Frame, Gripper, Imu, OpticalFrame, Target, World};
pub use point::{Point, Vector};
pub use rotation::RotationError;
pub use stamp::Stamp;
pub use transform::Transform;
pub use tree::{FrameTree, LookupError, TreeError};
