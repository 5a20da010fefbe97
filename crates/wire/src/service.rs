//! Service names, the per-instance iceoryx2 configuration and the node every stage creates.
//!
//! A pipeline instance (`[a-z0-9_-]{1,32}`, e.g. `default` or a test's unique id) isolates
//! one pipeline from every other on the machine three times over:
//!
//! - every service it uses is named `reachline/<instance>/<boundary>`, so two pipelines never
//!   open each other's services by name;
//! - every node is created with [`instance_config`], whose iceoryx2 file prefix is
//!   `iox2_rl_u<uid>_<instance>_` instead of the default `iox2_`; and
//! - whose iceoryx2 root directory is the user's own, `/tmp/reachline_iox2_u<uid>/`
//!   ([`root_dir`]), not the shared `/tmp/iceoryx2/`: iceoryx2 creates its files for their
//!   owner only (0600, directories 0750), so in a shared root the first user's directory would
//!   lock every other user out, and in `/dev/shm` two users' runs of one instance would collide.
//!   Users cannot open each other's services.
//!
//! iceoryx2 keeps a service's static configuration and its nodes under that root and the shared
//! memory in `/dev/shm`, and names every file after hashes and ids behind the prefix (seen with
//! iceoryx2 0.10, `<root>` being `/tmp/reachline_iox2_u<uid>/`:
//! `<root>services/<prefix><service hash>.service`, `<root>nodes/<prefix><node id>.node_monitor*`,
//! `<root>nodes/<node id>/<prefix>...`, `/dev/shm/<prefix><hash>_<id>.dynamic`, `.data` and
//! `.connection`), so only the prefix tells which files belong to a run: a launcher or test
//! finds every file of an instance with [`instance_files`] and, once every process of the run
//! has exited, removes the one file iceoryx2 keeps on purpose (and what killed stages left)
//! with [`remove_instance_leftovers`].
//!
//! A pipeline split across computers (`[[host]]`, `reachline run --host NAME`) gives each host
//! its own iceoryx2 domain: with a host set ([`set_host`], or [`HOST_ENV`] in the environment,
//! which the launcher passes to its stages), the prefix is `iox2_rl_u<uid>_<instance>.<host>.`
//! (instance and host short enough together for iceoryx2's socket paths). On two computers that changes
//! nothing; on one (tests, trying a split out) the two hosts' stages cannot see each other
//! through shared memory, and only the link carries what crosses.
//!
//! A subscriber outside the pipeline (a C, C++ or Python controller) sets the same prefix
//! (`global.prefix`) and root (`global.root_path`) in its iceoryx2 config and opens the same
//! service name; `docs/wire_layout.md` lists every boundary's payload, user header and queue
//! sizes ([`crate::layout_markdown`] renders it from the code).

use std::path::{Path, PathBuf};

use core::fmt::Debug;
use core::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeBuilder, NodeState, NodeView, node_name::NodeName};
use iceoryx2::prelude::{CallbackProgression, FileName, SemanticString, ZeroCopySend, ipc};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::service::service_name::ServiceName;

use crate::{ImageHeader, TransportError, WireError};

/// A publish-subscribe service of images: `[u8]` pixels with an [`ImageHeader`] user header.
pub type ImageService = publish_subscribe::PortFactory<ipc::Service, [u8], ImageHeader>;
/// A publish-subscribe service of one fixed-size message type (`Detections`, `Points`, `Target`).
pub type MessageService<T> = publish_subscribe::PortFactory<ipc::Service, T, ()>;
/// The event service that wakes a boundary's subscribers.
pub type EventService = event::PortFactory<ipc::Service>;

pub use crate::boundary::{
    ALIVE, Boundary, BoundaryId, CLOSED_PUBLISHERS, DEPTH, DETECTIONS, EXTRINSIC, FRAMES, GATED, OBSERVATIONS, POINTS,
    Qos, STATE, TARGET_POINTS, TARGETS, TRUTH, VERDICTS,
};

/// A boundary's service held open ([`BoundaryId::hold_service`]); dropping it lets the service
/// go once no port uses it.
pub struct HeldService(#[allow(dead_code)] Box<dyn core::any::Any>);

impl HeldService {
    pub(crate) fn new<S: 'static>(service: S) -> HeldService {
        HeldService(Box::new(service))
    }
}

impl core::fmt::Debug for HeldService {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("HeldService")
    }
}

/// The event id a publisher notifies after each send.
pub const DATA_EVENT: usize = 1;
/// The event id a producer notifies once, after its last send: nothing more will come on this
/// boundary. Because a send queues the sample before the notification, a consumer that sees it
/// and then drains its subscriber has everything.
pub const END_OF_STREAM: usize = 2;

