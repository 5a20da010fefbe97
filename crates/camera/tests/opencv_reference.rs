//! reachline's camera models against OpenCV 5.1 on real calibrations.
//!
//! The fixtures in `tests/data/opencv/` were computed outside this project
//! by `tools/opencv_reference/generate.py` (OpenCV's `undistortPoints` with
//! a tight termination criterion, `projectPoints`, and the `cv2.fisheye`
//! equivalents); its README gives the command and versions.

mod common;

use common::{CAMERAS, camera, fixture};
use reachline_camera::Pixel;
use reachline_frames::{CameraOptical, Point};

#[test]
fn unproject_matches_opencv_undistort_points_times_depth() {
    for (name, model) in CAMERAS {
        let cam = camera(name, model);
        let rows = fixture(&format!("{name}_unproject.csv"));
        assert!(rows.len() > 500, "{name}: {} rows", rows.len());
        let mut worst = 0.0f64;
        for r in &rows {
            let p: Point<CameraOptical> = cam
                .unproject_depth(Pixel::new(r[0], r[1]), r[2])
                .unwrap_or_else(|e| panic!("{name} ({}, {}): {e}", r[0], r[1]));
            let err = (p.coords() - nalgebra::Point3::new(r[3], r[4], r[5])).norm();
            worst = worst.max(err);
        }
        println!("{name}: {} pixels, max |p - p_opencv| = {worst:.3e} m", rows.len());
        assert!(worst < 1e-6, "{name}: max error {worst:e} m");
    }
}

#[test]
fn project_matches_opencv_project_points() {
    for (name, model) in CAMERAS {
        let cam = camera(name, model);
        let rows = fixture(&format!("{name}_project.csv"));
        assert_eq!(rows.len(), 300, "{name}");
        let mut worst = 0.0f64;
        for r in &rows {
            let px = cam.project(&Point::<CameraOptical>::new(r[0], r[1], r[2])).unwrap();
            worst = worst.max((px.u - r[3]).abs().max((px.v - r[4]).abs()));
        }
        println!("{name}: max |pixel - opencv| = {worst:.3e} px");
        assert!(worst < 1e-9, "{name}: max error {worst:e} px");
    }
}

#[test]
fn fisheye_pixels_beyond_ninety_degrees_have_rays_but_no_z_depth() {
    // The left and right columns of the fisheye sample look more than 90°
    // off axis; OpenCV's undistortPoints returns a wrong point there without
    // a warning (see the generator's README). reachline returns the unit ray
    // and refuses a z-depth.
    let cam = camera("fisheye_image_pipeline_ost", Some(reachline_camera::ModelName::Equidistant));
    let px = Pixel::new(0.0, 273.0);
    let ray: reachline_frames::Vector<CameraOptical> = cam.unproject_ray(px).unwrap();
    assert!(ray.coords().z < 0.0, "{:?}", ray);
    assert!((ray.norm() - 1.0).abs() < 1e-14);
    let back = cam.project(&Point::<CameraOptical>::from_nalgebra(ray.coords().into())).unwrap();
    assert!((back.u - px.u).abs() < 1e-8 && (back.v - px.v).abs() < 1e-8, "{back:?}");
    assert_eq!(
        cam.unproject_depth::<CameraOptical>(px, 2.0).unwrap_err(),
        reachline_camera::UnprojectError::BehindCamera
    );
}
