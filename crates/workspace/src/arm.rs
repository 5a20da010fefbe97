//! The arm from its URDF in the workspace: inverse kinematics for the target with the tool on
//! the approach, then the arm's own links against each other and against the workspace.
//!
//! The checks, in order, once the target point itself is clear ([`Workspace::query_with_normal`](crate::Workspace::query_with_normal)):
//!
//! 1. `no_ik_solution`: the target is beyond the arm's reach ball, the capability map says no
//!    voxel near it has a solution, or the solver finds none within the joint limits and finds
//!    none without them either;
//! 2. `joint_limit`: no solution within the limits, but one beyond them (the joint furthest out
//!    is named);
//! 3. `self_collision`: at the solution two links touch that may not ([`reachline_arm::body`]);
//! 4. `arm_collision`: at the solution a moving link touches an obstacle or enters a keep-out zone;
//! 5. `approach_blocked`: the gripper's straight sweep from the standoff point is blocked, or at
//!    the standoff point the arm has no solution or touches something.
//!
//! The arm is checked at the target and at the standoff point, not between them: the sweep of
//! the gripper covers the part that moves along the approach line.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use parry3d_f64::bounding_volume::BoundingVolume;
use parry3d_f64::math::Pose;
use parry3d_f64::query::PointQuery;
use reachline_arm::ik::{self, Goal, IkOptions};
use reachline_arm::map::{CapabilityMap, MapAnswer};
use reachline_arm::{Body, Chain, Joints};

use crate::keep_out::KeepOut;
use crate::obstacle::Obstacle;
use crate::solid::{Geometry, Solid};

/// Random seeds of the second, unlimited solve that asks whether the limits are why.
const LIMIT_RETRY_SEEDS: usize = 3;

/// Random seeds for a target at the workspace's fringe: its voxel has no solution in the map,
/// only a neighbour's. Most such targets are just beyond reach, where every seed fails at full
/// cost, and the neighbour's seed is the start most likely to converge (docs/arm.md).
const FRINGE_RANDOM_SEEDS: usize = 2;

/// The arm a workspace's verdicts come from.
pub struct Arm {
    /// The chain from the base link to the tool link.
    pub(crate) chain: Chain,
    /// Its collision body.
    pub(crate) body: Body,
    /// `X_FB`: the base link in the workspace frame.
    pub(crate) X_FB: Isometry3<f64>,
    /// The tool-frame axis that travels along the approach direction.
    pub(crate) a_T: Unit<Vector3<f64>>,
    /// How far the tool axis may tilt from the approach direction, radians.
    pub(crate) cone_rad: f64,
    /// The solver's settings.
    pub(crate) ik: IkOptions,
    /// The farthest the tool point gets from the base origin, metres (sampled, with 5 % added).
    pub(crate) reach_m: f64,
    /// The first seed when the caller has none: every joint at the middle of its limits (0 for
    /// a continuous one), a ready pose away from the limits.
    pub(crate) home: Joints,
    /// The capability map, when the file names one: an O(1) first check and the seed.
    pub(crate) map: Option<CapabilityMap>,
    /// Where the file's `[arm.map]` goes and what it is built for.
    pub(crate) map_plan: Option<MapPlan>,
}

/// A capability map as the workspace file asks for it (`reachline reach-map` builds it).
#[derive(Debug, Clone)]
pub struct MapPlan {
    /// The map file.
    pub file: std::path::PathBuf,
    /// What it samples (the arm's tool axis, seeds for the workspace's approach).
    pub spec: reachline_arm::map::MapSpec,
    /// The URDF file's FNV-1a hash: a map of another URDF is refused.
    pub urdf_hash: u64,
}

/// What the solver found for a target: the joint values and how good they are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmSolution {
    /// The chain's joint values, base first.
    pub q: Joints,
    /// Yoshikawa's manipulability at `q` (0 at a singularity).
    pub manipulability: f64,
    /// Remaining distance of the tool point from the target, metres.
    pub position_error_m: f64,
    /// Remaining tilt beyond the allowed cone, radians.
    pub angle_error_rad: f64,
}

/// What decided that there is no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecidedBy {
    /// The target is farther from the base than the arm ever reaches.
    BeyondReach,
    /// The capability map has no solution in the target's voxel or any neighbour.
    Map,
    /// The solver tried every seed.
    Solver,
}

impl DecidedBy {
    /// Its snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            DecidedBy::BeyondReach => "beyond_reach",
            DecidedBy::Map => "map",
            DecidedBy::Solver => "solver",
        }
    }
}

/// Why the solver failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkMiss {
    /// What decided it.
    pub decided_by: DecidedBy,
    /// The closest the tool point came, metres (infinite when the solver did not run).
    pub position_error_m: f64,
    /// The remaining tilt there, radians.
    pub angle_error_rad: f64,
    /// The configuration that came closest (zero joints when the solver did not run).
    pub closest: Joints,
    /// Whether a joint limit stopped any of the solver's steps.
    pub limited: bool,
}

