//! Inverse kinematics on the shipped arms: every solution re-checked by the whole robot's
//! forward kinematics (a different code path from the solver's chain product) and within the
//! joint limits; goals made from random reachable configurations are solved.

#![allow(non_snake_case)] // monogram names (X_BT) are the convention

use std::path::PathBuf;

use nalgebra::{Point3, Unit, Vector3};
use reachline_arm::ik::{self, Goal, IkOptions};
use reachline_arm::{Chain, Packages, urdf};

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/example-robot-data")
}

fn panda() -> Chain {
    let robot = urdf::load(
        &robots().join("robots/panda_description/urdf/panda.urdf"),
        &Packages::new().with("example-robot-data", robots()),
    )
    .unwrap();
    Chain::new(robot, "panda_link0", "panda_hand_tcp", &[]).unwrap()
}

fn ur5() -> Chain {
    let robot = urdf::load(
        &robots().join("robots/ur_description/urdf/ur5_robot.urdf"),
        &Packages::new().with("example-robot-data", robots()),
    )
    .unwrap();
    Chain::new(robot, "base_link", "tool0", &[]).unwrap()
}

/// Solves goals built from `n` random configurations; returns how many were solved.
fn solve_random(chain: &Chain, a_T: Unit<Vector3<f64>>, n: u64, pose_goal: bool) -> usize {
    let options = IkOptions::default();
    let mut solved = 0;
    for i in 0..n {
        let truth = ik::random_configuration(chain, 10_000 + i);
        let X = chain.tool_pose(&truth);
        let goal = if pose_goal {
            Goal::Pose(X)
        } else {
            Goal::Approach {
                position: Point3::from(X.translation.vector),
                axis: Unit::new_normalize(X.rotation * a_T.into_inner()),
                cone_rad: 0.0,
            }
        };
        let Ok(s) = ik::solve(chain, &a_T, &goal, &[], &options) else { continue };
        solved += 1;
        assert!(chain.within_limits(&s.q, 0.0), "goal {i}: a solution outside the limits: {:?}", s.q);
        // The whole robot's FK from the root, in the base frame.
        let poses = chain.robot.forward(&chain.full_configuration(&s.q));
        let X_BT = poses[chain.base].inverse() * poses[chain.tool];
        let dp = (X_BT.translation.vector - X.translation.vector).norm();
        assert!(dp <= options.position_tolerance_m, "goal {i}: FK puts the tool {dp} m off");
        let a = X_BT.rotation * a_T.into_inner();
        let want = X.rotation * a_T.into_inner();
        assert!(a.angle(&want) <= options.angle_tolerance_rad + 1e-9, "goal {i}: axis off by {}", a.angle(&want));
        if pose_goal {
            assert!(X_BT.rotation.angle_to(&X.rotation) <= options.angle_tolerance_rad + 1e-9);
        }
    }
    eprintln!("{}: {solved} of {n} solved", chain.robot.name);
    solved
}

#[test]
fn panda_approach_goals_from_random_configurations_are_solved_and_check_out() {
    let solved = solve_random(&panda(), Vector3::z_axis(), 300, false);
    assert!(solved >= 285, "only {solved} of 300 reachable goals solved");
}

#[test]
fn panda_pose_goals_from_random_configurations_are_solved_and_check_out() {
    let solved = solve_random(&panda(), Vector3::z_axis(), 200, true);
    assert!(solved >= 180, "only {solved} of 200 reachable poses solved");
}

#[test]
fn ur5_approach_goals_from_random_configurations_are_solved_and_check_out() {
    let solved = solve_random(&ur5(), Vector3::z_axis(), 300, false);
    assert!(solved >= 285, "only {solved} of 300 reachable goals solved");
}

