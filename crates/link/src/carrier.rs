//! [`ZenohCarrier`]: the carrier contract of `iceoryx2-link-carrier`, over a zenoh session.
//!
//! - **Offers** are zenoh liveliness tokens, one per offered service, under
//!   `<prefix>/offer/<peer>/<service hash>/<descriptor>`, the descriptor being its JSON in hex
//!   (a token carries no payload, so the key does). A token goes with the session that declared
//!   it, so a peer that disappears withdraws its offers without saying so, and the other side's
//!   link closes its mirrors.
//! - **Frames** of a service go on `<prefix>/data/<service hash>/<descriptor digest>`: reliable, blocking on
//!   congestion (the carrier contract allows no loss), sent to remote subscribers only.
//! - **Wake-ups**: every change of the peers' offers and every arriving frame signals the link's
//!   wake handle, so a link can sleep until there is work.

use std::collections::BTreeMap;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use iceoryx2::service::service_hash::ServiceHash;
use iceoryx2_bb_elementary::generation::Generation;
use iceoryx2_link_backend::service_description::ServiceDescriptor;
use iceoryx2_link_backend::{Reactive, WakeHandle};
use iceoryx2_link_carrier::{Announcement, Carrier, Channel, Frame, Offer, PeerId};
use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, SampleKind};

use crate::LinkError;

/// What the session's callbacks share with the carrier.
#[derive(Default)]
struct Shared {
    /// The peers' offers, by token key.
    offers: BTreeMap<String, Offer>,
    generation: u64,
    wake: Option<WakeHandle>,
}

impl Shared {
    fn signal(&self) {
        if let Some(w) = &self.wake {
            w.signal();
        }
    }
}

/// How a carrier orders a service's notifications after its samples, when a link asks it to
/// ([`ZenohCarrier::events_after_samples`]). A subscriber woken by a notification whose sample
/// has not crossed yet finds nothing and sleeps until the next one: so a cycle's notifications
/// are sent after its samples, and an arriving notification is handed out only in a cycle after
/// every frame that arrived before it.
#[derive(Default)]
struct Order {
    defer: std::sync::atomic::AtomicBool,
    /// Frames arrived, of any channel: each arriving frame's index.
    arrivals: std::sync::atomic::AtomicU64,
    /// Notifications that arrived before this index may be handed out.
    released: std::sync::atomic::AtomicU64,
    /// Notifications to send at the end of the cycle.
    deferred: Mutex<Vec<(Arc<Publisher<'static>>, Vec<u8>)>>,
}

/// A link's hold on a carrier's ordering of notifications after samples.
pub struct EventOrder(Arc<Order>);

impl EventOrder {
    /// Call before a cycle: the mark [`EventOrder::after_cycle`] takes.
    pub fn before_cycle(&self) -> u64 {
        self.0.arrivals.load(std::sync::atomic::Ordering::Acquire)
    }

    /// Call after a cycle: sends its notifications, and releases those that arrived before it began.
    pub fn after_cycle(&self, mark: u64) -> Result<(), LinkError> {
        let deferred = std::mem::take(&mut *self.0.deferred.lock().unwrap_or_else(|e| e.into_inner()));
        self.0.released.store(mark, std::sync::atomic::Ordering::Release);
        for (publisher, bytes) in deferred {
            publisher.put(bytes).wait().map_err(|e| LinkError::Zenoh(format!("send: {e}")))?;
        }
        Ok(())
    }
}

/// A carrier over one zenoh session: a peer of every other carrier with the same key prefix
/// that its session reaches.
pub struct ZenohCarrier {
    session: zenoh::Session,
    prefix: String,
    peer: PeerId,
    shared: Arc<Mutex<Shared>>,
    tokens: BTreeMap<String, LivelinessToken>,
    order: Arc<Order>,
    _offers: Subscriber<()>,
}

impl ZenohCarrier {
    /// A carrier on `session`, its keys under `prefix` (a zenoh key expression without
    /// wildcards, e.g. `reachline/link/default`). The peer id is the session's zenoh id.
    pub fn new(session: zenoh::Session, prefix: &str) -> Result<ZenohCarrier, LinkError> {
        if prefix.is_empty() || prefix.contains(['*', '$', '?', '#']) || prefix.ends_with('/') {
            return Err(LinkError::Prefix(prefix.to_string()));
        }
        let mut id = [0u8; PeerId::LENGTH];
        id.copy_from_slice(&session.zid().to_le_bytes()[..PeerId::LENGTH]);
        let peer = PeerId::new(id);
        let shared = Arc::new(Mutex::new(Shared::default()));
        let own = hex(peer.as_bytes());
        let on_offer = {
            let (shared, prefix) = (shared.clone(), prefix.to_string());
            move |sample: zenoh::sample::Sample| {
                let key = sample.key_expr().as_str().to_string();
                let Some(offer) = parse_offer(&prefix, &key) else { return };
                if hex(offer.peer.as_bytes()) == own {
                    return;
                }
                let mut s = shared.lock().unwrap_or_else(|e| e.into_inner());
                let changed = match sample.kind() {
                    SampleKind::Put => s.offers.insert(key, offer).is_none(),
                    SampleKind::Delete => s.offers.remove(&key).is_some(),
                };
                if changed {
                    s.generation += 1;
                    s.signal();
                }
            }
        };
        let offers = session
            .liveliness()
            .declare_subscriber(format!("{prefix}/offer/**"))
            .history(true)
            .callback(on_offer)
            .wait()
            .map_err(|e| LinkError::Zenoh(format!("subscribe to the offers: {e}")))?;
        Ok(ZenohCarrier {
            session,
            prefix: prefix.to_string(),
            peer,
            shared,
            tokens: BTreeMap::new(),
            order: Arc::default(),
            _offers: offers,
        })
    }

