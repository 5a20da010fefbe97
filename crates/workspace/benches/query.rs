#![allow(missing_docs)] // criterion_group! generates undocumented items
//! Point queries per second: a workspace of primitives (the shipped
//! table-top arm with its mesh obstacle swapped for the equal box), and the
//! same workspace with a mesh envelope of 5120 triangles (an icosphere).
//!
//! `cargo bench -p reachline-workspace --bench query -- --warm-up-time 1 --measurement-time 4`

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reachline_frames::{Base, Point};
use reachline_workspace::{Workspace, file};

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces")
}

/// The table-top arm with every shape a primitive.
fn primitive_toml() -> String {
    std::fs::read_to_string(config().join("table_top_arm.toml")).unwrap().replace(
        "shape = \"mesh\"\nfile = \"meshes/cube.obj\"\nunits = \"m\"",
        "shape = \"box\"\nsize_m = [0.2, 0.2, 0.2]",
    )
}

fn without_approach(toml: &str) -> String {
    toml[..toml.find("[approach]").expect("the example has an approach")].to_owned()
}

/// An icosphere of radius `r` about `c`, subdivided `levels` times (20 * 4^levels triangles), as OBJ text.
fn icosphere_obj(c: [f64; 3], r: f64, levels: u32) -> (String, usize) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [f64; 3]| {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|x| x / n)
    };
    v = v.into_iter().map(unit).collect();
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: usize, b: usize, v: &mut Vec<[f64; 3]>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(unit([0, 1, 2].map(|i| (v[a][i] + v[b][i]) / 2.0)));
                v.len() - 1
            })
        };
        f = f
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (midpoint(a, b, &mut v), midpoint(b, c, &mut v), midpoint(c, a, &mut v));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    let mut obj = String::new();
    for p in &v {
        writeln!(obj, "v {:?} {:?} {:?}", c[0] + r * p[0], c[1] + r * p[1], c[2] + r * p[2]).unwrap();
    }
    for t in &f {
        writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    (obj, f.len())
}

/// The primitive workspace with its shell swapped for an icosphere mesh of the same outer radius.
fn mesh_envelope(toml: &str) -> (Workspace<Base>, usize) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench_query");
    std::fs::create_dir_all(&dir).unwrap();
    let (obj, triangles) = icosphere_obj([0.0, 0.0, 0.333], 0.855, 4);
    std::fs::write(dir.join("reach_icosphere.obj"), obj).unwrap();
    let start = toml.find("[[envelope.shell]]").unwrap();
    let end = start + toml[start..].find("[[obstacle]]").unwrap();
    let mesh = "[[envelope.mesh]]\nname = \"reach\"\nfile = \"reach_icosphere.obj\"\nunits = \"m\"\n\n";
    let text = format!("{}{mesh}{}", &toml[..start], &toml[end..]);
    (file::parse(&text, &dir.join("mesh_envelope.toml")).unwrap(), triangles)
}

/// Deterministic points filling the envelope's box (a mix of every verdict).
fn points(n: usize) -> Vec<Point<Base>> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| Point::new(-0.3 + 1.2 * u(), -0.9 + 1.8 * u(), -0.05 + 1.25 * u())).collect()
}

/// A named benchmark: a workspace and the points to query.
type Case<'a> = (&'a str, &'a Workspace<Base>, &'a [Point<Base>]);

fn run(c: &mut Criterion, group: &str, cases: &[Case<'_>]) {
    let mut g = c.benchmark_group(group);
    for (name, ws, pts) in cases {
        g.throughput(Throughput::Elements(pts.len() as u64));
        g.bench_function(*name, |b| b.iter(|| pts.iter().filter(|p| ws.query(black_box(p)).is_reachable()).count()));
    }
    g.finish();
}

fn queries(c: &mut Criterion) {
    let toml = primitive_toml();
    let full = file::parse::<Base>(&toml, &config().join("bench.toml")).unwrap();
    let points_only = file::parse::<Base>(&without_approach(&toml), &config().join("bench.toml")).unwrap();
    let (mesh, triangles) = mesh_envelope(&toml);
    let (mesh_points_only, _) = mesh_envelope(&without_approach(&toml));
    let mixed = points(4096);
    let reachable: Vec<_> = mixed.iter().copied().filter(|p| full.query(p).is_reachable()).collect();
    eprintln!(
        "{} points, {} reachable in the primitive workspace; mesh envelope of {triangles} triangles",
        mixed.len(),
        reachable.len()
    );
    run(
        c,
        "primitive_workspace",
        &[
            ("mixed_points_no_approach", &points_only, &mixed),
            ("mixed_points", &full, &mixed),
            ("reachable_points_with_sweep", &full, &reachable),
        ],
    );
    run(
        c,
        "mesh_envelope_5120_triangles",
        &[
            ("mixed_points_no_approach", &mesh_points_only, &mixed),
            ("mixed_points", &mesh, &mixed),
            ("reachable_points_with_sweep", &mesh, &reachable),
        ],
    );
}

criterion_group!(benches, queries);
criterion_main!(benches);
