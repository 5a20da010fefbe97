//! The ROS 2 bag source of ingest: a bag in MCAP storage (CDR `sensor_msgs/msg/Image` colour
//! and registered depth, `sensor_msgs/msg/CameraInfo`, `tf2_msgs/msg/TFMessage`) replayed as a
//! camera at its recorded pace, like the TUM source.
//!
//! The bag is read twice. Loading the config reads it once to check and index it: every image,
//! camera info and transform is decoded and validated ([`reachline_ros2::check`]), a message that
//! fails is refused under its reason and counted (`rejected_ros` in ingest's report, never
//! misread), colour and depth are paired by stamp (approximate time within
//! `max_difference_ms`), and the body's pose is taken from `/tf` (the `world_frame` →
//! `body_frame` transform) or from a `nav_msgs/msg/Odometry` topic. The replay streams the bag again and copies each pair's pixels once,
//! into the loaned shared memory; only the pairs' images not yet delivered are held.
//!
//! Time: a bag's stamps are wall-clock (ns since the Unix epoch); the pipeline runs on
//! `CLOCK_MONOTONIC`. Stamp `t` is replayed at `anchor + (t - t_0) / speed`, one offset for the
//! whole bag (`t_0` the first pair's colour stamp); ingest's report records it as
//! `extra.stamp_offset_ns` (monotonic minus stamp, at speed 1).
//!
//! The bag's camera info must be the camera file's (backproject reads the file): a bag whose
//! camera differs is refused when the config loads, naming the value.
//!
//! Config (`config/stages/ingest_rosbag.toml`, with the keys every source takes, in [`super`]):
//!
//! ```toml
//! source = "rosbag"
//! bag = "../../runs/rosbag_default"        # a bag directory (metadata.yaml) or one .mcap file
//! camera = "../cameras/realsense_d435i_ir_left.yaml"   # must match the bag's camera_info
//! color_topic = "/camera/color/image_raw"  # rgb8, bgr8 or mono8
//! depth_topic = "/camera/aligned_depth_to_color/image_raw"   # 16UC1 (mm) or 32FC1 (m)
//! camera_info_topic = "/camera/color/camera_info"
//! tf_topic = "/tf"                        # or odometry_topic = "/odom" (nav_msgs/msg/Odometry)
//! world_frame = "world"                    # the parent of the body's transform on /tf
//! body_frame = "base_link"                 # its child
//! max_difference_ms = 20.0                 # colour-depth pairing window
//! speed = 1.0                              # replay pace: 1 = as recorded
//! decode_quiet_ms = 3.0                    # after sending a frame, wait this long before copying the next
//! ```
#![allow(non_snake_case)] // monogram names (X_WB) are the point

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use reachline_camera::Camera;
use reachline_config::ConfigError;
use reachline_ros2::bag::{Bag, BagMessage};
use reachline_ros2::check::{self, Refusal};
use reachline_ros2::msg::{CameraInfo, Image, Odometry, TfMessage};
use reachline_wire::{FrameName, Header};
use serde::Deserialize;

use super::ros_frames::{copy_pair, decode_pair, odometry_pose, same_camera, tf_poses};
use super::{Io, Timing, non_negative_ms, send_state};
use crate::metric::{Counter, Group, Measure};
use crate::stage::{Context, Progress};
use crate::{Ports, StageError, StageSpec, Stats};

/// The topics the source reads.
#[derive(Debug, Clone)]
pub struct Topics {
    /// Colour images.
    pub color: String,
    /// Depth images registered to the colour camera.
    pub depth: String,
    /// The colour camera's calibration.
    pub camera_info: String,
    /// The body's pose.
    pub pose: PoseTopic,
}

/// Where the body's pose comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PoseTopic {
    /// The `world_frame` → `body_frame` edge of a `tf2_msgs/msg/TFMessage` topic.
    Tf(String),
    /// A `nav_msgs/msg/Odometry` topic (its frame id `world_frame`, child `body_frame`).
    Odometry(String),
}