    /// Orders every service's notifications after its samples, cycle by cycle, for a link that
    /// calls the returned hold's [`EventOrder::before_cycle`] and [`EventOrder::after_cycle`]
    /// around each propagation (without it, each frame is sent and handed out as it comes).
    pub fn events_after_samples(&self) -> EventOrder {
        self.order.defer.store(true, std::sync::atomic::Ordering::Release);
        EventOrder(self.order.clone())
    }

    /// This carrier's peer id (its session's zenoh id).
    pub fn peer(&self) -> PeerId {
        self.peer
    }

    fn offer_key(&self, hash: &ServiceHash) -> String {
        format!("{}/offer/{}/{}", self.prefix, hex(self.peer.as_bytes()), hash.as_str())
    }
}

/// The offer a token key stands for, or `None` for a key that is not one (another version's,
/// or mangled: a peer's keys arrive from the network).
fn parse_offer(prefix: &str, key: &str) -> Option<Offer> {
    let rest = key.strip_prefix(prefix)?.strip_prefix("/offer/")?;
    let mut parts = rest.split('/');
    let (peer, hash, descriptor) = (parts.next()?, parts.next()?, parts.next()?);
    if parts.next().is_some() {
        return None;
    }
    let peer: [u8; PeerId::LENGTH] = unhex(peer)?.try_into().ok()?;
    let descriptor: ServiceDescriptor = serde_json::from_slice(&unhex(descriptor)?).ok()?;
    // The hash in the key is what a withdrawal names; it must be the descriptor's own.
    (descriptor.hash.as_str() == hash).then_some(Offer { peer: PeerId::new(peer), descriptor })
}

/// FNV-1a, 64 bits: a digest that is the same on every peer and every build (std's hasher is
/// neither promised to be).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len()).step_by(2).map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok()).collect()
}

impl Carrier for ZenohCarrier {
    type AnnouncementError = LinkError;
    type ListError = LinkError;
    type ChannelError = LinkError;
    type Channel = ZenohChannel;

    fn announce(&mut self, announcement: Announcement) -> Result<(), LinkError> {
        match announcement {
            Announcement::Offered { descriptor } => {
                let hash = descriptor.hash;
                let json = serde_json::to_vec(&descriptor).map_err(|e| LinkError::Descriptor(e.to_string()))?;
                let key = format!("{}/{}", self.offer_key(&hash), hex(&json));
                let token = self
                    .session
                    .liveliness()
                    .declare_token(key)
                    .wait()
                    .map_err(|e| LinkError::Zenoh(format!("offer {}: {e}", hash.as_str())))?;
                // A second offer of one service replaces the first (and its token goes).
                self.tokens.insert(hash.as_str().to_string(), token);
            }
            Announcement::Withdrawn { hash } => {
                if let Some(token) = self.tokens.remove(hash.as_str()) {
                    token.undeclare().wait().map_err(|e| LinkError::Zenoh(format!("withdraw: {e}")))?;
                }
            }
        }
        Ok(())
    }

    fn generation(&self) -> Generation {
        Generation::At(self.shared.lock().unwrap_or_else(|e| e.into_inner()).generation)
    }

    fn offers(&self, callback: &mut dyn FnMut(Offer)) -> Result<(), LinkError> {
        let offers: Vec<Offer> =
            self.shared.lock().unwrap_or_else(|e| e.into_inner()).offers.values().cloned().collect();
        for offer in offers {
            callback(offer);
        }
        Ok(())
    }

