//! A capability map (Zacharias, Borst and Hirzinger, "Capturing robot workspace structure:
//! representing robot capabilities", IROS 2007; the Reuleaux package for MoveIt): for each voxel
//! of a grid around the base, which of a fixed set of approach directions the tool can reach the
//! voxel's centre along, and one configuration that does.
//!
//! A [`lookup`](CapabilityMap::lookup) is O(1): it rules a point out for certain where the map
//! holds no solution near it, and otherwise hands the solver a seed that is already close, so
//! the solver's iterations go to targets that can succeed. [`build`](CapabilityMap::build) makes
//! a map, [`save`](CapabilityMap::save) and [`load`](CapabilityMap::load) keep it on disk
//! (`file.rs` documents the format).

mod build;
mod directions;
mod error;
mod file;
mod grid;

use nalgebra::{Point3, Unit, Vector3};

use crate::chain::{Joints, MAX_CHAIN_JOINTS};
use crate::ik::IkOptions;

pub use build::{REACH_MARGIN, REACH_SAMPLES, sampled_reach_m};
pub use directions::{cap_radius, fibonacci_directions};
pub use error::{Corruption, MapError, MapField};
pub use file::{FORMAT_VERSION, MAGIC, fnv1a};
pub use grid::{Cell, Grid};

/// The most approach directions a map samples: one bit each in a voxel's `u64` mask.
pub const MAX_DIRECTIONS: usize = 64;

/// What a map samples, and how hard it tries at each sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSpec {
    /// Voxel edge, metres.
    pub voxel_m: f64,
    /// Approach directions per voxel ([`fibonacci_directions`]), 1 to [`MAX_DIRECTIONS`].
    pub directions: usize,
    /// The tilt each direction's solve allows, radians. [`cap_radius`] of `directions` (the
    /// default) lets each direction stand for the axes around it, so a point the tool reaches
    /// with any axis shows up under some direction; 0 asks for the sampled axes exactly.
    pub cone_rad: f64,
    /// The tool axis in the tool frame (the one that points along the approach).
    pub a_T: Unit<Vector3<f64>>,
    /// The approach the kept seed is for (base frame): each voxel keeps the solution of its
    /// solved direction nearest this axis. A seed for another axis must turn the wrist the whole
    /// way round and is no better than a random one (on the Panda, top-down targets converged
    /// from random seeds in 19 µs and from an upward-pointing seed in 25 µs).
    pub seed_axis: Unit<Vector3<f64>>,
    /// The solver's options for each sample.
    pub ik: IkOptions,
}

impl Default for MapSpec {
    /// 5 cm voxels, 32 directions with their cap radius as the cone, tool axis +z, seeds for a
    /// top-down approach (-z), and the solver's defaults but for 2 random seeds instead of 10.
    /// With a neighbour's solution as the first seed almost every solvable sample converges
    /// from it, so random seeds are paid nearly only by samples that fail: on the Panda, 10
    /// seeds take three times as long (150 s against 50 s on two cores) to solve 5 % more
    /// (voxel, direction) pairs, nearly all at full stretch, where an inner neighbour already
    /// keeps a point from being ruled out. A seed creeping toward a solution is followed to the
    /// end (`creep_gain` 0): the map is built once, and each voxel it misses can rule a
    /// reachable point out.
    fn default() -> MapSpec {
        MapSpec {
            voxel_m: 0.05,
            directions: 32,
            cone_rad: cap_radius(32),
            a_T: Vector3::z_axis(),
            seed_axis: -Vector3::z_axis(),
            ik: IkOptions { random_seeds: 2, creep_gain: 0.0, ..IkOptions::default() },
        }
    }
}

/// What the map says about a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapAnswer {
    /// Out of reach: outside the reach ball, or no voxel within one of the point's holds a
    /// solution. Decisive: no IK needs to be tried.
    Unreachable,
    /// Maybe reachable: solve, starting from `seed`.
    Try {
        /// A configuration solving a sample at the point's voxel, or at the neighbouring voxel
        /// nearest the point when the point's own voxel has none: the solved direction's
        /// nearest [`MapSpec::seed_axis`].
        seed: Joints,
        /// The share of directions solved at the point's own voxel (0 when only a neighbour
        /// holds a solution).
        fraction: f64,
    },
}

