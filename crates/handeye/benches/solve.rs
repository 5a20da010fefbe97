//! Hand-eye solve time for 60 pose pairs, per method, and the default method's time against
//! the number of pairs (10 to 240).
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

criterion_group!(benches, solve, scaling);
criterion_main!(benches);
