//! Whole-image back-projection with rays computed once per camera.
//!
//! Undistortion costs a Newton solve per pixel, but the answer depends only
//! on the pixel, not the depth. A [`RayTable`] holds each pixel's plane
//! coordinates `(x/z, y/z)` so turning a depth image into a point cloud is
//! three multiplies per pixel. Values are `f32`: at 10 m that is still
//! sub-micrometre resolution, and it halves the memory traffic.

use crate::depth::{DepthError, DepthRange, DepthScale};
use crate::{Camera, Pixel};
use reachline_frames::CameraOptical;

/// Per-pixel plane coordinates of a camera; NaN where a pixel has no valid
/// ray in front of the camera (no convergence, outside the field of view, or
/// beyond 90° on a fisheye).
#[derive(Debug, Clone)]
pub struct RayTable {
    width: u32,
    height: u32,
    x: Vec<f32>,
    y: Vec<f32>,
}

impl RayTable {
    /// Computes every pixel's ray (a one-off cost of one undistortion per pixel).
    pub fn new(camera: &Camera) -> Self {
        let (w, h) = (camera.width(), camera.height());
        let n = w as usize * h as usize;
        let (mut x, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for v in 0..h {
            for u in 0..w {
                let ray = camera.unproject_ray::<CameraOptical>(Pixel::new(u as f64, v as f64)).ok();
                match ray.map(|r| r.coords()).filter(|r| r.z > 1e-12) {
                    Some(r) => {
                        x.push((r.x / r.z) as f32);
                        y.push((r.y / r.z) as f32);
                    }
                    None => {
                        x.push(f32::NAN);
                        y.push(f32::NAN);
                    }
                }
            }
        }
        Self { width: w, height: h, x, y }
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Every pixel's plane coordinates `[x/z, y/z]`, row-major; NaN where the
    /// pixel has no ray in front of the camera. For renderers and custom loops.
    pub fn planes(&self) -> impl ExactSizeIterator<Item = [f32; 2]> + '_ {
        self.x.iter().zip(&self.y).map(|(&x, &y)| [x, y])
    }

    /// Number of pixels with a valid ray.
    pub fn valid_rays(&self) -> usize {
        self.x.iter().filter(|v| !v.is_nan()).count()
    }

    /// Back-projects a `u16` depth image into an organised point cloud
    /// (`out[i]` belongs to pixel i, row-major). Invalid depth (0 or outside
    /// `range`) and pixels without a ray give NaN points; returns the count of
    /// valid points.
    pub fn backproject_u16(
        &self,
        depth: &[u16],
        scale: DepthScale,
        range: &DepthRange,
        out: &mut [[f32; 3]],
    ) -> Result<usize, DepthError> {
        let inv = (1.0 / scale.units_per_metre()) as f32;
        // Bounds in raw units: an integer test is exact and cheaper than float compares.
        let lo = (range.min_m() * scale.units_per_metre()).ceil().clamp(1.0, 65536.0) as u32;
        let hi = (range.max_m() * scale.units_per_metre()).floor().min(65535.0) as u32;
        self.fill(depth, out, |d| if (d as u32) >= lo && (d as u32) <= hi { d as f32 * inv } else { f32::NAN })
    }

    /// Back-projects an `f32` metres depth image (NaN or 0 for no return).
    pub fn backproject_f32(
        &self,
        depth: &[f32],
        range: &DepthRange,
        out: &mut [[f32; 3]],
    ) -> Result<usize, DepthError> {
        let (lo, hi) = (range.min_m() as f32, range.max_m().min(f32::MAX as f64) as f32);
        // `d > 0.0` is false for NaN.
        self.fill(depth, out, |d| if d > 0.0 && d >= lo && d <= hi { d } else { f32::NAN })
    }

    /// The shared loop: `z_of` maps a raw depth to metres, or NaN when invalid.
    #[inline(always)]
    fn fill<D: Copy>(&self, depth: &[D], out: &mut [[f32; 3]], z_of: impl Fn(D) -> f32) -> Result<usize, DepthError> {
        let (width, height) = (self.width, self.height);
        for len in [depth.len(), out.len()] {
            if len != self.x.len() {
                return Err(DepthError::BufferSize { len, width, height });
            }
        }
        // Eight pixels at a time into one flat run of 24 floats, with the invalid depths selected
        // to NaN without a branch, so the compiler keeps the lanes in SIMD registers (the plain
        // per-pixel loop stayed scalar: 2.7x a memcpy of the cloud, against 2.2x with 4 lanes).
        const LANES: usize = 8;
        let mut valid = 0usize;
        let flat = out.as_flattened_mut();
        let (mut p, mut d) = (flat.chunks_exact_mut(3 * LANES), depth.chunks_exact(LANES));
        let (mut x, mut y) = (self.x.chunks_exact(LANES), self.y.chunks_exact(LANES));
        for (((p, d), x), y) in (&mut p).zip(&mut d).zip(&mut x).zip(&mut y) {
            let mut z = [0f32; LANES];
            let mut run = [0f32; 3 * LANES];
            for i in 0..LANES {
                z[i] = z_of(d[i]);
            }
            for i in 0..LANES {
                run[3 * i] = x[i] * z[i];
                run[3 * i + 1] = y[i] * z[i];
                run[3 * i + 2] = z[i];
            }
            p.copy_from_slice(&run);
            for i in 0..LANES {
                valid += !(x[i] * z[i]).is_nan() as usize;
            }
        }
        let rest = p.into_remainder().chunks_exact_mut(3).zip(d.remainder()).zip(x.remainder()).zip(y.remainder());
        for (((p, &d), &x), &y) in rest {
            let z = z_of(d);
            p.copy_from_slice(&[x * z, y * z, z]);
            valid += !(x * z).is_nan() as usize;
        }
        Ok(valid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Distortion, Intrinsics};

    #[test]
    fn table_matches_per_pixel_unprojection() {
        // 64x48 is whole blocks of 16; 13x7 (91 pixels) ends with a partial one.
        for (w, h) in [(64, 48), (13, 7)] {
            matches_at(w, h);
        }
    }

    fn matches_at(w: u32, h: u32) {
        let cam = Camera::new(
            w,
            h,
            Intrinsics::new(51.7, 51.6, 31.8, 25.5),
            Distortion::PlumbBob([0.262383, -0.953104, -0.005358, 0.002628, 1.163314]),
        )
        .unwrap();
        let table = RayTable::new(&cam);
        let depth: Vec<u16> = (0..w * h).map(|i| if i % 7 == 0 { 0 } else { 5000 + i as u16 }).collect();
        let mut cloud = vec![[0.0f32; 3]; depth.len()];
        let valid = table.backproject_u16(&depth, DepthScale::TUM, &DepthRange::ANY, &mut cloud).unwrap();
        assert_eq!(valid, depth.iter().filter(|d| **d != 0).count());
        for (i, (&d, p)) in depth.iter().zip(&cloud).enumerate() {
            let (u, v) = ((i % w as usize) as f64, (i / w as usize) as f64);
            if d == 0 {
                assert!(p[2].is_nan());
                continue;
            }
            let exact = cam.unproject_depth::<CameraOptical>(Pixel::new(u, v), d as f64 / 5000.0).unwrap().coords();
            for k in 0..3 {
                assert!((p[k] as f64 - exact[k]).abs() < 1e-6 * exact[2], "pixel {u},{v}");
            }
        }
        // Out-of-range depth is NaN too.
        let range = DepthRange::new(0.0, 1.0).unwrap();
        assert_eq!(table.backproject_u16(&depth, DepthScale::TUM, &range, &mut cloud).unwrap(), 0);
        assert!(table.backproject_u16(&depth[1..], DepthScale::TUM, &range, &mut cloud).is_err());
    }
}
