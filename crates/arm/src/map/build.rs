//! Building a map: the reach ball from random configurations, then every voxel centre inside
//! it solved for every direction, layer by layer on two threads.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use nalgebra::{Point3, Unit, Vector3};

use super::{BuiltFor, CapabilityMap, Grid, MAX_DIRECTIONS, MapSpec, NO_SEED, fibonacci_directions};
use crate::chain::{Chain, Joints};
use crate::ik::{self, Goal, IkOptions};

/// Random configurations whose tool distance from the base estimates the reach.
pub const REACH_SAMPLES: u64 = 20_000;

/// The sampled reach is grown by this factor: sampling only ever underestimates it.
pub const REACH_MARGIN: f64 = 1.05;

/// The position-only solve, which alone leaves a voxel empty, tries this many times the
/// random seeds of each direction's solve.
pub const EMPTY_SEEDS_FACTOR: usize = 4;

/// Spacing of the voxels' random seed indices: room for every seed a voxel draws.
const RANDOM_STRIDE: u64 = 1 << 16;

/// Worker threads: the machine this targets has two cores.
const THREADS: usize = 2;

/// The reach ball's radius about the base origin: [`REACH_MARGIN`] times the tool point's
/// largest distance over [`REACH_SAMPLES`] random configurations (the same ones the workspace's
/// reach ball uses).
pub fn sampled_reach_m(chain: &Chain) -> f64 {
    let far = (0..REACH_SAMPLES)
        .map(|i| chain.tool_pose(&ik::random_configuration(chain, 1_000_000 + i)).translation.vector.norm())
        .fold(0.0, f64::max);
    REACH_MARGIN * far
}

/// One z layer's result: masks in layer order, and the seed of each voxel that has one.
struct Layer {
    masks: Vec<u64>,
    seeds: Vec<(usize, Joints)>,
}

impl CapabilityMap {
    /// Builds the map of `chain` for `spec`, calling `progress(done, total)` now and then with
    /// the voxels solved so far out of those inside the reach ball (and once at the end).
    ///
    /// Each voxel centre is first solved for position alone (any axis); a centre out of reach
    /// costs that one failed solve instead of one per direction. Each direction's solve is
    /// seeded with the same direction's solution at the previous voxel along x and along y,
    /// then the voxel's own solution for its nearest direction solved so far, then the
    /// position-only solution, then the solver's random seeds. Layers are independent
    /// of each other, so the map is the same whichever thread solved which layer.
    ///
    /// # Panics
    /// If `spec.voxel_m` is not positive and finite, or `spec.directions` is not 1 to
    /// [`MAX_DIRECTIONS`] (a configuration loader checks these first).
    pub fn build(chain: &Chain, spec: &MapSpec, progress: &mut dyn FnMut(usize, usize)) -> CapabilityMap {
        assert!(spec.voxel_m.is_finite() && spec.voxel_m > 0.0, "voxel_m {} must be positive", spec.voxel_m);
        assert!(
            (1..=MAX_DIRECTIONS).contains(&spec.directions),
            "{} directions: 1 to {MAX_DIRECTIONS}",
            spec.directions
        );
        let directions = fibonacci_directions(spec.directions);
        let grid = Grid::around_ball(sampled_reach_m(chain), spec.voxel_m);
        let total = (0..grid.len()).filter(|&v| grid.in_ball(&grid.centre(grid.cell(v)))).count();
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let mut layers: Vec<(usize, Layer)> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..THREADS)
                .map(|_| {
                    s.spawn(|| {
                        let mut out = Vec::new();
                        loop {
                            let k = next.fetch_add(1, Ordering::Relaxed);
                            if k >= grid.dims[2] {
                                return out;
                            }
                            out.push((k, solve_layer(chain, spec, &grid, &directions, k, &done)));
                        }
                    })
                })
                .collect();
            while !workers.iter().all(|w| w.is_finished()) {
                progress(done.load(Ordering::Relaxed), total);
                std::thread::sleep(Duration::from_millis(50));
            }
            workers
                .into_iter()
                .flat_map(|w| w.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
                .collect()
        });
        progress(total, total);
        layers.sort_by_key(|(k, _)| *k);
        let per_layer = grid.dims[0] * grid.dims[1];
        let mut masks = Vec::with_capacity(grid.len());
        let mut slots = vec![NO_SEED; grid.len()];
        let mut seeds = Vec::new();
        for (k, layer) in layers {
            masks.extend_from_slice(&layer.masks);
            for (v, q) in layer.seeds {
                slots[k * per_layer + v] = (seeds.len() / chain.dof()) as u32;
                seeds.extend(q.as_slice().iter().zip(chain.joints()).map(|(&x, joint)| to_f32_within(x, joint.limits)));
            }
        }
        let built_for = BuiltFor {
            base: chain.robot.links[chain.base].name.clone(),
            tool: chain.robot.links[chain.tool].name.clone(),
            joints: chain.joints().map(|j| j.name.clone()).collect(),
            cone_rad: spec.cone_rad,
            a_T: spec.a_T,
            seed_axis: spec.seed_axis,
        };
        CapabilityMap { built_for, grid, directions, masks, slots, seeds }
    }
}