impl IkMiss {
    /// A miss decided before the solver ran.
    pub(crate) fn undecided(decided_by: DecidedBy, dof: usize) -> IkMiss {
        IkMiss {
            decided_by,
            position_error_m: f64::INFINITY,
            angle_error_rad: f64::INFINITY,
            closest: Joints::zeros(dof),
            limited: false,
        }
    }
}

/// The arm's verdict before the approach sweep.
pub(crate) enum ArmCheck<'w> {
    Miss(IkMiss),
    JointLimit { joint: &'w str, value: f64, lower: f64, upper: f64, solution: ArmSolution },
    SelfCollision { a: &'w str, b: &'w str, solution: ArmSolution },
    Collision { link: &'w str, with: &'w str, solution: ArmSolution },
    Clear(ArmSolution),
}

impl Arm {
    /// The robot's name (URDF `<robot name>`).
    pub fn robot_name(&self) -> &str {
        &self.chain.robot.name
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The base link's pose in the workspace frame.
    pub fn X_FB(&self) -> &Isometry3<f64> {
        &self.X_FB
    }

    /// The sampled reach: no tool point is farther than this from the base origin, metres.
    pub fn reach_m(&self) -> f64 {
        self.reach_m
    }

    /// The tool-frame approach axis.
    pub fn tool_axis(&self) -> Unit<Vector3<f64>> {
        self.a_T
    }

    /// The allowed tilt, radians.
    pub fn cone_rad(&self) -> f64 {
        self.cone_rad
    }

    /// The capability map in use, if any.
    pub fn map(&self) -> Option<&CapabilityMap> {
        self.map.as_ref()
    }

    /// The `[arm.map]` the file asks for, if any.
    pub fn map_plan(&self) -> Option<&MapPlan> {
        self.map_plan.as_ref()
    }

    /// The solver's options.
    pub fn ik_options(&self) -> &IkOptions {
        &self.ik
    }

    /// Every link's pose in the workspace frame at chain values `q`.
    pub fn link_poses(&self, q: &Joints) -> Vec<Isometry3<f64>> {
        let mut full = self.chain.full_configuration(q);
        let mut poses = vec![Isometry3::identity(); self.chain.robot.links.len()];
        self.chain.link_poses_into(q, &mut full, &mut poses);
        poses.iter().map(|X_BL| self.X_FB * X_BL).collect()
    }

    fn solution(&self, s: &ik::Solution) -> ArmSolution {
        ArmSolution {
            q: s.q,
            manipulability: self.chain.manipulability(&s.q),
            position_error_m: s.position_error_m,
            angle_error_rad: s.angle_error_rad,
        }
    }

    fn goal(&self, p_F: &Point3<f64>, d_F: &Unit<Vector3<f64>>) -> Goal {
        let X_BF = self.X_FB.inverse();
        Goal::Approach { position: X_BF * p_F, axis: X_BF.rotation * *d_F, cone_rad: self.cone_rad }
    }

    /// Solves for the tool at `p_F` travelling along `d_F` (workspace frame), from `seeds` (or
    /// the capability map's seed and the ready pose), accepting the first solution at which the
    /// arm touches nothing. `Err` holds the miss and, when solutions converged but all touched
    /// something, the first of them.
    #[allow(clippy::result_large_err)] // stack values both ways: no allocation per target
    fn solve_clear<'w>(
        &'w self,
        p_F: &Point3<f64>,
        d_F: &Unit<Vector3<f64>>,
        seeds: &[Joints],
        obstacles: &'w [Obstacle],
        zones: &'w [KeepOut],
    ) -> Result<ik::Solution, (IkMiss, Option<ik::Solution>)> {
        let p_B = self.X_FB.inverse() * p_F;
        if p_B.coords.norm() > self.reach_m {
            return Err((IkMiss::undecided(DecidedBy::BeyondReach, self.chain.dof()), None));
        }
        let mut own = [self.home; 2];
        let mut n = 1;
        let mut options = self.ik;
        if let Some(map) = &self.map {
            match map.lookup(&p_B) {
                MapAnswer::Unreachable => return Err((IkMiss::undecided(DecidedBy::Map, self.chain.dof()), None)),
                MapAnswer::Try { seed, fraction } => {
                    own = [seed, self.home];
                    n = 2;
                    if fraction == 0.0 {
                        options.random_seeds = options.random_seeds.min(FRINGE_RANDOM_SEEDS);
                    }
                }
            }
        }
        let seeds = if seeds.is_empty() { &own[..n] } else { seeds };
        let mut clear = |q: &Joints| self.touches(q, obstacles, zones).is_none();
        ik::solve_where(&self.chain, &self.a_T, &self.goal(p_F, d_F), seeds, &options, &mut clear).map_err(|f| {
            let miss = IkMiss {
                decided_by: DecidedBy::Solver,
                position_error_m: f.position_error_m,
                angle_error_rad: f.angle_error_rad,
                closest: f.closest,
                limited: f.limited,
            };
            (miss, f.refused)
        })
    }