/// A horizontal layer of the map, for a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// The layer's centre height, metres (base frame).
    pub z_m: f64,
    /// The voxel centres' x, metres, one per column.
    pub x_m: Vec<f64>,
    /// The voxel centres' y, metres, one per row.
    pub y_m: Vec<f64>,
    /// The share of directions solved, row by row: `fraction[row * x_m.len() + column]`.
    pub fraction: Vec<f64>,
}

/// What the map was built for, kept to be checked when it is loaded.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BuiltFor {
    pub base: String,
    pub tool: String,
    pub joints: Vec<String>,
    pub cone_rad: f64,
    pub a_T: Unit<Vector3<f64>>,
    pub seed_axis: Unit<Vector3<f64>>,
}

/// The map: per voxel a bitmask of the directions solved at its centre and, where any is, one
/// configuration that solves one of them (the one nearest [`MapSpec::seed_axis`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CapabilityMap {
    pub(crate) built_for: BuiltFor,
    pub(crate) grid: Grid,
    pub(crate) directions: Vec<Unit<Vector3<f64>>>,
    /// Bit `d` set: direction `d` was solved at the voxel's centre.
    pub(crate) masks: Vec<u64>,
    /// Per voxel, its seed's index in `seeds` (in `dof` values), or [`NO_SEED`].
    pub(crate) slots: Vec<u32>,
    /// The seeds, `dof` values each, in voxel order. f32 keeps a 5 cm Panda map about 1 MB;
    /// a seed only needs to be near a solution.
    pub(crate) seeds: Vec<f32>,
}

pub(crate) const NO_SEED: u32 = u32::MAX;

impl CapabilityMap {
    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The approach directions, in mask bit order (base frame).
    pub fn directions(&self) -> &[Unit<Vector3<f64>>] {
        &self.directions
    }

    /// The cone each direction's solve allowed, radians.
    pub fn cone_rad(&self) -> f64 {
        self.built_for.cone_rad
    }

    /// The tool axis it was built for, tool frame.
    pub fn a_T(&self) -> Unit<Vector3<f64>> {
        self.built_for.a_T
    }

    /// The approach its seeds are for, base frame.
    pub fn seed_axis(&self) -> Unit<Vector3<f64>> {
        self.built_for.seed_axis
    }

    /// The chain's joint count.
    pub fn dof(&self) -> usize {
        self.built_for.joints.len()
    }

    /// The base link's name.
    pub fn base_link(&self) -> &str {
        &self.built_for.base
    }

    /// The tool link's name.
    pub fn tool_link(&self) -> &str {
        &self.built_for.tool
    }

    /// The chain's moving joints' names, base first.
    pub fn joint_names(&self) -> &[String] {
        &self.built_for.joints
    }

    /// Voxel `index`'s direction mask.
    pub fn mask(&self, index: usize) -> u64 {
        self.masks[index]
    }

    /// How many voxels hold at least one solution.
    pub fn reachable_voxels(&self) -> usize {
        self.masks.iter().filter(|&&m| m != 0).count()
    }

    /// The share of directions solved at voxel `index`, in [0, 1].
    pub fn fraction(&self, index: usize) -> f64 {
        self.masks[index].count_ones() as f64 / self.directions.len() as f64
    }

    /// The share of directions solved at the voxel holding `p_B` (0 outside the grid).
    pub fn fraction_at(&self, p_B: &Point3<f64>) -> f64 {
        self.grid.cell_of(p_B).map_or(0.0, |c| self.fraction(self.grid.index(c)))
    }

