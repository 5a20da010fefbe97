//! The bridge stage: the pipeline's targets, verdicts, body pose and extrinsic as ROS 2 topics
//! over DDS, so a controller, RViz or Foxglove on ROS 2 sees reachline with no plugin and no ROS
//! install on this side ([`reachline_bridge`]; the DDS stack is rustdds, behind the `dds`
//! feature). The shared-memory graph stays the fast path; the bridge only listens to it.
//!
//! What it publishes (names under `namespace`, [`reachline_bridge::topics`]; docs/ros2.md):
//! - `<ns>/target`: each published target, `geometry_msgs/msg/PoseStamped` in the world frame,
//!   and `<ns>/targets`: a wake-up's targets of one frame as one `geometry_msgs/msg/PoseArray`;
//!   reliable, keep last 10.
//! - `<ns>/markers`: every verdict the gate decided on (`gated`), published or not, as a sphere
//!   and its reason, `visualization_msgs/msg/MarkerArray`; reliable, keep last 10.
//! - `/tf`: the body's pose (`world` → `base_link`) from `state`; reliable, keep last 100.
//! - `/tf_static`: the camera extrinsic (`base_link` → the optical frame), again whenever refine
//!   publishes a new version; reliable, transient local (a late subscriber gets it).
//! - `<ns>/camera_info`: the camera model, `sensor_msgs/msg/CameraInfo`, with each frame of
//!   targets and once at the start; reliable, keep last 10.
//!
//! Stamps are capture times: the pipeline's `CLOCK_MONOTONIC` mapped to the wall clock by one
//! offset measured when the bridge starts ([`reachline_bridge::clock`]); its report records the
//! offset (`extra.stamp_offset_ns`) and how far it may be off (`stamp_offset_uncertainty_us`).
//!
//! Config (`config/stages/bridge.toml`):
//!
//! ```toml
//! namespace = "/reachline"   # the topics' prefix (ROS 2 name rules)
//! domain_id = 0              # ROS_DOMAIN_ID, 0 to 232
//! network = "loopback"       # or "all": discovery and traffic on every interface
//! camera = "../cameras/realsense_d435i_ir_left.yaml"   # the model sent as camera_info
//! camera_frame = "camera_optical"
//! wait_for_subscribers_ms = 0   # before ready, wait this long for a subscriber on every topic
//! ```
//!
//! DDS delivers nothing written before a subscriber matched (volatile topics), and discovery
//! takes a few hundred milliseconds; `wait_for_subscribers_ms` holds the stage's ready until
//! every topic has a subscriber or the time is up, as `ros2 topic pub --wait-matching-subscriptions` does.
#![allow(non_snake_case)] // monogram names are the point

use std::path::Path;

use reachline_bridge::topics::Topics;
use reachline_camera::Camera;
use reachline_config::ConfigError;
use serde::Deserialize;

use crate::ports::Wake;
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checks, Kind, Ports, StageError, Stats};

/// The bridge's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The topic names.
    pub topics: Topics,
    /// The DDS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u16,
    /// Discovery and traffic on 127.0.0.1 only.
    pub loopback_only: bool,
    /// The camera model sent as `camera_info`.
    pub camera: Camera,
    /// Its frame id.
    pub camera_frame: String,
    /// How long to wait, when the stage opens, for a subscriber on every topic, ns (0: none).
    pub wait_for_subscribers_ns: i64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    namespace: Option<String>,
    domain_id: Option<u16>,
    network: Option<String>,
    camera: std::path::PathBuf,
    camera_frame: Option<String>,
    wait_for_subscribers_ms: Option<f64>,
}

impl Config {
    /// Reads and checks the config; a build without the `dds` feature refuses it, saying how to
    /// build one with it.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let text = reachline_config::read(path)?;
        let doc: Doc = reachline_config::from_toml(&text, path)?;
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "bridge", key, m));
        let topics = Topics::new(doc.namespace.as_deref().unwrap_or("/reachline"))
            .map_err(|e| bad("namespace", e.to_string()))?;
        let (domain_id, loopback_only) = network_keys(path, "bridge", doc.domain_id, doc.network.as_deref())?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let camera = reachline_camera::file::load(&dir.join(&doc.camera), None)?.camera;
        let camera_frame = doc.camera_frame.unwrap_or_else(|| "camera_optical".into());
        let wait_for_subscribers_ns = crate::ingest::non_negative_ms(
            path,
            "bridge",
            "wait_for_subscribers_ms",
            doc.wait_for_subscribers_ms.unwrap_or(0.0),
        )?;
        if !cfg!(feature = "dds") {
            return Err(StageError::NotBuilt { kind: Kind::Bridge.as_str(), feature: "dds" });
        }
        Ok(Config { topics, domain_id, loopback_only, camera, camera_frame, wait_for_subscribers_ns })
    }
}

