//! [`ZenohCarrier`] against iceoryx2's own conformance suites for a carrier (discovery,
//! propagation, wake-ups) and for a tunnel over it (discovery, publish-subscribe with fixed-size
//! and slice payloads, events): the contract as upstream tests it, not as we read it.
//!
//! Every peer is a zenoh session on 127.0.0.1 with scouting off, listening on a port of its own
//! and connected to every earlier peer of its fixture; each fixture has a key prefix of its own,
//! so the suites' tests, run in parallel, do not see each other.

// Upstream's test macro checks `target_os = "qnx"`, which this toolchain does not list.
#![allow(unexpected_cfgs)]

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use iceoryx2::service::ipc::Service as Ipc;
use iceoryx2::service::service_hash::ServiceHash;
use iceoryx2_bb_testing::instantiate_conformance_tests;
use iceoryx2_link_conformance_tests::fixture::{CarrierFixture, TunnelFixture};
use iceoryx2_link_conformance_tests::parameters::{AnyName, Event, FixedSizePayload, PublishSubscribe, SlicePayload};
use reachline_link::{Endpoints, ZenohCarrier, open_session};

/// Peers of one fixture: a zenoh mesh on 127.0.0.1 under a prefix of its own.
pub struct Zenoh {
    prefix: String,
    peers: Vec<SocketAddr>,
}

fn free_port() -> SocketAddr {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free port on 127.0.0.1")
}

impl CarrierFixture for Zenoh {
    type Carrier = ZenohCarrier;

    fn new() -> Self {
        static FIXTURES: AtomicUsize = AtomicUsize::new(0);
        let n = FIXTURES.fetch_add(1, Ordering::Relaxed);
        Zenoh { prefix: format!("reachline/conformance/{}/{n}", std::process::id()), peers: Vec::new() }
    }

    fn carrier(&mut self) -> ZenohCarrier {
        let listen = free_port();
        let endpoints = Endpoints { listen: vec![listen], connect: self.peers.clone() };
        let session = open_session(&endpoints).expect("a zenoh session on 127.0.0.1");
        self.peers.push(listen);
        ZenohCarrier::new(session, &self.prefix).expect("a carrier")
    }

    /// A subscription reaches the other peers asynchronously: wait for it as upstream's own
    /// fixtures for networked carriers do, by time.
    fn sync(&self, _: &ServiceHash, _: Duration) -> bool {
        std::thread::sleep(Duration::from_millis(300));
        true
    }
}

impl TunnelFixture for Zenoh {}

instantiate_conformance_tests!(iceoryx2_link_conformance_tests::carrier_discovery, Zenoh);
instantiate_conformance_tests!(iceoryx2_link_conformance_tests::carrier_propagation, Zenoh);
instantiate_conformance_tests!(iceoryx2_link_conformance_tests::carrier_wake, Zenoh);
instantiate_conformance_tests!(iceoryx2_link_conformance_tests::tunnel_discovery, Ipc, PublishSubscribe<AnyName, FixedSizePayload<u64>, u64>, Zenoh);
// A fixed-size message under a user header, as most boundaries are, and a slice under one, as
// the images are (`[u8]` under `ImageHeader`).
mod fixed_size {
    use super::*;
    instantiate_conformance_tests!(iceoryx2_link_conformance_tests::tunnel_publish_subscribe, Ipc, PublishSubscribe<AnyName, FixedSizePayload<u64>, u64>, Zenoh);
}
mod slice {
    use super::*;
    instantiate_conformance_tests!(iceoryx2_link_conformance_tests::tunnel_publish_subscribe, Ipc, PublishSubscribe<AnyName, SlicePayload<u8>, u64>, Zenoh);
}
instantiate_conformance_tests!(iceoryx2_link_conformance_tests::tunnel_event, Ipc, Event<AnyName>, Zenoh);

// Upstream's harness: its `main` runs every registered test (libtest-mimic arguments).
#[allow(missing_docs)]
mod harness {
    iceoryx2_bb_testing::test_harness!();
}
pub use harness::main;
