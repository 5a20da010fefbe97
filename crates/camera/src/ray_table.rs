//! Whole-image back-projection with rays computed once per camera.
//!
//! Undistortion costs a Newton solve per pixel, but the answer depends only
//! on the pixel, not the depth. A [`RayTable`] holds each pixel's plane
//! coordinates `(x/z, y/z)` so turning a depth image into a point cloud is
//! three multiplies per pixel. Values are `f32`: at 10 m that is still
//! sub-micrometre resolution, and it halves the memory traffic.

#[cfg(target_arch = "x86_64")]
mod avx2;
mod metres;
#[cfg(target_arch = "x86_64")]
mod sse2;

use crate::depth::{DepthError, DepthRange, DepthScale};
use crate::{Camera, Pixel};
use metres::{FromF32, FromU16, Metres};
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
        let lo = (range.min_m() * scale.units_per_metre()).ceil().clamp(1.0, 65536.0) as u32;
        let hi = (range.max_m() * scale.units_per_metre()).floor().min(65535.0) as u32;
        self.fill(depth, out, FromU16 { lo, hi, inv })
    }

    /// Back-projects an `f32` metres depth image (NaN or 0 for no return).
    pub fn backproject_f32(
        &self,
        depth: &[f32],
        range: &DepthRange,
        out: &mut [[f32; 3]],
    ) -> Result<usize, DepthError> {
        let (lo, hi) = (range.min_m() as f32, range.max_m().min(f32::MAX as f64) as f32);
        self.fill(depth, out, FromF32 { lo, hi })
    }

    /// The shared loop: on x86-64 whole groups of eight pixels in AVX2 where the CPU has it,
    /// else of four in SSE2; the rest one at a time.
    #[inline(always)]
    fn fill<D: Copy>(&self, depth: &[D], out: &mut [[f32; 3]], metres: impl Metres<D>) -> Result<usize, DepthError> {
        let (width, height) = (self.width, self.height);
        for len in [depth.len(), out.len()] {
            if len != self.x.len() {
                return Err(DepthError::BufferSize { len, width, height });
            }
        }
        #[cfg(target_arch = "x86_64")]
        let (done, mut valid) = metres
            .eight(&self.x, &self.y, depth, out.as_flattened_mut())
            .unwrap_or_else(|| sse2::fill(&self.x, &self.y, depth, out.as_flattened_mut(), metres));
        #[cfg(not(target_arch = "x86_64"))]
        let (done, mut valid) = (0, 0);
        valid += fill_scalar(&self.x[done..], &self.y[done..], &depth[done..], &mut out[done..], metres);
        Ok(valid)
    }
}

/// One pixel at a time; returns the valid points. The pixels the vector loop leaves, every
/// pixel off x86-64, and the reference the vector loop is tested against.
fn fill_scalar<D: Copy>(x: &[f32], y: &[f32], depth: &[D], out: &mut [[f32; 3]], metres: impl Metres<D>) -> usize {
    let mut valid = 0;
    for (((p, &d), &x), &y) in out.iter_mut().zip(depth).zip(x).zip(y) {
        let z = metres.one(d);
        *p = [x * z, y * z, z];
        valid += !(x * z).is_nan() as usize;
    }
    valid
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

    #[test]
    fn the_vector_loop_gives_the_bits_of_the_scalar_one() {
        // Every u16 value once, at 256x256 (whole groups of four), against range bounds that
        // cut inside it, through a distorted camera with some pixels' rays marked invalid.
        let cam = Camera::new(
            256,
            256,
            Intrinsics::new(200.0, 200.0, 127.5, 127.5),
            Distortion::PlumbBob([0.1, -0.05, 0.001, 0.001, 0.0]),
        )
        .unwrap();
        let mut table = RayTable::new(&cam);
        for i in (0..256 * 256).step_by(37) {
            (table.x[i], table.y[i]) = (f32::NAN, f32::NAN);
        }
        let depth: Vec<u16> = (0..=u16::MAX).map(|d| d.rotate_left(7)).collect();
        let range = DepthRange::new(0.5, 10.0).unwrap();
        let (mut fast, mut slow) = (vec![[0.0f32; 3]; depth.len()], vec![[0.0f32; 3]; depth.len()]);
        let valid = table.backproject_u16(&depth, DepthScale::TUM, &range, &mut fast).unwrap();
        let metres = FromU16 { lo: 2500, hi: 50000, inv: 1.0 / 5000.0 };
        assert_eq!(valid, fill_scalar(&table.x, &table.y, &depth, &mut slow, metres));
        let bits = |c: &[[f32; 3]]| c.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fast), bits(&slow));
        assert!(valid > 10_000 && valid < 50_000, "{valid} valid: the range cuts inside the data");
        // The public call took one of the two x86-64 loops: check each against the scalar one.
        #[cfg(target_arch = "x86_64")]
        {
            let (scalar, expect) = (slow.clone(), valid);
            type Loop<'a> = &'a dyn Fn(&mut [f32]) -> Option<(usize, usize)>;
            let mut each = |fill: Loop, name: &str| {
                fast.fill([0.0; 3]);
                let Some((done, mut n)) = fill(fast.as_flattened_mut()) else {
                    eprintln!("{name}: not on this CPU");
                    return;
                };
                assert_eq!(done, depth.len(), "{name}: 256 x 256 is whole groups");
                n += fill_scalar(&table.x[done..], &table.y[done..], &depth[done..], &mut fast[done..], metres);
                assert_eq!((n, bits(&fast)), (expect, bits(&scalar)), "{name}");
            };
            each(&|out| Some(sse2::fill(&table.x, &table.y, &depth, out, metres)), "SSE2");
            each(&|out| avx2::try_u16(&table.x, &table.y, &depth, out, metres), "AVX2");
        }

        // f32 depth: the same values in metres, with NaN, 0, negative and infinite ones.
        let mut depth_m: Vec<f32> = depth.iter().map(|&d| d as f32 / 5000.0).collect();
        depth_m[..4].copy_from_slice(&[f32::NAN, 0.0, -1.0, f32::INFINITY]);
        let valid = table.backproject_f32(&depth_m, &range, &mut fast).unwrap();
        let metres_f32 = FromF32 { lo: 0.5, hi: 10.0 };
        let expect = fill_scalar(&table.x, &table.y, &depth_m, &mut slow, metres_f32);
        assert_eq!((valid, bits(&fast)), (expect, bits(&slow)));
        #[cfg(target_arch = "x86_64")]
        {
            let (_, n) = sse2::fill(&table.x, &table.y, &depth_m, fast.as_flattened_mut(), metres_f32);
            assert_eq!((n, bits(&fast)), (expect, bits(&slow)), "SSE2, f32 depth");
            if let Some(wide) = avx2::try_f32(&table.x, &table.y, &depth_m, fast.as_flattened_mut(), metres_f32) {
                assert_eq!((wide.1, bits(&fast)), (expect, bits(&slow)), "AVX2, f32 depth");
            }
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
