//! The x86-64 inner loop of whole-image back-projection, four pixels a step in SSE2 (every
//! x86-64 has it): the loop for CPUs without AVX2 (`super::avx2` is taken where there is).
//!
//! The point is the stores. The compiler vectorises the multiplies of a plain loop but writes
//! the interleaved `[x, y, z]` points one float at a time, three stores a pixel, and that bound
//! it (2.3x a memcpy of the cloud). Here four points are interleaved into three whole registers
//! in six shuffles: 0.75 stores a pixel. `safe_arch` wraps the intrinsics as safe functions (they
//! exist when the target has SSE2) and `bytemuck` moves registers to and from arrays.

use bytemuck::cast;
use safe_arch::{
    cast_to_m128i_from_m128, cmp_ordered_mask_m128, m128, m128i, mul_m128, shuffle_abi_f32_all_m128 as shuffle,
    sub_i32_m128i, zeroed_m128i,
};

use super::metres::Metres;

/// The immediate of `_mm_shuffle_ps`: lanes `a, b` of the result from the first operand, `c, d`
/// from the second.
const fn pick(a: i32, b: i32, c: i32, d: i32) -> i32 {
    a | (b << 2) | (c << 4) | (d << 6)
}

/// Four points, interleaved: `[x0 y0 z0 x1] [y1 z1 x2 y2] [z2 x3 y3 z3]`, in six shuffles. Each
/// of the first three gathers two of the pairs the last three need, in lanes (0, 2) and (1, 3).
#[inline(always)]
fn interleave(x: m128, y: m128, z: m128) -> [m128; 3] {
    let x0y0_x2y2 = shuffle::<{ pick(0, 2, 0, 2) }>(x, y); // x0 x2 y0 y2
    let z0x1_z2x3 = shuffle::<{ pick(0, 2, 1, 3) }>(z, x); // z0 z2 x1 x3
    let y1z1_y3z3 = shuffle::<{ pick(1, 3, 1, 3) }>(y, z); // y1 y3 z1 z3
    [
        shuffle::<{ pick(0, 2, 0, 2) }>(x0y0_x2y2, z0x1_z2x3),
        shuffle::<{ pick(0, 2, 1, 3) }>(y1z1_y3z3, x0y0_x2y2),
        shuffle::<{ pick(1, 3, 1, 3) }>(z0x1_z2x3, y1z1_y3z3),
    ]
}

/// Back-projects the whole groups of four pixels: `out` gets 12 floats per group. Returns the
/// pixels done (the caller finishes the rest) and how many of them got a valid point.
#[inline(always)]
pub(super) fn fill<D: Copy>(
    x: &[f32],
    y: &[f32],
    depth: &[D],
    out: &mut [f32],
    metres: impl Metres<D>,
) -> (usize, usize) {
    let (x, _) = x.as_chunks::<4>();
    let (y, _) = y.as_chunks::<4>();
    let (depth, _) = depth.as_chunks::<4>();
    let (out, _) = out.as_chunks_mut::<12>();
    // Count the valid lanes as integers: a true compare is -1, so subtracting it adds 1.
    let mut valid: m128i = zeroed_m128i();
    let mut done = 0;
    for (((x, y), d), out) in x.iter().zip(y).zip(depth).zip(out.iter_mut()) {
        let z = metres.four(*d);
        let (xz, yz) = (mul_m128(m128::from(*x), z), mul_m128(m128::from(*y), z));
        valid = sub_i32_m128i(valid, cast_to_m128i_from_m128(cmp_ordered_mask_m128(xz, xz)));
        *out = cast(interleave(xz, yz, z));
        done += 4;
    }
    let lanes: [i32; 4] = cast(valid);
    (done, lanes.iter().map(|&n| n as usize).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleave_puts_each_coordinate_in_place() {
        let (x, y, z) = ([0.0, 3.0, 6.0, 9.0], [1.0, 4.0, 7.0, 10.0], [2.0, 5.0, 8.0, 11.0]);
        let out: [f32; 12] = cast(interleave(m128::from(x), m128::from(y), m128::from(z)));
        assert_eq!(out, core::array::from_fn(|i| i as f32));
    }
}
