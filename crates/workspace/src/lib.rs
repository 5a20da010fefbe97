//! Reachability of target points against a robot workspace.
//!
//! A back-projected point is only a target if the arm can get there: inside
//! the reach envelope, clear of the obstacles (the table, the robot's own
//! body, walls), outside every keep-out zone, and with a free straight
//! approach for the gripper. A [`Workspace`] answers that for one point, a
//! batch, a point cloud or a plotting grid with one code path, and says why
//! not with a [`ReasonCode`] that maps onto the project's [`FailureLabel`]s:
//!
//! ```
//! use reachline_frames::{Base, Point};
//! use reachline_workspace::{file, ReasonCode};
//!
//! let toml = r#"
//!     frame = "arm_base"
//!     [[envelope.shell]]
//!     center_m = [0.0, 0.0, 0.3]
//!     inner_radius_m = 0.2
//!     outer_radius_m = 0.8
//!     [[obstacle]]
//!     name = "table"
//!     shape = "box"
//!     size_m = [2.0, 2.0, 0.1]
//!     translation_m = [0.0, 0.0, -0.05]
//! "#;
//! let ws = file::parse::<Base>(toml, "inline.toml".as_ref()).unwrap();
//! let v = ws.query(&Point::new(0.5, 0.0, 0.3));
//! assert!(v.is_reachable());
//! assert!((v.margin_m.unwrap() - 0.3).abs() < 1e-12);           // 0.3 m inside the outer sphere
//! assert!((v.clearance_m().unwrap() - 0.3).abs() < 1e-12);      // 0.3 m above the table
//! assert_eq!(v.obstacle(), Some("table"));
//! let v = ws.query(&Point::new(0.5, 0.0, -0.02));
//! assert_eq!(v.code(), Some(ReasonCode::InCollision));
//! assert_eq!(v.failure_label().unwrap().as_str(), "planning_error");
//! ```
//!
//! # parry3d in f64
//!
//! This crate is the only one that touches parry, and it uses the `f64`
//! build (`parry3d-f64`), chosen deliberately:
//!
//! - The rest of the project is `f64` end to end (frames, transforms, the
//!   CSV output that prints every number losslessly). With `f64` inside, the
//!   boundary conversions in `convert.rs` copy without rounding, and the
//!   margin and clearance a user reads are exactly what was computed, not a
//!   float widened to 17 noisy digits.
//! - Hand-computed checks can be held to 1e-12 m, so a real error of a few
//!   micrometres cannot hide inside an `f32` tolerance.
//! - `f32` would have been accurate enough: its spacing is 0.24 µm at 2 m
//!   and 0.48 µm at 4 m, three orders below the millimetre that matters, and
//!   points far from the base (a mobile manipulator in a large world) are
//!   moved into the base frame in `f64` before any parry query.
//! - It costs nothing measurable in speed: in a one-off comparison on the
//!   development machine (2 vCPU Xeon; not kept in the repository) parry
//!   0.31 projected points onto a 5040-triangle mesh at 370 k points/s in
//!   `f32` and 374 k in `f64`, onto a cuboid at 38.9 and 37.9 M points/s.
//!   Its only cost is memory for meshes (a few thousand triangles:
//!   negligible). The `query` benchmark measures whole verdicts
//!   (`docs/reachability.md`, "Speed").
//!
//! No parry or glam type appears in this crate's public API: points are
//! [`reachline_frames::Point`]s, poses nalgebra isometries.
//!
//! # Inside a mesh
//!
//! A mesh is accepted only when it is closed, consistently oriented and
//! outward facing ([`mesh`]). parry's `TriMesh` with `ORIENTED` flags then
//! decides inside or outside by the pseudo-normal of the nearest feature
//! (face, edge or vertex), which is exact for such a mesh; the signed
//! distance is minus the distance to the nearest surface point inside.
//!
//! # The approach sweep
//!
//! See [`approach`]: the gripper's convex shape is cast with parry's
//! `cast_shapes` from the standoff point to the target against every
//! obstacle and keep-out zone whose bounding box meets the swept box.
#![allow(non_snake_case)] // monogram names (X_FS, p_B) are the convention

pub mod approach;
pub mod arm;
mod arm_file;
mod convert;
pub mod envelope;
pub mod file;
mod keep_out;
mod obstacle;
#[cfg(feature = "plot")]
pub mod plot;
mod solid;
pub mod verdict;
mod workspace;

pub use approach::ApproachRule;
pub use arm::{Arm, ArmSolution, DecidedBy, IkMiss, MapPlan};
pub use file::WorkspaceFileError;
pub use mesh::{Mesh, MeshError, MeshProblem, MeshUnits};
pub use reachline_mesh as mesh;
pub use verdict::{ApproachHit, Blocker, FailureLabel, InvalidInput, Nearest, Reason, ReasonCode, Verdict};
pub use workspace::Workspace;
