//! The approach directions a map samples: a Fibonacci lattice on the unit sphere, nearly even
//! spacing for any count (Gonzalez, "Measurement of areas on a sphere using Fibonacci and
//! latitude–longitude lattices", Math. Geosci. 2010).

use nalgebra::{Unit, Vector3};

/// `n` unit directions, the first near +z and the last near -z, each standing for an equal area
/// of the sphere. The same `n` always gives the same directions, so a map file stores only `n`.
pub fn fibonacci_directions(n: usize) -> Vec<Unit<Vector3<f64>>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            Unit::new_normalize(Vector3::new(r * phi.cos(), r * phi.sin(), z))
        })
        .collect()
}

/// The angular radius of a spherical cap holding 1/`n` of the sphere, radians: the cone that
/// lets each of `n` lattice directions stand for the axes around it (`acos(1 - 2/n)`; 0.355 rad,
/// 20°, for 32). The caps tile the sphere's area, so their cones leave only thin gaps between
/// directions.
pub fn cap_radius(n: usize) -> f64 {
    (1.0 - 2.0 / n.max(1) as f64).clamp(-1.0, 1.0).acos()
}
