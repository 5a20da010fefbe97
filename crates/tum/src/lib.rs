//! RGB-D sequences in the layout of the TUM RGB-D benchmark (Sturm et al., IROS 2012), the
//! format most recorded RGB-D datasets and tools already read and write:
//!
//! ```text
//! rgb.txt          # timestamp filename, one colour frame per line ('#' lines are comments)
//! depth.txt        # timestamp filename, one depth frame per line
//! groundtruth.txt  # timestamp tx ty tz qx qy qz qw: the colour camera's optical centre in the
//!                  # world (optional; TUM's comes from motion capture at ~100 Hz)
//! rgb/*.png        # 8-bit RGB
//! depth/*.png      # 16-bit grey, 5000 units per metre, 0 = no depth
//! ```
//!
//! Colour and depth are captured by separate sensors at separate times, so a sequence is used
//! through its [`associate`]d pairs: TUM's `associate.py` rule, the closest depth frame within
//! `max_difference` of each colour frame, each used once. Timestamps are read as exact decimal
//! nanoseconds, not `f64` seconds, so a 1.3e9 s epoch keeps sub-microsecond steps.
//!
//! [`Sequence::open`] checks every line and that every named file exists before a frame is read,
//! so a broken folder is refused at start, naming the file and line; [`Writer`] produces the same
//! layout (reachline exports its synthetic world with it).
#![allow(non_snake_case)] // monogram names (X_WC) are the point

mod associate;
mod error;
mod groundtruth;
mod image;
mod list;
mod sequence;
mod time;
mod writer;

pub use associate::{Pair, associate, associate_times};
pub use error::TumError;
pub use groundtruth::{PoseSample, Trajectory};
pub use image::{DEPTH_UNITS_PER_M, read_depth, read_rgb, write_depth, write_rgb};
pub use list::{Entry, read_list};
pub use sequence::Sequence;
pub use time::{format_time, parse_time};
pub use writer::Writer;