/// The `domain_id` (default 0) and `network` (`"loopback"`, the default, or `"all"`) keys of a
/// stage on DDS, checked: the domain and whether to stay on 127.0.0.1.
pub(crate) fn network_keys(
    path: &Path,
    entry: &str,
    domain_id: Option<u16>,
    network: Option<&str>,
) -> Result<(u16, bool), StageError> {
    let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, entry, key, m));
    let domain_id = domain_id.unwrap_or(0);
    // ROS 2's range: DDS's port mapping leaves room for 233 domains.
    if domain_id > 232 {
        return Err(bad("domain_id", format!("{domain_id}: expected 0 to 232 (ROS_DOMAIN_ID)")));
    }
    let loopback_only = match network {
        None | Some("loopback") => true,
        Some("all") => false,
        Some(other) => return Err(bad("network", format!("{other:?}: expected \"loopback\" or \"all\""))),
    };
    Ok((domain_id, loopback_only))
}

#[cfg(feature = "dds")]
pub use running::{Bridge, Io};

#[cfg(not(feature = "dds"))]
pub use unbuilt::{Bridge, Io};

/// A build without DDS: the kind is known (a pipeline naming it is validated), its config is
/// refused when loaded.
#[cfg(not(feature = "dds"))]
mod unbuilt {
    use super::*;

    /// The bridge stage (not in this build).
    pub struct Bridge;
    /// Its ports (none in this build).
    pub struct Io;

    impl Stage for Bridge {
        const KIND: Kind = Kind::Bridge;
        type Config = Config;
        type Io = Io;
        type Error = StageError;

        fn load(path: &Path) -> Result<Config, StageError> {
            Config::load(path)
        }

        fn open(_: Config, _: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Bridge, Io), StageError> {
            Err(StageError::NotBuilt { kind: Kind::Bridge.as_str(), feature: "dds" })
        }

        fn inputs(_: &Io) -> Vec<&dyn Wake> {
            Vec::new()
        }

        fn outputs(_: &Io) -> Vec<&dyn Ending> {
            Vec::new()
        }

        fn process(&mut self, _: &Io, _: &Context<'_>, _: i64, _: &mut Stats) -> Result<Progress, StageError> {
            Ok(Progress::Done)
        }
    }

    impl Checks for Bridge {}
}

#[cfg(feature = "dds")]
mod running {
    use reachline_bridge::clock::StampClock;
    use reachline_bridge::convert;
    use reachline_bridge::dds::{Network, Participant, Qos, Writer};
    use reachline_ros2::msg::{CameraInfo, MarkerArray, PoseArray, PoseStamped, TfMessage};
    use reachline_wire::service::{EXTRINSIC, GATED, STATE, TARGETS};
    use reachline_wire::{Extrinsic, RobotState, Target};

    use super::*;
    use crate::metric::{Counter, Group, Measure};
    use crate::ports::Input;

    /// How long the bridge waits at the end for its readers to acknowledge the last samples.
    const LINGER_NS: i64 = 2_000_000_000;

    /// The bridge stage, running: its DDS participant and writers.
    pub struct Bridge {
        config: Config,
        clock: StampClock,
        _participant: Participant,
        target: Writer,
        targets: Writer,
        markers: Writer,
        tf: Writer,
        tf_static: Writer,
        camera_info: Writer,
        /// The extrinsic version last sent on `/tf_static` (refine re-sends the current one).
        extrinsic_version: Option<u32>,
        /// Each writer's incompatible-QoS count already reported.
        incompatible_reported: [u64; 6],
        /// The last capture time camera info was sent for.
        camera_info_ns: Option<i64>,
        /// The targets and verdicts of this wake-up, sent as arrays at its end.
        frame_targets: Vec<Target>,
        frame_verdicts: Vec<Target>,
    }

    /// The bridge's ports.
    pub struct Io {
        targets_in: Input<Target>,
        gated_in: Option<Input<Target>>,
        state_in: Option<Input<RobotState>>,
        extrinsic_in: Option<Input<Extrinsic>>,
    }

    impl Stage for Bridge {
        const KIND: Kind = Kind::Bridge;
        type Config = Config;
        type Io = Io;
        type Error = StageError;

