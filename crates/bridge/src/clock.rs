//! ROS stamps are wall-clock (ns since the Unix epoch); the pipeline runs on `CLOCK_MONOTONIC`.
//! A [`StampClock`] maps one onto the other with an offset measured once, when the bridge starts,
//! so every stamp it writes keeps the distances between the pipeline's times exactly (a wall
//! clock stepped by NTP afterwards does not reorder them).

use reachline_ros2::msg::Time;

/// Monotonic time to ROS time: `unix = monotonic + offset_ns`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StampClock {
    /// Wall clock minus monotonic clock, ns.
    pub offset_ns: i64,
    /// Half the width of the tightest reading, ns: how far the offset may be off.
    pub uncertainty_ns: i64,
}

impl StampClock {
    /// Measures the offset: the wall clock read between two monotonic readings, the tightest
    /// of `tries` such brackets (a preempted reading is wide and loses).
    pub fn measure(tries: usize, monotonic_ns: impl Fn() -> i64, unix_ns: impl Fn() -> i64) -> StampClock {
        let mut best = StampClock { offset_ns: 0, uncertainty_ns: i64::MAX };
        for _ in 0..tries.max(1) {
            let before = monotonic_ns();
            let wall = unix_ns();
            let after = monotonic_ns();
            let half = (after - before) / 2;
            if half < best.uncertainty_ns {
                best = StampClock { offset_ns: wall - (before + half), uncertainty_ns: half };
            }
        }
        best
    }

    /// The ROS stamp of a monotonic time, or `None` before 1970 or past 2038 (ROS's `sec` is an
    /// `i32`).
    pub fn stamp(&self, monotonic_ns: i64) -> Option<Time> {
        Time::from_nanos(monotonic_ns.checked_add(self.offset_ns)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tightest_bracket_sets_the_offset() {
        use std::cell::Cell;
        // Monotonic readings 100, 180 (wide), then 200, 202 (tight); wall 1e18 + 150, 1e18 + 201.
        let mono = [100, 180, 200, 202];
        let (m, w) = (Cell::new(0), Cell::new(0));
        let clock = StampClock::measure(
            2,
            || {
                let v = mono[m.get()];
                m.set(m.get() + 1);
                v
            },
            || {
                let v = [1_000_000_000_000_000_150, 1_000_000_000_000_000_201][w.get()];
                w.set(w.get() + 1);
                v
            },
        );
        assert_eq!(clock, StampClock { offset_ns: 1_000_000_000_000_000_000, uncertainty_ns: 1 });
        let t = clock.stamp(2_500_000_000).unwrap();
        assert_eq!((t.sec, t.nanosec), (1_000_000_002, 500_000_000));
        assert_eq!(clock.stamp(i64::MAX), None);
    }
}
