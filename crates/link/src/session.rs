//! [`open_session`]: a zenoh peer session that reaches only the endpoints it is given.

use zenoh::Wait;

use crate::{Endpoints, LinkError};

/// Opens a zenoh session in peer mode on `endpoints`, with multicast scouting and gossip off:
/// it talks to the addresses named and no others.
pub fn open_session(endpoints: &Endpoints) -> Result<zenoh::Session, LinkError> {
    let mut config = zenoh::Config::default();
    let json = |v: &[String]| serde_json::to_string(v).expect("strings serialize");
    let set = |config: &mut zenoh::Config, key: &str, value: &str| {
        config.insert_json5(key, value).map_err(|e| LinkError::Zenoh(format!("config {key} = {value}: {e}")))
    };
    set(&mut config, "mode", "\"peer\"")?;
    set(&mut config, "scouting/multicast/enabled", "false")?;
    set(&mut config, "scouting/gossip/enabled", "false")?;
    set(&mut config, "listen/endpoints", &json(&Endpoints::locators(&endpoints.listen)))?;
    set(&mut config, "connect/endpoints", &json(&Endpoints::locators(&endpoints.connect)))?;
    // A peer that is not up yet is retried rather than failing the open.
    set(&mut config, "connect/timeout_ms", "-1")?;
    set(&mut config, "connect/exit_on_failure", "false")?;
    zenoh::open(config).wait().map_err(|e| LinkError::Zenoh(format!("open a session on {endpoints:?}: {e}")))
}
