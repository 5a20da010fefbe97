//! The live ROS 2 source of ingest: a camera driver's colour and registered depth
//! `sensor_msgs/msg/Image`, its `CameraInfo`, and the body's pose from `/tf` or a
//! `nav_msgs/msg/Odometry` topic, subscribed over DDS (rustdds; `--features dds`) with no ROS
//! install.
//!
//! Every message is decoded and checked as the bag source checks it ([`reachline_ros2::check`]);
//! one that fails is refused under its reason and counted (`rejected_ros` in ingest's report),
//! never misread. Colour and depth are paired by stamp as they come ([`super::pairing`]). A
//! pair waits, at most `wait_ms`, for the body's pose at its stamp (tf2's message filter) and
//! for a camera info that matches the camera file (backproject reads the file); then its
//! pixels are copied once, from the DDS sample into the loaned shared memory.
//!
//! Time: ROS stamps are wall-clock; the pipeline runs on `CLOCK_MONOTONIC`. The source measures
//! the offset once when it starts (the bridge's [`StampClock`](reachline_bridge::clock)), and a
//! frame's capture time is its colour stamp minus it (recorded as `extra.stamp_offset_ns`). A
//! stamp older than `max_age_ms` or more than [`FUTURE_NS`] ahead (a driver on a host whose
//! clock is not synchronised) is refused.
//!
//! Config (`config/stages/ingest_ros2.toml`, with the keys every source takes, in [`super`]):
//!
//! ```toml
//! source = "ros2"
//! camera = "../cameras/realsense_d435i_ir_left.yaml"   # must match the driver's camera_info
//! color_topic = "/camera/color/image_raw"              # rgb8, bgr8 or mono8
//! depth_topic = "/camera/aligned_depth_to_color/image_raw"   # 16UC1 (mm) or 32FC1 (m)
//! camera_info_topic = "/camera/color/camera_info"
//! tf_topic = "/tf"                    # or odometry_topic = "/odom"
//! world_frame = "world"
//! body_frame = "base_link"
//! image_qos = "sensor_data"           # or "reliable", as the driver publishes
//! max_difference_ms = 20.0            # colour-depth pairing window
//! wait_ms = 100.0                     # how long a pair waits for its pose and the camera info
//! max_age_ms = 1000.0                 # older stamps are refused
//! end_after_idle_ms = 0.0             # end the stream when no image came this long (0: never)
//! domain_id = 0                       # ROS_DOMAIN_ID
//! network = "loopback"                # or "all"
//! ```
#![allow(non_snake_case)] // monogram names (X_WB) are the point

use std::path::{Path, PathBuf};

use reachline_camera::Camera;
use reachline_config::ConfigError;
use serde::Deserialize;

use super::rosbag::PoseTopic;
use super::{Timing, non_negative_ms};
use crate::{StageError, StageSpec};

/// A stamp this far ahead of the clock is refused (`stamp_in_future`).
pub const FUTURE_NS: i64 = 100_000_000;

