//! The synthetic world the `ingest` stage renders from: a robot body moving
//! along a trajectory, a camera mounted on it, coloured spheres and boxes on
//! a ground plane, ray-cast RGB-D frames and the ground truth to score a
//! run against. A pure library: no IPC, no clock, no threads.
//!
//! Time is world time: a [`Stamp`](reachline_frames::Stamp) of nanoseconds
//! since the world started. The ingest stage maps it to capture stamps on
//! the shared monotonic clock by adding its start time.
//!
//! ```
//! use reachline_world::World;
//! use std::path::Path;
//!
//! let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml");
//! let world = World::load(&path)?;
//! let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
//! let t = world.frame_time(3);                   // frame 3 at 30 Hz: 0.1 s
//! world.render(t, &mut rgb, &mut depth)?;        // straight into (loaned) buffers
//! let truth = world.truth(t);                    // what a perfect pipeline would report
//! let X_WB = world.X_WB(t);                      // the robot state at capture time
//! let states: Vec<_> = world.state_samples(world.frame_time(2), t).collect(); // 200 Hz: 70, 75, .., 100 ms
//! assert_eq!(states.len(), 7);
//! # let _ = (truth, X_WB);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![allow(non_snake_case)] // monogram names (X_WB, p_C) are the point

pub mod file;
mod noise;
mod object;
mod plate;
mod render;
mod trajectory;
mod truth;
mod world;

pub use file::WorldFileError;
pub use noise::DepthNoise;
pub use object::{Ground, Object, Rgb, Shape};
pub use plate::{Plate, Texture, TextureError};
pub use render::{RenderError, RenderStats};
pub use trajectory::{Heading, Trajectory, Waypoint};
pub use truth::{FrameTruth, ObjectTruth, View, Visibility};
pub use world::{Light, StateSample, Surface, SurfaceHit, World, WorldSpec};
