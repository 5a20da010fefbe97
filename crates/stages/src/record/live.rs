//! The live view: the recorder's channels served while the run goes, over the Foxglove WebSocket
//! protocol, by the `foxglove` crate's own server (feature `live`).
//!
//! Every channel the recorder writes is advertised under the same topic, schema and bytes as in
//! the MCAP file, so Foxglove's panels read the live run and its recording alike. A message is
//! encoded once and handed to the server only when a client is subscribed to its channel; images
//! are downscaled for the view on their own (`[live] downscale`), and only then.
//!
//! The server runs on its own tokio threads and queues up to `backlog` messages per client,
//! dropping the oldest when a client does not read, so a slow or stalled viewer costs the
//! recorder a queue push and never waits it (the recorder itself is a leaf subscriber: nothing
//! of the pipeline waits for it either).

use std::net::SocketAddr;
use std::path::Path;
use std::time::Duration;

use reachline_config::ConfigError;
use reachline_record::Schema;
use serde::Deserialize;

use crate::StageError;

/// The `[live]` table of the record stage's config.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveConfig {
    /// Where the server listens (port 0: any free port, written to `live.json`).
    pub bind: SocketAddr,
    /// Live images are 1/this of the camera's size (1, 2, 4 or 8).
    pub downscale: u32,
    /// Messages queued per client before the oldest is dropped.
    pub backlog: usize,
    /// How long the server is given, at the end of the run, to send what it has queued.
    pub drain: Duration,
}

/// The table as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LiveDoc {
    bind: Option<String>,
    downscale: Option<u32>,
    backlog: Option<usize>,
    drain_ms: Option<f64>,
}

impl LiveDoc {
    pub(super) fn check(self, path: &Path) -> Result<LiveConfig, StageError> {
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "live", key, m));
        let bind = self.bind.unwrap_or_else(|| "127.0.0.1:8765".into());
        let bind: SocketAddr = bind.parse().map_err(|e| {
            bad("bind", format!("{bind:?}: {e}; expected an address and port such as \"127.0.0.1:8765\""))
        })?;
        let downscale = self.downscale.unwrap_or(2);
        if ![1, 2, 4, 8].contains(&downscale) {
            return Err(bad("downscale", format!("{downscale}: expected 1, 2, 4 or 8")));
        }
        let backlog = self.backlog.unwrap_or(256);
        if !(1..=65_536).contains(&backlog) {
            return Err(bad("backlog", format!("{backlog}: expected 1 to 65536 messages")));
        }
        let drain_ms = self.drain_ms.unwrap_or(300.0);
        if !(drain_ms.is_finite() && (0.0..=10_000.0).contains(&drain_ms)) {
            return Err(bad("drain_ms", format!("{drain_ms}: expected 0 to 10000 ms")));
        }
        Ok(LiveConfig { bind, downscale, backlog, drain: Duration::from_secs_f64(drain_ms * 1e-3) })
    }
}

/// Where a running live view can be reached: `live.json` in the run directory.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LiveAddress {
    /// `ws://host:port`, what Foxglove's "Open connection" dialog takes.
    pub url: String,
    /// The port the server got.
    pub port: u16,
    /// The same, as a link that opens the Foxglove app on it.
    pub app_url: String,
}

impl LiveAddress {
    /// The address of a server bound to `bind` that got `port`.
    pub fn new(bind: SocketAddr, port: u16) -> LiveAddress {
        let url = format!("ws://{}:{port}", bind.ip());
        let app_url = format!("https://app.foxglove.dev/view?ds=foxglove-websocket&ds.url={url}");
        LiveAddress { url, port, app_url }
    }
}

#[cfg(feature = "live")]
pub use server::Live;

#[cfg(feature = "live")]
mod server {
    use super::*;
    use std::collections::BTreeMap;
    use std::sync::Arc;