    /// Voxel `index`'s seed, if it holds a solution.
    pub fn seed(&self, index: usize) -> Option<Joints> {
        let slot = self.slots[index];
        (slot != NO_SEED).then(|| {
            let n = self.dof();
            let mut q = [0.0; MAX_CHAIN_JOINTS];
            for (v, &s) in q.iter_mut().zip(&self.seeds[slot as usize * n..(slot as usize + 1) * n]) {
                *v = s as f64;
            }
            Joints::from_slice(&q[..n])
        })
    }

    /// What the map says about `p_B` (base frame), in O(1).
    ///
    /// The rule for [`MapAnswer::Unreachable`] inside the ball: neither the point's voxel nor
    /// any of its 26 neighbours holds a solution. Every voxel centre that does is then at least
    /// 1.5 voxels from the point along some axis (the point is within half a voxel of its own
    /// centre, the nearest such centre two voxels from that). The set of positions the tool
    /// reaches with an axis near a given one is a solid region whose boundary moves smoothly
    /// with the axis, so a reachable point normally has sampled centres with solutions well
    /// within 1.5 voxels of it. The risk is a false verdict where that fails: a reachable region
    /// thinner than the voxel (the shell at full stretch, a pocket between joint limits), or
    /// samples the map's solver missed (it tries few seeds, see [`MapSpec::ik`]).
    /// `tests/map.rs` counts the reachable points ruled out: none of 20,000 random
    /// configurations' tool points nor of 500 at full stretch on the Panda's 5 cm map, none of
    /// 200 and 100 on a 10 cm map of 16 directions. Coarser voxels or fewer directions raise
    /// the risk.
    pub fn lookup(&self, p_B: &Point3<f64>) -> MapAnswer {
        if !self.grid.in_ball(p_B) {
            return MapAnswer::Unreachable;
        }
        let Some(c) = self.grid.cell_of(p_B) else { return MapAnswer::Unreachable };
        let v = self.grid.index(c);
        if self.masks[v] != 0 {
            return match self.seed(v) {
                Some(seed) => MapAnswer::Try { seed, fraction: self.fraction(v) },
                None => MapAnswer::Unreachable, // not made by build nor accepted by load
            };
        }
        let mut nearest: Option<(f64, usize)> = None;
        for dk in -1..=1_isize {
            for dj in -1..=1_isize {
                for di in -1..=1_isize {
                    let n = [c[0].checked_add_signed(di), c[1].checked_add_signed(dj), c[2].checked_add_signed(dk)];
                    let [Some(i), Some(j), Some(k)] = n else { continue };
                    if i >= self.grid.dims[0] || j >= self.grid.dims[1] || k >= self.grid.dims[2] {
                        continue;
                    }
                    let w = self.grid.index([i, j, k]);
                    if self.masks[w] == 0 {
                        continue;
                    }
                    let d2 = (self.grid.centre([i, j, k]) - p_B).norm_squared();
                    if nearest.is_none_or(|(best, _)| d2 < best) {
                        nearest = Some((d2, w));
                    }
                }
            }
        }
        match nearest.and_then(|(_, w)| self.seed(w)) {
            Some(seed) => MapAnswer::Try { seed, fraction: 0.0 },
            None => MapAnswer::Unreachable,
        }
    }

    /// The layer of voxels holding height `z` (base frame), or `None` outside the grid.
    pub fn slice_z(&self, z: f64) -> Option<Slice> {
        let g = &self.grid;
        let f = (z - g.p_BG.z) / g.voxel_m;
        if !(f >= 0.0 && f < g.dims[2] as f64) {
            return None;
        }
        let k = f as usize;
        let [nx, ny, _] = g.dims;
        let x_m = (0..nx).map(|i| g.centre([i, 0, k]).x).collect();
        let y_m = (0..ny).map(|j| g.centre([0, j, k]).y).collect();
        let fraction =
            (0..ny).flat_map(|j| (0..nx).map(move |i| [i, j, k])).map(|c| self.fraction(g.index(c))).collect();
        Some(Slice { z_m: g.centre([0, 0, k]).z, x_m, y_m, fraction })
    }
}
