//! The AVX2 inner loop of whole-image back-projection, eight pixels a step, taken at run time
//! when the CPU has AVX2 (Intel's since 2013, AMD's since 2015; the SSE2 loop stays for the rest).
//!
//! The SSE2 loop was bound by its instructions, not by memory: 0.68–0.73 ns a pixel whether
//! the image fitted L2 or filled L3, twice a memcpy of the cloud. Eight lanes halve the
//! instructions a pixel. The interleave is the SSE2 one within each 128-bit half, then three
//! half swaps put the eight points in order.
//!
//! The functions carry `#[target_feature(enable = "avx2")]`, so the intrinsics in them are safe
//! to call; only calling them is unsafe, and [`super::RayTable`] does that once it has checked
//! the CPU.

use bytemuck::cast;
use core::arch::x86_64::{
    __m128i, __m256, __m256i, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_ORD_Q, _mm256_and_ps, _mm256_and_si256,
    _mm256_blendv_ps, _mm256_castps_si256, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_cmpgt_epi32, _mm256_cvtepi32_ps,
    _mm256_cvtepu16_epi32, _mm256_mul_ps, _mm256_permute2f128_ps, _mm256_set1_epi32, _mm256_set1_ps, _mm256_setzero_ps,
    _mm256_setzero_si256, _mm256_shuffle_ps, _mm256_sub_epi32,
};

use super::metres::{FromF32, FromU16};

/// The immediate of `_mm256_shuffle_ps` (per 128-bit half): lanes `a, b` from the first
/// operand, `c, d` from the second.
const fn pick(a: i32, b: i32, c: i32, d: i32) -> i32 {
    a | (b << 2) | (c << 4) | (d << 6)
}

/// Eight points, interleaved into 24 floats: the SSE2 interleave of four in each half, giving
/// `[A0 | B0] [A1 | B1] [A2 | B2]` (A the first four points' 12 floats, B the last four's),
/// then the halves reordered to `[A0 A1] [A2 B0] [B1 B2]`.
#[inline]
#[target_feature(enable = "avx2")]
fn interleave(x: __m256, y: __m256, z: __m256) -> [__m256; 3] {
    let x0y0_x2y2 = _mm256_shuffle_ps::<{ pick(0, 2, 0, 2) }>(x, y);
    let z0x1_z2x3 = _mm256_shuffle_ps::<{ pick(0, 2, 1, 3) }>(z, x);
    let y1z1_y3z3 = _mm256_shuffle_ps::<{ pick(1, 3, 1, 3) }>(y, z);
    let r0 = _mm256_shuffle_ps::<{ pick(0, 2, 0, 2) }>(x0y0_x2y2, z0x1_z2x3);
    let r1 = _mm256_shuffle_ps::<{ pick(0, 2, 1, 3) }>(y1z1_y3z3, x0y0_x2y2);
    let r2 = _mm256_shuffle_ps::<{ pick(1, 3, 1, 3) }>(z0x1_z2x3, y1z1_y3z3);
    [
        _mm256_permute2f128_ps::<0x20>(r0, r1), // r0.lo, r1.lo
        _mm256_permute2f128_ps::<0x30>(r2, r0), // r2.lo, r0.hi
        _mm256_permute2f128_ps::<0x31>(r1, r2), // r1.hi, r2.hi
    ]
}

/// The shared loop over whole groups of eight pixels, `z` from each group's raw depth. Returns
/// the pixels done and how many got a valid point (a finite `x z`).
#[inline]
#[target_feature(enable = "avx2")]
fn fill<D: Copy>(x: &[f32], y: &[f32], depth: &[D], out: &mut [f32], z: impl Fn(&[D; 8]) -> __m256) -> (usize, usize) {
    let (x, _) = x.as_chunks::<8>();
    let (y, _) = y.as_chunks::<8>();
    let (depth, _) = depth.as_chunks::<8>();
    let (out, _) = out.as_chunks_mut::<24>();
    // A true compare is -1 in every bit: subtracting it counts the lane.
    let mut valid: __m256i = _mm256_setzero_si256();
    let mut done = 0;
    for (((x, y), d), out) in x.iter().zip(y).zip(depth).zip(out.iter_mut()) {
        let z = z(d);
        let (xz, yz) = (_mm256_mul_ps(cast(*x), z), _mm256_mul_ps(cast(*y), z));
        valid = _mm256_sub_epi32(valid, _mm256_castps_si256(_mm256_cmp_ps::<_CMP_ORD_Q>(xz, xz)));
        *out = cast(interleave(xz, yz, z));
        done += 8;
    }
    let lanes: [i32; 8] = cast(valid);
    (done, lanes.iter().map(|&n| n as usize).sum())
}

