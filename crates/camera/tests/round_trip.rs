//! Dense round trips: every pixel of every shipped camera back-projected and
//! re-projected, and random in-view points projected and back-projected.

mod common;

use common::{CAMERAS, camera};
use proptest::prelude::*;
use reachline_camera::{Camera, Distortion, Intrinsics, Pixel, UNDISTORT_TOLERANCE_PX};
use reachline_frames::{CameraOptical, Point, Vector};

/// Re-projection error of a pixel's ray, or None when the pixel has no ray.
fn ray_round_trip(cam: &Camera, px: Pixel) -> Option<f64> {
    let ray: Vector<CameraOptical> = cam.unproject_ray(px).ok()?;
    assert!((ray.norm() - 1.0).abs() < 1e-14);
    let back = cam.project(&Point::<CameraOptical>::from_nalgebra(ray.coords().into())).ok()?;
    Some((back.u - px.u).abs().max((back.v - px.v).abs()))
}

#[test]
fn every_pixel_round_trips() {
    for (name, model) in CAMERAS {
        let cam = camera(name, model);
        let (mut worst, mut failed) = (0.0f64, 0usize);
        for v in 0..cam.height() {
            for u in 0..cam.width() {
                match ray_round_trip(&cam, Pixel::new(u as f64, v as f64)) {
                    Some(e) => worst = worst.max(e),
                    None => failed += 1,
                }
            }
        }
        let total = cam.width() * cam.height();
        println!("{name}: {total} pixels, {failed} without a ray, max round-trip error {worst:.3e} px");
        // Rounding in normalising the ray adds a little to the solver's tolerance.
        assert!(worst < 2.0 * UNDISTORT_TOLERANCE_PX, "{name}: {worst:e} px");
        assert_eq!(failed, 0, "{name}: every pixel of a real calibration has a ray");
    }
}

fn fisheye() -> Camera {
    Camera::new(
        800,
        503,
        Intrinsics::new(290.05, 289.39, 399.94, 273.89),
        Distortion::Equidistant([-0.030464, -0.019695, 0.002098, 0.001030]),
    )
    .unwrap()
}

proptest! {
    #[test]
    fn points_in_view_round_trip_through_pixels(
        xn in -0.55f64..0.55, yn in -0.4f64..0.4, z in 0.2f64..20.0,
    ) {
        for (name, model) in CAMERAS {
            let cam = camera(name, model);
            let p = Point::<CameraOptical>::new(xn * z, yn * z, z);
            let px = cam.project(&p).unwrap();
            if !cam.contains(px) { continue; }
            let back: Point<CameraOptical> = cam.unproject_depth(px, z).unwrap();
            prop_assert!((back - p).norm() < 1e-9 * z, "{} {:?} -> {:?} -> {:?}", name, p, px, back);
        }
    }

    #[test]
    fn fisheye_rays_round_trip_beyond_ninety_degrees(
        theta in 0.0f64..1.9, phi in -std::f64::consts::PI..std::f64::consts::PI,
    ) {
        let cam = fisheye();
        let ray = nalgebra::Vector3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let px = cam.project(&Point::<CameraOptical>::from_nalgebra(ray.into())).unwrap();
        if cam.contains(px) {
            let back: Vector<CameraOptical> = cam.unproject_ray(px).unwrap();
            prop_assert!((back.coords() - ray).norm() < 1e-9, "theta {theta}: {ray} -> {:?}", back);
        }
    }
}
