//! What a reachline stage process runs on, whatever the stage: its [`Ports`] (typed iceoryx2
//! publishers and subscribers that open only what the stage's pipeline entry lists), the wait
//! loop ([`ports::run_until_end`]), the [`Clock`], the [`heartbeat`], the traffic counts that
//! outlive the process ([`live`]) and its metrics ([`Stats`], named by the enums of [`metric`]).
//! The [`Stage`] trait every stage kind implements and the one loop that runs any of them
//! ([`stage::run`]), or several of them composed on one thread ([`compose::run`]); the stages themselves are in `reachline-stages`.

mod clock;
pub mod compose;
pub mod distribution;
mod error;
pub mod heartbeat;
pub mod live;
pub mod metric;
pub mod ports;
pub mod stage;
pub mod stats;

pub use clock::{Clock, MonotonicClock};
pub use error::RuntimeError;
pub use ports::Ports;
pub use stage::{Context, Progress, RunLimits, Stage};
pub use stats::Stats;
