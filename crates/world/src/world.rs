//! [`World`]: a loaded world file with the camera's per-pixel rays, and
//! the poses it implies at any time.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use reachline_camera::covariance::DepthNoise;
use reachline_camera::{Camera, DepthRange, DepthScale, Pixel, RayTable};
use reachline_frames::{Body, CameraOptical, Point, Stamp, Transform, World as WorldFrame};

use crate::file::{self, WorldFileError};
use crate::object::{Ground, Object, Prepared, Rgb};
use crate::plate::{Plate, PreparedPlate};
use crate::trajectory::Trajectory;

/// A directional light for Lambert shading: `rgb * (ambient + (1 - ambient) max(0, n·l))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Unit vector from the scene towards the light, in the world.
    pub towards_light_w: Vector3<f64>,
    /// The share of the colour lit regardless of orientation, in [0, 1].
    pub ambient: f64,
}

/// Everything a world file says, validated.
#[derive(Debug, Clone)]
pub struct WorldSpec {
    /// Seed of the depth noise.
    pub seed: u64,
    /// Colour of pixels whose ray hits nothing.
    pub background: Rgb,
    /// The camera (intrinsics, distortion, resolution).
    pub camera: Camera,
    /// Camera frame rate, Hz.
    pub frame_rate_hz: f64,
    /// Raw depth units per metre of the `u16` depth image.
    pub depth_scale: DepthScale,
    /// Depths rendered; a true depth outside it renders as 0 (no return).
    pub depth_range: DepthRange,
    /// `σ_z = a + b z²`.
    pub depth_noise: DepthNoise,
    /// Rate of the robot state samples `X_WB`, Hz (at least the frame rate).
    pub state_rate_hz: f64,
    /// The body's path.
    pub trajectory: Trajectory,
    /// The camera's true mounting, `X_BC` (what the renderer uses).
    pub x_bc_true: Transform<Body, CameraOptical>,
    /// The mounting the pipeline is told (the true one plus the file's `error`).
    pub x_bc_configured: Transform<Body, CameraOptical>,
    /// The ground plane, if any.
    pub ground: Option<Ground>,
    /// The light, if any; without one colours are flat.
    pub light: Option<Light>,
    /// The objects, in file order (their index is their id in the ground truth).
    pub objects: Vec<Object>,
    /// Flat printed plates (a calibration target), added with [`World::with_plate`].
    pub plates: Vec<Plate>,
}

/// One robot state sample.
#[derive(Debug, Clone, Copy)]
pub struct StateSample {
    /// Sample index k: the sample is at `k / state_rate_hz`.
    pub index: u64,
    /// World time of the sample.
    pub t: Stamp,
    /// The body's pose in the world.
    pub X_WB: Transform<WorldFrame, Body>,
}

/// What a single ray hit first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The object with this index in [`WorldSpec::objects`].
    Object(usize),
    /// The ground plane.
    Ground,
    /// The plate with this index in [`WorldSpec::plates`].
    Plate(usize),
}

/// A ray's first hit.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceHit {
    /// What was hit.
    pub surface: Surface,
    /// Depth: z of the hit in the optical frame, metres.
    pub depth_m: f64,
    /// The hit point in the world.
    pub p_W: Point<WorldFrame>,
    /// The hit point in the optical frame.
    pub p_C: Point<CameraOptical>,
    /// The unit surface normal at the hit, in the world, facing the camera.
    pub normal_W: Vector3<f64>,
}

/// A synthetic world ready to render: the spec and each pixel's ray.
#[derive(Debug, Clone)]
pub struct World {
    pub(crate) spec: WorldSpec,
    /// Per pixel (row-major) plane coordinates `(x/z, y/z)` from the camera's
    /// [`RayTable`]; NaN where a pixel has no ray in front of the camera.
    pub(crate) planes: Vec<[f32; 2]>,
    /// Per [`TILE`]x[`TILE`] pixel tile (row-major), the cone that holds all its rays.
    pub(crate) tiles: Vec<TileCone>,
}

/// Side of the square pixel tiles objects are culled by, pixels.
pub(crate) const TILE: u32 = 16;

