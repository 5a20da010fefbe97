//! AprilTag for reachline: the tag36h11 family (its codes, and which cells of a tag are black,
//! so the synthetic world can draw a target) and, with the `detector` feature, detection
//! through the reference C library (Olson 2011; Wang and Olson 2016; Krogius et al. 2019).
//!
//! Corners are in reachline's pixel convention, OpenCV's: the centre of the top-left pixel is
//! (0, 0). The C library puts that centre at (0.5, 0.5); [`detector`] converts.

pub mod draw;
mod family;
mod image;
pub mod refine;
mod tag36h11;

#[cfg(feature = "detector")]
#[allow(unsafe_code)]
pub mod detector;

pub use family::{Cells, Family, FamilyError};
pub use image::{Gray, ImageError, luma};
