//! Rendering against geometry computed by hand, and rendered depth
//! back-projected through the camera model against the ground truth.
#![allow(non_snake_case)] // monogram names (X_WC, p_C) are the point

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use reachline_camera::Pixel;
use reachline_frames::{CameraOptical, Point, Stamp};
use reachline_world::{RenderError, Surface, World};

fn worlds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds")
}

/// A camera at (0, 0, 1) looking along world +x (fx = fy = 500, principal
/// point exactly at pixel (320, 240)), a ball of radius 0.5 at 3 m ahead.
fn ahead(light: &str) -> World {
    let text = format!(
        r#"
        seed = 1
        background_rgb = [1, 2, 3]
        [camera]
        resolution = [640, 480]
        fx = 500.0
        fy = 500.0
        cx = 320.0
        cy = 240.0
        frame_rate_hz = 30.0
        [robot]
        state_rate_hz = 200.0
        trajectory = {{ kind = "fixed", translation_m = [0.0, 0.0, 0.0] }}
        [mount]
        translation_m = [0.0, 0.0, 1.0]
        link_rpy_deg = [0.0, 0.0, 0.0]
        [ground]
        rgb = [50, 60, 70]
        {light}
        [[object]]
        name = "ball"
        shape = "sphere"
        centre_m = [3.0, 0.0, 1.0]
        radius_m = 0.5
        rgb = [200, 100, 40]
        "#
    );
    World::parse(&text, &worlds_dir().join("test.toml")).unwrap()
}

fn frame(world: &World, t: Stamp) -> (Vec<u8>, Vec<u16>) {
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    world.render(t, &mut rgb, &mut depth).unwrap();
    (rgb, depth)
}

fn at<T: Copy>(buf: &[T], width: u32, channels: usize, u: u32, v: u32) -> &[T] {
    let i = (v as usize * width as usize + u as usize) * channels;
    &buf[i..i + channels]
}

#[test]
fn sphere_straight_ahead_renders_at_its_analytic_depth_and_colour() {
    let world = ahead("");
    let (rgb, depth) = frame(&world, Stamp::from_nanos(0));
    // The centre pixel looks along the axis: the nearest surface point is 3 - 0.5 m away.
    assert_eq!(at(&depth, 640, 1, 320, 240), &[2500]);
    assert_eq!(at(&rgb, 640, 3, 320, 240), &[200, 100, 40]);
    // 50 px right: plane x = 0.1, ray d = (0.1, 0, 1), sphere centre (0, 0, 3) in the optical
    // frame: the near root of |t d - c|^2 = r^2 is z = (3 - sqrt(9 - 1.01 * 8.75)) / 1.01.
    let z = (3.0 - (9.0 - 1.01 * 8.75f64).sqrt()) / 1.01;
    assert_eq!(at(&depth, 640, 1, 370, 240), &[(z * 1000.0).round() as u16], "z = {z}");
    // Looking down 0.32 (v = 400): the ground at z_W = 0 from 1 m up is 1 / 0.32 m ahead.
    assert_eq!(at(&depth, 640, 1, 320, 400), &[3125]);
    assert_eq!(at(&rgb, 640, 3, 320, 400), &[50, 60, 70]);
    // The top corner looks up and past the ball: no return, background colour.
    assert_eq!(at(&depth, 640, 1, 0, 0), &[0]);
    assert_eq!(at(&rgb, 640, 3, 0, 0), &[1, 2, 3]);
    // The ball's silhouette: radius 0.5 at 3 m is an angular radius of asin(1/6),
    // i.e. 500 tan(asin(1/6)) = 84.5 px: pixel 84 off axis hits, 85 does not.
    assert_ne!(at(&rgb, 640, 3, 320 + 84, 240), &[1, 2, 3]);
    assert!(at(&depth, 640, 1, 320 + 84, 240)[0] > 2500);
    assert_eq!(at(&rgb, 640, 3, 320 + 85, 240), &[1, 2, 3]);
    assert_eq!(at(&depth, 640, 1, 320 + 85, 240), &[0]);
}