/// A cone about `axis_C` (unit, optical frame) with half-angle `half_angle`
/// holding every ray of a tile; `None` axis when no pixel of it has a ray.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TileCone {
    pub axis_C: Option<Vector3<f64>>,
    pub half_angle: f64,
}

fn tile_cones(planes: &[[f32; 2]], width: u32, height: u32) -> Vec<TileCone> {
    let (tx, ty) = (width.div_ceil(TILE), height.div_ceil(TILE));
    let ray = |u: u32, v: u32| {
        let [x, y] = planes[v as usize * width as usize + u as usize];
        (!x.is_nan()).then(|| Vector3::new(x as f64, y as f64, 1.0).normalize())
    };
    let mut cones = Vec::with_capacity((tx * ty) as usize);
    for j in 0..ty {
        for i in 0..tx {
            let pixels = || {
                (j * TILE..((j + 1) * TILE).min(height))
                    .flat_map(move |v| (i * TILE..((i + 1) * TILE).min(width)).map(move |u| (u, v)))
            };
            let sum: Vector3<f64> = pixels().filter_map(|(u, v)| ray(u, v)).sum();
            let axis_C = (sum.norm() > 0.0).then(|| sum.normalize());
            let half_angle = axis_C.map_or(0.0, |a| {
                pixels().filter_map(|(u, v)| ray(u, v)).map(|r| a.dot(&r).clamp(-1.0, 1.0).acos()).fold(0.0, f64::max)
            });
            cones.push(TileCone { axis_C, half_angle });
        }
    }
    cones
}

impl World {
    /// A world from a validated spec; computes the camera's ray table once.
    pub fn new(spec: WorldSpec) -> Self {
        let planes: Vec<[f32; 2]> = RayTable::new(&spec.camera).planes().collect();
        let tiles = tile_cones(&planes, spec.camera.width(), spec.camera.height());
        Self { spec, planes, tiles }
    }

    /// Loads a world file (and the camera file it names).
    pub fn load(path: &Path) -> Result<Self, WorldFileError> {
        file::load(path).map(Self::new)
    }

    /// Parses world TOML; `path` names it in errors and anchors a relative camera file.
    pub fn parse(text: &str, path: &Path) -> Result<Self, WorldFileError> {
        file::parse(text, path).map(Self::new)
    }

    /// The same world with `plate` in it too; a name already taken by an object or a plate is
    /// refused.
    pub fn with_plate(mut self, plate: Plate) -> Result<Self, String> {
        let taken = self.spec.objects.iter().any(|o| o.name == plate.name)
            || self.spec.plates.iter().any(|p| p.name == plate.name);
        if taken {
            return Err(format!("the world already has something named '{}'", plate.name));
        }
        self.spec.plates.push(plate);
        Ok(self)
    }

