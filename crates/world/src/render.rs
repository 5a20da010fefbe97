//! Ray casting a frame: every pixel's ray from the camera's ray table,
//! moved to the world with `X_WC(t) = X_WB(t) * X_BC_true`, intersected
//! analytically with every object and the ground plane.

use nalgebra::{Matrix3, Point3, Vector3};
use reachline_frames::Stamp;
use thiserror::Error;

use crate::noise::{PixelNormals, frame_key, sigma};
use crate::object::{Prepared, Rgb, Shape};
use crate::plate::PreparedPlate;
use crate::world::{Surface, TILE, World};
use reachline_frames::{CameraOptical, Transform, World as WorldFrame};

/// Why a frame could not be rendered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum RenderError {
    /// The RGB buffer is not `width * height * 3` bytes.
    #[error("RGB buffer holds {len} bytes, expected {expected} ({width}x{height}x3)")]
    RgbLength {
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        expected: usize,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The depth buffer is not `width * height` values.
    #[error("depth buffer holds {len} values, expected {expected} ({width}x{height})")]
    DepthLength {
        /// Values given.
        len: usize,
        /// Values needed.
        expected: usize,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// A band of rows does not fit the image, or its buffers disagree.
    #[error(
        "rows {first_row}.. with {len} depth values: not whole rows of a {width}x{height} image, or an RGB buffer of another length"
    )]
    Rows {
        /// The band's first row.
        first_row: u32,
        /// Depth values given.
        len: usize,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
}

/// What a rendered frame contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderStats {
    /// Pixels with a depth (non-zero).
    pub valid_depth: usize,
    /// Pixels whose ray hit an object (not the ground or nothing).
    pub object_pixels: usize,
}

impl World {
    /// Renders the frame at world time `t` into caller-provided buffers:
    /// `rgb` row-major RGB8 (`width * height * 3` bytes), `depth` row-major
    /// `u16` z-depth in the file's units (`width * height` values, 0 = no
    /// return). Nothing is allocated beyond one small per-object table, so
    /// the buffers can be loaned shared memory.
    ///
    /// The depth noise is `N(0, σ_z(z))` with `σ_z = a + b z²`, drawn from a
    /// stream keyed by (seed, `t`, pixel): the same world, seed and time give
    /// identical buffers. A pixel whose true depth is outside the depth range
    /// gets 0; a noisy depth is clamped to the representable `1..=65535`.
    pub fn render(&self, t: Stamp, rgb: &mut [u8], depth: &mut [u16]) -> Result<RenderStats, RenderError> {
        let (width, height) = (self.camera().width(), self.camera().height());
        if rgb.len() != self.rgb_len() {
            return Err(RenderError::RgbLength { len: rgb.len(), expected: self.rgb_len(), width, height });
        }
        if depth.len() != self.depth_len() {
            return Err(RenderError::DepthLength { len: depth.len(), expected: self.depth_len(), width, height });
        }
        self.render_rows(t, 0, rgb, depth)
    }

    /// Renders the band of whole rows starting at `first_row` that `depth` (and `rgb`, three
    /// bytes a pixel) holds: the same pixels, noise included, as [`World::render`] gives those
    /// rows, so a frame can be rendered by several threads, one band each.
    pub fn render_rows(
        &self,
        t: Stamp,
        first_row: u32,
        rgb: &mut [u8],
        depth: &mut [u16],
    ) -> Result<RenderStats, RenderError> {
        let (width, height) = (self.camera().width(), self.camera().height());
        let rows = depth.len() / width as usize;
        if !depth.len().is_multiple_of(width as usize)
            || rgb.len() != depth.len() * 3
            || first_row as usize + rows > height as usize
        {
            return Err(RenderError::Rows { first_row, len: depth.len(), width, height });
        }
        let first = first_row as usize * width as usize;
        let spec = &self.spec;
        let X_WC = self.X_WC(t);
        let r: Matrix3<f64> = *X_WC.rotation().to_rotation_matrix().matrix();
        let origin: Point3<f64> = X_WC.translation().coords().into();
        let prepared: Vec<Prepared> = spec.objects.iter().map(|o| Prepared::new(o, &origin)).collect();
        let plates: Vec<PreparedPlate> = spec.plates.iter().map(|p| PreparedPlate::new(p, &origin)).collect();
        let units = spec.depth_scale.units_per_metre();
        let (z_min, z_max) = (spec.depth_range.min_m(), spec.depth_range.max_m());
        let noisy = spec.depth_noise.a_m > 0.0 || spec.depth_noise.b_per_m > 0.0;
        let mut normals = PixelNormals::new(frame_key(spec.seed, t.nanos()));
        let mut stats = RenderStats { valid_depth: 0, object_pixels: 0 };
        let masks = self.tile_masks(&X_WC);
        let tiles_x = width.div_ceil(TILE) as usize;
        let (mut u, mut v) = (0u32, first_row);
        let planes = &self.planes[first..first + depth.len()];

        for (i, ((plane, px), z_out)) in (first..).zip(planes.iter().zip(rgb.chunks_exact_mut(3)).zip(depth.iter_mut()))
        {
            let mask = masks[(v / TILE) as usize * tiles_x + (u / TILE) as usize];
            let here = (u, v);
            u += 1;
            if u == width {
                (u, v) = (0, v + 1);
            }
            let [x, y] = *plane;
            if x.is_nan() {
                px.copy_from_slice(&spec.background);
                *z_out = 0;
                continue;
            }
            // d = R_WC (x, y, 1): the ray parameter of a hit is its depth.
            let d = r * Vector3::new(x as f64, y as f64, 1.0);
            let Some((surface, z, normal)) = self.first_hit(&origin, &d, &prepared, &plates, mask) else {
                px.copy_from_slice(&spec.background);
                *z_out = 0;
                continue;
            };
            let colour = match surface {
                Surface::Object(k) => {
                    stats.object_pixels += 1;
                    spec.objects[k].rgb
                }
                Surface::Ground => spec.ground.as_ref().expect("hit the ground").colour_at(&(origin + d * z)),
                Surface::Plate(k) => {
                    let grey = self.plate_pixel(&plates[k], &r, here, &origin, &prepared, mask);
                    [grey; 3]
                }
            };
            px.copy_from_slice(&self.shade(colour, &normal));
            *z_out = if z >= z_min && z <= z_max {
                let z = if noisy { z + sigma(&spec.depth_noise, z) * normals.at(i as u64) } else { z };
                stats.valid_depth += 1;
                // Rounds half up for z >= 0 (`as` truncates and saturates): one
                // instruction, where `round()` is a libm call on baseline x86-64.
                ((z * units + 0.5) as u16).max(1)
            } else {
                0
            };
        }
        Ok(stats)
    }

