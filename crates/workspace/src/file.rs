//! Workspace files (TOML). Every coordinate is in the file's `frame`, in
//! metres; angles in degrees or radians as the key says.
//!
//! ```toml
//! frame = "arm_base"               # must be the frame the workspace is loaded for
//! min_clearance_m = 0.01           # optional: closer than this to an obstacle is in collision (default 0)
//!
//! # The reach envelope is the union of its parts: shells and meshes, at least one.
//! [[envelope.shell]]
//! name = "arm"                     # optional
//! center_m = [0.0, 0.0, 0.333]     # the shoulder
//! inner_radius_m = 0.2             # 0 for a solid ball
//! outer_radius_m = 0.85
//! z_min_m = 0.0                    # optional height band
//! z_max_m = 1.2
//! cuts = [                         # optional: remove what lies beyond the plane through
//!   { point_m = [-0.2, 0.0, 0.0], normal = [-1.0, 0.0, 0.0] },  # point_m along normal
//! ]
//!
//! [[envelope.mesh]]
//! name = "cell"
//! file = "meshes/cell.obj"         # OBJ or STL, relative to this file; closed, outward normals
//! units = "m"                      # or "mm"
//! translation_m = [0.0, 0.0, 0.0]  # optional pose of the mesh (and rpy_deg / rpy_rad / quaternion_xyzw)
//!
//! [[obstacle]]                     # also [[keep_out]], with the same keys
//! name = "table"                   # unique among obstacles and keep-out zones
//! shape = "box"                    # box: size_m (full edge lengths); sphere: radius_m;
//! size_m = [1.2, 0.8, 0.05]        # capsule, cylinder: radius_m, length_m along local z;
//! translation_m = [0.45, 0.0, -0.025]  # mesh: file, units. The pose places the shape's centre
//! rpy_deg = [0.0, 0.0, 0.0]        # (a mesh's origin); rotation optional, at most one key
//!
//! [approach]                       # optional: without it no sweep is made
//! standoff_m = 0.12                # the gripper starts this far back from the target
//! direction = [0.0, 0.0, -1.0]     # direction of travel into the target (any non-zero length)
//! from_surface_normal = true       # optional, default true: a target with a normal n is approached along -n
//!
//! [approach.gripper]               # one convex shape (box, sphere, capsule, cylinder) in the gripper
//! shape = "capsule"                # frame: origin at the tool centre point, +z the direction of travel
//! radius_m = 0.04
//! length_m = 0.1
//! translation_m = [0.0, 0.0, -0.09]
//! ```
//!
//! Unknown keys, non-finite numbers, inside-out radii or height bands,
//! non-positive sizes, a key that does not apply to the shape, duplicate
//! names and meshes that are open, inconsistently oriented or inside out
//! are refused, naming the file, the entry and the key.

use std::collections::HashSet;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use reachline_frames::rotation::{self, DEFAULT_TOLERANCE};
use reachline_frames::{Base, Frame};
use serde::Deserialize;
use thiserror::Error;

use crate::approach::{Approach, ApproachRule};
use crate::envelope::{Cut, Envelope, NamedPart, Part, Shell};
use crate::keep_out::KeepOut;
use crate::mesh::{Mesh, MeshError, MeshUnits};
use crate::obstacle::Obstacle;
use crate::solid::{ShapeSpec, Solid};
use crate::workspace::Workspace;

