//! Taking whole CDR messages from one topic.

use std::sync::{Mutex, PoisonError};

use rustdds::{DomainParticipant, StatusEvented};

use super::cdr_body::CdrAdapter;
use super::{DdsError, ReaderStatus};

type Inner = rustdds::no_key::DataReader<Vec<u8>, CdrAdapter>;

/// A DDS reader of one ROS topic, made by [`super::Participant::reader`]. It keeps the last
/// [`super::Qos::depth`] samples not yet taken.
pub struct Reader {
    topic: String,
    // rustdds takes through `&mut`; the lock lets a `Reader` be shared like a `Writer`.
    inner: Mutex<Inner>,
    status: Mutex<ReaderStatus>,
    // The reader stops working once its participant is gone; it holds it alive.
    _participant: DomainParticipant,
}

impl std::fmt::Debug for Reader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reader").field("topic", &self.topic).finish_non_exhaustive()
    }
}

impl Reader {
    pub(crate) fn new(topic: &str, inner: Inner, participant: DomainParticipant) -> Reader {
        Reader {
            topic: topic.to_owned(),
            inner: Mutex::new(inner),
            status: Mutex::default(),
            _participant: participant,
        }
    }

    /// The ROS topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The oldest sample not yet taken, as a whole CDR message (the 4-byte header put back, so
    /// `reachline_ros2::msg::X::decode` takes it), or `None` when none is queued. Never blocks.
    pub fn take_cdr(&self) -> Result<Option<Vec<u8>>, DdsError> {
        let mut inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        match inner.take_next_sample() {
            Ok(sample) => Ok(sample.map(|s| s.into_value())),
            Err(source) => Err(DdsError::Read { topic: self.topic.clone(), source }),
        }
    }

    /// Registers the reader with `registry`: it is readable when a sample arrives.
    pub(crate) fn register(&self, registry: &mio::Registry, token: mio::Token) -> std::io::Result<()> {
        let mut inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        registry.register(&mut *inner, token, mio::Interest::READABLE)
    }

    /// The matches and QoS refusals discovery has reported so far (drains rustdds's events).
    pub fn status(&self) -> ReaderStatus {
        let inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        let mut status = self.status.lock().unwrap_or_else(PoisonError::into_inner);
        while let Some(event) = inner.try_recv_status() {
            status.apply(event);
        }
        status.clone()
    }
}
