#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Detection time on 640x480 frames of the default world at stride 2:
//! eight views around the lap in turn, the first alone, and a grey frame
//! (the prefilter alone, the floor of any frame's cost).
//!
//! `cargo bench -p reachline-detect --bench detect`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reachline_detect::{Blob, ColourBlobs};
use reachline_world::{Trajectory, World};

fn detect(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let world = World::load(&root.join("config/worlds/default.toml")).expect("shipped world");
    let mut detector = ColourBlobs::load(&root.join("config/detectors/colour_blobs.toml")).expect("shipped detector");
    let (width, height) = (world.camera().width(), world.camera().height());
    // Eight views evenly around the lap, rendered once.
    let lap_s = match world.spec().trajectory {
        Trajectory::Circle { period_s, .. } => period_s,
        _ => 24.0,
    };
    let lap = (lap_s * world.spec().frame_rate_hz).round() as u64;
    let frames: Vec<Vec<u8>> = (0..8)
        .map(|k| {
            let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
            world.render(world.frame_time(k * lap / 8), &mut rgb, &mut depth).unwrap();
            rgb
        })
        .collect();
    let mut out: Vec<Blob> = Vec::with_capacity(32);
    let mut g = c.benchmark_group("detect");
    g.throughput(Throughput::Elements(u64::from(width) * u64::from(height)));
    let mut n = 0;
    g.bench_function("default_world_640x480_stride2", |b| {
        b.iter(|| {
            n = (n + 1) % frames.len();
            detector.detect(black_box(&frames[n]), width, height, width * 3, &mut out).unwrap();
            black_box(out.len())
        })
    });
    g.bench_function("default_world_640x480_stride2_frame0", |b| {
        b.iter(|| {
            detector.detect(black_box(&frames[0]), width, height, width * 3, &mut out).unwrap();
            black_box(out.len())
        })
    });
    let grey = vec![96u8; world.rgb_len()];
    g.bench_function("grey_640x480_stride2", |b| {
        b.iter(|| {
            detector.detect(black_box(&grey), width, height, width * 3, &mut out).unwrap();
            black_box(out.len())
        })
    });
    g.finish();
}

criterion_group!(benches, detect);
criterion_main!(benches);
