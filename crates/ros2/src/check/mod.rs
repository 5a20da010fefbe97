//! What a decoded message must satisfy before the pipeline uses it.
//!
//! Each check returns the typed value the pipeline works with (an encoding, a
//! [`reachline_camera::Camera`], an [`nalgebra::Isometry3`]) or a [`Refusal`] naming the field
//! and value at fault; [`Refusal::label`] is the stable name to count it under. Nothing is
//! repaired silently: a quaternion off unit norm, or a `step` too short for the row, is refused
//! rather than renormalised or guessed around, since either means the publisher and the
//! pipeline disagree about what the numbers are.

mod camera_info;
mod image;
mod refusal;
mod transform;

pub use camera_info::camera_info;
pub use image::{ColorEncoding, DepthEncoding, color, depth};
pub(crate) use image::{Layout, layout};
pub use refusal::Refusal;
pub use transform::{QUATERNION_NORM_TOLERANCE, transform};
