//! Time stamps on the one monotonic clock every reachline process shares.

use std::fmt;

/// A time in integer nanoseconds.
///
/// Integer nanoseconds keep stamps exact across processes and files (an
/// `f64` of seconds since boot loses nanoseconds after about 100 days).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Stamp(pub i64);

impl Stamp {
    /// A stamp from integer nanoseconds.
    pub const fn from_nanos(nanos: i64) -> Self {
        Self(nanos)
    }

    /// A stamp from seconds, rounded to the nearest nanosecond; `None` when
    /// the value is not finite or does not fit.
    pub fn from_secs_f64(secs: f64) -> Option<Self> {
        let nanos = (secs * 1e9).round();
        (nanos.is_finite() && nanos.abs() < i64::MAX as f64).then_some(Self(nanos as i64))
    }

    /// Nanoseconds.
    pub const fn nanos(self) -> i64 {
        self.0
    }

    /// Seconds, as `f64`, for printing and interpolation weights.
    pub fn secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
}

impl fmt::Display for Stamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.9} s", self.secs_f64())
    }
}