#[test]
fn lambert_shading_follows_the_normal() {
    // Light from behind the camera and above at 45 degrees; the ball's nearest point faces -x.
    let world = ahead("[light]\ndirection = [-1.0, 0.0, 1.0]\nambient = 0.2");
    let (rgb, _) = frame(&world, Stamp::from_nanos(0));
    let f = 0.2 + 0.8 * std::f64::consts::FRAC_1_SQRT_2;
    let expected = [200.0, 100.0, 40.0].map(|c: f64| (c * f).round() as u8);
    assert_eq!(at(&rgb, 640, 3, 320, 240), &expected);
    // The ground's normal is +z: n.l = 1/sqrt(2) as well.
    let ground = [50.0, 60.0, 70.0].map(|c: f64| (c * f).round() as u8);
    assert_eq!(at(&rgb, 640, 3, 320, 400), &ground);
}

#[test]
fn buffer_lengths_are_checked() {
    let world = ahead("");
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let t = Stamp::from_nanos(0);
    assert_eq!(
        world.render(t, &mut rgb[..world.rgb_len() - 1], &mut depth),
        Err(RenderError::RgbLength { len: 640 * 480 * 3 - 1, expected: 640 * 480 * 3, width: 640, height: 480 })
    );
    let mut long = vec![0u16; world.depth_len() + 1];
    let err = world.render(t, &mut rgb, &mut long).unwrap_err();
    assert_eq!(err, RenderError::DepthLength { len: 640 * 480 + 1, expected: 640 * 480, width: 640, height: 480 });
    assert!(err.to_string().contains("307201") && err.to_string().contains("640x480"), "{err}");
    assert!(world.render(t, &mut [], &mut []).is_err());
}

fn without_noise(name: &str, camera_file: Option<&str>) -> World {
    let path = worlds_dir().join(name);
    let mut text =
        std::fs::read_to_string(&path).unwrap().replace("depth_noise = { a_m = 0.001, b_per_m = 0.001 }", "");
    if let Some(file) = camera_file {
        text = text.replace("../cameras/realsense_d435i_ir_left.yaml", file);
    }
    World::parse(&text, &path).unwrap()
}

/// Back-projects rendered depth at each visible object's pixel through the
/// camera model and `X_WC(t)` and compares it with the ground truth.
fn backprojection_recovers_truth(world: &World) {
    let camera = world.camera();
    let scale = world.spec().depth_scale.units_per_metre();
    let mut checked = 0;
    for n in (0..720).step_by(24) {
        let t = world.frame_time(n);
        let (_, depth) = frame(world, t);
        let truth = world.truth(t);
        let X_WC = world.X_WC(t);
        for o in &truth.objects {
            let Some(view) = o.view() else { continue };
            // The truth is self-consistent: its pixel and depth back-project to its surface point.
            let p_C: Point<CameraOptical> = camera.unproject_depth(view.pixel, view.surface_C.coords().z).unwrap();
            assert!((X_WC * p_C - view.surface_W).norm() < 1e-9);
            assert!((X_WC.inverse() * view.surface_W - view.surface_C).norm() < 1e-9);
            // The rendered pixel nearest the truth pixel: its depth, back-projected, lands
            // on the surface the exact ray through that pixel meets, to the depth quantisation.
            let (u, v) = (view.pixel.u.round(), view.pixel.v.round());
            let px = Pixel::new(u, v);
            let hit = world.cast(t, px).unwrap();
            if hit.surface != Surface::Object(o.index) {
                continue; // the silhouette's edge lies between the two pixels
            }
            let raw = depth[v as usize * camera.width() as usize + u as usize];
            assert_ne!(raw, 0, "frame {n} object {}", o.index);
            let p_C: Point<CameraOptical> = camera.unproject_depth(px, raw as f64 / scale).unwrap();
            let p_W = X_WC * p_C;
            let ray_over_z = p_C.coords().coords.norm() / p_C.coords().z;
            let tolerance = 0.5 / scale * ray_over_z + 1e-6;
            let error = (p_W - hit.p_W).norm();
            assert!(error <= tolerance, "frame {n} object {}: {error} m > {tolerance} m", o.index);
            // And the truth's surface point is within the half-pixel's depth change of it.
            assert!((p_W - view.surface_W).norm() < 0.01, "frame {n} object {}", o.index);
            checked += 1;
        }
    }
    assert!(checked > 90, "only {checked} object views checked");
}

