//! Hand-eye solve time for 60 pose pairs, per method, the default method's time against
//! the number of pairs (10 to 240), and the image-based solve's against the number of views.
//!
//! `cargo bench -p reachline-handeye --bench solve`
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use reachline_handeye::synthetic::{Scenario, generate};
use reachline_handeye::{Method, NoProgress, Options, Setup, TranslationPrior, calibrate};

fn solve(c: &mut Criterion) {
    let data = generate(&Scenario { pairs: 60, rot_noise_deg: 0.2, trans_noise_m: 0.002, outlier_fraction: 0.1 }, 7);
    let mut g = c.benchmark_group("calibrate_60_pairs");
    g.sample_size(20);
    for method in Method::ALL {
        let options = Options { method, ..Options::default() };
        g.bench_function(method.name(), |b| {
            b.iter(|| calibrate(black_box(&data.pairs), Setup::EyeInHand, &options, &mut NoProgress).unwrap())
        });
    }
    let t = data.X_true.translation.vector;
    let prior = TranslationPrior { nominal_m: [t.x + 0.003, t.y, t.z], radius_m: 0.01 };
    let options = Options { prior: Some(prior), ..Options::default() };
    g.bench_function("reachline_with_prior", |b| {
        b.iter(|| calibrate(black_box(&data.pairs), Setup::EyeInHand, &options, &mut NoProgress).unwrap())
    });
    g.finish();
}

/// The default method from 10 to 240 pairs (same noise and outlier share).
fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("calibrate_default_by_pairs");
    g.sample_size(10);
    for pairs in [10usize, 30, 60, 120, 240] {
        let data = generate(&Scenario { pairs, rot_noise_deg: 0.2, trans_noise_m: 0.002, outlier_fraction: 0.1 }, 7);
        let options = Options::default();
        g.bench_function(pairs.to_string(), |b| {
            b.iter(|| calibrate(black_box(&data.pairs), Setup::EyeInHand, &options, &mut NoProgress).unwrap())
        });
    }
    g.finish();
}

/// The image-based solve (PnP, the pose-pair start, the reprojection bundle adjustment) at 10, 20
/// and 30 views of a 6 x 6 AprilGrid (up to 144 points a view), 0.5 px and a precise robot.
fn images(c: &mut Criterion) {
    use reachline_camera::{Camera, Intrinsics, ModelName};
    use reachline_handeye::synthetic::{ViewScenario, generate_views};
    use reachline_handeye::{Board, ImageOptions, Layout, calibrate_images};
    let d = ModelName::PlumbBob.with_coefficients(&[-0.12, 0.08, 0.0007, -0.0004, 0.0]).unwrap();
    let camera = Camera::new(640, 480, Intrinsics::new(610.0, 608.0, 321.0, 238.5), d).unwrap();
    let board = Board::new(Layout::AprilGrid { rows: 6, cols: 6, size_m: 0.04, spacing: 0.3 }).unwrap();
    let mut g = c.benchmark_group("calibrate_images_by_views");
    g.sample_size(10);
    for views in [10usize, 20, 30] {
        let sc = ViewScenario { views, pixel_sigma_px: 0.5, robot_rot_deg: 0.002, robot_trans_m: 0.00002 };
        let data = generate_views(&sc, &board, &camera, 7);
        let options = ImageOptions::default();
        g.bench_function(views.to_string(), |b| {
            b.iter(|| {
                calibrate_images(black_box(&data.views), &board, &camera, Setup::EyeInHand, &options, &mut NoProgress)
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, solve, scaling, images);
criterion_main!(benches);
