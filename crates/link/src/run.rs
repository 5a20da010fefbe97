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
use zenoh::Wait;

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
    /// The allowed services the link bridges now, as `pubsub:<name>` and `event:<name>`.
    pub bridged: std::sync::Mutex<std::collections::BTreeSet<String>>,
}

impl LinkCounts {
    /// Whether the link bridges the publish-subscribe (`event` false) or event service `name` now.
    pub fn bridges(&self, name: &str, event: bool) -> bool {
        let key = format!("{}:{name}", if event { "event" } else { "pubsub" });
        self.bridged.lock().unwrap_or_else(|e| e.into_inner()).contains(&key)
    }
}

/// Another host's clock against this one's ([`LinkThread::clock_offset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClockOffset {
    /// What to add to this host's clock to read the other's.
    pub offset_ns: i64,
    /// The round trip of the query it came from: the offset is right to within half of it.
    pub round_trip_ns: i64,
}

/// What a [`PeerWatch`] saw.
#[derive(Debug, Default, Clone)]
pub struct PeerCounts {
    /// The keys alive now.
    pub alive: std::collections::BTreeSet<String>,
    /// Every key seen alive.
    pub ever: std::collections::BTreeSet<String>,
    /// Keys that said they would go (`<key>/ended`), and have not gone yet.
    pub ending: std::collections::BTreeSet<String>,
    /// Times a key alive went away without saying it would (no `<key>/ended` first).
    pub lost: u64,
    /// Times a key went away after `<key>/ended` was declared: a peer that ended on purpose.
    pub ended: u64,
    /// Times a key that had gone came back.
    pub resumed: u64,
}

/// The suffix a peer declares under its key before it goes on purpose ([`PeerCounts::ended`]).
pub const ENDED: &str = "ended";

