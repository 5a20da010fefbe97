//! The bounded, time-ordered sample buffer of one dynamic edge.

use std::collections::VecDeque;

use nalgebra::{Isometry3, Translation3};

use crate::Stamp;
use crate::rotation::slerp;

/// Where a requested time fell relative to the buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Sampled {
    /// Interpolated between two samples, or exactly on one.
    Inside(Isometry3<f64>),
    /// Outside the buffered span by `gap_ns`; the nearest end sample is given
    /// so the caller can apply its tolerance.
    Outside {
        /// The sample at the nearer end of the buffer.
        nearest: Isometry3<f64>,
        /// How far the requested time lies outside the buffer, nanoseconds.
        gap_ns: i64,
    },
    /// No samples yet.
    Empty,
}

/// Samples of `X_parent_child` over time, oldest first, at most `capacity`.
#[derive(Debug, Clone)]
pub struct PoseBuffer {
    capacity: usize,
    samples: VecDeque<(Stamp, Isometry3<f64>)>,
}

impl PoseBuffer {
    /// An empty buffer holding at most `capacity` samples (at least 2).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(2);
        Self { capacity, samples: VecDeque::with_capacity(capacity) }
    }

    /// Inserts a sample in time order. A sample at an existing stamp replaces
    /// it; when full, the oldest sample is dropped, and a sample older than
    /// everything in a full buffer is not stored (returns `false`).
    pub fn insert(&mut self, stamp: Stamp, pose: Isometry3<f64>) -> bool {
        let idx = self.samples.partition_point(|(t, _)| *t < stamp);
        if let Some((t, p)) = self.samples.get_mut(idx)
            && *t == stamp
        {
            *p = pose;
            return true;
        }
        if self.samples.len() == self.capacity {
            if idx == 0 {
                return false;
            }
            self.samples.pop_front();
            self.samples.insert(idx - 1, (stamp, pose));
        } else {
            self.samples.insert(idx, (stamp, pose));
        }
        true
    }

    /// The number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when no sample has arrived.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The oldest and newest stamps, if any.
    pub fn span(&self) -> Option<(Stamp, Stamp)> {
        Some((self.samples.front()?.0, self.samples.back()?.0))
    }

    /// The pose at `t`: slerp of the rotation and lerp of the translation
    /// between the two samples around `t`.
    pub(crate) fn sample(&self, t: Stamp) -> Sampled {
        let (Some(first), Some(last)) = (self.samples.front(), self.samples.back()) else {
            return Sampled::Empty;
        };
        if t < first.0 {
            return Sampled::Outside { nearest: first.1, gap_ns: first.0.nanos() - t.nanos() };
        }
        if t > last.0 {
            return Sampled::Outside { nearest: last.1, gap_ns: t.nanos() - last.0.nanos() };
        }
        let idx = self.samples.partition_point(|(s, _)| *s < t);
        let (t1, p1) = self.samples[idx];
        if t1 == t || idx == 0 {
            return Sampled::Inside(p1);
        }
        let (t0, p0) = self.samples[idx - 1];
        let alpha = (t.nanos() - t0.nanos()) as f64 / (t1.nanos() - t0.nanos()) as f64;
        let translation = p0.translation.vector.lerp(&p1.translation.vector, alpha);
        let rotation = slerp(&p0.rotation, &p1.rotation, alpha);
        Sampled::Inside(Isometry3::from_parts(Translation3::from(translation), rotation))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    fn pose(x: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
    }

    #[test]
    fn interpolates_between_samples() {
        let mut b = PoseBuffer::new(4);
        b.insert(Stamp(0), pose(0.0, 0.0));
        b.insert(Stamp(1_000), pose(1.0, 0.4));
        let Sampled::Inside(p) = b.sample(Stamp(250)) else { panic!("inside") };
        assert!((p.translation.x - 0.25).abs() < 1e-15);
        assert!((p.rotation.angle() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn keeps_order_and_bound() {
        let mut b = PoseBuffer::new(3);
        for t in [30, 10, 20, 40] {
            assert!(b.insert(Stamp(t), pose(t as f64, 0.0)));
        }
        assert_eq!(b.len(), 3);
        assert_eq!(b.span(), Some((Stamp(20), Stamp(40))));
        // Older than everything in a full buffer: not stored.
        assert!(!b.insert(Stamp(5), pose(5.0, 0.0)));
        // Same stamp replaces.
        assert!(b.insert(Stamp(30), pose(99.0, 0.0)));
        let Sampled::Inside(p) = b.sample(Stamp(30)) else { panic!() };
        assert_eq!(p.translation.x, 99.0);
    }

    #[test]
    fn reports_the_gap_outside() {
        let mut b = PoseBuffer::new(3);
        assert_eq!(b.sample(Stamp(0)), Sampled::Empty);
        b.insert(Stamp(100), pose(0.0, 0.0));
        b.insert(Stamp(200), pose(1.0, 0.0));
        assert!(matches!(b.sample(Stamp(250)), Sampled::Outside { gap_ns: 50, .. }));
        assert!(matches!(b.sample(Stamp(40)), Sampled::Outside { gap_ns: 60, .. }));
    }
}