/// Checks an instance, boundary or stage name: 1 to 32 characters of `[a-z0-9_-]`.
pub fn validate_name(what: &'static str, name: &str) -> Result<(), WireError> {
    let ok = (1..=32).contains(&name.len())
        && name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-');
    if ok { Ok(()) } else { Err(WireError::BadName { what, name: name.to_string() }) }
}

/// The service between stages at `boundary` of pipeline `instance`: `reachline/<instance>/<boundary>`.
///
/// A publish-subscribe service and the event service that wakes its subscribers share the name
/// (iceoryx2 tells services apart by name and messaging pattern).
pub fn service_name(instance: &str, boundary: impl Into<BoundaryId>) -> Result<ServiceName, TransportError> {
    service_name_raw(instance, boundary.into().name())
}

/// [`service_name`] for a service that is not a pipeline boundary (a benchmark's or a test's own).
pub fn service_name_raw(instance: &str, boundary: &str) -> Result<ServiceName, TransportError> {
    let name = format!("reachline/{instance}/{boundary}");
    let op = || format!("name service {name}");
    validate_name("instance", instance).map_err(|e| TransportError::new(op(), e))?;
    validate_name("boundary", boundary).map_err(|e| TransportError::new(op(), e))?;
    ServiceName::new(&name).map_err(|e| TransportError::new(op(), e))
}

/// The user this process runs as (the owner of `/proc/self`).
pub fn user_id() -> Result<u32, TransportError> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata("/proc/self")
        .map(|m| m.uid())
        .map_err(|e| TransportError::new("find the current user from /proc/self", e))
}

/// The environment variable that names the host whose iceoryx2 domain a process joins.
pub const HOST_ENV: &str = "REACHLINE_HOST";

static HOST: std::sync::OnceLock<Result<Option<String>, String>> = std::sync::OnceLock::new();

/// Joins this process to `host`'s iceoryx2 domain. Call it before any node is created; it
/// fails once the process has used another domain (or [`HOST_ENV`] names another host).
pub fn set_host(host: &str) -> Result<(), TransportError> {
    let what = || format!("join host {host:?}'s iceoryx2 domain");
    validate_name("host", host).map_err(|e| TransportError::new(what(), e))?;
    let set = HOST.get_or_init(|| Ok(Some(host.to_string())));
    match set {
        Ok(Some(h)) if h == host => Ok(()),
        other => Err(TransportError::new(
            what(),
            std::io::Error::other(format!("this process is already in the domain of {other:?}")),
        )),
    }
}

/// The host this process's domain belongs to: [`set_host`]'s, else [`HOST_ENV`]'s, else none.
pub fn host() -> Result<Option<&'static str>, TransportError> {
    let set = HOST.get_or_init(|| match std::env::var(HOST_ENV) {
        Ok(h) => validate_name("host", &h)
            .map(|_| Some(h.clone()))
            .map_err(|_| format!("{HOST_ENV}={h:?}: expected 1 to 32 of [a-z0-9_-]")),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(e) => Err(format!("{HOST_ENV}: {e}")),
    });
    match set {
        Ok(h) => Ok(h.as_deref()),
        Err(e) => Err(TransportError::new("read the host's domain", std::io::Error::other(e.clone()))),
    }
}

/// The file prefix of every iceoryx2 file of `instance`: `iox2_rl_u<uid>_<instance>_`, or
/// `iox2_rl_u<uid>_<instance>.<host>.` on a host ([`host`]).
pub fn instance_prefix(instance: &str) -> Result<String, TransportError> {
    validate_name("instance", instance)
        .map_err(|e| TransportError::new(format!("name the files of instance {instance:?}"), e))?;
    let Some(h) = host()? else {
        return Ok(format!("iox2_rl_u{}_{instance}_", user_id()?));
    };
    let prefix = format!("iox2_rl_u{}_{instance}.{h}.", user_id()?);
    // An event listener is a Unix socket at `<root><prefix><u128 hash>.event`, and a socket's
    // path holds at most 107 bytes: iceoryx2 fails to create it past that.
    let path = root_dir()?.len() + prefix.len() + 39 + ".event".len();
    if path > 107 {
        return Err(TransportError::new(
            format!("name the files of instance {instance:?} on host {h:?}"),
            std::io::Error::other(format!(
                "together they make iceoryx2's socket paths {path} bytes long, past the 107 a Unix socket allows: shorten \
                 the instance or the host name"
            )),
        ));
    }
    Ok(prefix)
}

/// The iceoryx2 root directory of this user's pipelines: `/tmp/reachline_iox2_u<uid>/` (a host's
/// domain differs by its prefix alone).
pub fn root_dir() -> Result<String, TransportError> {
    Ok(format!("/tmp/reachline_iox2_u{}/", user_id()?))
}