/// Why a workspace file could not be loaded.
#[derive(Debug, Error)]
pub enum WorkspaceFileError {
    /// Reading, parsing, or a value: the failures every config file shares.
    #[error(transparent)]
    Config(#[from] reachline_config::ConfigError),
    /// A mesh file named by an entry could not be used.
    #[error("{path}: {entry} key `file`: {source}")]
    Mesh {
        /// The workspace file.
        path: PathBuf,
        /// Which entry.
        entry: String,
        /// What is wrong with the mesh (names the mesh file).
        source: Box<MeshError>,
    },
    /// The `[arm]`'s URDF or SRDF (or a mesh it names) could not be used.
    #[error("{path}: [arm]: {source}")]
    Robot {
        /// The workspace file.
        path: PathBuf,
        /// What is wrong (names the URDF, its line, element and attribute).
        source: Box<reachline_arm::RobotError>,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    frame: String,
    min_clearance_m: Option<f64>,
    envelope: Option<EnvelopeDoc>,
    arm: Option<crate::arm_file::ArmDoc>,
    #[serde(default)]
    obstacle: Vec<ShapeDoc>,
    #[serde(default)]
    keep_out: Vec<ShapeDoc>,
    approach: Option<ApproachDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvelopeDoc {
    #[serde(default)]
    shell: Vec<ShellDoc>,
    #[serde(default)]
    mesh: Vec<MeshDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShellDoc {
    name: Option<String>,
    center_m: [f64; 3],
    inner_radius_m: f64,
    outer_radius_m: f64,
    #[serde(default)]
    cuts: Vec<CutDoc>,
    z_min_m: Option<f64>,
    z_max_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CutDoc {
    point_m: [f64; 3],
    normal: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshDoc {
    name: Option<String>,
    file: String,
    units: String,
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
    rpy_rad: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
}

// `flatten` and `deny_unknown_fields` do not combine in serde, so every
// shape's keys live in one struct and `spec` checks which apply.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeDoc {
    name: Option<String>,
    shape: String,
    size_m: Option<[f64; 3]>,
    radius_m: Option<f64>,
    length_m: Option<f64>,
    file: Option<String>,
    units: Option<String>,
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
    rpy_rad: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ApproachDoc {
    standoff_m: f64,
    direction: [f64; 3],
    from_surface_normal: Option<bool>,
    gripper: ShapeDoc,
}

/// Errors name the file and the entry.
pub(crate) struct Ctx<'a> {
    pub(crate) path: &'a Path,
    pub(crate) entry: String,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, key: &'static str, message: impl Into<String>) -> WorkspaceFileError {
        reachline_config::ConfigError::value(self.path, self.entry.clone(), key, message).into()
    }

    pub(crate) fn finite<const N: usize>(
        &self,
        key: &'static str,
        v: [f64; N],
    ) -> Result<[f64; N], WorkspaceFileError> {
        if v.iter().all(|x| x.is_finite()) { Ok(v) } else { Err(self.err(key, format!("{v:?} is not finite"))) }
    }

    pub(crate) fn positive(&self, key: &'static str, v: f64) -> Result<f64, WorkspaceFileError> {
        if v.is_finite() && v > 0.0 { Ok(v) } else { Err(self.err(key, format!("{v} must be a finite number > 0"))) }
    }

    pub(crate) fn direction(&self, key: &'static str, v: [f64; 3]) -> Result<Unit<Vector3<f64>>, WorkspaceFileError> {
        let v = self.finite(key, v)?;
        Unit::try_new(Vector3::from(v), 1e-9)
            .ok_or_else(|| self.err(key, format!("{v:?} has no direction (zero length)")))
    }

    pub(crate) fn pose(
        &self,
        translation_m: Option<[f64; 3]>,
        rpy_deg: Option<[f64; 3]>,
        rpy_rad: Option<[f64; 3]>,
        quaternion_xyzw: Option<[f64; 4]>,
    ) -> Result<Isometry3<f64>, WorkspaceFileError> {
        let t = self.finite("translation_m", translation_m.unwrap_or([0.0; 3]))?;
        let given = [rpy_deg.is_some(), rpy_rad.is_some(), quaternion_xyzw.is_some()];
        if given.iter().filter(|g| **g).count() > 1 {
            return Err(self.err("rotation", "give at most one of rpy_deg, rpy_rad, quaternion_xyzw"));
        }
        let q = if let Some(r) = rpy_deg {
            let r = self.finite("rpy_deg", r)?;
            rotation::from_rpy(r[0].to_radians(), r[1].to_radians(), r[2].to_radians())
                .map_err(|e| self.err("rpy_deg", e.to_string()))?
        } else if let Some(r) = rpy_rad {
            let r = self.finite("rpy_rad", r)?;
            rotation::from_rpy(r[0], r[1], r[2]).map_err(|e| self.err("rpy_rad", e.to_string()))?
        } else if let Some(q) = quaternion_xyzw {
            rotation::from_quaternion_xyzw(q, DEFAULT_TOLERANCE)
                .map_err(|e| self.err("quaternion_xyzw", e.to_string()))?
        } else {
            UnitQuaternion::identity()
        };
        Ok(Isometry3::from_parts(Translation3::from(Vector3::from(t)), q))
    }

    fn units(&self, units: &str) -> Result<MeshUnits, WorkspaceFileError> {
        match units {
            "m" => Ok(MeshUnits::Metre),
            "mm" => Ok(MeshUnits::Millimetre),
            other => Err(self.err("units", format!("'{other}' is not a mesh unit (expected \"m\" or \"mm\")"))),
        }
    }

    fn mesh(&self, dir: &Path, file: &str, units: MeshUnits) -> Result<Mesh, WorkspaceFileError> {
        Mesh::load(&dir.join(file), units).map_err(|source| WorkspaceFileError::Mesh {
            path: self.path.to_owned(),
            entry: self.entry.clone(),
            source: Box::new(source),
        })
    }

    /// The shape a `shape = ...` entry describes, refusing keys that do not apply.
    fn spec(&self, doc: &ShapeDoc, dir: &Path, allow_mesh: bool) -> Result<ShapeSpec, WorkspaceFileError> {
        let present: [(&'static str, bool); 5] = [
            ("size_m", doc.size_m.is_some()),
            ("radius_m", doc.radius_m.is_some()),
            ("length_m", doc.length_m.is_some()),
            ("file", doc.file.is_some()),
            ("units", doc.units.is_some()),
        ];
        let (wanted, spec): (&[&'static str], _) = match doc.shape.as_str() {
            "box" => (&["size_m"], 0),
            "sphere" => (&["radius_m"], 1),
            "capsule" => (&["radius_m", "length_m"], 2),
            "cylinder" => (&["radius_m", "length_m"], 3),
            "mesh" if allow_mesh => (&["file", "units"], 4),
            "mesh" => return Err(self.err("shape", "the gripper must be convex: box, sphere, capsule or cylinder")),
            other => {
                return Err(self.err(
                    "shape",
                    format!("'{other}' is not a shape (expected box, sphere, capsule, cylinder or mesh)"),
                ));
            }
        };
        for (key, given) in present {
            if given && !wanted.contains(&key) {
                return Err(self
                    .err(key, format!("does not apply to shape \"{}\" (it takes {})", doc.shape, wanted.join(", "))));
            }
            if !given && wanted.contains(&key) {
                return Err(self.err(key, format!("missing: shape \"{}\" takes {}", doc.shape, wanted.join(", "))));
            }
        }
        Ok(match spec {
            0 => {
                let s = self.finite("size_m", doc.size_m.expect("checked"))?;
                if s.iter().any(|x| *x <= 0.0) {
                    return Err(self.err("size_m", format!("{s:?}: every edge length must be > 0")));
                }
                ShapeSpec::Box { size_m: Vector3::from(s) }
            }
            1 => ShapeSpec::Sphere { radius_m: self.positive("radius_m", doc.radius_m.expect("checked"))? },
            2 | 3 => {
                let radius_m = self.positive("radius_m", doc.radius_m.expect("checked"))?;
                let length_m = self.positive("length_m", doc.length_m.expect("checked"))?;
                if spec == 2 {
                    ShapeSpec::Capsule { radius_m, length_m }
                } else {
                    ShapeSpec::Cylinder { radius_m, length_m }
                }
            }
            _ => {
                let units = self.units(doc.units.as_deref().expect("checked"))?;
                ShapeSpec::Mesh(self.mesh(dir, doc.file.as_deref().expect("checked"), units)?)
            }
        })
    }

    fn shape_pose(&self, doc: &ShapeDoc) -> Result<Isometry3<f64>, WorkspaceFileError> {
        self.pose(doc.translation_m, doc.rpy_deg, doc.rpy_rad, doc.quaternion_xyzw)
    }
}

/// `obstacle[2] "table"`, or `obstacle[2]` for an entry without a name.
fn entry_name(table: &str, i: usize, name: Option<&str>) -> String {
    match name {
        Some(n) => format!("{table}[{i}] \"{n}\""),
        None => format!("{table}[{i}]"),
    }
}

/// Reads a workspace file for frame `F` (the arm base by default).
pub fn load<F: Frame>(path: &Path) -> Result<Workspace<F>, WorkspaceFileError> {
    let text = reachline_config::read(path)?;
    parse(&text, path)
}

/// [`load`] for the arm base frame.
pub fn load_base(path: &Path) -> Result<Workspace<Base>, WorkspaceFileError> {
    load(path)
}

/// Reads a workspace file without its `[arm.map]` (which may not exist yet): for building the
/// map ([`Arm::map_plan`](crate::Arm::map_plan) says where it goes and what for).
pub fn load_without_map<F: Frame>(path: &Path) -> Result<Workspace<F>, WorkspaceFileError> {
    let text = reachline_config::read(path)?;
    parse_with(&text, path, false)
}

/// Parses workspace TOML; `path` names the file in errors and mesh files
/// are found relative to its directory.
pub fn parse<F: Frame>(text: &str, path: &Path) -> Result<Workspace<F>, WorkspaceFileError> {
    parse_with(text, path, true)
}

fn parse_with<F: Frame>(text: &str, path: &Path, load_map: bool) -> Result<Workspace<F>, WorkspaceFileError> {
    let doc: Doc = reachline_config::from_toml(text, path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let top = Ctx { path, entry: "top level".into() };
    if doc.frame != F::NAME {
        return Err(
            top.err("frame", format!("'{}' is not the frame this workspace is loaded for ('{}')", doc.frame, F::NAME))
        );
    }
    let min_clearance_m = doc.min_clearance_m.unwrap_or(0.0);
    if !(min_clearance_m.is_finite() && min_clearance_m >= 0.0) {
        return Err(top.err("min_clearance_m", format!("{min_clearance_m} must be a finite number >= 0")));
    }

    let mut parts = Vec::new();
    let no_envelope = EnvelopeDoc { shell: Vec::new(), mesh: Vec::new() };
    let envelope = doc.envelope.as_ref().unwrap_or(&no_envelope);
    for (i, s) in envelope.shell.iter().enumerate() {
        let name = s.name.clone().unwrap_or_else(|| format!("shell[{i}]"));
        let ctx = Ctx { path, entry: entry_name("envelope.shell", i, s.name.as_deref()) };
        let center = ctx.finite("center_m", s.center_m)?;
        let (inner, outer) = (s.inner_radius_m, s.outer_radius_m);
        if !inner.is_finite() || inner < 0.0 {
            return Err(ctx.err("inner_radius_m", format!("{inner} must be a finite number >= 0")));
        }
        if !outer.is_finite() || outer <= inner {
            return Err(ctx.err(
                "outer_radius_m",
                format!("{outer} must be finite and larger than inner_radius_m = {inner} (inside-out shell)"),
            ));
        }
        for (key, z) in [("z_min_m", s.z_min_m), ("z_max_m", s.z_max_m)] {
            if let Some(z) = z
                && !z.is_finite()
            {
                return Err(ctx.err(key, format!("{z} is not finite")));
            }
        }
        if let (Some(lo), Some(hi)) = (s.z_min_m, s.z_max_m)
            && lo >= hi
        {
            return Err(ctx.err("z_max_m", format!("{hi} must be above z_min_m = {lo} (inside-out height band)")));
        }
        let mut cuts = Vec::with_capacity(s.cuts.len());
        for c in &s.cuts {
            let point = Point3::from(ctx.finite("cuts.point_m", c.point_m)?);
            cuts.push(Cut { point, normal: ctx.direction("cuts.normal", c.normal)? });
        }
        let shell = Shell {
            center: Point3::from(center),
            inner_radius_m: inner,
            outer_radius_m: outer,
            cuts,
            z_min_m: s.z_min_m,
            z_max_m: s.z_max_m,
        };
        parts.push(NamedPart { name, part: Part::Shell(shell) });
    }
    for (i, m) in envelope.mesh.iter().enumerate() {
        let name = m.name.clone().unwrap_or_else(|| format!("mesh[{i}]"));
        let ctx = Ctx { path, entry: entry_name("envelope.mesh", i, m.name.as_deref()) };
        let units = ctx.units(&m.units)?;
        let pose = ctx.pose(m.translation_m, m.rpy_deg, m.rpy_rad, m.quaternion_xyzw)?;
        let mesh = ctx.mesh(dir, &m.file, units)?;
        parts.push(NamedPart { name, part: Part::Mesh(Solid::new(&ShapeSpec::Mesh(mesh), &pose)) });
    }
    let mut arm = match &doc.arm {
        None => None,
        Some(a) => Some(crate::arm_file::load(a, path, dir)?),
    };
    let envelope_from_arm = arm.is_some() && parts.is_empty();
    if let Some((arm, _)) = arm.as_ref().filter(|_| envelope_from_arm) {
        let shell = Shell {
            center: arm.X_FB * Point3::origin(),
            inner_radius_m: 0.0,
            outer_radius_m: arm.reach_m,
            cuts: Vec::new(),
            z_min_m: None,
            z_max_m: None,
        };
        parts.push(NamedPart { name: format!("reach of {}", arm.robot_name()), part: Part::Shell(shell) });
    }
    if parts.is_empty() {
        return Err(Ctx { path, entry: "envelope".into() }.err(
            "shell",
            "the envelope needs at least one [[envelope.shell]] or [[envelope.mesh]] (or an [arm], whose reach it then is)",
        ));
    }

    let mut names = HashSet::new();
    let mut named_solids = |list: &[ShapeDoc], table: &str| -> Result<Vec<(String, Solid)>, WorkspaceFileError> {
        let mut out = Vec::with_capacity(list.len());
        for (i, d) in list.iter().enumerate() {
            let ctx = Ctx { path, entry: entry_name(table, i, d.name.as_deref()) };
            let name = match d.name.as_deref().map(str::trim) {
                None | Some("") => {
                    return Err(ctx.err("name", "missing: every obstacle and keep-out zone needs a name"));
                }
                Some(n) => n.to_owned(),
            };
            if !names.insert(name.clone()) {
                return Err(ctx.err("name", format!("'{name}' is used twice (obstacle and zone names must be unique)")));
            }
            let spec = ctx.spec(d, dir, true)?;
            out.push((name, Solid::new(&spec, &ctx.shape_pose(d)?)));
        }
        Ok(out)
    };
    let obstacles =
        named_solids(&doc.obstacle, "obstacle")?.into_iter().map(|(name, solid)| Obstacle { name, solid }).collect();
    let zones =
        named_solids(&doc.keep_out, "keep_out")?.into_iter().map(|(name, solid)| KeepOut { name, solid }).collect();

    let approach = match &doc.approach {
        None => None,
        Some(a) => {
            let ctx = Ctx { path, entry: "approach".into() };
            let rule = ApproachRule {
                direction: ctx.direction("direction", a.direction)?,
                from_surface_normal: a.from_surface_normal.unwrap_or(true),
                standoff_m: ctx.positive("standoff_m", a.standoff_m)?,
            };
            let ctx = Ctx { path, entry: "approach.gripper".into() };
            if a.gripper.name.is_some() {
                return Err(ctx.err("name", "the gripper takes no name"));
            }
            let spec = ctx.spec(&a.gripper, dir, false)?;
            Some(Approach::new(rule, &spec, &ctx.shape_pose(&a.gripper)?))
        }
    };

    if let (Some((arm, urdf_path)), Some(a_doc)) = (arm.as_mut(), &doc.arm) {
        let Some(approach) = &approach else {
            return Err(Ctx { path, entry: "arm".into() }
                .err("approach", "an [arm] needs an [approach]: the direction the tool travels into a target"));
        };
        crate::arm_file::plan_map(arm, a_doc, path, dir, urdf_path, &approach.rule.direction, load_map)?;
    }
    let arm = arm.map(|(a, _)| a);
    Ok(Workspace {
        envelope: Envelope { parts },
        obstacles,
        zones,
        approach,
        min_clearance_m,
        arm,
        envelope_from_arm,
        frame: PhantomData,
    })
}
