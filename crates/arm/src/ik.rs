//! Numerical inverse kinematics: damped least squares with joint limits, from several seeds.
//!
//! Each iteration solves `(J Jᵀ + λ² I) y = e`, `Δq = Jᵀ y` on the 6×6 system (no allocation
//! whatever the chain's length), with the damping `λ² = ½‖e‖² + λ₀²` of Sugihara's
//! Levenberg–Marquardt method (IEEE T-RO 2011): large far from the goal, where a pseudo-inverse
//! step overshoots, and vanishing at it, so convergence is quadratic near a solution. Steps are
//! capped at [`MAX_STEP_RAD`] and joints clamped into their limits after each step. Rotation
//! errors are weighted by [`IkOptions::rotation_weight_m`] (metres per radian) so the position
//! and orientation parts of the error are comparable.
//!
//! Why numerical: the shipped Panda has seven joints (no closed form without fixing one), and
//! one solver for every URDF keeps a user's own arm on the same path as the shipped ones. An
//! analytic UR solver would be faster per call, but with the capability map's seeds the
//! numerical one converges in a few iterations, which keeps the reach stage within its budget.
//!
//! Seeds: the caller's first (the capability map's stored solution, say), then deterministic
//! pseudo-random configurations within the limits, so a verdict never depends on the run.

use nalgebra::{Isometry3, Matrix6, Point3, Unit, Vector3, Vector6};

use crate::chain::{Chain, Joints, MAX_CHAIN_JOINTS};

/// The largest change of any joint in one iteration, radians (or metres for a prismatic joint).
pub const MAX_STEP_RAD: f64 = 0.4;

/// Iterations over which [`IkOptions::creep_gain`] is measured.
pub const CREEP_WINDOW: usize = 10;

/// What the tool must do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Reach this tool pose `X_BT` exactly.
    Pose(Isometry3<f64>),
    /// Put the tool point at `position` with the tool axis within `cone_rad` of `axis` (both in
    /// the base frame); the roll about the axis is free.
    Approach {
        /// Where the tool point must be.
        position: Point3<f64>,
        /// The direction the tool axis should point (unit).
        axis: Unit<Vector3<f64>>,
        /// The tilt allowed away from `axis`, radians (0: exactly along it).
        cone_rad: f64,
    },
}

/// How hard the solver tries and what counts as solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Iterations per seed.
    pub max_iterations: usize,
    /// Random seeds tried after the caller's.
    pub random_seeds: usize,
    /// Solved when the tool point is this close, metres.
    pub position_tolerance_m: f64,
    /// Solved when the tool axis (or pose) is this close, radians.
    pub angle_tolerance_rad: f64,
    /// Metres of error one radian of rotation error counts as.
    pub rotation_weight_m: f64,
    /// Keep every joint within its limits (off only to ask whether the limits are why it fails).
    pub respect_limits: bool,
    /// A seed whose error falls by less than this share over [`CREEP_WINDOW`] iterations is
    /// abandoned (0: never). Damped least squares toward a point just beyond the arm's reach
    /// keeps creeping toward the boundary by a fraction of a percent a step, and would spend
    /// every iteration of every seed; near a solution it converges quadratically instead.
    pub creep_gain: f64,
    /// Solutions the caller's test may refuse ([`solve_where`]) before the solver gives up: a
    /// target whose solutions all collide would otherwise cost every seed.
    pub max_refused: usize,
}

impl Default for IkOptions {
    fn default() -> IkOptions {
        IkOptions {
            max_iterations: 80,
            random_seeds: 10,
            position_tolerance_m: 1e-4,
            angle_tolerance_rad: 1e-3,
            rotation_weight_m: 0.2,
            respect_limits: true,
            creep_gain: 0.01,
            max_refused: 3,
        }
    }
}

/// A configuration that puts the tool on the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The chain's joint values.
    pub q: Joints,
    /// The remaining distance of the tool point from the goal, metres.
    pub position_error_m: f64,
    /// The remaining angle beyond what the goal allows, radians.
    pub angle_error_rad: f64,
    /// Iterations spent, over every seed tried.
    pub iterations: usize,
}

