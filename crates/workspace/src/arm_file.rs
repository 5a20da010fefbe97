//! The workspace file's `[arm]` table: the URDF, the chain, where the base stands and how the
//! tool approaches.
//!
//! ```toml
//! [arm]
//! urdf = "../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
//! srdf = "../robots/example-robot-data/robots/panda_description/srdf/panda.srdf"  # optional
//! packages = { example-robot-data = "../robots/example-robot-data" }  # package:// roots
//! base_link = "panda_link0"
//! tool_link = "panda_hand_tcp"
//! translation_m = [0.0, 0.0, 0.0]   # the base link in the workspace frame (and rpy_deg, ...)
//! tool_axis = [0.0, 0.0, 1.0]       # optional: the tool-frame axis along the approach (default +z)
//! cone_deg = 15.0                   # optional: tilt allowed from the approach direction (default 0)
//! hold = { panda_finger_joint1 = 0.04 }   # optional: joints off the chain (default 0, clamped)
//! allowed_collisions = [["panda_link0", "panda_link2"]]   # optional: more pairs not checked
//! open_meshes = ["forearm_link"]    # optional: links whose open collision mesh is accepted
//!                                   # (checked through its convex hull, which a hole does not change)
//!
//! [arm.map]                         # optional: a capability map, built by `reachline reach-map`
//! file = "maps/panda.reachmap"
//! voxel_m = 0.05                    # optional (default 0.05)
//! directions = 32                   # optional: approach directions per voxel (default 32)
//!
//! [arm.ik]                          # optional: the solver
//! max_iterations = 80
//! random_seeds = 10
//! position_tolerance_m = 1e-4
//! angle_tolerance_deg = 0.06
//! creep_gain = 0.01                 # a seed gaining under 1 % in 10 iterations is given up (0: off)
//! ```
//!
//! Paths are relative to the workspace file. A workspace with `[arm]` needs `[approach]` (the
//! direction the tool travels in); its `[envelope]` becomes optional, and without one the
//! envelope is the arm's reach ball.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Unit, Vector3};
use reachline_arm::ik::IkOptions;
use reachline_arm::{Body, Chain, Packages};
use serde::Deserialize;

use reachline_arm::map::{CapabilityMap, MAX_DIRECTIONS, MapSpec, cap_radius, fnv1a};