/// iceoryx2's global configuration with the file prefix of `instance` ([`instance_prefix`]).
pub fn instance_config(instance: &str) -> Result<Config, TransportError> {
    let prefix = instance_prefix(instance)?;
    let mut config = Config::global_config().clone();
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| TransportError::new(format!("use file prefix {prefix}"), e))?;
    let root = root_dir()?;
    let path = iceoryx2::prelude::Path::new(root.as_bytes())
        .map_err(|e| TransportError::new(format!("use iceoryx2 root {root}"), e))?;
    config.global.set_root_path(&path);
    Ok(config)
}

/// A node of pipeline `instance` named `<instance>/<stage>`, with [`instance_config`].
///
/// After creating it, removes what dead nodes of the same instance left behind (a stage that
/// crashed), so a restarted stage starts clean.
pub fn create_node(instance: &str, stage: &str) -> Result<Node<ipc::Service>, TransportError> {
    let name = format!("{instance}/{stage}");
    validate_name("stage", stage).map_err(|e| TransportError::new(format!("name node {name}"), e))?;
    let config = instance_config(instance)?;
    let node_name = NodeName::new(&name).map_err(|e| TransportError::new(format!("name node {name}"), e))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(&config)
        .create::<ipc::Service>()
        .map_err(|e| TransportError::new(format!("create node {name}"), e))?;
    node.try_cleanup_dead_nodes();
    Ok(node)
}

/// Opens (or creates) the image service at `boundary`: `[u8]` payload, [`ImageHeader`] user header.
///
/// Opened, it takes the publisher limit its creator gave it (the launcher's,
/// [`BoundaryId::hold_service`]); created here (a process outside a launched pipeline), the
/// boundary is closed: one publisher ([`CLOSED_PUBLISHERS`]).
///
/// Fails with iceoryx2's `PublishSubscribeOpenError::IncompatibleTypes` as the cause
/// ([`TransportError::is_incompatible_types`]) when the service exists with another payload or
/// header type, e.g. a build of another [`crate::LAYOUT_VERSION`].
pub fn open_image_service(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &Boundary<[u8], ImageHeader>,
) -> Result<ImageService, TransportError> {
    open_image_service_raw(node, instance, boundary.name(), Qos { publishers: CLOSED_PUBLISHERS, ..boundary.qos() })
}

/// [`open_image_service`] for a service that is not a pipeline boundary (a benchmark's own).
pub fn open_image_service_raw(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &str,
    qos: Qos,
) -> Result<ImageService, TransportError> {
    let name = service_name_raw(instance, boundary)?;
    node.service_builder(&name)
        .publish_subscribe::<[u8]>()
        .user_header::<ImageHeader>()
        // No `payload_alignment`: the bytes follow the 8-aligned header, so a depth frame's u16
        // are aligned anyway (checked where they are cast), and iceoryx2-link 0.10 cannot
        // describe a slice whose element size is not a multiple of its alignment, so a split
        // pipeline could not carry the images.
        .subscriber_max_buffer_size(qos.buffer)
        .subscriber_max_borrowed_samples(qos.borrowed)
        .max_publishers(qos.publishers)
        .max_subscribers(qos.subscribers)
        .open_or_create()
        .map_err(|e| TransportError::new(format!("open image service {name}"), e))
}

/// Opens (or creates) the publish-subscribe service of `T` at `boundary`; the publisher limit
/// as in [`open_image_service`].
pub fn open_message_service<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &Boundary<T>,
) -> Result<MessageService<T>, TransportError> {
    open_message_service_raw(node, instance, boundary.name(), Qos { publishers: CLOSED_PUBLISHERS, ..boundary.qos() })
}

/// [`open_message_service`] for a service that is not a pipeline boundary (a test's own).
pub fn open_message_service_raw<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &str,
    qos: Qos,
) -> Result<MessageService<T>, TransportError> {
    let name = service_name_raw(instance, boundary)?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .history_size(qos.history)
        .subscriber_max_buffer_size(qos.buffer)
        .subscriber_max_borrowed_samples(qos.borrowed)
        .max_publishers(qos.publishers)
        .max_subscribers(qos.subscribers)
        .open_or_create()
        .map_err(|e| TransportError::new(format!("open message service {name}"), e))
}

/// Whether pipeline `instance` has the publish-subscribe service of `boundary` yet: a process
/// outside the pipeline (an external detector) creates no node before it does, since the
/// launcher refuses to start beside a live node of its instance and creates every service
/// itself, with the publishers the pipeline file allows.
pub fn boundary_exists(instance: &str, boundary: impl Into<BoundaryId>) -> Result<bool, TransportError> {
    use iceoryx2::prelude::MessagingPattern;
    use iceoryx2::service::Service;
    let boundary = boundary.into();
    let name = service_name(instance, boundary)?;
    ipc::Service::does_exist(&name, &instance_config(instance)?, MessagingPattern::PublishSubscribe)
        .map_err(|e| TransportError::new(format!("look for service {name}"), e))
}