        fn load(path: &Path) -> Result<Config, StageError> {
            Config::load(path)
        }

        fn open(
            config: Config,
            ports: &Ports,
            cx: &Context<'_>,
            stats: &mut Stats,
        ) -> Result<(Bridge, Io), StageError> {
            let io = Io {
                targets_in: ports.input(&TARGETS)?,
                gated_in: ports.optional_input(&GATED)?,
                state_in: ports.optional_input(&STATE)?,
                extrinsic_in: ports.optional_input(&EXTRINSIC)?,
            };
            let clock = StampClock::measure(64, || cx.clock.now_ns(), reachline_wire::unix_ns);
            // Far beyond a histogram's range (a wall-clock epoch): the report's extra values.
            stats.extra.insert("stamp_offset_ns".into(), clock.offset_ns.into());
            stats.sample(Measure::StampOffsetUncertaintyUs, clock.uncertainty_ns as f64 * 1e-3);
            let participant =
                Participant::new(&Network { domain_id: config.domain_id, loopback_only: config.loopback_only })?;
            let t = &config.topics;
            let writer = |topic: &str, ros_type: &str, qos| participant.writer(topic, ros_type, qos);
            let mut bridge = Bridge {
                clock,
                target: writer(&t.target, PoseStamped::TYPE, Qos::Reliable { depth: 10 })?,
                targets: writer(&t.targets, PoseArray::TYPE, Qos::Reliable { depth: 10 })?,
                markers: writer(&t.markers, MarkerArray::TYPE, Qos::Reliable { depth: 10 })?,
                tf: writer(&t.tf, TfMessage::TYPE, Qos::Reliable { depth: 100 })?,
                tf_static: writer(&t.tf_static, TfMessage::TYPE, Qos::Latched)?,
                camera_info: writer(&t.camera_info, CameraInfo::TYPE, Qos::Reliable { depth: 10 })?,
                _participant: participant,
                camera_info_ns: None,
                extrinsic_version: None,
                incompatible_reported: [0; 6],
                frame_targets: Vec::new(),
                frame_verdicts: Vec::new(),
                config,
            };
            bridge.wait_for_subscribers(cx, stats);
            bridge.send_camera_info(cx.clock.now_ns(), stats)?;
            Ok((bridge, io))
        }

        fn inputs(io: &Io) -> Vec<&dyn Wake> {
            let mut inputs: Vec<&dyn Wake> = vec![&io.targets_in];
            if let Some(i) = &io.gated_in {
                inputs.push(i);
            }
            if let Some(i) = &io.state_in {
                inputs.push(i);
            }
            if let Some(i) = &io.extrinsic_in {
                inputs.push(i);
            }
            inputs
        }

        fn outputs(_: &Io) -> Vec<&dyn Ending> {
            Vec::new()
        }

        fn process(&mut self, io: &Io, cx: &Context<'_>, _: i64, stats: &mut Stats) -> Result<Progress, StageError> {
            if let Some(input) = &io.extrinsic_in {
                while let Some(sample) = input.receive()? {
                    let e = sample.payload();
                    if self.extrinsic_version == Some(e.version) {
                        continue;
                    }
                    match e
                        .validate()
                        .map_err(convert::ConvertError::from)
                        .and_then(|()| convert::extrinsic_tf(&self.clock, e))
                    {
                        Ok(tf) => {
                            self.tf_static.write_cdr(&tf.encode())?;
                            self.extrinsic_version = Some(e.version);
                            stats.count(Counter::RosTfStatic, 1);
                        }
                        Err(err) => stats.label(Group::RejectedExtrinsic, err.label()),
                    }
                }
            }
            while let Some(sample) = io.targets_in.receive()? {
                let recv = cx.clock.now_ns();
                let t = *sample.payload();
                drop(sample);
                match t
                    .validate()
                    .map_err(convert::ConvertError::from)
                    .and_then(|()| convert::target_pose(&self.clock, &t))
                {
                    Ok(pose) => {
                        self.target.write_cdr(&pose.encode())?;
                        stats.count(Counter::RosTargets, 1);
                        stats.sample(Measure::BridgeUs, (cx.clock.now_ns() - recv) as f64 * 1e-3);
                        self.frame_targets.push(t);
                    }
                    Err(err) => stats.label(Group::Rejected, err.label()),
                }
            }
            if let Some(input) = &io.gated_in {
                while let Some(sample) = input.receive()? {
                    let t = *sample.payload();
                    match t.validate() {
                        Ok(()) => self.frame_verdicts.push(t),
                        Err(e) => stats.label(Group::Rejected, &format!("malformed_{}", e.label())),
                    }
                }
            }
            if let Some(input) = &io.state_in {
                while let Some(sample) = input.receive()? {
                    let s = sample.payload();
                    match s
                        .validate()
                        .map_err(convert::ConvertError::from)
                        .and_then(|()| convert::state_tf(&self.clock, s))
                    {
                        Ok(tf) => {
                            self.tf.write_cdr(&tf.encode())?;
                            stats.count(Counter::RosTf, 1);
                        }
                        Err(err) => stats.label(Group::RejectedState, err.label()),
                    }
                }
            }
            self.send_frames(stats)?;
            Ok(Progress::Continue)
        }

