//! ROS 2's QoS profiles as DDS QoS policies.

use rustdds::policy::{Durability, History, Reliability};
use rustdds::{QosPolicies, QosPolicyBuilder};

/// The QoS of a topic, as ROS 2 names its profiles. Writer and reader must agree (a best-effort
/// writer never matches a reliable reader; a volatile writer never matches a transient-local
/// reader): see [`super::WriterStatus`] and [`super::ReaderStatus`] for a refusal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qos {
    /// `rclcpp::SensorDataQoS`: best effort, keep last 5, volatile. Images and other streams
    /// where a late sample is worth less than the next one.
    SensorData,
    /// Reliable, keep last `depth`, volatile: ROS 2's default profile (`depth` 10 there).
    /// A writer keeps only `depth` unacknowledged samples, so a burst longer than that can still
    /// lose the oldest.
    Reliable {
        /// Samples kept per writer and per reader, at least 1.
        depth: i32,
    },
    /// Reliable, keep last 1, transient local: a reader that joins late still gets the last
    /// sample (`/tf_static`, "latched" in ROS 1).
    Latched,
}

/// A reliable writer blocks at most this long for room in its history (rmw_fastrtps's default).
const MAX_BLOCKING_MS: i64 = 100;

impl Qos {
    /// The history depth.
    pub fn depth(self) -> i32 {
        match self {
            Qos::SensorData => 5,
            Qos::Reliable { depth } => depth,
            Qos::Latched => 1,
        }
    }

    pub(crate) fn policies(self) -> QosPolicies {
        let reliable = Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(MAX_BLOCKING_MS) };
        let (reliability, durability) = match self {
            Qos::SensorData => (Reliability::BestEffort, Durability::Volatile),
            Qos::Reliable { .. } => (reliable, Durability::Volatile),
            Qos::Latched => (reliable, Durability::TransientLocal),
        };
        QosPolicyBuilder::new()
            .reliability(reliability)
            .history(History::KeepLast { depth: self.depth() })
            .durability(durability)
            .build()
    }
}