impl PoseTopic {
    fn name(&self) -> &str {
        match self {
            PoseTopic::Tf(t) | PoseTopic::Odometry(t) => t,
        }
    }
}

/// A colour image and the depth image paired with it, by their positions in the bag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairPlan {
    /// The colour image's position among the bag's messages.
    pub color: u64,
    /// The depth image's.
    pub depth: u64,
    /// The colour image's stamp, ns since the Unix epoch: the pair's capture time.
    pub stamp_ns: i64,
}

/// The rosbag source's config: the bag, indexed and checked.
#[derive(Debug, Clone)]
pub struct Config {
    /// The bag.
    pub bag: PathBuf,
    /// The topics.
    pub topics: Topics,
    /// The frames' size, from the camera file.
    pub width: u32,
    /// The frames' size, from the camera file.
    pub height: u32,
    /// Replay pace relative to the recording.
    pub speed: f64,
    /// How long after sending a frame the next one starts copying, ns.
    pub decode_quiet_ns: i64,
    /// The pairs, in stamp order.
    pub pairs: Vec<PairPlan>,
    /// Colour images without a depth image within the window.
    pub unpaired_color: u64,
    /// The body's pose `X_WB` from `/tf`, in stamp order (ns since the Unix epoch).
    pub poses: Vec<(i64, Isometry3<f64>)>,
    /// The messages refused while indexing, per reason.
    pub refused: BTreeMap<&'static str, u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "rosbag", checked by `ingest::Config::load`
    camera_latency_ms: Option<f64>,
    start_delay_ms: Option<f64>,
    bag: PathBuf,
    camera: PathBuf,
    color_topic: Option<String>,
    depth_topic: Option<String>,
    camera_info_topic: Option<String>,
    tf_topic: Option<String>,
    odometry_topic: Option<String>,
    world_frame: Option<String>,
    body_frame: Option<String>,
    max_difference_ms: Option<f64>,
    speed: Option<f64>,
    decode_quiet_ms: Option<f64>,
}

/// What the index pass found, before pairing.
#[derive(Default)]
struct Index {
    color: Vec<(i64, u64)>,
    depth: Vec<(i64, u64)>,
    poses: Vec<(i64, Isometry3<f64>)>,
    camera: Option<Camera>,
    refused: BTreeMap<&'static str, u64>,
}

impl Index {
    fn refuse(&mut self, r: &Refusal) {
        self.count(r.label());
    }

