//! What discovery has found for a writer or a reader: matches, and the remote endpoints it
//! refused for their QoS.

use rustdds::{DataReaderStatus, DataWriterStatus};

/// A [`super::Writer`]'s view of its readers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WriterStatus {
    /// Readers matched now (same topic and type, compatible QoS).
    pub matched: u64,
    /// Readers refused so far because their QoS asks more than this writer offers (DDS's
    /// offered-incompatible-QoS count).
    pub incompatible_qos: u64,
    /// The policy of the last refusal as rustdds names it (`"Reliability"`, `"Durability"`, ..).
    pub incompatible_policy: Option<String>,
}

/// A [`super::Reader`]'s view of its writers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReaderStatus {
    /// Writers matched now (same topic and type, compatible QoS).
    pub matched: u64,
    /// Writers refused so far because they offer less than this reader's QoS asks (DDS's
    /// requested-incompatible-QoS count).
    pub incompatible_qos: u64,
    /// The policy of the last refusal as rustdds names it (`"Reliability"`, `"Durability"`, ..).
    pub incompatible_policy: Option<String>,
}

// rustdds counts in DDS's `long`; a count is never negative.
fn count(n: i32) -> u64 {
    u64::try_from(n).unwrap_or(0)
}

impl WriterStatus {
    pub(crate) fn apply(&mut self, event: DataWriterStatus) {
        match event {
            DataWriterStatus::PublicationMatched { current, .. } => self.matched = count(current.count()),
            DataWriterStatus::OfferedIncompatibleQos { count: total, last_policy_id, .. } => {
                self.incompatible_qos = count(total.count());
                self.incompatible_policy = Some(format!("{last_policy_id:?}"));
            }
            DataWriterStatus::LivelinessLost { .. } | DataWriterStatus::OfferedDeadlineMissed { .. } => {}
        }
    }
}

impl ReaderStatus {
    pub(crate) fn apply(&mut self, event: DataReaderStatus) {
        match event {
            DataReaderStatus::SubscriptionMatched { current, .. } => self.matched = count(current.count()),
            DataReaderStatus::RequestedIncompatibleQos { count: total, last_policy_id, .. } => {
                self.incompatible_qos = count(total.count());
                self.incompatible_policy = Some(format!("{last_policy_id:?}"));
            }
            _ => {} // liveliness, deadlines, rejected and lost samples: not reported here
        }
    }
}
