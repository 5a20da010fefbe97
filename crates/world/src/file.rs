//! World files (TOML). The format is documented in `config/worlds/README.md`;
//! in short:
//!
//! ```toml
//! seed = 7
//! background_rgb = [40, 40, 48]
//!
//! [camera]
//! file = "../cameras/realsense_d435i_ir_left.yaml" # relative to this file; or inline:
//! # resolution = [640, 480], fx = 600.0, fy = 600.0, cx = 319.5, cy = 239.5,
//! # model = "plumb_bob", distortion = [k1, k2, p1, p2, k3]
//! frame_rate_hz = 30.0
//! depth_units_per_m = 1000.0                  # optional, default 1000 (millimetres)
//! depth_range_m = [0.1, 10.0]                 # optional, default [0.1, 10]; outside: 0
//! depth_noise = { a_m = 0.001, b_per_m = 0.002 } # optional, sigma_z = a + b z^2
//!
//! [robot]
//! state_rate_hz = 200.0
//! trajectory = { kind = "circle", centre_m = [0.0, 0.0, 0.0], radius_m = 2.0, period_s = 20.0, heading = "inward" }
//!
//! [mount]                                     # the TRUE X_BC
//! translation_m = [0.2, 0.0, 0.6]
//! link_rpy_deg = [0.0, 15.0, 0.0]             # or rpy_deg / quaternion_xyzw of the optical frame
//! error = { translation_m = [0.01, 0.0, 0.0], rpy_deg = [0.0, 0.0, 1.0] } # optional
//!
//! [ground]
//! rgb = [90, 90, 90]
//!
//! [light]                                     # optional: without it colours are flat
//! direction = [0.3, 0.2, 1.0]
//! ambient = 0.4
//!
//! [[object]]
//! name = "red_ball"
//! shape = "sphere"
//! centre_m = [0.0, 0.0, 0.15]
//! radius_m = 0.15
//! rgb = [220, 30, 30]
//! ```
//!
//! Unknown keys are refused, and every invalid value is an error naming
//! the file, the entry, the key and the value.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, UnitQuaternion, Vector3};
use reachline_camera::covariance::DepthNoise;
use reachline_camera::file::CameraFileError;
use reachline_camera::{Camera, DepthRange, DepthScale, Distortion, Intrinsics, ModelName};
use reachline_frames::rotation::{self, DEFAULT_TOLERANCE};
use reachline_frames::{Body, CameraOptical, Transform};
use serde::Deserialize;
use thiserror::Error;

use reachline_config::ConfigError;

use crate::object::{Ground, Object, Rgb, Shape};
use crate::trajectory::{Heading, Trajectory, Waypoint};
use crate::world::{Light, WorldSpec};

