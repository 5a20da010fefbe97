#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Detection time on 640x480 frames of the default world at stride 2:
//! eight views around the lap in turn, the first alone, and a grey frame
//! (the prefilter alone, the floor of any frame's cost); and the shipped detector (320 samples
//! across) at 320x240, 640x480 and 1280x720.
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
    let lap_s = match world.spec().trajectory {
        Trajectory::Circle { period_s, .. } => period_s,
        _ => 24.0,
    };
    let lap = (lap_s * world.spec().frame_rate_hz).round() as u64;
    let frames = eight_views(&world, lap);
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

    // The shipped detector (320 samples across) at the bench's three frame sizes, eight views
    // each: its work per frame against the pixels, as in the pipeline bench's end-to-end rows.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench_detect");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root.join("config/worlds/default.toml")).unwrap();
    let mut g = c.benchmark_group("detect_shipped_by_size");
    for (w, h) in [(320u32, 240u32), (640, 480), (1280, 720)] {
        // The D435i's intrinsics scaled: the same field of view at every size.
        let s = f64::from(w) / 640.0;
        let (f, cx, cy) = (385.7544860839844 * s, 323.1204833984375 * s, 236.7432098388672 * s);
        let camera = dir.join(format!("camera_{w}x{h}.yaml"));
        std::fs::write(
            &camera,
            format!(
                "image_width: {w}\nimage_height: {h}\ncamera_name: bench\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [{f}, 0.0, {cx}, 0.0, {f}, {cy}, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
            ),
        )
        .unwrap();
        let text = text.replace("\"../cameras/realsense_d435i_ir_left.yaml\"", &format!("{camera:?}"));
        let world = World::parse(&text, &root.join("config/worlds/default.toml")).expect("the scaled world");
        let frames = eight_views(&world, lap);
        g.throughput(Throughput::Elements(u64::from(w) * u64::from(h)));
        let mut n = 0;
        g.bench_function(format!("{w}x{h}"), |b| {
            b.iter(|| {
                n = (n + 1) % frames.len();
                detector.detect(black_box(&frames[n]), w, h, w * 3, &mut out).unwrap();
                black_box(out.len())
            })
        });
    }
    g.finish();
}

/// The RGB of eight views evenly around a lap of `lap` frames, rendered once.
fn eight_views(world: &World, lap: u64) -> Vec<Vec<u8>> {
    (0..8)
        .map(|k| {
            let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
            world.render(world.frame_time(k * lap / 8), &mut rgb, &mut depth).unwrap();
            rgb
        })
        .collect()
}

criterion_group!(benches, detect);
criterion_main!(benches);
