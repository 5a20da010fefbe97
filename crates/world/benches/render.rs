#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Render time of one 640x480 RGB-D frame of the default world.
//!
//! `cargo bench -p reachline-world --bench render`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reachline_world::World;

fn load_default() -> World {
    World::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml")).expect("shipped world")
}

fn render(c: &mut Criterion) {
    let world = load_default();
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let mut g = c.benchmark_group("render");
    g.throughput(Throughput::Elements(world.depth_len() as u64));
    let mut n = 0u64;
    g.bench_function("default_world_640x480_rgbd", |b| {
        b.iter(|| {
            n = (n + 1) % 720; // a lap's worth of frames: a different view every time
            world.render(black_box(world.frame_time(n)), &mut rgb, &mut depth).unwrap()
        })
    });
    let noiseless = World::parse(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml"))
            .unwrap()
            .replace("depth_noise = { a_m = 0.001, b_per_m = 0.001 }", ""),
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/worlds/default.toml"),
    )
    .unwrap();
    g.bench_function("default_world_640x480_rgbd_no_noise", |b| {
        b.iter(|| {
            n = (n + 1) % 720;
            noiseless.render(black_box(noiseless.frame_time(n)), &mut rgb, &mut depth).unwrap()
        })
    });
    g.bench_function("truth", |b| {
        b.iter(|| {
            n = (n + 1) % 720;
            world.truth(black_box(world.frame_time(n)))
        })
    });
    g.finish();
    c.bench_function("load_default_world", |b| b.iter(load_default));
}

criterion_group!(benches, render);
criterion_main!(benches);