    /// Per tile, the objects whose bounding sphere some ray of the tile may
    /// meet (bit k for object k): a ray within `α` of the tile's axis meets a
    /// sphere of radius R at distance D only if the axis is within
    /// `α + asin(R / D)` of the sphere's centre (triangle inequality on angles).
    fn tile_masks(&self, X_WC: &Transform<WorldFrame, CameraOptical>) -> Vec<u128> {
        let origin: Point3<f64> = X_WC.translation().coords().into();
        let r_WC = X_WC.rotation();
        let spheres: Vec<(Vector3<f64>, f64)> = self
            .spec
            .objects
            .iter()
            .map(|o| {
                let radius = match o.shape {
                    Shape::Sphere { radius_m } => radius_m,
                    Shape::Box { half_m, .. } => half_m.norm(),
                };
                (o.centre_m - origin, radius)
            })
            .collect();
        self.tiles
            .iter()
            .map(|tile| {
                let Some(axis_C) = tile.axis_C else { return 0 };
                let axis = r_WC * axis_C;
                let mut mask = 0u128;
                for (k, (to_centre, radius)) in spheres.iter().enumerate() {
                    let dist = to_centre.norm();
                    let hit = dist <= radius * (1.0 + 1e-9) || {
                        let angle = (axis.dot(to_centre) / dist).clamp(-1.0, 1.0).acos();
                        angle <= tile.half_angle + (radius / dist).asin() + 1e-9
                    };
                    mask |= u128::from(hit) << k;
                }
                mask
            })
            .collect()
    }

    /// A plate pixel's grey: the mean of 16 rays spread over the pixel (an n-rooks pattern:
    /// 16 distinct columns and rows), as a camera's pixel averages the light over its area, so
    /// a printed edge is shaded by how much of the pixel it covers. A ray that misses the
    /// plate takes the grey of what is behind it. Sub-pixel rays step along the neighbouring
    /// pixels' rays (the distortion is smooth over one pixel).
    fn plate_pixel(
        &self,
        plate: &PreparedPlate<'_>,
        r: &Matrix3<f64>,
        (u, v): (u32, u32),
        origin: &Point3<f64>,
        prepared: &[Prepared],
        mask: u128,
    ) -> u8 {
        const N: u32 = 4;
        let width = self.camera().width() as usize;
        let height = self.camera().height() as usize;
        let (ui, vi) = (u as usize, v as usize);
        let plane = |u: usize, v: usize| {
            let [x, y] = self.planes[v * width + u];
            (!x.is_nan()).then_some([f64::from(x), f64::from(y)])
        };
        let Some(c) = plane(ui, vi) else { return plate.back_grey_or_white() };
        // The change of the ray per pixel along u and v, from whichever neighbours exist.
        let diff = |a: Option<[f64; 2]>, b: Option<[f64; 2]>| a.zip(b).map(|(a, b)| [a[0] - b[0], a[1] - b[1]]);
        let du = (ui + 1 < width)
            .then(|| diff(plane(ui + 1, vi), Some(c)))
            .flatten()
            .or_else(|| (ui > 0).then(|| diff(Some(c), plane(ui - 1, vi))).flatten());
        let dv = (vi + 1 < height)
            .then(|| diff(plane(ui, vi + 1), Some(c)))
            .flatten()
            .or_else(|| (vi > 0).then(|| diff(Some(c), plane(ui, vi - 1))).flatten());
        let (Some(du), Some(dv)) = (du, dv) else {
            return plate.grey(&(r * Vector3::new(c[0], c[1], 1.0))).unwrap_or(255);
        };
        let mut sum = 0u32;
        for sy in 0..N {
            for sx in 0..N {
                let a = (f64::from(N * sx + sy) + 0.5) / f64::from(N * N) - 0.5;
                let b = (f64::from(N * sy + sx) + 0.5) / f64::from(N * N) - 0.5;
                let d = r * Vector3::new(c[0] + a * du[0] + b * dv[0], c[1] + a * du[1] + b * dv[1], 1.0);
                let grey = match plate.grey(&d) {
                    Some(g) => g,
                    None => match self.first_hit(origin, &d, prepared, &[], mask) {
                        Some((Surface::Object(k), _, _)) => luma(self.spec.objects[k].rgb),
                        Some((Surface::Ground, z, _)) => {
                            luma(self.spec.ground.as_ref().expect("hit the ground").colour_at(&(origin + d * z)))
                        }
                        _ => luma(self.spec.background),
                    },
                };
                sum += u32::from(grey);
            }
        }
        ((sum + N * N / 2) / (N * N)) as u8
    }

