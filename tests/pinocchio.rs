//! Forward kinematics of every shipped arm against Pinocchio (PyPI `pin`), which no one here
//! wrote: 1,000 random configurations within the joint limits per URDF, every link's pose in the
//! root link's frame to 1e-9 m and 1e-9 rad.
//!
//! `tools/python/pinocchio_fk.py` draws the configurations and writes Pinocchio's poses; this
//! test reads the same URDF with `reachline_arm::urdf` and compares link by link.

#![allow(non_snake_case)] // monogram names (R_pin) are the convention

mod support;

use std::path::Path;
use std::process::Command;

use nalgebra::{Matrix3, Vector3};
use reachline_arm::{Packages, urdf};
use serde_json::Value;
use support::{repo, scratch, show, venv_python};

const SAMPLES: usize = 1000;

fn packages() -> Packages {
    Packages::new().with("example-robot-data", repo().join("config/robots/example-robot-data"))
}

fn check(urdf_rel: &str, seed: u64) {
    check_accepting_open(urdf_rel, seed, &[]);
}

/// [`check`] for a URDF some of whose links' meshes are open (accepted through their hulls).
fn check_accepting_open(urdf_rel: &str, seed: u64, open: &[&str]) {
    let python = venv_python("venv-pin", "requirements-pinocchio.txt");
    let dir = scratch(&format!("pinocchio-{seed}"));
    let out = dir.join("fk.json");
    let urdf_path = repo().join(urdf_rel);
    let o = Command::new(&python)
        .arg(repo().join("tools/python/pinocchio_fk.py"))
        .arg(&urdf_path)
        .args(["--samples", &SAMPLES.to_string(), "--seed", &seed.to_string(), "--out"])
        .arg(&out)
        .output()
        .expect("run pinocchio_fk.py");
    assert!(o.status.success(), "pinocchio_fk.py failed: {}", show(&o));
    let doc: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let open: Vec<String> = open.iter().map(|s| s.to_string()).collect();
    let robot = urdf::load_accepting_open(&urdf_path, &packages(), &open).unwrap_or_else(|e| panic!("{e}"));
    let samples = doc["samples"].as_array().unwrap();
    assert_eq!(samples.len(), SAMPLES);
    let (mut worst_m, mut worst_rad, mut compared) = (0.0_f64, 0.0_f64, 0usize);
    for (s, sample) in samples.iter().enumerate() {
        let mut q = vec![f64::NAN; robot.dof()];
        for joint in robot.movable_joints() {
            let v =
                sample["q"][&joint.name].as_f64().unwrap_or_else(|| panic!("sample {s}: no value for {}", joint.name));
            q[joint.index.unwrap()] = v;
        }
        let poses = robot.forward(&q);
        let links = sample["links"].as_object().unwrap();
        assert_eq!(links.len(), robot.links.len(), "Pinocchio and we see different link sets");
        for (name, pose) in links {
            let l = robot.link(name).unwrap_or_else(|| panic!("Pinocchio has link {name}, we do not"));
            let t: Vec<f64> = pose["translation"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            let r: Vec<f64> = pose["rotation"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|row| row.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
                .collect();
            let R_pin = Matrix3::from_row_slice(&r);
            let ours = &poses[l];
            let dt = (ours.translation.vector - Vector3::new(t[0], t[1], t[2])).norm();
            // The angle between the two rotations from the skew part of R_oursᵀ R_pin (sin θ):
            // exact near zero, where acos of the trace loses half the digits.
            let D = ours.rotation.to_rotation_matrix().matrix().transpose() * R_pin;
            let dr = 0.5 * Vector3::new(D[(2, 1)] - D[(1, 2)], D[(0, 2)] - D[(2, 0)], D[(1, 0)] - D[(0, 1)]).norm();
            assert!(D.trace() > 0.0, "sample {s}, link {name}: rotations differ by more than 90 degrees");
            assert!(dt <= 1e-9, "sample {s}, link {name}: position differs by {dt:e} m");
            assert!(dr <= 1e-9, "sample {s}, link {name}: rotation differs by {dr:e} rad");
            worst_m = worst_m.max(dt);
            worst_rad = worst_rad.max(dr);
            compared += 1;
        }
    }
    eprintln!(
        "{}: {compared} link poses over {SAMPLES} configurations; worst {worst_m:.2e} m, {worst_rad:.2e} rad",
        Path::new(urdf_rel).file_name().unwrap().to_string_lossy()
    );
}

#[test]
fn panda_forward_kinematics_matches_pinocchio() {
    check("config/robots/example-robot-data/robots/panda_description/urdf/panda.urdf", 11);
}

#[test]
fn ur5_forward_kinematics_matches_pinocchio() {
    check("config/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf", 12);
}

#[test]
fn joint_limited_ur5_forward_kinematics_matches_pinocchio() {
    check("config/robots/example-robot-data/robots/ur_description/urdf/ur5_joint_limited_robot.urdf", 13);
}

#[test]
fn ur10_forward_kinematics_matches_pinocchio() {
    // Its forearm's collision mesh is open (config/workspaces/mobile_ur10.toml says why that is
    // accepted); kinematics do not depend on it.
    check_accepting_open(
        "config/robots/example-robot-data/robots/ur_description/urdf/ur10_robot.urdf",
        14,
        &["forearm_link"],
    );
}
