//! Sleeping until a reader has a sample.

use std::time::Duration;

use super::{DdsError, Reader};

/// An epoll set of [`Reader`]s: [`Waiter::wait`] returns when one of them has a sample or the
/// time is up. rustdds wakes it once per arrival, so take everything queued after a wake.
pub struct Waiter {
    poll: mio::Poll,
    events: mio::Events,
}

impl std::fmt::Debug for Waiter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Waiter").finish_non_exhaustive()
    }
}

impl Waiter {
    /// A waiter on `readers`.
    pub fn new(readers: &[&Reader]) -> Result<Waiter, DdsError> {
        let poll = mio::Poll::new().map_err(|source| DdsError::Wait { source })?;
        for (i, reader) in readers.iter().enumerate() {
            reader.register(poll.registry(), mio::Token(i)).map_err(|source| DdsError::Wait { source })?;
        }
        Ok(Waiter { poll, events: mio::Events::with_capacity(readers.len().max(1)) })
    }

    /// Sleeps until a reader has a sample (true) or `timeout` passes (false). A signal ends the
    /// wait early, as a timeout.
    pub fn wait(&mut self, timeout: Duration) -> Result<bool, DdsError> {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => Ok(!self.events.is_empty()),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(false),
            Err(source) => Err(DdsError::Wait { source }),
        }
    }
}
