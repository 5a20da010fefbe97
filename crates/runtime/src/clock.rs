//! The clock a stage reads: `CLOCK_MONOTONIC`, the same in every process of the machine.

/// Where a stage gets the time, so its logic can be driven by another clock in a test or a replay.
pub trait Clock {
    /// Now, monotonic ns.
    fn now_ns(&self) -> i64;
    /// Sleeps until `deadline_ns` (returns at once when it has passed).
    fn sleep_until(&self, deadline_ns: i64);
}

/// The machine's `CLOCK_MONOTONIC`, shared by every stage process.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now_ns(&self) -> i64 {
        reachline_wire::monotonic_ns()
    }

    /// Sleeps in slices of at most a heartbeat period, beating between them.
    fn sleep_until(&self, deadline_ns: i64) {
        loop {
            let wait = deadline_ns - self.now_ns();
            if wait <= 0 {
                return;
            }
            std::thread::sleep(std::time::Duration::from_nanos(wait.min(crate::heartbeat::PERIOD_NS) as u64));
            crate::heartbeat::beat();
        }
    }
}