    /// Lambert shading of a colour at a surface with unit normal `n` (world).
    #[inline(always)]
    fn shade(&self, rgb: Rgb, n: &Vector3<f64>) -> Rgb {
        match &self.spec.light {
            None => rgb,
            Some(l) => {
                let f = l.ambient + (1.0 - l.ambient) * n.dot(&l.towards_light_w).max(0.0);
                // f is in [0, 1], so c * f + 0.5 < 256: truncation rounds (see `render`).
                rgb.map(|c| (c as f64 * f + 0.5) as u8)
            }
        }
    }
}

/// Rec. 601 luma of a colour.
fn luma(c: Rgb) -> u8 {
    ((299 * u32::from(c[0]) + 587 * u32::from(c[1]) + 114 * u32::from(c[2]) + 500) / 1000) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tile culling changes nothing: the same frames rendered with every
    /// object tested at every pixel are identical, byte for byte.
    #[test]
    fn culling_is_exact() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        for text in [text.clone(), text.replace("realsense_d435i_ir_left", "tum_fr1_rgb")] {
            let culled = World::parse(&text, &path).unwrap();
            let mut exhaustive = culled.clone();
            for tile in &mut exhaustive.tiles {
                tile.half_angle = std::f64::consts::PI;
            }
            let n = culled.depth_len();
            let (mut rgb_a, mut depth_a, mut rgb_b, mut depth_b) =
                (vec![0; n * 3], vec![0; n], vec![0; n * 3], vec![0; n]);
            let mut culled_some = false;
            for frame in (0..720).step_by(120) {
                let t = culled.frame_time(frame);
                let a = culled.render(t, &mut rgb_a, &mut depth_a).unwrap();
                let b = exhaustive.render(t, &mut rgb_b, &mut depth_b).unwrap();
                assert_eq!(a, b);
                assert!(rgb_a == rgb_b && depth_a == depth_b, "frame {frame}");
                culled_some |= culled.tile_masks(&culled.X_WC(t)).iter().any(|m| *m != (1 << 5) - 1);
            }
            assert!(culled_some);
        }
    }

    /// Bands rendered separately (as ingest's render threads do) are the whole frame's rows.
    #[test]
    fn bands_of_rows_match_the_whole_frame() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml");
        let world = World::load(&path).unwrap();
        let (w, n) = (world.camera().width() as usize, world.depth_len());
        let t = world.frame_time(17);
        let (mut rgb, mut depth) = (vec![0; n * 3], vec![0; n]);
        world.render(t, &mut rgb, &mut depth).unwrap();
        let (mut rgb_b, mut depth_b) = (vec![0; n * 3], vec![0; n]);
        let split = 173;
        let (top_rgb, bottom_rgb) = rgb_b.split_at_mut(split * w * 3);
        let (top_depth, bottom_depth) = depth_b.split_at_mut(split * w);
        world.render_rows(t, 0, top_rgb, top_depth).unwrap();
        world.render_rows(t, split as u32, bottom_rgb, bottom_depth).unwrap();
        assert!(rgb == rgb_b && depth == depth_b);
        let mut short = vec![0; w * 3];
        assert!(matches!(
            world.render_rows(t, 480, &mut short, &mut vec![0; w]),
            Err(RenderError::Rows { first_row: 480, .. })
        ));
        assert!(world.render_rows(t, 0, &mut short, &mut vec![0; w + 1]).is_err());
    }
}