use crate::arm::{Arm, MapPlan};
use crate::file::{Ctx, WorkspaceFileError};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ArmDoc {
    urdf: String,
    srdf: Option<String>,
    #[serde(default)]
    packages: BTreeMap<String, String>,
    base_link: String,
    tool_link: String,
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
    rpy_rad: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
    tool_axis: Option<[f64; 3]>,
    cone_deg: Option<f64>,
    #[serde(default)]
    hold: BTreeMap<String, f64>,
    #[serde(default)]
    allowed_collisions: Vec<[String; 2]>,
    #[serde(default)]
    open_meshes: Vec<String>,
    map: Option<MapDoc>,
    ik: Option<IkDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapDoc {
    file: String,
    voxel_m: Option<f64>,
    directions: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IkDoc {
    max_iterations: Option<usize>,
    random_seeds: Option<usize>,
    position_tolerance_m: Option<f64>,
    angle_tolerance_deg: Option<f64>,
    creep_gain: Option<f64>,
}

/// Reads `[arm]`; `path` is the workspace file and `dir` its directory.
pub(crate) fn load(doc: &ArmDoc, path: &Path, dir: &Path) -> Result<(Arm, PathBuf), WorkspaceFileError> {
    let ctx = Ctx { path, entry: "arm".into() };
    let mut packages = Packages::new();
    for (name, rel) in &doc.packages {
        let d = dir.join(rel);
        if !d.is_dir() {
            return Err(ctx.err("packages", format!("package \"{name}\": {} is not a directory", d.display())));
        }
        packages = packages.with(name, d);
    }
    let urdf_path = dir.join(&doc.urdf);
    let robot = reachline_arm::urdf::load_accepting_open(&urdf_path, &packages, &doc.open_meshes)
        .map_err(|source| WorkspaceFileError::Robot { path: path.to_owned(), source: Box::new(source) })?;
    let hold: Vec<(String, f64)> = doc.hold.iter().map(|(k, v)| (k.clone(), *v)).collect();
    let chain = Chain::new(robot, &doc.base_link, &doc.tool_link, &hold).map_err(|e| {
        let key = match e {
            reachline_arm::ChainError::Hold { .. } => "hold",
            reachline_arm::ChainError::UnknownLink(ref l) if *l == doc.base_link => "base_link",
            _ => "tool_link",
        };
        ctx.err(key, format!("{}: {e}", urdf_path.display()))
    })?;
    let mut disabled: Vec<(String, String)> = Vec::new();
    if let Some(srdf) = &doc.srdf {
        disabled = reachline_arm::srdf::load_disabled(&dir.join(srdf))
            .map_err(|source| WorkspaceFileError::Robot { path: path.to_owned(), source: Box::new(source) })?;
    }
    disabled.extend(doc.allowed_collisions.iter().map(|[a, b]| (a.clone(), b.clone())));
    let body = Body::new(&chain, &disabled).map_err(|e| ctx.err("allowed_collisions", e.to_string()))?;
    let X_FB: Isometry3<f64> = ctx.pose(doc.translation_m, doc.rpy_deg, doc.rpy_rad, doc.quaternion_xyzw)?;
    let a_T = match doc.tool_axis {
        Some(v) => ctx.direction("tool_axis", v)?,
        None => Unit::new_unchecked(Vector3::z()),
    };
    let cone_deg = doc.cone_deg.unwrap_or(0.0);
    if !(cone_deg.is_finite() && (0.0..=90.0).contains(&cone_deg)) {
        return Err(ctx.err("cone_deg", format!("{cone_deg}: expected 0 to 90 degrees")));
    }
    let mut ik = IkOptions::default();
    if let Some(d) = &doc.ik {
        let ctx = Ctx { path, entry: "arm.ik".into() };
        if let Some(n) = d.max_iterations {
            if !(1..=10_000).contains(&n) {
                return Err(ctx.err("max_iterations", format!("{n}: expected 1 to 10000")));
            }
            ik.max_iterations = n;
        }
        if let Some(n) = d.random_seeds {
            if n > 1000 {
                return Err(ctx.err("random_seeds", format!("{n}: expected at most 1000")));
            }
            ik.random_seeds = n;
        }
        if let Some(t) = d.position_tolerance_m {
            ik.position_tolerance_m = ctx.positive("position_tolerance_m", t)?;
        }
        if let Some(t) = d.angle_tolerance_deg {
            ik.angle_tolerance_rad = ctx.positive("angle_tolerance_deg", t)?.to_radians();
        }
        if let Some(g) = d.creep_gain {
            if !(g.is_finite() && (0.0..1.0).contains(&g)) {
                return Err(ctx.err("creep_gain", format!("{g}: expected 0 (off) to below 1")));
            }
            ik.creep_gain = g;
        }
    }
    // The ball beyond which no IK is tried: sampled, grown by 5 % (the map's own reach).
    let reach_m = reachline_arm::map::sampled_reach_m(&chain);
    let mut home = reachline_arm::Joints::zeros(chain.dof());
    for (v, joint) in home.as_mut_slice().iter_mut().zip(chain.joints()) {
        *v = joint.limits.map_or(0.0, |l| 0.5 * (l.lower + l.upper));
    }
    let arm =
        Arm { chain, body, X_FB, a_T, cone_rad: cone_deg.to_radians(), ik, reach_m, home, map: None, map_plan: None };
    Ok((arm, urdf_path))
}

/// Where the `[arm.map]` goes and what it is built for, once the approach direction `d_F` is
/// known (the map keeps seeds for it); with `load_map`, reads it too.
pub(crate) fn plan_map(
    arm: &mut Arm,
    doc: &ArmDoc,
    path: &Path,
    dir: &Path,
    urdf_path: &Path,
    d_F: &Unit<Vector3<f64>>,
    load_map: bool,
) -> Result<(), WorkspaceFileError> {
    let Some(m) = &doc.map else { return Ok(()) };
    let ctx = Ctx { path, entry: "arm.map".into() };
    let voxel_m = m.voxel_m.map(|v| ctx.positive("voxel_m", v)).transpose()?.unwrap_or(0.05);
    if !(0.005..=0.5).contains(&voxel_m) {
        return Err(ctx.err("voxel_m", format!("{voxel_m}: expected 0.005 to 0.5 m")));
    }
    let directions = m.directions.unwrap_or(32);
    if !(1..=MAX_DIRECTIONS).contains(&directions) {
        return Err(ctx.err("directions", format!("{directions}: expected 1 to {MAX_DIRECTIONS}")));
    }
    let seed_axis = Unit::new_normalize(arm.X_FB.rotation.inverse() * d_F.into_inner());
    let spec = MapSpec {
        voxel_m,
        directions,
        cone_rad: cap_radius(directions),
        a_T: arm.a_T,
        seed_axis,
        ..MapSpec::default()
    };
    let urdf = std::fs::read(urdf_path).map_err(|e| ctx.err("file", format!("{}: {e}", urdf_path.display())))?;
    let plan = MapPlan { file: dir.join(&m.file), spec, urdf_hash: fnv1a(&urdf) };
    if load_map {
        if !plan.file.exists() {
            return Err(ctx.err(
                "file",
                format!(
                    "{} does not exist: build it with `reachline reach-map --workspace {}`",
                    plan.file.display(),
                    path.display()
                ),
            ));
        }
        let map = CapabilityMap::load(&plan.file, &arm.chain, &plan.spec, plan.urdf_hash).map_err(|e| {
            ctx.err("file", format!("{e} (`reachline reach-map --workspace {}` rebuilds it)", path.display()))
        })?;
        arm.map = Some(map);
    }
    arm.map_plan = Some(plan);
    Ok(())
}