#[test]
fn rendered_depth_back_projects_to_the_true_surface() {
    backprojection_recovers_truth(&without_noise("default.toml", None));
}

#[test]
fn the_calibration_world_renders_with_the_true_extrinsic() {
    // Its configured extrinsic is wrong by centimetres; the truth and the pixels use the true one.
    backprojection_recovers_truth(&without_noise("calibration.toml", None));
}

#[test]
fn rendered_depth_back_projects_to_the_true_surface_through_distortion() {
    // TUM fr1: strong plumb_bob distortion, so a renderer ignoring it would miss by pixels.
    backprojection_recovers_truth(&without_noise("default.toml", Some("../cameras/tum_fr1_rgb.yaml")));
}

#[test]
fn same_seed_same_buffers_other_seed_other_noise() {
    let world = World::load(&worlds_dir().join("default.toml")).unwrap();
    let t = world.frame_time(17);
    let (rgb_a, depth_a) = frame(&world, t);
    let (rgb_b, depth_b) = frame(&world, t);
    assert_eq!(rgb_a, rgb_b);
    assert_eq!(depth_a, depth_b);
    let reseeded = world.clone().with_seed(world.spec().seed + 1);
    let (rgb_c, depth_c) = frame(&reseeded, t);
    assert_eq!(rgb_a, rgb_c, "the noise is in the depth only");
    let differ = depth_a.iter().zip(&depth_c).filter(|(a, c)| a != c).count();
    assert!(differ > depth_a.len() / 2, "only {differ} pixels differ");
    // Another frame time is another stream too.
    let (_, depth_d) = frame(&world, world.frame_time(18));
    assert_ne!(depth_a, depth_d);
}

#[test]
fn depth_noise_has_the_configured_sigma() {
    let noisy = World::load(&worlds_dir().join("default.toml")).unwrap();
    let clean = without_noise("default.toml", None);
    let t = noisy.frame_time(5);
    let ((_, dn), (_, dc)) = (frame(&noisy, t), frame(&clean, t));
    // Normalised residuals (noisy - clean) / sigma(z) over every pixel with depth.
    let (mut n, mut s, mut s2) = (0.0, 0.0, 0.0);
    for (&a, &c) in dn.iter().zip(&dc) {
        if c == 0 {
            assert_eq!(a, 0);
            continue;
        }
        let z = c as f64 / 1000.0;
        let sigma = 0.001 + 0.001 * z * z;
        let r = (a as f64 - c as f64) / 1000.0 / sigma;
        n += 1.0;
        s += r;
        s2 += r * r;
    }
    assert!(n > 100_000.0, "{n} pixels with depth");
    let (mean, sd) = (s / n, (s2 / n - (s / n).powi(2)).sqrt());
    // Quantisation to 1 mm adds about 0.29 mm rms, a fraction of sigma (>= 1 mm).
    assert!(mean.abs() < 0.02, "mean {mean}");
    assert!((sd - 1.0).abs() < 0.1, "sd {sd}");
}

#[test]
fn state_samples_run_at_the_state_rate_between_frames() {
    let world = World::load(&worlds_dir().join("default.toml")).unwrap();
    let (from, to) = (world.frame_time(30), world.frame_time(31)); // 1 s to 1.0333 s
    let samples: Vec<_> = world.state_samples(from, to).collect();
    let times: Vec<i64> = samples.iter().map(|s| s.t.nanos()).collect();
    assert_eq!(
        times,
        vec![1_000_000_000, 1_005_000_000, 1_010_000_000, 1_015_000_000, 1_020_000_000, 1_025_000_000, 1_030_000_000]
    );
    for s in &samples {
        assert_eq!(s.X_WB.isometry(), world.X_WB(s.t).isometry());
        // On the 1.6 m circle about the origin, facing its centre.
        let p = s.X_WB.translation().coords();
        assert!((p.xy().norm() - 1.6).abs() < 1e-9);
        let forward = s.X_WB.rotation() * Vector3::x();
        assert!((forward + p.normalize()).norm() < 1e-9);
    }
    assert_eq!(world.state_samples(to, from).count(), 0);
    assert_eq!(world.state_samples(Stamp::from_nanos(-10), Stamp::from_nanos(0)).count(), 1);
}