#[test]
fn a_point_beyond_reach_fails_with_the_closest_configuration() {
    let chain = panda();
    let goal = Goal::Approach { position: Point3::new(2.0, 0.0, 0.5), axis: -Vector3::z_axis(), cone_rad: 0.2 };
    let f = ik::solve(&chain, &Vector3::z_axis(), &goal, &[], &IkOptions::default()).unwrap_err();
    // The Panda reaches about 0.855 m from its shoulder at z = 0.333.
    assert!(f.position_error_m > 1.0 && f.position_error_m < 1.3, "{f:?}");
    assert_eq!(f.seeds, IkOptions::default().random_seeds);
    assert!(chain.within_limits(&f.closest, 0.0));
}

#[test]
fn a_search_pressed_against_a_limit_says_so() {
    // Stretched toward a far point, the Panda's elbow (joint 4, at most -0.07 rad) stops at its
    // limit; without limits nothing stops it.
    let chain = panda();
    let goal = Goal::Approach { position: Point3::new(2.0, 0.0, 0.5), axis: -Vector3::z_axis(), cone_rad: 0.2 };
    let f = ik::solve(&chain, &Vector3::z_axis(), &goal, &[], &IkOptions::default()).unwrap_err();
    assert!(f.limited, "{f:?}");
    let free = IkOptions { respect_limits: false, ..IkOptions::default() };
    let f = ik::solve(&chain, &Vector3::z_axis(), &goal, &[], &free).unwrap_err();
    assert!(!f.limited, "{f:?}");
}

#[test]
fn a_seed_creeping_toward_a_point_just_out_of_reach_is_given_up_early() {
    // 2 cm beyond the farthest the UR5's tool gets from its base: damped least squares creeps
    // toward the boundary a fraction of a percent a step.
    let chain = ur5();
    let X = chain.tool_pose(&reachline_arm::Joints::from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let p = Point3::from(X.translation.vector);
    let farthest = reachline_arm::map::sampled_reach_m(&chain) / reachline_arm::map::REACH_MARGIN;
    let out = Point3::from(p.coords.normalize() * (farthest + 0.02));
    let axis = Unit::new_normalize(X.rotation * Vector3::z());
    let goal = Goal::Approach { position: out, axis, cone_rad: 0.5 };
    let seed = [reachline_arm::Joints::from_slice(&[0.1, -0.3, 0.6, 0.1, 0.1, 0.0])];
    let run = |creep_gain| {
        let o = IkOptions { random_seeds: 0, creep_gain, ..IkOptions::default() };
        ik::solve(&chain, &Vector3::z_axis(), &goal, &seed, &o).unwrap_err()
    };
    let (all, early) = (run(0.0), run(0.01));
    eprintln!("every iteration: {all:?}\ngiven up: {early:?}");
    assert!(early.iterations < all.iterations, "{} >= {}", early.iterations, all.iterations);
    // It stops near where the whole run ends: within a centimetre of the boundary's distance.
    assert!((early.position_error_m - all.position_error_m).abs() < 0.01, "{early:?} against {all:?}");
}

#[test]
fn the_cone_allows_a_tilt_and_no_more() {
    let chain = panda();
    let down = -Vector3::z_axis();
    let goal = Goal::Approach { position: Point3::new(0.5, 0.1, 0.3), axis: down, cone_rad: 0.3 };
    let s = ik::solve(&chain, &Vector3::z_axis(), &goal, &[], &IkOptions::default()).unwrap();
    let a = chain.tool_pose(&s.q).rotation * Vector3::z();
    assert!(a.angle(&down) <= 0.3 + 1e-3, "tilt {}", a.angle(&down));
}

#[test]
fn manipulability_vanishes_at_a_singularity() {
    let chain = ur5();
    // Elbow straight (elbow_joint = 0) is the UR's elbow singularity.
    let q = reachline_arm::Joints::from_slice(&[0.3, -1.0, 0.0, -1.0, 1.2, 0.4]);
    let m = chain.manipulability(&q);
    let bent = reachline_arm::Joints::from_slice(&[0.3, -1.0, 1.5, -1.0, 1.2, 0.4]);
    assert!(m < 1e-6 && chain.manipulability(&bent) > 1e-3, "straight {m}, bent {}", chain.manipulability(&bent));
}
