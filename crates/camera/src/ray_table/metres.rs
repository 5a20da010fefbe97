//! Raw depth to metres, NaN where invalid: per pixel, and on x86-64 four pixels at a time.
//! Both give the same bits (one conversion, one multiply, IEEE either way).

#[cfg(target_arch = "x86_64")]
use safe_arch::{
    bitand_m128, bitand_m128i, bitandnot_m128, bitor_m128, cast_to_m128_from_m128i, cmp_ge_mask_m128,
    cmp_gt_mask_i32_m128i, cmp_gt_mask_m128, cmp_le_mask_m128, cmp_lt_mask_i32_m128i, convert_to_m128_from_i32_m128i,
    m128, mul_m128, set_i64_m128i_s, set_splat_i32_m128i, set_splat_m128, unpack_low_i16_m128i, zeroed_m128,
    zeroed_m128i,
};

/// How one depth encoding becomes metres.
pub(super) trait Metres<D>: Copy {
    /// One pixel.
    fn one(&self, d: D) -> f32;
    /// Four pixels.
    #[cfg(target_arch = "x86_64")]
    fn four(&self, d: [D; 4]) -> m128;
    /// The whole groups of eight pixels in AVX2 (`super::avx2`), when the CPU has it: the
    /// pixels done and the valid points among them.
    #[cfg(target_arch = "x86_64")]
    fn eight(&self, x: &[f32], y: &[f32], depth: &[D], out: &mut [f32]) -> Option<(usize, usize)>;
}

/// `u16` depth: valid in `lo..=hi` raw units (1 ≤ lo, hi ≤ 65535; an integer test is exact and
/// cheaper than float compares), times `inv` metres per unit.
#[derive(Debug, Clone, Copy)]
pub(super) struct FromU16 {
    pub lo: u32,
    pub hi: u32,
    pub inv: f32,
}

/// `f32` depth in metres: valid when positive and in `lo..=hi` (every compare is false for NaN).
#[derive(Debug, Clone, Copy)]
pub(super) struct FromF32 {
    pub lo: f32,
    pub hi: f32,
}

/// Where `valid` is set, `z`; elsewhere NaN.
#[cfg(target_arch = "x86_64")]
fn or_nan(valid: m128, z: m128) -> m128 {
    bitor_m128(bitand_m128(valid, z), bitandnot_m128(valid, set_splat_m128(f32::NAN)))
}

impl Metres<u16> for FromU16 {
    #[inline(always)]
    fn one(&self, d: u16) -> f32 {
        if (d as u32) >= self.lo && (d as u32) <= self.hi { d as f32 * self.inv } else { f32::NAN }
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn four(&self, d: [u16; 4]) -> m128 {
        // Widen to i32 lanes (zero-extend), where both bounds fit a signed compare.
        let raw = unpack_low_i16_m128i(set_i64_m128i_s(bytemuck::cast(d)), zeroed_m128i());
        let above = cmp_gt_mask_i32_m128i(raw, set_splat_i32_m128i(self.lo as i32 - 1));
        let below = cmp_lt_mask_i32_m128i(raw, set_splat_i32_m128i(self.hi as i32 + 1));
        let valid = cast_to_m128_from_m128i(bitand_m128i(above, below));
        or_nan(valid, mul_m128(convert_to_m128_from_i32_m128i(raw), set_splat_m128(self.inv)))
    }

    #[cfg(target_arch = "x86_64")]
    fn eight(&self, x: &[f32], y: &[f32], depth: &[u16], out: &mut [f32]) -> Option<(usize, usize)> {
        super::avx2::try_u16(x, y, depth, out, *self)
    }
}

impl Metres<f32> for FromF32 {
    #[inline(always)]
    fn one(&self, d: f32) -> f32 {
        if d > 0.0 && d >= self.lo && d <= self.hi { d } else { f32::NAN }
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn four(&self, d: [f32; 4]) -> m128 {
        let d = m128::from(d);
        let positive = cmp_gt_mask_m128(d, zeroed_m128());
        let inside =
            bitand_m128(cmp_ge_mask_m128(d, set_splat_m128(self.lo)), cmp_le_mask_m128(d, set_splat_m128(self.hi)));
        or_nan(bitand_m128(positive, inside), d)
    }

    #[cfg(target_arch = "x86_64")]
    fn eight(&self, x: &[f32], y: &[f32], depth: &[f32], out: &mut [f32]) -> Option<(usize, usize)> {
        super::avx2::try_f32(x, y, depth, out, *self)
    }
}