/// The ros2 source's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The camera file (the driver's camera info must match it).
    pub camera_file: PathBuf,
    /// Its camera.
    pub camera: Camera,
    /// Colour images.
    pub color_topic: String,
    /// Depth images registered to the colour camera.
    pub depth_topic: String,
    /// The colour camera's calibration.
    pub camera_info_topic: String,
    /// The body's pose.
    pub pose: PoseTopic,
    /// The parent of the body's transform.
    pub world_frame: String,
    /// Its child.
    pub body_frame: String,
    /// Images and camera info as best effort (`SensorDataQoS`), else reliable.
    pub image_best_effort: bool,
    /// Colour-depth pairing window, ns.
    pub max_difference_ns: i64,
    /// How long a pair waits for its pose and the camera info, ns.
    pub wait_ns: i64,
    /// Older stamps are refused, ns.
    pub max_age_ns: i64,
    /// The stream ends when no image came this long, ns (`None`: never).
    pub end_after_idle_ns: Option<i64>,
    /// The DDS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u16,
    /// Discovery and traffic on 127.0.0.1 only.
    pub loopback_only: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "ros2", checked by `ingest::Config::load`
    camera: PathBuf,
    color_topic: Option<String>,
    depth_topic: Option<String>,
    camera_info_topic: Option<String>,
    tf_topic: Option<String>,
    odometry_topic: Option<String>,
    world_frame: Option<String>,
    body_frame: Option<String>,
    image_qos: Option<String>,
    max_difference_ms: Option<f64>,
    wait_ms: Option<f64>,
    max_age_ms: Option<f64>,
    end_after_idle_ms: Option<f64>,
    domain_id: Option<u16>,
    network: Option<String>,
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`); a build without the `dds`
    /// feature refuses it, saying how to build one with it.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "ingest", key, m));
        let ms = |key, v: Option<f64>, default| non_negative_ms(path, "ingest", key, v.unwrap_or(default));
        let camera_file = dir.join(&doc.camera);
        let camera = reachline_camera::file::load(&camera_file, None)?.camera;
        let topic = |key: &'static str, v: Option<String>, default: &str| {
            let t = v.unwrap_or_else(|| default.into());
            reachline_bridge::topics::check_topic(&t).map_err(|e| bad(key, e.to_string()))?;
            Ok::<_, StageError>(t)
        };
        let pose = match (doc.tf_topic, doc.odometry_topic) {
            (Some(_), Some(_)) => {
                return Err(bad("odometry_topic", "the body's pose comes from one topic: remove tf_topic".into()));
            }
            (None, Some(odom)) => PoseTopic::Odometry(topic("odometry_topic", Some(odom), "")?),
            (tf, None) => PoseTopic::Tf(topic("tf_topic", tf, "/tf")?),
        };
        let image_best_effort = match doc.image_qos.as_deref() {
            None | Some("sensor_data") => true,
            Some("reliable") => false,
            Some(other) => {
                return Err(bad("image_qos", format!("{other:?}: expected \"sensor_data\" or \"reliable\"")));
            }
        };
        let (domain_id, loopback_only) =
            crate::bridge::network_keys(path, "ingest", doc.domain_id, doc.network.as_deref())?;
        let end_after_idle_ns = Some(ms("end_after_idle_ms", doc.end_after_idle_ms, 0.0)?).filter(|&ns| ns > 0);
        let max_age_ns = ms("max_age_ms", doc.max_age_ms, 1000.0)?;
        if max_age_ns == 0 {
            return Err(bad("max_age_ms", "0: every stamp would be too old".into()));
        }
        let config = Config {
            color_topic: topic("color_topic", doc.color_topic, "/camera/color/image_raw")?,
            depth_topic: topic("depth_topic", doc.depth_topic, "/camera/aligned_depth_to_color/image_raw")?,
            camera_info_topic: topic("camera_info_topic", doc.camera_info_topic, "/camera/color/camera_info")?,
            pose,
            world_frame: doc.world_frame.unwrap_or_else(|| "world".into()),
            body_frame: doc.body_frame.unwrap_or_else(|| "base_link".into()),
            image_best_effort,
            max_difference_ns: ms("max_difference_ms", doc.max_difference_ms, 20.0)?,
            wait_ns: ms("wait_ms", doc.wait_ms, 100.0)?,
            max_age_ns,
            end_after_idle_ns,
            domain_id,
            loopback_only,
            camera_file,
            camera,
        };
        if !cfg!(feature = "dds") {
            return Err(StageError::NotBuilt { kind: "ingest (source = \"ros2\")", feature: "dds" });
        }
        Ok((config, Timing::default()))
    }

    /// The frames' size, from the camera file.
    pub fn frame_size(&self) -> (u32, u32) {
        (self.camera.width(), self.camera.height())
    }
}

/// Refuses ports this source cannot serve (a live camera has no ground truth).
pub(crate) fn check_ports(spec: &StageSpec) -> Result<(), StageError> {
    super::refuse_truth_ports(spec, "the ros2 source")
}

#[cfg(feature = "dds")]
pub use live::Live;

/// A build without DDS: a `ros2` config is refused when loaded, so none is ever running.
#[cfg(not(feature = "dds"))]
#[derive(Debug)]
pub enum Live {}

#[cfg(not(feature = "dds"))]
impl Live {
    pub(crate) fn open(
        _: Config,
        _: &crate::Ports,
        _: &crate::stage::Context<'_>,
        _: &mut crate::Stats,
    ) -> Result<(Live, super::Io), StageError> {
        Err(StageError::NotBuilt { kind: "ingest (source = \"ros2\")", feature: "dds" })
    }

    pub(crate) fn frame(
        &mut self,
        _: &super::Io,
        _: &crate::stage::Context<'_>,
        _: &mut crate::Stats,
    ) -> Result<crate::stage::Progress, StageError> {
        match *self {}
    }

    pub(crate) fn finish(self, _: &super::Io, _: &crate::stage::Context<'_>, _: &mut crate::Stats) {
        match self {}
    }
}

#[cfg(feature = "dds")]
mod live;