    fn count(&mut self, label: &'static str) {
        *self.refused.entry(label).or_insert(0) += 1;
    }
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`); the bag is opened and indexed, so
    /// a bag without the topics, pairs or camera the pipeline needs is refused before a process
    /// starts.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |key: &'static str, m: String| StageError::from(ConfigError::value(path, "ingest", key, m));
        let camera_file = dir.join(&doc.camera);
        let camera = reachline_camera::file::load(&camera_file, None)?.camera;
        let max_difference_ns =
            non_negative_ms(path, "ingest", "max_difference_ms", doc.max_difference_ms.unwrap_or(20.0))?;
        let speed = doc.speed.unwrap_or(1.0);
        if !(speed.is_finite() && (0.01..=100.0).contains(&speed)) {
            return Err(bad("speed", format!("{speed}: expected 0.01 to 100 (1 = as recorded)")));
        }
        let decode_quiet_ns = non_negative_ms(path, "ingest", "decode_quiet_ms", doc.decode_quiet_ms.unwrap_or(3.0))?;
        let topics = Topics {
            color: doc.color_topic.unwrap_or_else(|| "/camera/color/image_raw".into()),
            depth: doc.depth_topic.unwrap_or_else(|| "/camera/aligned_depth_to_color/image_raw".into()),
            camera_info: doc.camera_info_topic.unwrap_or_else(|| "/camera/color/camera_info".into()),
            pose: match (doc.tf_topic, doc.odometry_topic) {
                (Some(_), Some(_)) => {
                    return Err(bad("odometry_topic", "the body's pose comes from one topic: remove tf_topic".into()));
                }
                (None, Some(odom)) => PoseTopic::Odometry(odom),
                (tf, None) => PoseTopic::Tf(tf.unwrap_or_else(|| "/tf".into())),
            },
        };
        let world_frame = doc.world_frame.unwrap_or_else(|| "world".into());
        let body_frame = doc.body_frame.unwrap_or_else(|| "base_link".into());

        let bag_path = dir.join(&doc.bag);
        let bag = Bag::open(&bag_path).map_err(|e| {
            let hint = if bag_path.exists() {
                ""
            } else {
                " (tools/python/write_rosbag.py makes one of a `reachline export-tum` folder)"
            };
            bad("bag", format!("{e}{hint}"))
        })?;
        for (key, topic, msgtype) in [
            ("color_topic", &topics.color, Image::TYPE),
            ("depth_topic", &topics.depth, Image::TYPE),
            ("camera_info_topic", &topics.camera_info, CameraInfo::TYPE),
            match &topics.pose {
                PoseTopic::Tf(t) => ("tf_topic", t, TfMessage::TYPE),
                PoseTopic::Odometry(t) => ("odometry_topic", t, Odometry::TYPE),
            },
        ] {
            match bag.topic(topic) {
                Some(t) if t.msgtype == msgtype => {}
                Some(t) => return Err(bad(key, format!("{topic} carries {}, expected {msgtype}", t.msgtype))),
                None => {
                    let present: Vec<String> =
                        bag.topics().iter().map(|t| format!("{} ({})", t.name, t.msgtype)).collect();
                    let m = format!("{topic}: not in {}; it has {}", bag_path.display(), present.join(", "));
                    return Err(bad(key, m));
                }
            }
        }

        let (w, h) = (camera.width(), camera.height());
        let mut index = Index::default();
        let messages = bag.messages().map_err(|e| bad("bag", e.to_string()))?;
        for message in messages {
            let message = message.map_err(|e| bad("bag", e.to_string()))?;
            let topic = message.topic.as_ref();
            if topic == topics.color || topic == topics.depth {
                let is_color = topic == topics.color;
                let checked = Image::decode(&message.data).map_err(Refusal::from).and_then(|image| {
                    if is_color {
                        check::color(&image, w, h).map(|_| ())
                    } else {
                        check::depth(&image, w, h).map(|_| ())
                    }
                    .and_then(|()| image.header.stamp.to_nanos().map_err(Refusal::from))
                });
                match checked {
                    Ok(stamp) if is_color => index.color.push((stamp, message.ordinal)),
                    Ok(stamp) => index.depth.push((stamp, message.ordinal)),
                    Err(r) => index.refuse(&r),
                }
            } else if topic == topics.camera_info {
                match CameraInfo::decode(&message.data).map_err(Refusal::from).and_then(|i| check::camera_info(&i)) {
                    Ok(c) => {
                        if index.camera.is_none() {
                            same_camera(&c, &camera).map_err(|m| {
                                bad(
                                    "camera",
                                    format!("{}: the bag's {}: {m}", camera_file.display(), topics.camera_info),
                                )
                            })?;
                            index.camera = Some(c);
                        } else if index.camera.as_ref() != Some(&c) {
                            index.count("camera_info_changed");
                        }
                    }
                    Err(r) => index.refuse(&r),
                }
            } else if matches!(&topics.pose, PoseTopic::Odometry(t) if t == topic) {
                match Odometry::decode(&message.data).map(|o| odometry_pose(o, &world_frame, &body_frame)) {
                    Ok(None) => index.count("odometry_other_frames"),
                    Ok(Some(Ok(pose))) => index.poses.push(pose),
                    Ok(Some(Err(r))) => index.refuse(&r),
                    Err(e) => index.refuse(&Refusal::from(e)),
                }
            } else if matches!(&topics.pose, PoseTopic::Tf(t) if t == topic) {
                match TfMessage::decode(&message.data) {
                    Ok(tf) => {
                        for pose in tf_poses(&tf, &world_frame, &body_frame) {
                            match pose {
                                Ok(pose) => index.poses.push(pose),
                                Err(r) => index.refuse(&r),
                            }
                        }
                    }
                    Err(e) => index.refuse(&Refusal::from(e)),
                }
            }
        }
        if index.camera.is_none() {
            return Err(bad("camera_info_topic", format!("{}: no valid camera info in the bag", topics.camera_info)));
        }
        if index.poses.is_empty() {
            let m = format!(
                "no {world_frame} -> {body_frame} pose on {}: set world_frame and body_frame",
                topics.pose.name()
            );
            let key = if matches!(topics.pose, PoseTopic::Tf(_)) { "tf_topic" } else { "odometry_topic" };
            return Err(bad(key, m));
        }
        index.color.sort_unstable();
        index.depth.sort_unstable();
        index.poses.sort_by_key(|&(t, _)| t);
        let times = |v: &[(i64, u64)]| v.iter().map(|&(t, _)| t).collect::<Vec<_>>();
        let pairs: Vec<PairPlan> =
            reachline_tum::associate_times(&times(&index.color), &times(&index.depth), max_difference_ns)
                .into_iter()
                .map(|(i, j)| PairPlan { color: index.color[i].1, depth: index.depth[j].1, stamp_ns: index.color[i].0 })
                .collect();
        if pairs.is_empty() {
            let m = format!(
                "{} colour and {} depth images, none within {} ms of the other",
                index.color.len(),
                index.depth.len(),
                max_difference_ns as f64 * 1e-6
            );
            return Err(bad("max_difference_ms", m));
        }
        let config = Config {
            bag: bag_path,
            topics,
            width: w,
            height: h,
            speed,
            decode_quiet_ns,
            unpaired_color: (index.color.len() - pairs.len()) as u64,
            pairs,
            poses: index.poses,
            refused: index.refused,
        };
        Ok((config, Timing { camera_latency_ms: doc.camera_latency_ms, start_delay_ms: doc.start_delay_ms }))
    }
}

/// Refuses ports this source cannot serve (a bag has no ground truth to answer detections with).
pub(crate) fn check_ports(spec: &StageSpec) -> Result<(), StageError> {
    super::refuse_truth_ports(spec, "the rosbag source")
}

/// A bag, replaying.
pub struct Replay {
    config: Config,
    optical: FrameName,
    camera_latency_ns: i64,
    /// Pairs to replay.
    frames: usize,
    /// The first pair's stamp, and when it is replayed on the clock.
    t0: i64,
    anchor: i64,
    next_pose: usize,
    /// The next pair.
    n: usize,
    last_send_ns: i64,
    /// The bag, streaming again from the start.
    messages: Box<dyn Iterator<Item = Result<BagMessage, reachline_ros2::bag::BagError>>>,
    /// The images of pairs yet to be delivered, by position.
    wanted: HashSet<u64>,
    /// Those read ahead of their pair, by position.
    held: HashMap<u64, Vec<u8>>,
}

impl Replay {
    /// Opens the ports and the bag; the first capture is `start_delay_ns` from now.
    pub(crate) fn open(
        (camera_latency_ns, start_delay_ns): (i64, i64),
        config: Config,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Replay, Io), StageError> {
        check_ports(cx.spec)?;
        let io = Io::open(ports, config.width, config.height, false)?;
        for (label, n) in &config.refused {
            stats.add(Group::RejectedRos, label, *n);
        }
        stats.count(Counter::UnpairedRgb, config.unpaired_color);
        let frames = cx.limits.frames.map_or(config.pairs.len(), |f| (f as usize).min(config.pairs.len()));
        let wanted = config.pairs[..frames].iter().flat_map(|p| [p.color, p.depth]).collect();
        let bag = Bag::open(&config.bag)?;
        let messages = Box::new(bag.messages()?);
        let t0 = config.pairs[0].stamp_ns;
        let anchor = cx.clock.now_ns() + start_delay_ns;
        // Far beyond a histogram's range (a wall-clock epoch): the report's extra values.
        stats.extra.insert("stamp_offset_ns".into(), (anchor - t0).into());
        let t_first_pose = t0 - 1_000_000_000;
        let next_pose = config.poses.partition_point(|&(t, _)| t < t_first_pose);
        let replay = Replay {
            optical: FrameName::new("camera_optical")?,
            camera_latency_ns,
            frames,
            t0,
            anchor,
            next_pose,
            n: 0,
            last_send_ns: 0,
            messages,
            wanted,
            held: HashMap::new(),
            config,
        };
        Ok((replay, io))
    }

    /// The clock time a stamp is replayed at.
    fn replay(&self, t_ns: i64) -> i64 {
        self.anchor + ((t_ns - self.t0) as f64 / self.config.speed).round() as i64
    }

    /// The bytes of the image at `ordinal`, reading the bag on until it comes.
    fn take(&mut self, ordinal: u64) -> Result<Vec<u8>, StageError> {
        loop {
            if let Some(data) = self.held.remove(&ordinal) {
                return Ok(data);
            }
            let Some(message) = self.messages.next() else {
                return Err(StageError::BagEnded { bag: self.config.bag.clone(), ordinal });
            };
            let message = message?;
            if self.wanted.remove(&message.ordinal) {
                self.held.insert(message.ordinal, message.data);
            }
        }
    }

    /// Copies and delivers the next pair, with the body's poses up to its delivery.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        let (n, clock) = (self.n, cx.clock);
        let Some(&pair) = self.config.pairs.get(n).filter(|_| n < self.frames) else {
            return Ok(Progress::Done);
        };
        // Reading and copying a frame takes a core for a while: give the pipeline the previous one first.
        clock.sleep_until(self.last_send_ns + self.config.decode_quiet_ns);
        let capture_ns = self.replay(pair.stamp_ns);
        let deliver_ns = capture_ns + self.camera_latency_ns;
        let decode = tracing::info_span!("decode", seq = n).entered();
        let decode_start = clock.now_ns();
        let (color, depth) = (self.take(pair.color)?, self.take(pair.depth)?);
        let (w, h) = (self.config.width, self.config.height);
        // Checked when the bag was indexed; checked again, as these are the bytes read now.
        let (color, color_encoding, depth, depth_encoding) = decode_pair(&color, &depth, w, h)?;
        let header = Header::new(n as u64, capture_ns, self.optical);
        let (rgb_loan, depth_loan, valid) = copy_pair(io, header, (&color, color_encoding), (&depth, depth_encoding))?;
        stats.sample(Measure::DecodeMs, (clock.now_ns() - decode_start) as f64 * 1e-6);
        drop(decode);
        stats.count(Counter::ValidDepthPixels, valid);
        if clock.now_ns() > deliver_ns {
            stats.count(Counter::LateFrames, 1);
        }
        clock.sleep_until(deliver_ns);

        while let Some(&(t, ref X_WB)) = self.config.poses.get(self.next_pose) {
            let at = self.replay(t);
            if at > deliver_ns {
                break;
            }
            send_state(&io.state_out, self.next_pose as u64, at, X_WB, clock)?;
            stats.count(Counter::States, 1);
            self.next_pose += 1;
        }
        {
            let _span = tracing::info_span!("ingest", seq = n).entered();
            io.camera.send(rgb_loan, depth_loan, clock.now_ns(), clock)?;
        }
        self.last_send_ns = clock.now_ns();
        self.n += 1;
        stats.count(Counter::Frames, 1);
        Ok(Progress::Continue)
    }
}
