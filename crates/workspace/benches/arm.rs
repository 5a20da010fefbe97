#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Verdicts from the arm's URDF, per target, on the default pipeline's workspace
//! (config/workspaces/mobile_ur10.toml: a UR10 with its capability map), by how the verdict is
//! reached: a solution found (and checked for collisions), ruled out by the map in O(1), beyond
//! the reach ball, the solver trying every seed, and the same reachable targets without the map.
//!
//! `cargo bench -p reachline-workspace --bench arm -- --warm-up-time 1 --measurement-time 4`

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reachline_frames::{Base, Point};
use reachline_workspace::{DecidedBy, Reason, Workspace, file};

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces")
}

/// Targets in front of and around the robot, sorted by how their verdict is reached.
fn classes(ws: &Workspace<Base>) -> Vec<(&'static str, Vec<Point<Base>>)> {
    let (mut reachable, mut map, mut beyond, mut solver) = (vec![], vec![], vec![], vec![]);
    for i in 0..40 {
        for j in 0..30 {
            for k in 0..6 {
                let p = Point::new(-1.5 + 0.1 * i as f64, -1.5 + 0.1 * j as f64, -0.4 + 0.25 * k as f64);
                let class = match ws.query(&p).reason {
                    None => &mut reachable,
                    Some(Reason::NoIkSolution(m)) => match m.decided_by {
                        DecidedBy::Map => &mut map,
                        DecidedBy::BeyondReach => &mut beyond,
                        DecidedBy::Solver => &mut solver,
                    },
                    Some(_) => continue,
                };
                if class.len() < 64 {
                    class.push(p);
                }
            }
        }
    }
    vec![("reachable", reachable), ("ruled_out_by_map", map), ("beyond_reach", beyond), ("solver_fails", solver)]
}

fn bench(c: &mut Criterion) {
    let ws: Workspace<Base> = file::load(&config().join("mobile_ur10.toml")).unwrap();
    let toml = std::fs::read_to_string(config().join("mobile_ur10.toml")).unwrap();
    let cut = toml.find("[arm.map]").expect("the workspace has a map");
    let end = toml[cut..].find("\n\n").map_or(toml.len(), |e| cut + e);
    let no_map = format!("{}{}", &toml[..cut], &toml[end..]);
    let ws_no_map: Workspace<Base> = file::parse(&no_map, &config().join("mobile_ur10.toml")).unwrap();
    let mut g = c.benchmark_group("arm");
    let sets = classes(&ws);
    for (name, points) in &sets {
        if points.is_empty() {
            continue;
        }
        g.throughput(Throughput::Elements(points.len() as u64));
        g.bench_function(format!("{name}/{}", points.len()), |b| {
            b.iter(|| points.iter().map(|p| black_box(ws.query(black_box(p))).is_reachable() as u32).sum::<u32>())
        });
    }
    let reachable = &sets[0].1;
    g.throughput(Throughput::Elements(reachable.len() as u64));
    g.bench_function(format!("reachable_without_map/{}", reachable.len()), |b| {
        b.iter(|| reachable.iter().map(|p| black_box(ws_no_map.query(black_box(p))).is_reachable() as u32).sum::<u32>())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
