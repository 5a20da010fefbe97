//! A robot arm from its URDF: the kinematic tree ([`Robot`], read by [`urdf`]), the chain from a
//! base link to a tool link ([`Chain`]), forward kinematics for every link, numerical inverse
//! kinematics ([`ik`]), a capability map of what the tool reaches ([`map`]) and the links'
//! collision shapes ([`Body`]).
//!
//! Frames follow REP 103 (x forward, y left, z up, metres and radians). Names are monograms:
//! `X_BT` is the tool link T's pose in the base link B's frame.
//!
//! Forward kinematics is checked against Pinocchio on every shipped arm (`tests/pinocchio.rs`).
#![allow(non_snake_case)] // monogram names (X_BT, J) are the convention

pub mod body;
pub mod chain;
mod error;
pub mod ik;
pub mod map;
mod robot;
pub mod srdf;
pub mod urdf;

pub use body::{Body, BodyError, Placed};
pub use chain::{Chain, ChainError, Joints, MAX_CHAIN_JOINTS};
pub use error::{Place, RobotError};
pub use ik::{Failure, Goal, IkOptions, Solution};
pub use map::{CapabilityMap, MapAnswer, MapError, MapSpec};
pub use robot::{Collision, Geometry, Joint, JointId, JointKind, Limits, Link, LinkId, Robot};
pub use urdf::Packages;
