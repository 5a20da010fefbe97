//! [`LinkThread`]: a link between this domain's iceoryx2 services and its peers', on a thread.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::node::NodeBuilder;
use iceoryx2::service::ipc;
use iceoryx2_link::Link;
use iceoryx2_link_tunnel::Tunnel;

use crate::{Endpoints, LinkError, ZenohCarrier, open_session};

/// What a link thread did, readable while it runs.
#[derive(Debug, Default)]
pub struct LinkCounts {
    /// Discovery cycles that failed (the link retries on the next).
    pub discovery_errors: AtomicU64,
    /// Propagation cycles that failed (a malformed frame, a full mirror).
    pub propagation_errors: AtomicU64,
    /// Cycles run.
    pub cycles: AtomicU64,
}

/// A running link: this domain's services that `allow` names are offered to the peers, the
/// peers' that it names are mirrored here. Stops when dropped.
pub struct LinkThread {
    stop: Arc<AtomicBool>,
    counts: Arc<LinkCounts>,
    thread: Option<JoinHandle<()>>,
}

/// How long a cycle sleeps before it looks at both sides again. The link's wake-up is not
/// used: a 200 us `timed_wait` on it returned after about 10 ms (iceoryx2 0.10, this
/// machine), which made every crossing wait that long; a plain sleep bounds the wait.
const POLL: Duration = Duration::from_micros(200);

/// How often the link looks for services that appeared or went, on either side.
const DISCOVER: Duration = Duration::from_millis(50);

impl LinkThread {
    /// Starts a link for the iceoryx2 domain `config` over a zenoh session on `endpoints`,
    /// keys under `prefix`, bridging the services named in `allow` (exact service names).
    /// Returns once the session is open and the link's node exists.
    pub fn spawn(
        config: Config,
        endpoints: Endpoints,
        prefix: String,
        allow: Vec<String>,
    ) -> Result<LinkThread, LinkError> {
        let stop = Arc::new(AtomicBool::new(false));
        let counts = Arc::new(LinkCounts::default());
        let (ready, started) = std::sync::mpsc::channel();
        let thread = {
            let (stop, counts) = (stop.clone(), counts.clone());
            std::thread::Builder::new()
                .name("link".into())
                .spawn(move || {
                    let setup = || -> Result<_, LinkError> {
                        let node = NodeBuilder::new()
                            .config(&config)
                            .create::<ipc::Service>()
                            .map_err(|e| LinkError::Node(format!("{e:?}")))?;
                        let carrier = ZenohCarrier::new(open_session(&endpoints)?, &prefix)?;
                        let mut link = Link::new(node, Tunnel::new(carrier, &config))
                            .with_filter(move |name| allow.iter().any(|a| a == name.as_str()));
                        let listener = link.listener().map_err(|e| LinkError::Node(format!("{e:?}")))?;
                        Ok((link, listener))
                    };
                    let (mut link, listener) = match setup() {
                        Ok(l) => {
                            let _ = ready.send(Ok(()));
                            l
                        }
                        Err(e) => {
                            let _ = ready.send(Err(e));
                            return;
                        }
                    };
                    let mut discovered: Option<std::time::Instant> = None;
                    while !stop.load(Ordering::Relaxed) {
                        // Discovery lists the domain's services from the file system: milliseconds
                        // a cycle, so it runs every DISCOVER, not on every wake-up for a frame.
                        if discovered.is_none_or(|t| t.elapsed() >= DISCOVER) {
                            if link.discover().is_err() {
                                counts.discovery_errors.fetch_add(1, Ordering::Relaxed);
                            }
                            discovered = Some(std::time::Instant::now());
                        }
                        if link.propagate().is_err() {
                            counts.propagation_errors.fetch_add(1, Ordering::Relaxed);
                        }
                        counts.cycles.fetch_add(1, Ordering::Relaxed);
                        let _ = listener.try_wait(|_| {});
                        std::thread::sleep(POLL);
                    }
                })
                .map_err(|e| LinkError::Node(format!("spawn the link thread: {e}")))?
        };
        match started.recv() {
            Ok(Ok(())) => Ok(LinkThread { stop, counts, thread: Some(thread) }),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(LinkError::Node("the link thread ended before it started".into())),
        }
    }

    /// What it did so far.
    pub fn counts(&self) -> &LinkCounts {
        &self.counts
    }
}

impl Drop for LinkThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