/// Opens (or creates) the event service at `boundary`, whose listener wakes the subscribers of the
/// publish-subscribe service of the same name: a publisher notifies after each send.
pub fn open_event_service(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: impl Into<BoundaryId>,
) -> Result<EventService, TransportError> {
    open_event_service_raw(node, instance, boundary.into().name())
}

/// [`open_event_service`] for a service that is not a pipeline boundary (a test's own).
pub fn open_event_service_raw(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &str,
) -> Result<EventService, TransportError> {
    let name = service_name_raw(instance, boundary)?;
    node.service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| TransportError::new(format!("open event service {name}"), e))
}

/// Every file iceoryx2 keeps for `instance`, under `/dev/shm` and the user's iceoryx2 root
/// ([`root_dir`]): after a clean shutdown of every node this is empty.
pub fn instance_files(instance: &str) -> Result<Vec<PathBuf>, TransportError> {
    let config = instance_config(instance)?;
    let prefix = config.global.prefix.to_string();
    let root = PathBuf::from(config.global.root_path().to_string());
    let mut found = Vec::new();
    for dir in [Path::new("/dev/shm"), root.as_path()] {
        collect_prefixed(dir, &prefix, &mut found);
    }
    found.sort();
    Ok(found)
}

/// After every process of `instance` has exited: cleans up after its dead nodes (a stage that
/// was killed) the iceoryx2 way, then removes the files that remain. Returns every file of the
/// instance that existed when it was called; none exists on return.
///
/// One file always remains after a clean shutdown: `/dev/shm/<prefix><hash>_node.<version>.global_mgmt`,
/// iceoryx2's persistent node counter of the domain (the prefix), which iceoryx2 never removes
/// while the domain may be in use. With one prefix per instance it is this instance's alone, so
/// the launcher removes it once it has reaped all its stages. Calling this while a process of
/// the instance still runs breaks that process's iceoryx2 files.
pub fn remove_instance_leftovers(instance: &str) -> Result<Vec<PathBuf>, TransportError> {
    let found = instance_files(instance)?;
    let config = instance_config(instance)?;
    let mut dead = Vec::new();
    Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    })
    .map_err(|e| TransportError::new(format!("list the nodes of instance {instance}"), e))?;
    for view in dead {
        let id = format!("{:?}", view.id());
        view.blocking_remove_stale_resources(Duration::from_secs(1))
            .map_err(|e| TransportError::new(format!("clean up dead node {id}"), e))?;
    }
    // Deepest first, so a directory is empty when its turn comes.
    for path in instance_files(instance)?.into_iter().rev() {
        let result = if path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) };
        match result {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(TransportError::new(format!("remove {}", path.display()), e)),
        }
    }
    Ok(found)
}

fn collect_prefixed(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path.clone());
        }
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            collect_prefixed(&path, prefix, found);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransportCause;

    /// The `what` of the [`WireError::BadName`] that made `result` fail.
    fn bad_name<T>(result: Result<T, TransportError>) -> Option<&'static str> {
        match result {
            Err(TransportError { source: TransportCause::Name(WireError::BadName { what, .. }), .. }) => Some(what),
            _ => None,
        }
    }

    #[test]
    fn names_a_service_after_instance_and_boundary() {
        assert_eq!(service_name("default", FRAMES).unwrap().as_str(), "reachline/default/frames");
        let uid = user_id().unwrap();
        assert_eq!(instance_prefix("run-7_a").unwrap(), format!("iox2_rl_u{uid}_run-7_a_"));
        let config = instance_config("abc").unwrap();
        assert_eq!(config.global.prefix.to_string(), format!("iox2_rl_u{uid}_abc_"));
        assert_eq!(config.global.root_path().to_string(), format!("/tmp/reachline_iox2_u{uid}/"));
    }

    #[test]
    fn rejects_bad_instance_and_boundary_names() {
        for bad in ["", "Default", "a/b", "a b", "ü", "../x", &"a".repeat(33)] {
            assert_eq!(bad_name(service_name(bad, FRAMES)), Some("instance"), "{bad:?}");
            assert_eq!(bad_name(service_name_raw("ok", bad)), Some("boundary"), "{bad:?}");
        }
        assert!(service_name_raw(&"a".repeat(32), "x").is_ok());
        assert_eq!(bad_name(create_node("ok", "Detect")), Some("stage"));
        assert_eq!(bad_name(instance_files("a/../b")), Some("instance"));
        let err = service_name("A", FRAMES).unwrap_err();
        assert_eq!(
            err.to_string(),
            "name service reachline/A/frames failed: bad instance name \"A\": expected 1 to 32 characters of [a-z0-9_-]"
        );
    }
}
