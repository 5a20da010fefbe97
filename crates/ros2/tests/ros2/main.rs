//! reachline-ros2's integration tests, one binary (as ripgrep keeps them): golden bytes from
//! rosbags, refusals, pixel copies, bags, and never-panic properties.
#![allow(non_snake_case)] // monogram names (X_PC)

mod bag;
mod fixtures;
mod golden;
mod never_panics;
mod pixels;
mod refusals;
