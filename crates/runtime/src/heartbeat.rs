//! Heartbeats: a stage's main loop says it is alive, so the launcher can tell a hung stage
//! (a deadlock, an endless loop, a process stopped with SIGSTOP) from one that is just idle.
//!
//! With [`enable`] (the launcher starts stages with `--heartbeat`), [`beat`] prints `ALIVE` on
//! stdout at most every [`PERIOD_NS`]. It is called from the places a working stage passes
//! often: each turn of the wait loop (which wakes at least every 500 ms even when idle) and
//! every slice of [`MonotonicClock`](crate::MonotonicClock)'s
//! [`sleep_until`](crate::Clock::sleep_until), so a long planned sleep beats while a stuck loop
//! does not. It is process-wide because a stage is a process.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};

/// The shortest time between two `ALIVE` lines, ns.
pub const PERIOD_NS: i64 = 250_000_000;

static ENABLED: AtomicBool = AtomicBool::new(false);
static LAST: AtomicI64 = AtomicI64::new(i64::MIN);

/// Starts beating (once per process; `reachline stage --heartbeat`).
pub fn enable() {
    ENABLED.store(true, Ordering::Relaxed);
}

/// Says the stage is alive, when the last line is older than [`PERIOD_NS`].
pub fn beat() {
    if !ENABLED.load(Ordering::Relaxed) {
        return;
    }
    let now = reachline_wire::monotonic_ns();
    let last = LAST.load(Ordering::Relaxed);
    if now.saturating_sub(last) >= PERIOD_NS {
        LAST.store(now, Ordering::Relaxed);
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "ALIVE");
        let _ = out.flush();
    }
}
