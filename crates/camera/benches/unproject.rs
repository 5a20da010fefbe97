#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Back-projection speed: single pixels through each model, and whole
//! 640x480 depth images into organised point clouds through a [`RayTable`], beside a memcpy of
//! the cloud's bytes (the memory-bandwidth bound, measured in the same run).
//!
//! `cargo bench -p reachline-camera --bench unproject`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reachline_camera::file;
use reachline_camera::{Camera, DepthRange, DepthScale, ModelName, Pixel, RayTable};
use reachline_frames::{CameraOptical, Point, Vector};

fn camera(name: &str, model: Option<ModelName>) -> Camera {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cameras").join(format!("{name}.yaml"));
    file::load(&path, model).expect("shipped camera").camera
}

fn single_pixel(c: &mut Criterion) {
    let mut g = c.benchmark_group("unproject_pixel");
    for (name, model) in [
        ("realsense_d435i_ir_left", None),
        ("tum_fr1_rgb", None),
        ("rational_polynomial_example", None),
        ("fisheye_image_pipeline_ost", Some(ModelName::Equidistant)),
    ] {
        let cam = camera(name, model);
        // Near the corner, where distortion is strongest and Newton works
        // hardest (for the fisheye, a pixel about 80 degrees off axis).
        let corner = Pixel::new(cam.width() as f64 * 0.9, cam.height() as f64 * 0.85);
        g.bench_function(format!("{name}/ray_corner"), |b| {
            b.iter(|| cam.unproject_ray::<CameraOptical>(black_box(corner)).unwrap())
        });
        g.bench_function(format!("{name}/point_corner"), |b| {
            b.iter(|| cam.unproject_depth::<CameraOptical>(black_box(corner), black_box(2.0)).unwrap())
        });
        let p: Vector<CameraOptical> = cam.unproject_ray(corner).unwrap();
        let p = Point::<CameraOptical>::from_nalgebra((p.coords() * 2.0).into());
        g.bench_function(format!("{name}/project_corner"), |b| b.iter(|| cam.project(black_box(&p)).unwrap()));
    }
    g.finish();
}

fn whole_image(c: &mut Criterion) {
    let cam = camera("tum_fr1_rgb", None);
    let table = RayTable::new(&cam);
    let n = (cam.width() * cam.height()) as usize;
    // A plausible depth image: a slanted plane with a hole every 13 pixels.
    let depth_u16: Vec<u16> = (0..n).map(|i| if i % 13 == 0 { 0 } else { 5000 + (i % 640) as u16 * 20 }).collect();
    let depth_f32: Vec<f32> = depth_u16.iter().map(|&d| if d == 0 { f32::NAN } else { d as f32 / 5000.0 }).collect();
    let mut cloud = vec![[0.0f32; 3]; n];
    let range = DepthRange::new(0.1, 10.0).unwrap();

    let mut g = c.benchmark_group("unproject_image_640x480");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("u16_tum_scale", |b| {
        b.iter(|| table.backproject_u16(black_box(&depth_u16), DepthScale::TUM, &range, black_box(&mut cloud)).unwrap())
    });
    g.bench_function("f32_metres", |b| {
        b.iter(|| table.backproject_f32(black_box(&depth_f32), &range, black_box(&mut cloud)).unwrap())
    });
    // The memory-bandwidth bound, in the same run: copying the cloud's bytes (12 per pixel)
    // writes what back-projection writes and reads more than its 2 (depth) + 8 (ray) per pixel.
    let source = cloud.clone();
    g.bench_function("memcpy_cloud_bytes", |b| b.iter(|| black_box(&mut cloud).copy_from_slice(black_box(&source))));
    g.finish();

    let mut g = c.benchmark_group("ray_table_build");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("tum_fr1_rgb_640x480", |b| b.iter(|| RayTable::new(black_box(&cam))));
    g.finish();
}

criterion_group!(benches, single_pixel, whole_image);
criterion_main!(benches);
