//! The robot body's path through the world: `X_WB(t)`.
//!
//! Times are world time: seconds since the world started (t = 0 at the
//! first frame). The ingest stage adds its own clock's start stamp.

use nalgebra::{UnitQuaternion, Vector3};
use reachline_frames::{Body, Transform, World, rotation};

/// One pose of a waypoint trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// World time, seconds.
    pub t_s: f64,
    /// `p_WB`: the body origin in the world, metres.
    pub translation_m: Vector3<f64>,
    /// `R_WB`.
    pub rotation: UnitQuaternion<f64>,
}

/// Which way the body faces on a circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heading {
    /// Body x along the direction of travel.
    Tangent,
    /// Body x towards the circle's centre.
    Inward,
    /// Body x away from the circle's centre.
    Outward,
}

/// A trajectory of the body in the world.
#[derive(Debug, Clone)]
pub enum Trajectory {
    /// The body stands still.
    Fixed(Transform<World, Body>),
    /// Piecewise linear in position, slerp in rotation (the short way round),
    /// between waypoints sorted by strictly increasing time. Before the first
    /// and after the last waypoint the body holds that pose.
    Waypoints(Vec<Waypoint>),
    /// A horizontal circle at constant speed.
    Circle {
        /// The circle's centre in the world, metres (its z is the body's height).
        centre_m: Vector3<f64>,
        /// Radius, metres (> 0).
        radius_m: f64,
        /// Time for one lap, seconds (> 0).
        period_s: f64,
        /// Angle of the body's position about the centre at t = 0, radians (0 = +x of the world).
        phase_rad: f64,
        /// True for clockwise seen from above (+z), false for counter-clockwise.
        clockwise: bool,
        /// Which way the body faces.
        heading: Heading,
    },
}

impl Trajectory {
    /// `X_WB` at world time `t_s` (seconds). Defined for every finite time.
    pub fn pose(&self, t_s: f64) -> Transform<World, Body> {
        match self {
            Self::Fixed(x) => *x,
            Self::Waypoints(w) => waypoint_pose(w, t_s),
            Self::Circle { centre_m, radius_m, period_s, phase_rad, clockwise, heading } => {
                let sign = if *clockwise { -1.0 } else { 1.0 };
                let phi = phase_rad + sign * std::f64::consts::TAU * t_s / period_s;
                let p = centre_m + Vector3::new(radius_m * phi.cos(), radius_m * phi.sin(), 0.0);
                let yaw = match heading {
                    Heading::Tangent => phi + sign * std::f64::consts::FRAC_PI_2,
                    Heading::Inward => phi + std::f64::consts::PI,
                    Heading::Outward => phi,
                };
                Transform::from_parts(p, UnitQuaternion::from_euler_angles(0.0, 0.0, yaw))
            }
        }
    }
}

fn waypoint_pose(w: &[Waypoint], t_s: f64) -> Transform<World, Body> {
    let at = |p: &Waypoint| Transform::from_parts(p.translation_m, p.rotation);
    let (first, last) = (&w[0], &w[w.len() - 1]);
    if t_s <= first.t_s {
        return at(first);
    }
    if t_s >= last.t_s {
        return at(last);
    }
    // The first waypoint later than t; t > first.t_s so i >= 1.
    let i = w.partition_point(|p| p.t_s <= t_s);
    let (a, b) = (&w[i - 1], &w[i]);
    let alpha = (t_s - a.t_s) / (b.t_s - a.t_s);
    Transform::from_parts(
        a.translation_m.lerp(&b.translation_m, alpha),
        rotation::slerp(&a.rotation, &b.rotation, alpha),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn waypoints() -> Trajectory {
        let wp = |t_s: f64, x: f64, y: f64, yaw_deg: f64| Waypoint {
            t_s,
            translation_m: Vector3::new(x, y, 0.0),
            rotation: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
        };
        Trajectory::Waypoints(vec![wp(0.0, 0.0, 0.0, 0.0), wp(2.0, 2.0, 0.0, 90.0), wp(4.0, 2.0, 2.0, 170.0)])
    }

    #[test]
    fn waypoints_interpolate_and_hold_at_the_ends() {
        let tr = waypoints();
        let mid = tr.pose(1.0);
        assert!((mid.translation().coords() - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((mid.rotation().angle_to(&UnitQuaternion::from_euler_angles(0.0, 0.0, 45f64.to_radians()))) < 1e-12);
        let q = tr.pose(3.0);
        assert!((q.translation().coords() - Vector3::new(2.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((q.rotation().angle_to(&UnitQuaternion::from_euler_angles(0.0, 0.0, 130f64.to_radians()))) < 1e-12);
        // At a waypoint exactly, and held outside the span.
        assert!((tr.pose(2.0).translation().coords() - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-12);
        assert_eq!(tr.pose(-1.0).translation().coords(), Vector3::zeros());
        assert!((tr.pose(9.0).translation().coords() - Vector3::new(2.0, 2.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn circle_is_where_the_formula_says() {
        let tr = Trajectory::Circle {
            centre_m: Vector3::new(1.0, 0.0, 0.0),
            radius_m: 2.0,
            period_s: 8.0,
            phase_rad: 0.0,
            clockwise: false,
            heading: Heading::Inward,
        };
        let x = tr.pose(2.0); // a quarter lap: at (1, 2), facing -y
        assert!((x.translation().coords() - Vector3::new(1.0, 2.0, 0.0)).norm() < 1e-12);
        let fwd = x.rotation() * Vector3::x();
        assert!((fwd - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{fwd}");
        let tangent = Trajectory::Circle {
            centre_m: Vector3::zeros(),
            radius_m: 1.0,
            period_s: 4.0,
            phase_rad: 0.0,
            clockwise: true,
            heading: Heading::Tangent,
        };
        // Clockwise from (1, 0): moving towards -y, so body x is -y.
        let fwd = tangent.pose(0.0).rotation() * Vector3::x();
        assert!((fwd - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{fwd}");
        assert!((tangent.pose(1.0).translation().coords() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    proptest! {
        /// Continuity: a nanosecond apart, the pose moves by no more than the
        /// fastest segment's speed allows (2 m/s and 45 deg/s here, so < 1e-8).
        #[test]
        fn waypoints_are_continuous(t in -1.0f64..5.0) {
            let tr = waypoints();
            let (a, b) = (tr.pose(t), tr.pose(t + 1e-9));
            prop_assert!((a.translation().coords() - b.translation().coords()).norm() < 1e-8);
            prop_assert!(a.rotation().angle_to(&b.rotation()) < 1e-8);
        }

        #[test]
        fn circle_stays_on_the_circle(t in -100.0f64..100.0) {
            let tr = Trajectory::Circle {
                centre_m: Vector3::new(0.5, -0.5, 0.3),
                radius_m: 1.5,
                period_s: 7.0,
                phase_rad: 0.4,
                clockwise: false,
                heading: Heading::Tangent,
            };
            let p = tr.pose(t).translation().coords() - Vector3::new(0.5, -0.5, 0.3);
            prop_assert!((p.xy().norm() - 1.5).abs() < 1e-9);
            prop_assert!(p.z.abs() < 1e-12);
            let b = tr.pose(t + 1e-9).translation().coords() - Vector3::new(0.5, -0.5, 0.3);
            prop_assert!((p - b).norm() < 1e-8);
        }
    }
}