/// [`fill_u16`] when the CPU has AVX2, else `None`.
#[allow(unsafe_code)]
pub(super) fn try_u16(x: &[f32], y: &[f32], depth: &[u16], out: &mut [f32], m: FromU16) -> Option<(usize, usize)> {
    // SAFETY: `fill_u16` needs AVX2, which the CPU has.
    std::is_x86_feature_detected!("avx2").then(|| unsafe { fill_u16(x, y, depth, out, m) })
}

/// [`fill_f32`] when the CPU has AVX2, else `None`.
#[allow(unsafe_code)]
pub(super) fn try_f32(x: &[f32], y: &[f32], depth: &[f32], out: &mut [f32], m: FromF32) -> Option<(usize, usize)> {
    // SAFETY: `fill_f32` needs AVX2, which the CPU has.
    std::is_x86_feature_detected!("avx2").then(|| unsafe { fill_f32(x, y, depth, out, m) })
}

/// `u16` depth: the same bits as [`super::metres::Metres::one`] (an integer range test, one
/// conversion, one multiply).
#[target_feature(enable = "avx2")]
pub(super) fn fill_u16(x: &[f32], y: &[f32], depth: &[u16], out: &mut [f32], m: FromU16) -> (usize, usize) {
    let (above, below) = (_mm256_set1_epi32(m.lo as i32 - 1), _mm256_set1_epi32(m.hi as i32 + 1));
    let (inv, nan) = (_mm256_set1_ps(m.inv), _mm256_set1_ps(f32::NAN));
    fill(x, y, depth, out, |d| {
        let raw = _mm256_cvtepu16_epi32(cast::<[u16; 8], __m128i>(*d));
        let valid = _mm256_and_si256(_mm256_cmpgt_epi32(raw, above), _mm256_cmpgt_epi32(below, raw));
        _mm256_blendv_ps(nan, _mm256_mul_ps(_mm256_cvtepi32_ps(raw), inv), _mm256_castsi256_ps(valid))
    })
}

/// `f32` depth in metres: valid when positive and in range (every compare is false for NaN).
#[target_feature(enable = "avx2")]
pub(super) fn fill_f32(x: &[f32], y: &[f32], depth: &[f32], out: &mut [f32], m: FromF32) -> (usize, usize) {
    let (lo, hi, nan) = (_mm256_set1_ps(m.lo), _mm256_set1_ps(m.hi), _mm256_set1_ps(f32::NAN));
    fill(x, y, depth, out, |d| {
        let d: __m256 = cast(*d);
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(d, _mm256_setzero_ps());
        let inside = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(d, lo), _mm256_cmp_ps::<_CMP_LE_OQ>(d, hi));
        _mm256_blendv_ps(nan, d, _mm256_and_ps(positive, inside))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(unsafe_code)]
    fn interleave_puts_each_coordinate_in_place() {
        if !std::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: the AVX2 loop is not run here");
            return;
        }
        let (x, y, z): ([f32; 8], [f32; 8], [f32; 8]) = (
            core::array::from_fn(|i| 3.0 * i as f32),
            core::array::from_fn(|i| 3.0 * i as f32 + 1.0),
            core::array::from_fn(|i| 3.0 * i as f32 + 2.0),
        );
        // SAFETY: the CPU has AVX2 (checked above).
        let out: [f32; 24] = cast(unsafe { interleave(cast(x), cast(y), cast(z)) });
        assert_eq!(out, core::array::from_fn(|i| i as f32));
    }
}