/// The peers' tokens, followed ([`LinkThread::watch`]).
pub struct PeerWatch {
    seen: Arc<std::sync::Mutex<PeerCounts>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl PeerWatch {
    /// What it saw so far.
    pub fn counts(&self) -> PeerCounts {
        self.seen.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// A running link: this domain's services that `allow` names are offered to the peers, the
/// peers' that it names are mirrored here. Stops when dropped.
pub struct LinkThread {
    session: zenoh::Session,
    tokens: std::sync::Mutex<Vec<zenoh::liveliness::LivelinessToken>>,
    queryables: std::sync::Mutex<Vec<zenoh::query::Queryable<()>>>,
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
        let session = open_session(&endpoints)?;
        let thread = {
            let (stop, counts, session) = (stop.clone(), counts.clone(), session.clone());
            std::thread::Builder::new()
                .name("link".into())
                .spawn(move || {
                    let setup = || -> Result<_, LinkError> {
                        let node = NodeBuilder::new()
                            .config(&config)
                            .create::<ipc::Service>()
                            .map_err(|e| LinkError::Node(format!("{e:?}")))?;
                        let carrier = ZenohCarrier::new(session, &prefix)?;
                        let order = carrier.events_after_samples();
                        let allowed = allow.clone();
                        let mut link = Link::new(node, Tunnel::new(carrier, &config))
                            .with_filter(move |name| allowed.iter().any(|a| a == name.as_str()));
                        let listener = link.listener().map_err(|e| LinkError::Node(format!("{e:?}")))?;
                        Ok((link, listener, order))
                    };
                    let (mut link, listener, order) = match setup() {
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
                        let mark = order.before_cycle();
                        // Discovery lists the domain's services from the file system: milliseconds
                        // a cycle, so it runs every DISCOVER, not on every wake-up for a frame.
                        if discovered.is_none_or(|t| t.elapsed() >= DISCOVER) {
                            if link.discover().is_err() {
                                counts.discovery_errors.fetch_add(1, Ordering::Relaxed);
                            }
                            let bridged = bridged_now(&link, &allow);
                            *counts.bridged.lock().unwrap_or_else(|e| e.into_inner()) = bridged;
                            discovered = Some(std::time::Instant::now());
                        }
                        let propagated = link.propagate();
                        if propagated.is_err() || order.after_cycle(mark).is_err() {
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
            Ok(Ok(())) => Ok(LinkThread {
                session,
                tokens: Default::default(),
                queryables: Default::default(),
                stop,
                counts,
                thread: Some(thread),
            }),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(LinkError::Node("the link thread ended before it started".into())),
        }
    }

    /// Declares `key` alive on the link's session (a zenoh liveliness token) until the link
    /// stops: how one host tells the others it is ready, and that it is still there.
    pub fn announce(&self, key: &str) -> Result<(), LinkError> {
        let token = self
            .session
            .liveliness()
            .declare_token(key)
            .wait()
            .map_err(|e| LinkError::Zenoh(format!("declare {key}: {e}")))?;
        self.tokens.lock().unwrap_or_else(|e| e.into_inner()).push(token);
        Ok(())
    }

    /// Answers clock queries on `key` with `now()` (ns, i64 little-endian) while the link runs:
    /// how the host whose clock a split pipeline reads lets the others measure their offset.
    pub fn serve_clock(&self, key: &str, now: fn() -> i64) -> Result<(), LinkError> {
        let reply_key = key.to_string();
        let queryable = self
            .session
            .declare_queryable(key)
            .callback(move |query| {
                let _ = query.reply(reply_key.as_str(), now().to_le_bytes().to_vec()).wait();
            })
            .wait()
            .map_err(|e| LinkError::Zenoh(format!("serve the clock on {key}: {e}")))?;
        self.queryables.lock().unwrap_or_else(|e| e.into_inner()).push(queryable);
        Ok(())
    }

    /// The offset from `now()` to the clock served on `key` ([`LinkThread::serve_clock`]), and
    /// the round trip it was measured over (its uncertainty is at most half of it): the best of
    /// `rounds` queries, each waiting at most `wait`. `None` when no answer came.
    pub fn clock_offset(
        &self,
        key: &str,
        now: fn() -> i64,
        rounds: usize,
        wait: Duration,
    ) -> Result<Option<ClockOffset>, LinkError> {
        let mut best: Option<ClockOffset> = None;
        for _ in 0..rounds {
            let t0 = now();
            let replies = self
                .session
                .get(key)
                .timeout(wait)
                .wait()
                .map_err(|e| LinkError::Zenoh(format!("ask {key} the time: {e}")))?;
            let Ok(reply) = replies.recv() else { continue };
            let t2 = now();
            let Ok(sample) = reply.result() else { continue };
            let bytes = sample.payload().to_bytes();
            let Ok(stamp) = <[u8; 8]>::try_from(&bytes[..]) else {
                return Err(LinkError::Zenoh(format!("{key} answered {} bytes, not an i64 of ns", bytes.len())));
            };
            let t1 = i64::from_le_bytes(stamp);
            let here = ClockOffset { offset_ns: t1 - (t0 + (t2 - t0) / 2), round_trip_ns: t2 - t0 };
            if best.is_none_or(|b| here.round_trip_ns < b.round_trip_ns) {
                best = Some(here);
            }
        }
        Ok(best)
    }

    /// Follows the peers' tokens under `prefix` ([`LinkThread::announce`]): which are alive now,
    /// and how often one went away and came back, while the returned watch lives.
    pub fn watch(&self, prefix: &str) -> Result<PeerWatch, LinkError> {
        let seen = Arc::new(std::sync::Mutex::new(PeerCounts::default()));
        let subscriber = {
            let seen = seen.clone();
            self.session
                .liveliness()
                .declare_subscriber(format!("{prefix}/**"))
                .history(true)
                .callback(move |sample| {
                    let key = sample.key_expr().as_str().to_string();
                    let mut seen = seen.lock().unwrap_or_else(|e| e.into_inner());
                    match sample.kind() {
                        zenoh::sample::SampleKind::Put => {
                            if let Some(peer) = key.strip_suffix(&format!("/{ENDED}")) {
                                seen.ending.insert(peer.to_string());
                                return;
                            }
                            if seen.alive.insert(key.clone()) && seen.ever.contains(&key) {
                                seen.resumed += 1;
                            }
                            seen.ever.insert(key);
                        }
                        zenoh::sample::SampleKind::Delete => {
                            // A session that closes withdraws its tokens in no set order.
                            let ended = seen.ending.remove(&key);
                            if seen.alive.remove(&key) {
                                if ended {
                                    seen.ended += 1;
                                } else {
                                    seen.lost += 1;
                                }
                            }
                        }
                    }
                })
                .wait()
                .map_err(|e| LinkError::Zenoh(format!("watch {prefix}/**: {e}")))?
        };
        Ok(PeerWatch { seen, _subscriber: subscriber })
    }

    /// What it did so far.
    pub fn counts(&self) -> &LinkCounts {
        &self.counts
    }
}

/// Which of the allowed services `link` bridges, as [`LinkCounts::bridged`] has them.
fn bridged_now<B>(link: &Link<ipc::Service, B>, allow: &[String]) -> std::collections::BTreeSet<String>
where
    B: iceoryx2_link_backend::Backend<ipc::Service>,
{
    use iceoryx2::service::Service;
    use iceoryx2::service::messaging_pattern::MessagingPattern;
    use iceoryx2::service::service_hash::ServiceHash;
    use iceoryx2::service::service_name::ServiceName;
    let mut out = std::collections::BTreeSet::new();
    for name in allow {
        let Ok(service) = ServiceName::new(name) else { continue };
        for (tag, pattern) in [("pubsub", MessagingPattern::PublishSubscribe), ("event", MessagingPattern::Event)] {
            let hash = ServiceHash::new::<<ipc::Service as Service>::ServiceNameHasher>(&service, pattern);
            if link.bridges().contains(&hash) {
                out.insert(format!("{tag}:{name}"));
            }
        }
    }
    out
}

impl Drop for LinkThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
