//! Writing whole CDR messages to one topic.

use std::sync::{Mutex, PoisonError};

use reachline_ros2::cdr::HEADER_LEN;
use rustdds::bytes::Bytes;
use rustdds::{DomainParticipant, StatusEvented};

use super::cdr_body::CdrAdapter;
use super::{DdsError, WriterStatus};

/// A DDS writer of one ROS topic, made by [`super::Participant::writer`].
pub struct Writer {
    topic: String,
    inner: rustdds::no_key::DataWriter<Bytes, CdrAdapter>,
    status: Mutex<WriterStatus>,
    // The writer stops working once its participant is gone; it holds it alive.
    _participant: DomainParticipant,
}

impl std::fmt::Debug for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Writer").field("topic", &self.topic).finish_non_exhaustive()
    }
}

impl Writer {
    pub(crate) fn new(
        topic: &str,
        inner: rustdds::no_key::DataWriter<Bytes, CdrAdapter>,
        participant: DomainParticipant,
    ) -> Writer {
        Writer { topic: topic.to_owned(), inner, status: Mutex::default(), _participant: participant }
    }

    /// The ROS topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Sends one message, `cdr` as [`reachline_ros2`] encodes it: the header `00 01 00 00`, then
    /// the body. Refused ([`DdsError::NotCdr`]) without a little-endian CDR header; the header's
    /// options bytes are not sent (rustdds always sends `00 00`). A reliable writer may block up
    /// to 100 ms for room in its history.
    pub fn write_cdr(&self, cdr: &[u8]) -> Result<(), DdsError> {
        if cdr.len() < HEADER_LEN || cdr[..2] != [0x00, 0x01] {
            let start = cdr[..cdr.len().min(HEADER_LEN)].to_vec();
            return Err(DdsError::NotCdr { topic: self.topic.clone(), len: cdr.len(), start });
        }
        let body = Bytes::copy_from_slice(&cdr[HEADER_LEN..]);
        self.inner.write(body, None).map_err(|e| DdsError::Write { topic: self.topic.clone(), source: e.forget_data() })
    }

    /// Waits up to `max_wait` until every matched reliable reader has acknowledged all that was
    /// written; false if one has not. A process that exits right after its last write would
    /// otherwise take the samples still being repaired with it.
    pub fn wait_acknowledged(&self, max_wait: std::time::Duration) -> bool {
        self.inner.wait_for_acknowledgments(max_wait).unwrap_or(false)
    }

    /// The matches and QoS refusals discovery has reported so far (drains rustdds's events).
    pub fn status(&self) -> WriterStatus {
        let mut status = self.status.lock().unwrap_or_else(PoisonError::into_inner);
        while let Some(event) = self.inner.try_recv_status() {
            status.apply(event);
        }
        status.clone()
    }
}
