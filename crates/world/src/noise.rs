//! Seeded, counter-based depth noise: `σ_z = a + b z²`.
//!
//! Every pixel's noise is a pure function of (seed, frame time, pixel
//! index), so a frame renders identically whatever order frames are
//! rendered in, and a replay of the same world file reproduces every buffer
//! bit for bit. The generator is SplitMix64's finaliser over the mixed
//! counter, and the normal deviate comes from the Box-Muller transform.

pub use reachline_camera::covariance::DepthNoise;

/// SplitMix64's output function: a bijective 64-bit mixer with full avalanche.
#[inline(always)]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key of one frame's noise stream: mixes the world's seed with the frame time.
#[inline]
pub(crate) fn frame_key(seed: u64, t_ns: i64) -> u64 {
    mix64(seed ^ mix64(t_ns as u64 ^ 0xD1B5_4A32_D192_ED03))
}

/// Two independent standard normal deviates for one counter of a frame's
/// stream (Box-Muller's cosine and sine branches).
#[inline(always)]
pub(crate) fn standard_normal_pair(key: u64, counter: u64) -> (f64, f64) {
    let bits = mix64(key ^ counter.wrapping_mul(0xA076_1D64_78BD_642F));
    // Two 26-bit uniforms: u1 in (0, 1] keeps the logarithm finite.
    let u1 = ((bits >> 38) as f64 + 1.0) * (1.0 / (1u64 << 26) as f64);
    let u2 = ((bits & ((1 << 26) - 1)) as f64) * (1.0 / (1u64 << 26) as f64);
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

/// Standard normal deviates by pixel index, computing each Box-Muller pair
/// once for two neighbouring pixels (2j and 2j + 1 share counter j). The
/// value for a pixel depends only on (key, index), not on which pixels were
/// asked for before.
pub(crate) struct PixelNormals {
    key: u64,
    cached: Option<(u64, f64)>,
}

impl PixelNormals {
    /// The stream of one frame.
    pub(crate) fn new(key: u64) -> Self {
        Self { key, cached: None }
    }

    /// The deviate of pixel `index`.
    #[inline(always)]
    pub(crate) fn at(&mut self, index: u64) -> f64 {
        let j = index >> 1;
        if index & 1 == 1
            && let Some((cj, v)) = self.cached
            && cj == j
        {
            return v;
        }
        let (a, b) = standard_normal_pair(self.key, j);
        if index & 1 == 0 {
            self.cached = Some((j, b));
            a
        } else {
            b
        }
    }
}

/// `σ_z` at depth `z_m`.
#[inline(always)]
pub(crate) fn sigma(noise: &DepthNoise, z_m: f64) -> f64 {
    noise.a_m + noise.b_per_m * z_m * z_m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_deviates_have_unit_variance_and_zero_mean() {
        let key = frame_key(42, 1_000_000);
        let n = 200_000u64;
        let (mut s, mut s2) = (0.0, 0.0);
        let mut normals = PixelNormals::new(key);
        for i in 0..n {
            let x = normals.at(i);
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
    }

    #[test]
    fn streams_depend_on_seed_and_time() {
        let a = PixelNormals::new(frame_key(1, 0)).at(7);
        assert_eq!(a, PixelNormals::new(frame_key(1, 0)).at(7));
        assert_ne!(a, PixelNormals::new(frame_key(2, 0)).at(7));
        assert_ne!(a, PixelNormals::new(frame_key(1, 33_333_333)).at(7));
        // Order does not matter: pixel 7 read after pixel 6 is pixel 7 read alone.
        let mut n = PixelNormals::new(frame_key(1, 0));
        let six = n.at(6);
        assert_eq!(n.at(7), a);
        assert_ne!(six, a);
    }
}
