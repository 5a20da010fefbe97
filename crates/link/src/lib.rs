//! reachline's boundaries beyond one shared-memory domain: iceoryx2's link (`iceoryx2-link`,
//! the tunnel backend of the same 0.10 release as the iceoryx2 crate) over a zenoh carrier.
//!
//! iceoryx2 0.10 publishes the link, its tunnel and the carrier contract, but no carrier
//! (the upstream README calls the link a prototype). [`ZenohCarrier`] is one, over a zenoh
//! session, and is checked against upstream's own conformance suites
//! (`iceoryx2-link-conformance-tests`: carrier discovery, propagation and wake-ups; the tunnel's
//! discovery and publish-subscribe), instantiated in `tests/conformance.rs`.
//!
//! A link node bridges only the services its allow-list admits; [`Endpoints`] names the zenoh
//! endpoints explicitly and turns multicast and gossip scouting off, so no traffic goes to an
//! address the configuration does not name.
//!
//! Everything but [`Endpoints`] needs the `zenoh` feature.
#![forbid(unsafe_code)]

#[cfg(feature = "zenoh")]
mod carrier;
mod endpoints;
#[cfg(feature = "zenoh")]
mod run;
#[cfg(feature = "zenoh")]
mod session;

#[cfg(feature = "zenoh")]
pub use carrier::{EventOrder, ZenohCarrier, ZenohChannel};
pub use endpoints::Endpoints;
#[cfg(feature = "zenoh")]
pub use run::{ClockOffset, ENDED, LinkCounts, LinkThread, PeerCounts, PeerWatch};
#[cfg(feature = "zenoh")]
pub use session::open_session;

/// What a link could not do.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// An endpoint is not `tcp/<ip>:<port>`.
    #[error("endpoint {0:?}: expected tcp/<ip>:<port>, e.g. tcp/127.0.0.1:7447")]
    Endpoint(String),
    /// A key prefix zenoh would read as a pattern.
    #[error("key prefix {0:?}: expected a zenoh key without wildcards or a trailing /, e.g. reachline/link/default")]
    Prefix(String),
    /// A service description could not be written down.
    #[error("service description: {0}")]
    Descriptor(String),
    /// The link's iceoryx2 node, its wake-up or its thread could not be made.
    #[error("link: {0}")]
    Node(String),
    /// zenoh refused (its message says why).
    #[error("zenoh: {0}")]
    Zenoh(String),
}