    fn open_channel(&mut self, descriptor: &ServiceDescriptor) -> Result<ZenohChannel, LinkError> {
        // One service name can be offered with other types on each side: the channel is the
        // descriptor's (its types included), not the name's.
        let json = serde_json::to_vec(descriptor).map_err(|e| LinkError::Descriptor(e.to_string()))?;
        let key = format!("{}/data/{}/{:016x}", self.prefix, descriptor.hash.as_str(), fnv1a(&json));
        let publisher = self
            .session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            // Sent at once, not held for a batch: a frame's latency is the graph's.
            .express(true)
            .allowed_destination(Locality::Remote)
            .wait()
            .map_err(|e| LinkError::Zenoh(format!("publish {key}: {e}")))?;
        let queue = Arc::new(Mutex::new(VecDeque::new()));
        let on_frame = {
            let (queue, shared, order) = (queue.clone(), self.shared.clone(), self.order.clone());
            move |sample: zenoh::sample::Sample| {
                let bytes = sample.payload().to_bytes().into_owned();
                let index = order.arrivals.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
                // The contract allows no loss, and zenoh's receive thread must not wait on the
                // link: the queue is unbounded, and the link empties it on every propagation.
                queue.lock().unwrap_or_else(|e| e.into_inner()).push_back((index, bytes));
                shared.lock().unwrap_or_else(|e| e.into_inner()).signal();
            }
        };
        let subscriber = self
            .session
            .declare_subscriber(key.clone())
            .allowed_origin(Locality::Remote)
            .callback(on_frame)
            .wait()
            .map_err(|e| LinkError::Zenoh(format!("subscribe {key}: {e}")))?;
        let event = matches!(descriptor.types, iceoryx2_link_backend::service_description::ServiceTypes::Event);
        Ok(ZenohChannel {
            publisher: Arc::new(publisher),
            queue,
            event,
            order: self.order.clone(),
            _subscriber: subscriber,
        })
    }
}

impl Reactive for ZenohCarrier {
    fn attach(&mut self, wake: WakeHandle) {
        self.shared.lock().unwrap_or_else(|e| e.into_inner()).wake = Some(wake);
    }
}

/// A channel's arrived frames, each with its arrival index ([`Order`]).
type Arrived = Arc<Mutex<VecDeque<(u64, Vec<u8>)>>>;

/// One service's frames, both ways.
pub struct ZenohChannel {
    publisher: Arc<Publisher<'static>>,
    /// Arrived frames, each with its arrival index.
    queue: Arrived,
    /// An event service's channel: its notifications are ordered after samples ([`Order`]).
    event: bool,
    order: Arc<Order>,
    _subscriber: Subscriber<()>,
}

impl Channel for ZenohChannel {
    type Error = LinkError;

    fn send(&mut self, frame: Frame<'_>) -> Result<(), LinkError> {
        if self.event && self.order.defer.load(std::sync::atomic::Ordering::Acquire) {
            let mut deferred = self.order.deferred.lock().unwrap_or_else(|e| e.into_inner());
            deferred.push((self.publisher.clone(), frame.to_bytes().to_vec()));
            return Ok(());
        }
        self.publisher.put(frame.to_bytes()).wait().map_err(|e| LinkError::Zenoh(format!("send: {e}")))
    }

    fn receive<R>(&mut self, on_frame: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, LinkError> {
        let mut queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        if self.event && self.order.defer.load(std::sync::atomic::Ordering::Acquire) {
            let released = self.order.released.load(std::sync::atomic::Ordering::Acquire);
            if queue.front().is_none_or(|(index, _)| *index >= released) {
                return Ok(None);
            }
        }
        let next = queue.pop_front();
        drop(queue);
        Ok(next.map(|(_, bytes)| on_frame(&bytes)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_round_trips_and_refuses_what_is_not_hex() {
        assert_eq!(unhex(&hex(&[0, 1, 0xab, 0xff])), Some(vec![0, 1, 0xab, 0xff]));
        for bad in ["a", "zz", "0g", "é0"] {
            assert_eq!(unhex(bad), None, "{bad}");
        }
    }

    #[test]
    fn a_key_that_is_not_an_offer_is_ignored() {
        for key in ["p/offer", "p/offer/00/11", "p/offer/zz/11/22", "q/offer/00/11/22", "p/offer/00/11/22/33"] {
            assert!(parse_offer("p", key).is_none(), "{key}");
        }
    }
}
