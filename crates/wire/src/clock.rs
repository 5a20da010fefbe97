//! The one clock every stage process stamps with: `CLOCK_MONOTONIC`, in nanoseconds.
//!
//! `CLOCK_MONOTONIC` is system-wide on Linux, so a time taken in one process can be compared
//! with a time taken in another: a receive stamp minus the sender's send stamp is the hop's
//! transit time. It does not jump with wall-clock changes and it stops during suspend.

use iceoryx2_bb_posix::clock::{ClockType, Time};

/// The environment variable that shifts a process's clock onto another host's (a split pipeline,
/// `docs/two_hosts.md`): ns added to `CLOCK_MONOTONIC`, measured by the launcher over the link.
pub const CLOCK_OFFSET_ENV: &str = "REACHLINE_CLOCK_OFFSET_NS";

static OFFSET_NS: std::sync::OnceLock<i64> = std::sync::OnceLock::new();

/// Reads [`CLOCK_OFFSET_ENV`], before the first stamp: [`monotonic_ns`] adds it from then on.
/// Absent, nothing is set (the offset stays 0 until [`set_clock_offset`]); anything but an
/// integer of ns is refused.
pub fn clock_offset_from_env() -> Result<i64, String> {
    let offset = match std::env::var(CLOCK_OFFSET_ENV) {
        Err(std::env::VarError::NotPresent) => return Ok(0),
        Ok(v) => v.trim().parse::<i64>().map_err(|_| format!("{CLOCK_OFFSET_ENV}={v:?}: expected an integer of ns"))?,
        Err(e) => return Err(format!("{CLOCK_OFFSET_ENV}: {e}")),
    };
    set_clock_offset(offset)?;
    Ok(offset)
}

/// Shifts [`monotonic_ns`] by `offset_ns` for the rest of the process; refused once another is set.
pub fn set_clock_offset(offset_ns: i64) -> Result<(), String> {
    match *OFFSET_NS.get_or_init(|| offset_ns) {
        o if o == offset_ns => Ok(()),
        o => Err(format!("the clock offset is already {o} ns; cannot make it {offset_ns} ns")),
    }
}

/// Nanoseconds on `CLOCK_MONOTONIC`, the clock of every `*_ns` field in this crate, plus the
/// process's clock offset ([`set_clock_offset`]; 0 unless its host reads another host's clock).
pub fn monotonic_ns() -> i64 {
    raw_monotonic_ns() + OFFSET_NS.get().copied().unwrap_or(0)
}

/// Nanoseconds on this machine's own `CLOCK_MONOTONIC`, without the offset.
///
/// Read through iceoryx2's POSIX layer (`iceoryx2_bb_posix::clock::Time`), which calls
/// `clock_gettime(CLOCK_MONOTONIC)`, so this crate needs no `unsafe` of its own.
///
/// # Panics
///
/// Only if the kernel refuses `CLOCK_MONOTONIC`, which POSIX requires and Linux always has.
pub fn raw_monotonic_ns() -> i64 {
    let now = Time::now_with_clock(ClockType::Monotonic).expect("clock_gettime(CLOCK_MONOTONIC) failed");
    // The monotonic clock counts from boot: i64 nanoseconds last 292 years.
    now.seconds() as i64 * 1_000_000_000 + i64::from(now.nanoseconds())
}

/// Now on the wall clock, ns since the Unix epoch (0 if the clock is before 1970): for dating
/// files and records, never for latencies.
pub fn unix_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_never_goes_back_and_matches_std_instant() {
        let start = std::time::Instant::now();
        let a = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(5));
        let b = monotonic_ns();
        let outer = start.elapsed().as_nanos() as i64;
        assert!(a > 0 && b > a);
        // Instant reads CLOCK_MONOTONIC too, and its interval encloses [a, b].
        assert!(b - a >= 5_000_000, "slept 5 ms but the clock moved {} ns", b - a);
        assert!(b - a <= outer, "b - a = {} ns > the enclosing Instant interval {outer} ns", b - a);
    }
}