/// Why no solution was found, with the closest configuration seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// The configuration that came closest (by weighted error).
    pub closest: Joints,
    /// Its position error, metres.
    pub position_error_m: f64,
    /// Its angle error, radians.
    pub angle_error_rad: f64,
    /// Seeds tried.
    pub seeds: usize,
    /// Iterations spent.
    pub iterations: usize,
    /// The first solution the caller's test refused ([`solve_where`]), if any converged.
    pub refused: Option<Solution>,
    /// Whether a joint limit ever stopped a step. When none did, the search was the same as
    /// without limits: solving again without them would retrace it.
    pub limited: bool,
}

/// The error of pose `X` against `goal`: the weighted 6-vector (position, then rotation), the
/// position and angle errors, and the axis whose rotation the goal leaves free (an approach).
fn residual(
    X: &Isometry3<f64>,
    goal: &Goal,
    a_T: &Unit<Vector3<f64>>,
    w: f64,
) -> (Vector6<f64>, f64, f64, Option<Vector3<f64>>) {
    match goal {
        Goal::Pose(G) => {
            let dp = G.translation.vector - X.translation.vector;
            let dr = (G.rotation * X.rotation.inverse()).scaled_axis();
            (Vector6::new(dp.x, dp.y, dp.z, w * dr.x, w * dr.y, w * dr.z), dp.norm(), dr.norm(), None)
        }
        Goal::Approach { position, axis, cone_rad } => {
            let dp = position.coords - X.translation.vector;
            let a = X.rotation * a_T.into_inner();
            let angle = a.dot(axis).clamp(-1.0, 1.0).acos();
            let excess = (angle - cone_rad).max(0.0);
            let dr = if excess > 0.0 {
                let c = a.cross(axis);
                let n = c.norm();
                let turn = if n > 1e-9 {
                    c / n
                } else {
                    a.cross(&Vector3::x()).try_normalize(1e-9).unwrap_or_else(|| a.cross(&Vector3::y()).normalize())
                };
                turn * excess
            } else {
                Vector3::zeros()
            };
            (Vector6::new(dp.x, dp.y, dp.z, w * dr.x, w * dr.y, w * dr.z), dp.norm(), excess, Some(a))
        }
    }
}

/// SplitMix64: a seed's pseudo-random configuration, the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A configuration drawn uniformly within the chain's limits (continuous joints in [-π, π]),
/// the same for the same `index`.
pub fn random_configuration(chain: &Chain, index: u64) -> Joints {
    let mut rng = Rng(index.wrapping_mul(0xD1B5_4A32_D192_ED03).wrapping_add(1));
    let mut q = Joints::zeros(chain.dof());
    for (v, joint) in q.as_mut_slice().iter_mut().zip(chain.joints()) {
        let (lo, hi) = joint.limits.map_or((-std::f64::consts::PI, std::f64::consts::PI), |l| (l.lower, l.upper));
        *v = lo + (hi - lo) * rng.next();
    }
    q
}

/// Solves for `goal` with the tool axis `a_T` (tool frame, for an approach goal), trying
/// `seeds` first and then [`IkOptions::random_seeds`] random configurations.
#[allow(clippy::result_large_err)] // both sides are stack values: no allocation per query
pub fn solve(
    chain: &Chain,
    a_T: &Unit<Vector3<f64>>,
    goal: &Goal,
    seeds: &[Joints],
    options: &IkOptions,
) -> Result<Solution, Failure> {
    solve_where(chain, a_T, goal, seeds, options, &mut |_| true)
}