    /// The same world with another noise seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.spec.seed = seed;
        self
    }

    /// The validated spec.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.spec.camera
    }

    /// Bytes of an RGB8 frame: `width * height * 3`.
    pub fn rgb_len(&self) -> usize {
        self.planes.len() * 3
    }

    /// Values of a `u16` depth frame: `width * height`.
    pub fn depth_len(&self) -> usize {
        self.planes.len()
    }

    /// World time of frame `n`: `n / frame_rate_hz`, to the nanosecond.
    pub fn frame_time(&self, n: u64) -> Stamp {
        Stamp::from_nanos((n as f64 * 1e9 / self.spec.frame_rate_hz).round() as i64)
    }

    /// World time of state sample `k`: `k / state_rate_hz`, to the nanosecond.
    pub fn state_time(&self, k: u64) -> Stamp {
        Stamp::from_nanos((k as f64 * 1e9 / self.spec.state_rate_hz).round() as i64)
    }

    /// The robot state samples with world times in `[from, to]` (both inclusive).
    pub fn state_samples(&self, from: Stamp, to: Stamp) -> impl Iterator<Item = StateSample> + '_ {
        let rate = self.spec.state_rate_hz;
        // One index either side of the estimate; the filter settles the ends exactly.
        let first = ((from.secs_f64() * rate).ceil() - 1.0).max(0.0) as u64;
        let last = (to.secs_f64() * rate).floor() + 1.0;
        let end = if last < 0.0 { 0 } else { last as u64 + 1 };
        (first..end).filter_map(move |k| {
            let t = self.state_time(k);
            (t >= from && t <= to).then(|| StateSample { index: k, t, X_WB: self.X_WB(t) })
        })
    }

    /// `X_WB(t)`: the body's pose at world time `t`.
    #[allow(non_snake_case)]
    pub fn X_WB(&self, t: Stamp) -> Transform<WorldFrame, Body> {
        self.spec.trajectory.pose(t.secs_f64())
    }

    /// The true camera mounting `X_BC`.
    #[allow(non_snake_case)]
    pub fn X_BC_true(&self) -> Transform<Body, CameraOptical> {
        self.spec.x_bc_true
    }

    /// The mounting the pipeline is configured with (true plus the file's error).
    #[allow(non_snake_case)]
    pub fn X_BC_configured(&self) -> Transform<Body, CameraOptical> {
        self.spec.x_bc_configured
    }

    /// The true camera pose `X_WC(t) = X_WB(t) * X_BC_true`.
    #[allow(non_snake_case)]
    pub fn X_WC(&self, t: Stamp) -> Transform<WorldFrame, CameraOptical> {
        self.X_WB(t) * self.spec.x_bc_true
    }

    /// The first surface the ray through `px` meets at time `t`, from the
    /// camera model in `f64` (no ray table, no noise): the exact answer the
    /// rendered pixel approximates. `None` when the pixel has no ray in
    /// front of the camera or the ray hits nothing.
    pub fn cast(&self, t: Stamp, px: Pixel) -> Option<SurfaceHit> {
        let ray = self.camera().unproject_ray::<CameraOptical>(px).ok()?.coords();
        if ray.z <= 1e-12 {
            return None;
        }
        let X_WC = self.X_WC(t);
        let d_c = ray / ray.z;
        let origin: Point3<f64> = X_WC.translation().coords().into();
        let d = X_WC.rotation() * d_c;
        let prepared: Vec<Prepared> = self.spec.objects.iter().map(|o| Prepared::new(o, &origin)).collect();
        let plates: Vec<PreparedPlate> = self.spec.plates.iter().map(|p| PreparedPlate::new(p, &origin)).collect();
        let (surface, depth_m, normal) = self.first_hit(&origin, &d, &prepared, &plates, u128::MAX)?;
        let p_W = Point::from_nalgebra(origin + d * depth_m);
        let p_C = Point::from_nalgebra((d_c * depth_m).into());
        Some(SurfaceHit { surface, depth_m, p_W, p_C, normal_W: normal })
    }

    /// The nearest hit along `origin + t d` among the objects whose bit is set
    /// in `mask` (and the ground), with its normal facing the camera.
    pub(crate) fn first_hit(
        &self,
        origin: &Point3<f64>,
        d: &Vector3<f64>,
        prepared: &[Prepared],
        plates: &[PreparedPlate<'_>],
        mask: u128,
    ) -> Option<(Surface, f64, Vector3<f64>)> {
        let mut best: Option<(Surface, f64)> = None;
        let mut bits = mask;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let Some(p) = prepared.get(i) else { break };
            if let Some(t) = p.t(d)
                && best.is_none_or(|(_, b)| t < b)
            {
                best = Some((Surface::Object(i), t));
            }
        }
        if let Some(g) = &self.spec.ground
            && let Some(t) = g.t(origin, d)
            && best.is_none_or(|(_, b)| t < b)
        {
            best = Some((Surface::Ground, t));
        }
        for (k, p) in plates.iter().enumerate() {
            if let Some(t) = p.t(d)
                && best.is_none_or(|(_, b)| t < b)
            {
                best = Some((Surface::Plate(k), t));
            }
        }
        let (surface, t) = best?;
        let mut normal = match surface {
            Surface::Object(i) => prepared[i].normal(d, t),
            Surface::Ground => self.spec.ground.as_ref().expect("hit the ground").normal(origin),
            Surface::Plate(k) => plates[k].normal(),
        };
        if normal.dot(d) > 0.0 {
            normal = -normal; // seen from inside (a camera within a sphere)
        }
        Some((surface, t, normal))
    }
}