/// Why a world file could not be loaded.
#[derive(Debug, Error)]
pub enum WorldFileError {
    /// Reading, parsing, or a value: the failures every config file shares.
    #[error(transparent)]
    Config(#[from] reachline_config::ConfigError),
    /// The camera file named by `camera.file` was refused.
    #[error("{path}: [camera] key `file`: {source}")]
    Camera {
        /// The world file.
        path: PathBuf,
        /// The camera file's own error (it names the camera file and key).
        source: CameraFileError,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    seed: u64,
    background_rgb: Rgb,
    camera: CameraDoc,
    robot: RobotDoc,
    mount: MountDoc,
    ground: Option<GroundDoc>,
    light: Option<LightDoc>,
    #[serde(default)]
    object: Vec<ObjectDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDoc {
    file: Option<String>,
    model: Option<String>,
    resolution: Option<[u32; 2]>,
    fx: Option<f64>,
    fy: Option<f64>,
    cx: Option<f64>,
    cy: Option<f64>,
    distortion: Option<Vec<f64>>,
    frame_rate_hz: f64,
    depth_units_per_m: Option<f64>,
    depth_range_m: Option<[f64; 2]>,
    depth_noise: Option<NoiseDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseDoc {
    a_m: f64,
    b_per_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotDoc {
    state_rate_hz: f64,
    trajectory: TrajectoryDoc,
}

// Every kind's keys live in one struct (`flatten` and `deny_unknown_fields`
// do not combine in serde); `trajectory` checks which apply to the kind.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectoryDoc {
    kind: String,
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
    waypoints: Option<Vec<WaypointDoc>>,
    centre_m: Option<[f64; 3]>,
    radius_m: Option<f64>,
    period_s: Option<f64>,
    phase_deg: Option<f64>,
    direction: Option<String>,
    heading: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointDoc {
    t_s: f64,
    translation_m: [f64; 3],
    rpy_deg: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MountDoc {
    translation_m: [f64; 3],
    rpy_deg: Option<[f64; 3]>,
    link_rpy_deg: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
    error: Option<ErrorDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ErrorDoc {
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundDoc {
    height_m: Option<f64>,
    rgb: Rgb,
    checker_rgb: Option<Rgb>,
    checker_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDoc {
    direction: [f64; 3],
    ambient: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectDoc {
    name: String,
    shape: String,
    centre_m: [f64; 3],
    rgb: Rgb,
    radius_m: Option<f64>,
    size_m: Option<[f64; 3]>,
    yaw_deg: Option<f64>,
}

/// The most objects a world may hold (the renderer culls them with a 128-bit mask per tile;
/// as many as one frame's detections can answer).
pub const MAX_OBJECTS: usize = 128;

/// The fixed rotation from a REP 103 camera link (x forward, y left, z up)
/// to its optical frame (x right, y down, z forward): roll -90°, yaw -90°.
pub fn r_link_optical() -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(-std::f64::consts::FRAC_PI_2, 0.0, -std::f64::consts::FRAC_PI_2)
}

/// Reads a world file, and the camera file it names.
pub fn load(path: &Path) -> Result<WorldSpec, WorldFileError> {
    let text = reachline_config::read(path)?;
    parse(&text, path)
}

type KeyError = (&'static str, String);

/// Parses world TOML. `path` names the file in errors, and a relative
/// `camera.file` is resolved against its directory.
pub fn parse(text: &str, path: &Path) -> Result<WorldSpec, WorldFileError> {
    let doc: Doc = reachline_config::from_toml(text, path)?;
    let err = |entry: &str| {
        let path = path.to_owned();
        let entry = entry.to_owned();
        move |(key, message): KeyError| -> WorldFileError { ConfigError::value(&path, entry, key, message).into() }
    };

    let (camera, frame_rate_hz, depth_scale, depth_range, depth_noise) = camera(&doc.camera, path)?;
    let state_rate_hz = doc.robot.state_rate_hz;
    positive("state_rate_hz", state_rate_hz).map_err(err("[robot]"))?;
    if state_rate_hz < frame_rate_hz {
        return Err(err("[robot]")((
            "state_rate_hz",
            format!(
                "{state_rate_hz} Hz is below the camera's {frame_rate_hz} Hz; the robot state must be sampled at least as often as frames"
            ),
        )));
    }
    let trajectory = trajectory(&doc.robot.trajectory).map_err(err("[robot.trajectory]"))?;
    let (x_bc_true, x_bc_configured) = mount(&doc.mount).map_err(err("[mount]"))?;
    let ground = doc.ground.as_ref().map(ground).transpose().map_err(err("[ground]"))?;
    let light = doc.light.as_ref().map(light).transpose().map_err(err("[light]"))?;
    if doc.object.len() > MAX_OBJECTS {
        return Err(err("top level")((
            "object",
            format!("{} objects; at most {MAX_OBJECTS} are supported", doc.object.len()),
        )));
    }
    let mut objects = Vec::with_capacity(doc.object.len());
    for (i, o) in doc.object.iter().enumerate() {
        let entry = format!("object[{i}] ({})", o.name);
        if objects.iter().any(|p: &Object| p.name == o.name) {
            return Err(err(&entry)((
                "name",
                format!("'{}' is used by an earlier object; names must be unique", o.name),
            )));
        }
        objects.push(object(o).map_err(err(&entry))?);
    }
    Ok(WorldSpec {
        seed: doc.seed,
        background: doc.background_rgb,
        camera,
        frame_rate_hz,
        depth_scale,
        depth_range,
        depth_noise,
        state_rate_hz,
        trajectory,
        x_bc_true,
        x_bc_configured,
        ground,
        light,
        objects,
        plates: vec![],
    })
}

fn finite3(key: &'static str, v: [f64; 3]) -> Result<Vector3<f64>, KeyError> {
    if v.iter().all(|x| x.is_finite()) { Ok(Vector3::from(v)) } else { Err((key, format!("{v:?} must be finite"))) }
}

fn positive(key: &'static str, v: f64) -> Result<f64, KeyError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err((key, format!("{v} must be a positive finite number"))) }
}

fn rpy(key: &'static str, deg: [f64; 3]) -> Result<UnitQuaternion<f64>, KeyError> {
    let r = finite3(key, deg)?;
    rotation::from_rpy(r.x.to_radians(), r.y.to_radians(), r.z.to_radians()).map_err(|e| (key, e.to_string()))
}

/// Refuses keys that were given but do not belong to `what`.
fn unused(what: &str, keys: &[(&'static str, bool)]) -> Result<(), KeyError> {
    match keys.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err((key, format!("does not apply to {what}"))),
        None => Ok(()),
    }
}

type CameraParts = (Camera, f64, DepthScale, DepthRange, DepthNoise);

fn camera(c: &CameraDoc, path: &Path) -> Result<CameraParts, WorldFileError> {
    let err =
        |(key, message): KeyError| -> WorldFileError { ConfigError::value(path, "[camera]", key, message).into() };
    let model = c.model.as_deref().map(|m| m.parse::<ModelName>()).transpose().map_err(|e| err(("model", e)))?;
    let camera = match &c.file {
        Some(file) => {
            let inline = [
                ("resolution", c.resolution.is_some()),
                ("fx", c.fx.is_some()),
                ("fy", c.fy.is_some()),
                ("cx", c.cx.is_some()),
                ("cy", c.cy.is_some()),
                ("distortion", c.distortion.is_some()),
            ];
            unused("a camera read from `file` (give either `file` or the inline keys)", &inline).map_err(err)?;
            let camera_path = path.parent().unwrap_or(Path::new("")).join(file);
            reachline_camera::file::load(&camera_path, model)
                .map_err(|source| WorldFileError::Camera { path: path.to_owned(), source })?
                .camera
        }
        None => {
            let need = |key: &'static str, v: Option<f64>| {
                v.ok_or_else(|| err((key, "missing: give `file` or resolution, fx, fy, cx, cy".into())))
            };
            let [width, height] = c
                .resolution
                .ok_or_else(|| err(("resolution", "missing: give `file` or `resolution = [w, h]`".into())))?;
            let k = Intrinsics::new(need("fx", c.fx)?, need("fy", c.fy)?, need("cx", c.cx)?, need("cy", c.cy)?);
            let coefficients = c.distortion.clone().unwrap_or_default();
            let model = model.unwrap_or(if coefficients.is_empty() { ModelName::None } else { ModelName::PlumbBob });
            let distortion: Distortion = model.with_coefficients(&coefficients).ok_or_else(|| {
                err((
                    "distortion",
                    format!(
                        "{} coefficients given, model {model} takes {}",
                        coefficients.len(),
                        model.coefficient_count()
                    ),
                ))
            })?;
            Camera::new(width, height, k, distortion).map_err(|e| {
                let key = match &e {
                    reachline_camera::CameraError::ImageSize { .. } => "resolution",
                    reachline_camera::CameraError::FocalLength { name, .. }
                    | reachline_camera::CameraError::PrincipalPoint { name, .. } => match *name {
                        "fx" => "fx",
                        "fy" => "fy",
                        "cx" => "cx",
                        _ => "cy",
                    },
                    reachline_camera::CameraError::Coefficient { .. } => "distortion",
                };
                err((key, e.to_string()))
            })?
        }
    };
    let frame_rate_hz = positive("frame_rate_hz", c.frame_rate_hz).map_err(err)?;
    let units = c.depth_units_per_m.unwrap_or(1000.0);
    let depth_scale = DepthScale::new(units).map_err(|e| err(("depth_units_per_m", format!("{units}: {e}"))))?;
    let [lo, hi] = c.depth_range_m.unwrap_or([0.1, 10.0]);
    let depth_range = DepthRange::new(lo, hi).map_err(|e| err(("depth_range_m", e.to_string())))?;
    if hi * units > 65535.0 {
        return Err(err((
            "depth_range_m",
            format!("{hi} m at {units} units per metre exceeds the u16 maximum 65535; lower the range or the units"),
        )));
    }
    let depth_noise = match &c.depth_noise {
        None => DepthNoise { a_m: 0.0, b_per_m: 0.0 },
        Some(n) => {
            for (key, v) in [("depth_noise.a_m", n.a_m), ("depth_noise.b_per_m", n.b_per_m)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(err((key, format!("{v} must be finite and >= 0"))));
                }
            }
            DepthNoise { a_m: n.a_m, b_per_m: n.b_per_m }
        }
    };
    Ok((camera, frame_rate_hz, depth_scale, depth_range, depth_noise))
}

fn trajectory(t: &TrajectoryDoc) -> Result<Trajectory, KeyError> {
    let fixed_keys = [("translation_m", t.translation_m.is_some()), ("rpy_deg", t.rpy_deg.is_some())];
    let waypoint_keys = [("waypoints", t.waypoints.is_some())];
    let circle_keys = [
        ("centre_m", t.centre_m.is_some()),
        ("radius_m", t.radius_m.is_some()),
        ("period_s", t.period_s.is_some()),
        ("phase_deg", t.phase_deg.is_some()),
        ("direction", t.direction.is_some()),
        ("heading", t.heading.is_some()),
    ];
    match t.kind.as_str() {
        "fixed" => {
            unused("kind = \"fixed\"", &waypoint_keys)?;
            unused("kind = \"fixed\"", &circle_keys)?;
            let p = finite3("translation_m", t.translation_m.ok_or(("translation_m", "missing".to_owned()))?)?;
            let q = rpy("rpy_deg", t.rpy_deg.unwrap_or([0.0; 3]))?;
            Ok(Trajectory::Fixed(Transform::from_parts(p, q)))
        }
        "waypoints" => {
            unused("kind = \"waypoints\"", &fixed_keys)?;
            unused("kind = \"waypoints\"", &circle_keys)?;
            let docs = t.waypoints.as_ref().ok_or(("waypoints", "missing".to_owned()))?;
            if docs.is_empty() {
                return Err(("waypoints", "needs at least one waypoint".into()));
            }
            let mut out: Vec<Waypoint> = Vec::with_capacity(docs.len());
            for (i, w) in docs.iter().enumerate() {
                let at = |m: String| ("waypoints", format!("waypoints[{i}]: {m}"));
                if !w.t_s.is_finite() {
                    return Err(at(format!("t_s = {} must be finite", w.t_s)));
                }
                if let Some(prev) = out.last()
                    && w.t_s <= prev.t_s
                {
                    return Err(at(format!("t_s = {} must be later than the previous waypoint's {}", w.t_s, prev.t_s)));
                }
                let translation_m =
                    finite3("waypoints", w.translation_m).map_err(|(_, m)| at(format!("translation_m {m}")))?;
                let rotation =
                    rpy("waypoints", w.rpy_deg.unwrap_or([0.0; 3])).map_err(|(_, m)| at(format!("rpy_deg {m}")))?;
                out.push(Waypoint { t_s: w.t_s, translation_m, rotation });
            }
            Ok(Trajectory::Waypoints(out))
        }
        "circle" => {
            unused("kind = \"circle\"", &fixed_keys)?;
            unused("kind = \"circle\"", &waypoint_keys)?;
            let centre_m = finite3("centre_m", t.centre_m.ok_or(("centre_m", "missing".to_owned()))?)?;
            let radius_m = positive("radius_m", t.radius_m.ok_or(("radius_m", "missing".to_owned()))?)?;
            let period_s = positive("period_s", t.period_s.ok_or(("period_s", "missing".to_owned()))?)?;
            let phase_deg = t.phase_deg.unwrap_or(0.0);
            if !phase_deg.is_finite() {
                return Err(("phase_deg", format!("{phase_deg} must be finite")));
            }
            let clockwise = match t.direction.as_deref().unwrap_or("ccw") {
                "ccw" => false,
                "cw" => true,
                other => return Err(("direction", format!("'{other}': accepted are \"ccw\" and \"cw\""))),
            };
            let heading = match t.heading.as_deref().unwrap_or("tangent") {
                "tangent" => Heading::Tangent,
                "inward" => Heading::Inward,
                "outward" => Heading::Outward,
                other => {
                    return Err(("heading", format!("'{other}': accepted are \"tangent\", \"inward\", \"outward\"")));
                }
            };
            Ok(Trajectory::Circle {
                centre_m,
                radius_m,
                period_s,
                phase_rad: phase_deg.to_radians(),
                clockwise,
                heading,
            })
        }
        other => Err(("kind", format!("'{other}': accepted are \"fixed\", \"waypoints\", \"circle\""))),
    }
}

type Mount = (Transform<Body, CameraOptical>, Transform<Body, CameraOptical>);

fn mount(m: &MountDoc) -> Result<Mount, KeyError> {
    let t = finite3("translation_m", m.translation_m)?;
    let r = match (m.rpy_deg, m.link_rpy_deg, m.quaternion_xyzw) {
        (Some(r), None, None) => rpy("rpy_deg", r)?,
        (None, Some(r), None) => rpy("link_rpy_deg", r)? * r_link_optical(),
        (None, None, Some(q)) => {
            rotation::from_quaternion_xyzw(q, DEFAULT_TOLERANCE).map_err(|e| ("quaternion_xyzw", e.to_string()))?
        }
        _ => return Err(("rotation", "give exactly one of rpy_deg, link_rpy_deg, quaternion_xyzw".into())),
    };
    let x_true = Transform::from_parts(t, r);
    let x_configured = match &m.error {
        None => x_true,
        Some(e) => {
            let dt = finite3("error.translation_m", e.translation_m.unwrap_or([0.0; 3]))?;
            let dr = rpy("error.rpy_deg", e.rpy_deg.unwrap_or([0.0; 3]))?;
            // Both in body axes: the configured camera sits dt further along
            // the body's axes and is turned by dr about the body's axes.
            Transform::from_parts(t + dt, dr * r)
        }
    };
    Ok((x_true, x_configured))
}

fn ground(g: &GroundDoc) -> Result<Ground, KeyError> {
    let height_m = g.height_m.unwrap_or(0.0);
    if !height_m.is_finite() {
        return Err(("height_m", format!("{height_m} must be finite")));
    }
    let checker = match (g.checker_rgb, g.checker_m) {
        (None, None) => None,
        (Some(c), Some(s)) => Some((c, positive("checker_m", s)?)),
        (Some(_), None) => return Err(("checker_m", "missing: checker_rgb needs checker_m (square size)".into())),
        (None, Some(_)) => return Err(("checker_rgb", "missing: checker_m needs checker_rgb (second colour)".into())),
    };
    Ok(Ground { height_m, rgb: g.rgb, checker })
}

fn light(l: &LightDoc) -> Result<Light, KeyError> {
    let d = finite3("direction", l.direction)?;
    if d.norm() < 1e-9 {
        return Err(("direction", format!("{:?} has no direction", l.direction)));
    }
    if !(l.ambient.is_finite() && (0.0..=1.0).contains(&l.ambient)) {
        return Err(("ambient", format!("{} must be in [0, 1]", l.ambient)));
    }
    Ok(Light { towards_light_w: d.normalize(), ambient: l.ambient })
}

fn object(o: &ObjectDoc) -> Result<Object, KeyError> {
    if o.name.is_empty() {
        return Err(("name", "must not be empty".into()));
    }
    let centre_m = Point3::from(finite3("centre_m", o.centre_m)?);
    let shape = match o.shape.as_str() {
        "sphere" => {
            unused("shape = \"sphere\"", &[("size_m", o.size_m.is_some()), ("yaw_deg", o.yaw_deg.is_some())])?;
            Shape::Sphere { radius_m: positive("radius_m", o.radius_m.ok_or(("radius_m", "missing".to_owned()))?)? }
        }
        "box" => {
            unused("shape = \"box\"", &[("radius_m", o.radius_m.is_some())])?;
            let size = o.size_m.ok_or(("size_m", "missing: give [x, y, z] edge lengths".to_owned()))?;
            for s in size {
                positive("size_m", s)?;
            }
            let yaw_deg = o.yaw_deg.unwrap_or(0.0);
            if !yaw_deg.is_finite() {
                return Err(("yaw_deg", format!("{yaw_deg} must be finite")));
            }
            Shape::Box { half_m: Vector3::from(size) * 0.5, yaw_rad: yaw_deg.to_radians() }
        }
        other => return Err(("shape", format!("'{other}': accepted are \"sphere\" and \"box\""))),
    };
    Ok(Object { name: o.name.clone(), rgb: o.rgb, centre_m, shape })
}