/// [`solve`], accepting only a solution `accept` approves (one that does not collide, say):
/// a solution it refuses sends the solver on to the next seed, and the first refused one is
/// kept in [`Failure::refused`].
#[allow(clippy::result_large_err)] // both sides are stack values: no allocation per query
pub fn solve_where(
    chain: &Chain,
    a_T: &Unit<Vector3<f64>>,
    goal: &Goal,
    seeds: &[Joints],
    options: &IkOptions,
    accept: &mut dyn FnMut(&Joints) -> bool,
) -> Result<Solution, Failure> {
    let n = chain.dof();
    let limits: [(f64, f64); MAX_CHAIN_JOINTS] = {
        let mut l = [(f64::NEG_INFINITY, f64::INFINITY); MAX_CHAIN_JOINTS];
        for (slot, joint) in l.iter_mut().zip(chain.joints()) {
            if let Some(lim) = joint.limits {
                *slot = (lim.lower, lim.upper);
            }
        }
        l
    };
    let w = options.rotation_weight_m;
    let mut J = [Vector6::zeros(); MAX_CHAIN_JOINTS];
    let mut best: Option<(f64, Joints, f64, f64)> = None;
    let mut iterations = 0;
    let mut refused = None;
    let mut refusals = 0;
    let mut limited = false;
    let total = seeds.len() + options.random_seeds;
    for s in 0..total {
        if refusals >= options.max_refused.max(1) && refused.is_some() {
            break;
        }
        let mut q = if s < seeds.len() { seeds[s] } else { random_configuration(chain, (s - seeds.len()) as u64) };
        if q.as_slice().len() != n {
            continue;
        }
        if options.respect_limits {
            for (v, &(lo, hi)) in q.as_mut_slice().iter_mut().zip(&limits) {
                *v = v.clamp(lo, hi);
            }
        }
        let mut last = f64::INFINITY;
        let mut stalled = 0;
        let mut window = f64::INFINITY;
        for it in 0..options.max_iterations {
            iterations += 1;
            let X = chain.tool_pose_and_jacobian(&q, &mut J);
            let (e, dp, da, free) = residual(&X, goal, a_T, w);
            let norm = e.norm();
            if best.is_none_or(|b| norm < b.0) {
                best = Some((norm, q, dp, da));
            }
            if dp <= options.position_tolerance_m && da <= options.angle_tolerance_rad {
                let solution = Solution { q, position_error_m: dp, angle_error_rad: da, iterations };
                if accept(&q) {
                    return Ok(solution);
                }
                refused.get_or_insert(solution);
                refusals += 1;
                break;
            }
            // A seed that stops improving is abandoned for the next one.
            stalled = if norm > 0.999 * last { stalled + 1 } else { 0 };
            if stalled >= 8 {
                break;
            }
            if options.creep_gain > 0.0 && it % CREEP_WINDOW == 0 {
                if norm > (1.0 - options.creep_gain) * window {
                    break;
                }
                window = norm;
            }
            last = norm;
            // Weighted rows; for an approach, rotation about the tool's own axis is free, so
            // that component of each column is removed.
            let mut A = Matrix6::zeros();
            for col in J.iter_mut().take(n) {
                let mut r = Vector3::new(col[3], col[4], col[5]);
                if let Some(a) = free {
                    r -= a * a.dot(&r);
                }
                col[3] = w * r.x;
                col[4] = w * r.y;
                col[5] = w * r.z;
                A += *col * col.transpose();
            }
            let damping = 0.5 * norm * norm + 1e-6;
            for i in 0..6 {
                A[(i, i)] += damping;
            }
            let Some(chol) = A.cholesky() else { break };
            let y = chol.solve(&e);
            let mut dq = [0.0; MAX_CHAIN_JOINTS];
            let mut largest: f64 = 0.0;
            for k in 0..n {
                dq[k] = J[k].dot(&y);
                largest = largest.max(dq[k].abs());
            }
            let scale = if largest > MAX_STEP_RAD { MAX_STEP_RAD / largest } else { 1.0 };
            for (k, v) in q.as_mut_slice().iter_mut().enumerate() {
                *v += scale * dq[k];
                if options.respect_limits {
                    let inside = v.clamp(limits[k].0, limits[k].1);
                    limited |= inside != *v;
                    *v = inside;
                }
            }
        }
    }
    let (_, closest, dp, da) = best.unwrap_or((f64::INFINITY, Joints::zeros(n), f64::INFINITY, f64::INFINITY));
    Err(Failure { closest, position_error_m: dp, angle_error_rad: da, seeds: total, iterations, refused, limited })
}