        fn postprocess(&mut self, _: &Io, _: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
            let mut reported = self.incompatible_reported;
            for ((topic, w), before) in self.writers().into_iter().zip(&mut reported) {
                // DDS's count is a running total.
                let total = w.status().incompatible_qos;
                if total > *before {
                    stats.add(Group::RosIncompatibleQos, topic, total - *before);
                    *before = total;
                }
            }
            self.incompatible_reported = reported;
            Ok(())
        }

        fn finish(mut self, _: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
            self.send_frames(stats)?;
            // The last samples may still be in repair; the process ends after this.
            let until = cx.clock.now_ns() + LINGER_NS;
            for (topic, w) in self.writers() {
                let left = until.saturating_sub(cx.clock.now_ns()).max(0);
                if !w.wait_acknowledged(core::time::Duration::from_nanos(left as u64)) {
                    stats.add(Group::RosUnacknowledged, topic, 1);
                }
            }
            Ok(())
        }
    }

    impl Bridge {
        /// This wake-up's targets and verdicts, one array per frame, and the camera info of each
        /// new frame.
        fn send_frames(&mut self, stats: &mut Stats) -> Result<(), StageError> {
            let targets = std::mem::take(&mut self.frame_targets);
            for frame in targets.chunk_by(|a, b| a.header.seq == b.header.seq) {
                let capture_ns = frame[0].header.capture_ns;
                match convert::frame_poses(&self.clock, capture_ns, frame) {
                    Ok(array) => {
                        self.targets.write_cdr(&array.encode())?;
                        stats.count(Counter::RosTargetArrays, 1);
                    }
                    Err(err) => stats.label(Group::Rejected, err.label()),
                }
                if self.camera_info_ns != Some(capture_ns) {
                    self.send_camera_info(capture_ns, stats)?;
                }
            }
            let verdicts = std::mem::take(&mut self.frame_verdicts);
            for frame in verdicts.chunk_by(|a, b| a.header.seq == b.header.seq) {
                match convert::verdict_markers(&self.clock, frame) {
                    Ok(markers) => {
                        self.markers.write_cdr(&markers.encode())?;
                        stats.count(Counter::RosMarkerArrays, 1);
                    }
                    Err(err) => stats.label(Group::Rejected, err.label()),
                }
            }
            Ok(())
        }

        fn writers(&self) -> [(&String, &Writer); 6] {
            let t = &self.config.topics;
            [
                (&t.target, &self.target),
                (&t.targets, &self.targets),
                (&t.markers, &self.markers),
                (&t.tf, &self.tf),
                (&t.tf_static, &self.tf_static),
                (&t.camera_info, &self.camera_info),
            ]
        }

        /// Waits until every topic has a subscriber, or `wait_for_subscribers_ns` is up.
        fn wait_for_subscribers(&self, cx: &Context<'_>, stats: &mut Stats) {
            let start = cx.clock.now_ns();
            let until = start + self.config.wait_for_subscribers_ns;
            while cx.clock.now_ns() < until && self.writers().iter().any(|(_, w)| w.status().matched == 0) {
                std::thread::sleep(core::time::Duration::from_millis(5));
            }
            stats.sample(Measure::SubscribersWaitedMs, (cx.clock.now_ns() - start) as f64 * 1e-6);
        }

        fn send_camera_info(&mut self, capture_ns: i64, stats: &mut Stats) -> Result<(), StageError> {
            let info = convert::camera_info(&self.clock, capture_ns, &self.config.camera_frame, &self.config.camera)
                .map_err(StageError::from)?;
            self.camera_info.write_cdr(&info.encode())?;
            self.camera_info_ns = Some(capture_ns);
            stats.count(Counter::RosCameraInfo, 1);
            Ok(())
        }
    }

    impl Checks for Bridge {}
}
