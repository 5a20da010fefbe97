//! `builtin_interfaces/msg/Time` and `Duration`, and `std_msgs/msg/Header`.

use crate::cdr::{CdrError, Reader, Writer};

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch of the clock (Unix
/// time for a driver on the system clock).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, `< 1_000_000_000`.
    pub nanosec: u32,
}

/// A [`Time`] whose `nanosec` is a second or more: not a time, though CDR carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("stamp {sec} s + {nanosec} ns: nanosec must be below 1000000000")]
pub struct TimeError {
    /// The seconds.
    pub sec: i32,
    /// The nanoseconds.
    pub nanosec: u32,
}

impl Time {
    /// The ROS name.
    pub const TYPE: &str = "builtin_interfaces/msg/Time";

    /// Nanoseconds since the epoch; refused if `nanosec` is not below a second (rclcpp's
    /// `Time` would carry it into `sec`, hiding a driver bug).
    pub fn to_nanos(&self) -> Result<i64, TimeError> {
        if i64::from(self.nanosec) >= NANOS_PER_SEC {
            return Err(TimeError { sec: self.sec, nanosec: self.nanosec });
        }
        Ok(i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec))
    }

    /// The time `ns` nanoseconds after the epoch (`sec` rounded toward the past, so `nanosec`
    /// stays below a second before the epoch too); `None` beyond `i32` seconds (2038).
    pub fn from_nanos(ns: i64) -> Option<Time> {
        let sec = i32::try_from(ns.div_euclid(NANOS_PER_SEC)).ok()?;
        Some(Time { sec, nanosec: ns.rem_euclid(NANOS_PER_SEC) as u32 })
    }

    /// Reads the layout (`int32 sec`, `uint32 nanosec`).
    pub fn read(r: &mut Reader<'_>) -> Result<Time, CdrError> {
        Ok(Time { sec: r.i32()?, nanosec: r.u32()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }
}

/// `builtin_interfaces/msg/Duration`: a span of time (a marker's `lifetime`, 0 for forever).
/// Negative spans keep `nanosec` positive: -1 ns is `sec: -1, nanosec: 999_999_999`, as
/// rclcpp writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Duration {
    /// Whole seconds, rounded toward the past.
    pub sec: i32,
    /// Nanoseconds to add to `sec`, `< 1_000_000_000`.
    pub nanosec: u32,
}

impl Duration {
    /// The ROS name.
    pub const TYPE: &str = "builtin_interfaces/msg/Duration";

    /// Reads the layout (`int32 sec`, `uint32 nanosec`), the same as [`Time`]'s.
    pub fn read(r: &mut Reader<'_>) -> Result<Duration, CdrError> {
        Ok(Duration { sec: r.i32()?, nanosec: r.u32()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }
}

/// `std_msgs/msg/Header`: when the data was captured and in which frame.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Header {
    /// Capture time.
    pub stamp: Time,
    /// The frame the data is expressed in (`camera_color_optical_frame`).
    pub frame_id: String,
}

impl Header {
    /// The ROS name.
    pub const TYPE: &str = "std_msgs/msg/Header";
    /// Bytes of the smallest on the wire (`frame_id` empty, written as length 0 with no NUL,
    /// which [`Reader::string`] takes): the bound on a lying element count.
    pub(crate) const MIN_CDR_BYTES: usize = 4 + 4 + 4;

    /// Reads the layout (`stamp`, `string frame_id`).
    pub fn read(r: &mut Reader<'_>) -> Result<Header, CdrError> {
        Ok(Header { stamp: Time::read(r)?, frame_id: r.string()?.to_owned() })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nanos_round_trip_and_an_out_of_range_nanosec_is_refused() {
        let t = Time { sec: 1_700_000_000, nanosec: 123_456_789 };
        assert_eq!(t.to_nanos(), Ok(1_700_000_000_123_456_789));
        assert_eq!(Time::from_nanos(1_700_000_000_123_456_789), Some(t));
        assert_eq!(Time::from_nanos(-1), Some(Time { sec: -1, nanosec: 999_999_999 }));
        assert_eq!(Time::from_nanos(i64::from(i32::MAX) * NANOS_PER_SEC + NANOS_PER_SEC), None);
        let bad = Time { sec: 1, nanosec: 1_000_000_000 };
        assert_eq!(bad.to_nanos(), Err(TimeError { sec: 1, nanosec: 1_000_000_000 }));
        assert!(bad.to_nanos().unwrap_err().to_string().contains("1000000000"));
    }
}