/// `x` as f32, nudged by one ulp where rounding would put a value at a limit outside it (a
/// solution clamped to the limit, say), so a loaded seed is within the limits exactly.
fn to_f32_within(x: f64, limits: Option<crate::robot::Limits>) -> f32 {
    let mut v = x as f32;
    if let Some(l) = limits {
        if (v as f64) > l.upper {
            v = v.next_down();
        }
        if (v as f64) < l.lower {
            v = v.next_up();
        }
    }
    v
}

/// Solves z layer `k`, counting each voxel inside the ball into `done`.
fn solve_layer(
    chain: &Chain,
    spec: &MapSpec,
    grid: &Grid,
    directions: &[Unit<Vector3<f64>>],
    k: usize,
    done: &AtomicUsize,
) -> Layer {
    let [nx, ny, _] = grid.dims;
    let nd = directions.len();
    // Each direction's solution at every voxel of the previous row (y - 1) and of this one.
    let mut above: Vec<Option<Joints>> = vec![None; nx * nd];
    let mut row: Vec<Option<Joints>> = vec![None; nx * nd];
    let mut layer = Layer { masks: vec![0; nx * ny], seeds: Vec::new() };
    for j in 0..ny {
        for i in 0..nx {
            row[i * nd..(i + 1) * nd].fill(None);
            let c = grid.centre([i, j, k]);
            if !grid.in_ball(&c) {
                continue;
            }
            let (done_row, rest) = row.split_at_mut(i * nd);
            let left = if i > 0 { &done_row[(i - 1) * nd..] } else { &[][..] };
            let up = &above[i * nd..(i + 1) * nd];
            let key = grid.index([i, j, k]) as u64;
            let (mask, seed) = solve_voxel(chain, spec, key, &c, directions, left, up, &mut rest[..nd]);
            layer.masks[i + nx * j] = mask;
            if let Some(q) = seed {
                layer.seeds.push((i + nx * j, q));
            }
            done.fetch_add(1, Ordering::Relaxed);
        }
        std::mem::swap(&mut above, &mut row);
    }
    layer
}

/// Solves voxel centre `c` for every direction, from its neighbours' solutions `left` and `up`
/// (one per direction each, or empty), writing its own into `out`; returns the mask and the
/// seed to keep (the solution of the solved direction nearest `spec.seed_axis`).
///
/// The random seeds are drawn for this voxel (`key`), not the same few everywhere: a voxel left
/// empty rules points out, and with the same seeds everywhere one unlucky pair would leave a
/// whole region empty, each empty voxel denying its neighbours a seed (the UR10's 5 cm map had
/// such holes, around points the arm reaches easily). The position-only solve, which alone
/// decides that a voxel is empty, gets [`EMPTY_SEEDS_FACTOR`] times as many.
#[allow(clippy::too_many_arguments)] // one voxel's inputs, called from one place
fn solve_voxel(
    chain: &Chain,
    spec: &MapSpec,
    key: u64,
    c: &Point3<f64>,
    directions: &[Unit<Vector3<f64>>],
    left: &[Option<Joints>],
    up: &[Option<Joints>],
    out: &mut [Option<Joints>],
) -> (u64, Option<Joints>) {
    let any = |s: &[Option<Joints>]| s.iter().flatten().next().copied();
    let random = |s: usize| ik::random_configuration(chain, key.wrapping_mul(RANDOM_STRIDE).wrapping_add(s as u64));
    let own_random = IkOptions { random_seeds: 0, ..spec.ik };
    let near: Vec<Joints> = [any(left), any(up)]
        .into_iter()
        .flatten()
        .chain((0..EMPTY_SEEDS_FACTOR * spec.ik.random_seeds).map(random))
        .collect();
    let anywhere = Goal::Approach { position: *c, axis: Vector3::z_axis(), cone_rad: std::f64::consts::PI };
    let Ok(reached) = ik::solve(chain, &spec.a_T, &anywhere, &near, &own_random) else { return (0, None) };
    let mut mask = 0;
    for (d, axis) in directions.iter().enumerate() {
        let own = (0..d)
            .filter(|&e| out[e].is_some())
            .max_by(|&a, &b| directions[a].dot(axis).total_cmp(&directions[b].dot(axis)))
            .and_then(|e| out[e]);
        let seeds: Vec<Joints> = [left.get(d).copied().flatten(), up.get(d).copied().flatten(), own, Some(reached.q)]
            .into_iter()
            .flatten()
            .chain(
                (0..spec.ik.random_seeds)
                    .map(|s| random(EMPTY_SEEDS_FACTOR * spec.ik.random_seeds + d * spec.ik.random_seeds + s)),
            )
            .collect();
        let goal = Goal::Approach { position: *c, axis: *axis, cone_rad: spec.cone_rad };
        if let Ok(s) = ik::solve(chain, &spec.a_T, &goal, &seeds, &own_random) {
            mask |= 1 << d;
            out[d] = Some(s.q);
        }
    }
    let nearest = (0..directions.len())
        .filter(|&d| out[d].is_some())
        .max_by(|&a, &b| directions[a].dot(&spec.seed_axis).total_cmp(&directions[b].dot(&spec.seed_axis)));
    (mask, nearest.and_then(|d| out[d]))
}
