//! Heartbeats: a stage's main loop says it is alive, so the launcher can tell a hung stage
//! (a deadlock, an endless loop, a process stopped with SIGSTOP) from one that is just idle.
//!
//! With [`enable`] (the launcher starts stages with `--heartbeat`), [`beat`] prints `ALIVE` on
//! stdout at most every [`PERIOD_NS`]. It is called from the places a working stage passes
//! often: each turn of the wait loop (which wakes at least every 500 ms even when idle) and
//! every slice of [`MonotonicClock`](crate::MonotonicClock)'s
//! [`sleep_until`](crate::Clock::sleep_until), so a long planned sleep beats while a stuck loop
//! does not. It is process-wide because a stage is a process.
//!
//! The beats also tell a stage that its launcher is gone. Once the launcher has died (killed
//! with SIGKILL, or crashed), the read end of the pipe is closed, and the next beat fails with
//! a broken pipe. The stage then ends as on SIGTERM: its outputs end and its report is written.
//! Without that, a stage would go on publishing targets with no one supervising it.

use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};

use iceoryx2_bb_posix::process::Process;
use iceoryx2_bb_posix::signal::{Signal, SignalHandler};

/// The shortest time between two `ALIVE` lines, ns.
pub const PERIOD_NS: i64 = 250_000_000;

static ENABLED: AtomicBool = AtomicBool::new(false);
static LAST: AtomicI64 = AtomicI64::new(i64::MIN);
static ORPHANED: AtomicBool = AtomicBool::new(false);

/// Starts beating (once per process; `reachline stage --heartbeat`).
pub fn enable() {
    // Installs the SIGINT/SIGTERM handlers, so that the SIGTERM a lost launcher leads to
    // ends the stage cleanly rather than killing it.
    let _ = SignalHandler::termination_requested();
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
        let written = writeln!(out, "ALIVE").and_then(|()| out.flush());
        if written.is_err_and(|e| e.kind() == ErrorKind::BrokenPipe) {
            orphaned();
        }
    }
}

/// No one reads the stage's stdout any more (a beat, or `READY`, met a broken pipe): the stage
/// stops itself as SIGTERM would stop it, once.
pub fn orphaned() {
    if ORPHANED.swap(true, Ordering::Relaxed) {
        return;
    }
    // The log is a file of the launcher's making, not a pipe to it, so this line is kept.
    let _ = writeln!(std::io::stderr(), "the launcher is gone (its end of the heartbeat pipe closed): stopping");
    let _ = Process::from_self().send_signal(Signal::Terminate);
}