    /// The arm's checks for a target at `p_F` approached along `d_F`.
    pub(crate) fn check<'w>(
        &'w self,
        p_F: &Point3<f64>,
        d_F: &Unit<Vector3<f64>>,
        obstacles: &'w [Obstacle],
        zones: &'w [KeepOut],
    ) -> ArmCheck<'w> {
        let miss = match self.solve_clear(p_F, d_F, &[], obstacles, zones) {
            Ok(s) => return ArmCheck::Clear(self.solution(&s)),
            // Every solution found touches something: the first says what.
            Err((_, Some(touching))) => {
                let solution = self.solution(&touching);
                return match self.touches(&touching.q, obstacles, zones) {
                    Some(Touch::SelfCollision(a, b)) => ArmCheck::SelfCollision { a, b, solution },
                    Some(Touch::World(link, with)) => ArmCheck::Collision { link, with, solution },
                    None => ArmCheck::Clear(solution),
                };
            }
            Err((miss, None)) => miss,
        };
        // A search no limit ever stopped is the same without limits, so they are not why.
        if miss.decided_by != DecidedBy::Solver || !miss.limited {
            return ArmCheck::Miss(miss);
        }
        // Would the arm get there without its limits? Then the limits are why. From the closest
        // limited configuration and a few more seeds: a cheaper second try.
        let free = IkOptions { respect_limits: false, random_seeds: LIMIT_RETRY_SEEDS, ..self.ik };
        let closest = [miss.closest];
        match ik::solve(&self.chain, &self.a_T, &self.goal(p_F, d_F), &closest, &free) {
            Ok(u) => match self.chain.worst_limit(&u.q) {
                Some((k, _)) => {
                    let joint = self.chain.joints().nth(k).expect("k is a chain joint");
                    let l = joint.limits.expect("only a limited joint is outside its limits");
                    ArmCheck::JointLimit {
                        joint: &joint.name,
                        value: u.q.as_slice()[k],
                        lower: l.lower,
                        upper: l.upper,
                        solution: self.solution(&u),
                    }
                }
                // A solution within the limits after all: the limited solver's seeds missed it.
                None => ArmCheck::Miss(miss),
            },
            Err(_) => ArmCheck::Miss(miss),
        }
    }

    /// The arm at the standoff point, seeded from the target's solution: `Err(None)` when it has
    /// no solution there, `Err(Some(name))` when it touches that obstacle or zone (or itself).
    pub(crate) fn check_standoff<'w>(
        &'w self,
        standoff_F: &Point3<f64>,
        d_F: &Unit<Vector3<f64>>,
        at_target: &Joints,
        obstacles: &'w [Obstacle],
        zones: &'w [KeepOut],
    ) -> Result<(), Option<&'w str>> {
        match self.solve_clear(standoff_F, d_F, std::slice::from_ref(at_target), obstacles, zones) {
            Ok(_) => Ok(()),
            Err((_, Some(touching))) => match self.touches(&touching.q, obstacles, zones) {
                Some(Touch::SelfCollision(a, _)) => Err(Some(a)),
                Some(Touch::World(_, with)) => Err(Some(with)),
                None => Ok(()),
            },
            Err((_, None)) => Err(None),
        }
    }

    /// The first contact of the arm at `q`: itself first, then the workspace.
    pub(crate) fn touches<'w>(
        &'w self,
        q: &Joints,
        obstacles: &'w [Obstacle],
        zones: &'w [KeepOut],
    ) -> Option<Touch<'w>> {
        let poses = self.link_poses(q);
        let mut placed = Vec::with_capacity(self.body.pieces.len());
        self.body.place(&poses, &mut placed);
        let links = &self.chain.robot.links;
        if let Some((a, b)) = self.body.self_collision(&placed) {
            return Some(Touch::SelfCollision(&links[a].name, &links[b].name));
        }
        for &i in &self.body.moving {
            let piece = &self.body.pieces[i];
            let at = &placed[i];
            let solids = obstacles
                .iter()
                .map(|o| (o.name.as_str(), &o.solid))
                .chain(zones.iter().map(|z| (z.name.as_str(), &z.solid)));
            for (name, solid) in solids {
                if at.aabb.intersects(&solid.aabb) && piece_meets(&at.pose, &*piece.shape, solid) {
                    return Some(Touch::World(&links[piece.link].name, name));
                }
            }
        }
        None
    }
}

/// A contact of the arm.
pub(crate) enum Touch<'w> {
    SelfCollision(&'w str, &'w str),
    World(&'w str, &'w str),
}

/// Whether a placed convex piece meets a workspace solid. A mesh solid is a surface to parry's
/// intersection test, so a piece wholly inside one is caught by testing one of its points.
fn piece_meets(at: &Pose, shape: &dyn parry3d_f64::shape::Shape, solid: &Solid) -> bool {
    if reachline_arm::body::touches(at, shape, &solid.pose, solid.shape()) {
        return true;
    }
    match &solid.geometry {
        Geometry::Mesh(mesh) => {
            let c = shape.compute_aabb(at).center();
            mesh.contains_point(&solid.pose, c)
        }
        _ => false,
    }
}