    use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, WebSocketServer, WebSocketServerHandle};

    /// The running server and one channel per recorded topic.
    pub struct Live {
        context: Arc<Context>,
        server: WebSocketServerHandle,
        channels: BTreeMap<String, Arc<RawChannel>>,
        address: LiveAddress,
        downscale: u32,
        drain: Duration,
    }

    impl Live {
        /// Starts the server, named after the run's instance.
        pub fn start(config: &LiveConfig, instance: &str) -> Result<Live, StageError> {
            let context = Context::new();
            let server = WebSocketServer::new()
                .name(format!("reachline {instance}"))
                .bind(config.bind.ip().to_string(), config.bind.port())
                .message_backlog_size(config.backlog)
                .context(&context)
                .start_blocking()
                .map_err(|e| StageError::Live(format!("cannot serve on {}: {e}", config.bind)))?;
            let address = LiveAddress::new(config.bind, server.port());
            Ok(Live {
                context,
                server,
                channels: BTreeMap::new(),
                address,
                downscale: config.downscale,
                drain: config.drain,
            })
        }

        /// Where clients connect.
        pub fn address(&self) -> &LiveAddress {
            &self.address
        }

        /// Images for the view are 1/this of their size.
        pub fn downscale(&self) -> u32 {
            self.downscale
        }

        /// Advertises `topic` with the schema its recording channel has.
        pub fn add(&mut self, topic: &str, schema: Schema<'_>) -> Result<(), StageError> {
            let channel = ChannelBuilder::new(topic)
                .context(&self.context)
                .message_encoding(schema.encoding.message_encoding())
                .schema(foxglove::Schema::new(schema.name, schema.encoding.schema_encoding(), schema.data.to_vec()))
                .build_raw()
                .map_err(|e| StageError::Live(format!("channel {topic}: {e}")))?;
            self.channels.insert(topic.to_string(), channel);
            Ok(())
        }

        /// Whether a client is subscribed to `topic` (else what would be sent is not built).
        pub fn wanted(&self, topic: &str) -> bool {
            self.channels.get(topic).is_some_and(|c| c.has_sinks())
        }

        /// Queues `message` for every client subscribed to `topic`; whether there was one.
        pub fn send(&self, topic: &str, message: &[u8], log_time_unix_ns: u64) -> bool {
            let Some(channel) = self.channels.get(topic).filter(|c| c.has_sinks()) else { return false };
            channel.log_with_meta(message, PartialMetadata::with_log_time(log_time_unix_ns));
            true
        }

        /// Gives the clients `drain` to take what is queued for them, then closes the server.
        /// A graceful stop waits for every client's last write, which a client that does not
        /// read never lets finish: it gets `drain` more, then its connection is dropped.
        pub fn finish(self) {
            std::thread::sleep(self.drain);
            for channel in self.channels.values() {
                channel.close();
            }
            let stopping = self.server.stop();
            let (done, stopped) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                stopping.wait_blocking();
                let _ = done.send(());
            });
            let _ = stopped.recv_timeout(self.drain.max(Duration::from_millis(100)));
        }
    }
}

/// Without the feature, `[live]` is refused when the config is read, so no value exists.
#[cfg(not(feature = "live"))]
pub enum Live {}

#[cfg(not(feature = "live"))]
#[allow(missing_docs)]
impl Live {
    pub fn start(_: &LiveConfig, _: &str) -> Result<Live, StageError> {
        Err(StageError::NotBuilt { kind: "record ([live])", feature: "live" })
    }
    pub fn address(&self) -> &LiveAddress {
        match *self {}
    }
    pub fn add(&mut self, _: &str, _: Schema<'_>) -> Result<(), StageError> {
        match *self {}
    }
    pub fn wanted(&self, _: &str) -> bool {
        match *self {}
    }
    pub fn send(&self, _: &str, _: &[u8], _: u64) -> bool {
        match *self {}
    }
    pub fn downscale(&self) -> u32 {
        match *self {}
    }
    pub fn finish(self) {
        match self {}
    }
}
