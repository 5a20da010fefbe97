#![allow(missing_docs)] // criterion_group! generates undocumented items
#![allow(non_snake_case)] // monogram names (p_B, a_T) are the convention
//! What a reach query costs on the shipped Panda, per target: a capability map lookup, IK from
//! the map's seed, IK from random seeds only, and IK for a target out of reach (every seed
//! fails, the cost the map's decisive answer saves). Top-down targets (axis -z, cone 15°)
//! over a table in front of the arm; each iteration takes the next target of the set, so a
//! figure is the mean over the set.
//!
//! The map is the 5 cm, 32-direction one ([`MapSpec::default`]), built once (about 40 s on two
//! cores) and kept in the target directory; a kept map made for another URDF or spec is refused
//! by its loader and rebuilt.
//!
//! `cargo bench -p reachline-arm --bench reach`

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point3, Vector3};
use reachline_arm::ik::{self, Goal, IkOptions};
use reachline_arm::map::{self, CapabilityMap, MapAnswer, MapSpec};
use reachline_arm::{Chain, Joints, Packages, urdf};

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/example-robot-data")
}

fn panda() -> (Chain, u64) {
    let path = robots().join("robots/panda_description/urdf/panda.urdf");
    let robot = urdf::load(&path, &Packages::new().with("example-robot-data", robots())).unwrap();
    (Chain::new(robot, "panda_link0", "panda_hand_tcp", &[]).unwrap(), map::fnv1a(&std::fs::read(&path).unwrap()))
}

fn the_map(chain: &Chain, hash: u64) -> CapabilityMap {
    let spec = MapSpec::default();
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("panda-5cm-32.reachmap");
    match CapabilityMap::load(&path, chain, &spec, hash) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("building the map ({e})");
            let t = std::time::Instant::now();
            let m = CapabilityMap::build(chain, &spec, &mut |_, _| {});
            eprintln!("built in {:.1} s", t.elapsed().as_secs_f64());
            m.save(&path, hash).unwrap();
            m
        }
    }
}

fn top_down(position: Point3<f64>) -> Goal {
    Goal::Approach { position, axis: -Vector3::z_axis(), cone_rad: 15f64.to_radians() }
}

/// A 4 x 4 x 4 grid over x 0.3–0.6 m, y -0.3–0.3 m, z 0.05–0.45 m: a table in front of the arm.
fn table() -> Vec<Point3<f64>> {
    let at = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * i as f64 / 3.0;
    (0..64).map(|n| Point3::new(at(0.3, 0.6, n % 4), at(-0.3, 0.3, (n / 4) % 4), at(0.05, 0.45, n / 16))).collect()
}

/// Points inside the reach ball but 0.95 to 1.1 m from the shoulder, beyond the arm.
fn beyond() -> Vec<Point3<f64>> {
    (0..64)
        .map(|n| {
            let (r, phi) = (0.95 + 0.15 * (n % 4) as f64 / 3.0, std::f64::consts::TAU * (n / 4) as f64 / 16.0);
            Point3::new(r * phi.cos(), r * phi.sin(), 0.333)
        })
        .collect()
}

fn reach(c: &mut Criterion) {
    let (chain, hash) = panda();
    let m = the_map(&chain, hash);
    let a_T = Vector3::z_axis();
    let options = IkOptions::default();
    let table = table();
    let beyond = beyond();
    let seeds: Vec<Joints> = table
        .iter()
        .map(|p| match m.lookup(p) {
            MapAnswer::Try { seed, .. } => seed,
            MapAnswer::Unreachable => panic!("{p} on the table ruled out"),
        })
        .collect();
    // Targets solved, and the mean iterations spent on them (every seed's).
    let solved = |seeded: bool| {
        let runs: Vec<usize> = table
            .iter()
            .zip(&seeds)
            .filter_map(|(p, s)| {
                let s = [*s];
                ik::solve(&chain, &a_T, &top_down(*p), if seeded { &s } else { &[] }, &options).ok()
            })
            .map(|s| s.iterations)
            .collect();
        (runs.len(), runs.iter().sum::<usize>() as f64 / runs.len().max(1) as f64)
    };
    let ((from_map, map_iterations), (from_random, random_iterations)) = (solved(true), solved(false));
    let ruled_out = beyond.iter().filter(|p| m.lookup(p) == MapAnswer::Unreachable).count();
    let failed: Vec<usize> = beyond
        .iter()
        .filter_map(|p| ik::solve(&chain, &a_T, &top_down(*p), &[], &options).err())
        .map(|f| f.iterations)
        .collect();
    eprintln!(
        "table: {from_map} of 64 solved from the map's seed in {map_iterations:.1} iterations, {from_random} of 64 from \
         random seeds in {random_iterations:.1}; beyond the arm: {ruled_out} of 64 ruled out by the map, IK fails {} of 64 \
         after {:.0} iterations",
        failed.len(),
        failed.iter().sum::<usize>() as f64 / failed.len().max(1) as f64
    );

    let mut g = c.benchmark_group("reach");
    let mut i = 0;
    g.bench_function("map lookup (table)", |b| {
        b.iter(|| {
            i = (i + 1) % table.len();
            black_box(m.lookup(black_box(&table[i])))
        })
    });
    g.bench_function("map lookup (beyond the arm)", |b| {
        b.iter(|| {
            i = (i + 1) % beyond.len();
            black_box(m.lookup(black_box(&beyond[i])))
        })
    });
    g.bench_function("lookup + IK from the map's seed (table, top-down)", |b| {
        b.iter(|| {
            i = (i + 1) % table.len();
            let seed = match m.lookup(&table[i]) {
                MapAnswer::Try { seed, .. } => seed,
                MapAnswer::Unreachable => unreachable!(),
            };
            black_box(ik::solve(&chain, &a_T, &top_down(table[i]), &[seed], &options).is_ok())
        })
    });
    g.bench_function("IK from random seeds (table, top-down)", |b| {
        b.iter(|| {
            i = (i + 1) % table.len();
            black_box(ik::solve(&chain, &a_T, &top_down(table[i]), &[], &options).is_ok())
        })
    });
    g.sample_size(20);
    g.bench_function("IK out of reach (beyond the arm, every seed fails)", |b| {
        b.iter(|| {
            i = (i + 1) % beyond.len();
            black_box(ik::solve(&chain, &a_T, &top_down(beyond[i]), &[], &options).is_ok())
        })
    });
    g.finish();
}

criterion_group!(benches, reach);
criterion_main!(benches);
