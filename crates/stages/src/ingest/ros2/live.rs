//! The ros2 source, running: its DDS readers, the pairing, and the frames and poses it sends.

use std::collections::VecDeque;
use std::time::Duration;

use nalgebra::Isometry3;
use reachline_bridge::clock::StampClock;
use reachline_bridge::dds::{Network, Participant, Qos, Reader, Waiter};
use reachline_ros2::check::{self, Refusal};
use reachline_ros2::msg::{CameraInfo, Image, Odometry, TfMessage};
use reachline_runtime::heartbeat;
use reachline_wire::{FrameName, Header};

use super::super::pairing::{Decided, Pairer, Refused};
use super::super::ros_frames::{copy_pair, decode_pair, odometry_pose, same_camera, tf_poses};
use super::super::{Io, send_state};
use super::{Config, FUTURE_NS, PoseTopic, check_ports};
use crate::metric::{Counter, Group, Measure};
use crate::stage::{Context, Progress};
use crate::{Ports, StageError, Stats};

/// The longest one wait on the readers lasts: the stage beats its heartbeat and sees a signal
/// between waits.
const WAIT_SLICE: Duration = Duration::from_millis(50);

/// An image taken from DDS: its CDR bytes, and when it was taken (monotonic).
struct Received {
    cdr: Vec<u8>,
    taken_ns: i64,
}

/// A pair decided, waiting for its pose and the camera info.
struct Pending {
    color: Received,
    depth: Received,
    capture_ns: i64,
    /// When it was decided: it waits until `decided_ns + wait_ns`.
    decided_ns: i64,
}

/// The ros2 source, running.
pub struct Live {
    config: Config,
    clock: StampClock,
    optical: FrameName,
    color: Reader,
    depth: Reader,
    camera_info: Reader,
    pose: Reader,
    waiter: Waiter,
    pairer: Pairer<Received>,
    pending: VecDeque<Pending>,
    /// Whether the last camera info matched the camera file (`None`: none yet).
    camera_ok: Option<bool>,
    /// The stamp of the last pose sent on `state` (ns since the Unix epoch).
    last_pose: Option<i64>,
    state_seq: u64,
    /// Frames sent.
    n: u64,
    frames: Option<u64>,
    /// When the last image was taken (monotonic); the stream ends after `end_after_idle_ns` of none.
    last_image_ns: Option<i64>,
    incompatible_reported: [u64; 4],
}

impl Live {
    /// Opens the ports, joins the DDS domain and subscribes.
    pub(crate) fn open(
        config: Config,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Live, Io), StageError> {
        check_ports(cx.spec)?;
        let (w, h) = config.frame_size();
        let io = Io::open(ports, w, h, false)?;
        let clock = StampClock::measure(64, || cx.clock.now_ns(), reachline_wire::unix_ns);
        // Far beyond a histogram's range (a wall-clock epoch): the report's extra values.
        stats.extra.insert("stamp_offset_ns".into(), clock.offset_ns.into());
        stats.sample(Measure::StampOffsetUncertaintyUs, clock.uncertainty_ns as f64 * 1e-3);
        let participant =
            Participant::new(&Network { domain_id: config.domain_id, loopback_only: config.loopback_only })?;
        let image_qos = if config.image_best_effort { Qos::SensorData } else { Qos::Reliable { depth: 5 } };
        let color = participant.reader(&config.color_topic, Image::TYPE, image_qos)?;
        let depth = participant.reader(&config.depth_topic, Image::TYPE, image_qos)?;
        let camera_info = participant.reader(&config.camera_info_topic, CameraInfo::TYPE, image_qos)?;
        let pose = match &config.pose {
            PoseTopic::Tf(t) => participant.reader(t, TfMessage::TYPE, Qos::Reliable { depth: 100 })?,
            PoseTopic::Odometry(t) => participant.reader(t, Odometry::TYPE, Qos::Reliable { depth: 10 })?,
        };
        let waiter = Waiter::new(&[&color, &depth, &camera_info, &pose])?;
        let live = Live {
            clock,
            optical: FrameName::new("camera_optical")?,
            color,
            depth,
            camera_info,
            pose,
            waiter,
            pairer: Pairer::new(config.max_difference_ns),
            pending: VecDeque::new(),
            camera_ok: None,
            last_pose: None,
            state_seq: 0,
            n: 0,
            frames: cx.limits.frames,
            last_image_ns: None,
            incompatible_reported: [0; 4],
            config,
        };
        Ok((live, io))
    }

    /// Sends the next frame once one is ready, or waits a slice for messages; takes and handles
    /// everything queued either way.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        if self.frames.is_some_and(|f| self.n >= f) {
            return Ok(Progress::Done);
        }
        self.take_all(io, cx, stats)?;
        let now = cx.clock.now_ns();
        let idle = self.config.end_after_idle_ns.zip(self.last_image_ns).is_some_and(|(idle, last)| now - last > idle);
        self.decide(idle, now, stats);
        if let Some(pending) = self.pending.front() {
            let waited = now >= pending.decided_ns + self.config.wait_ns;
            let posed = self.last_pose.is_some_and(|t| t >= pending.color_stamp(&self.clock));
            if (posed && self.camera_ok.is_some()) || waited || idle {
                let pending = self.pending.pop_front().expect("a front");
                if !posed {
                    stats.count(Counter::TfWaitExpired, 1);
                }
                self.send(pending, io, cx, stats)?;
                return Ok(Progress::Continue);
            }
        }
        if idle && self.pending.is_empty() {
            return Ok(Progress::Done);
        }
        let until_due = self.pending.front().map_or(WAIT_SLICE, |p| {
            Duration::from_nanos(
                (p.decided_ns + self.config.wait_ns - now).clamp(0, WAIT_SLICE.as_nanos() as i64) as u64
            )
        });
        self.waiter.wait(until_due)?;
        heartbeat::beat();
        Ok(Progress::Continue)
    }

    /// Reports each reader's QoS refusals not yet reported.
    pub(crate) fn finish(self, _: &Io, _: &Context<'_>, stats: &mut Stats) {
        let mut this = self;
        this.report_qos(stats);
        stats.count(Counter::UnpairedDepth, this.pairer.unpaired_depth);
    }

    fn report_qos(&mut self, stats: &mut Stats) {
        let readers = [&self.color, &self.depth, &self.camera_info, &self.pose];
        for (reader, reported) in readers.into_iter().zip(&mut self.incompatible_reported) {
            let total = reader.status().incompatible_qos;
            if total > *reported {
                stats.add(Group::RosIncompatibleQos, reader.topic(), total - *reported);
                *reported = total;
            }
        }
    }

    /// Takes every queued message: poses are sent on at once, images queued for pairing.
    fn take_all(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        let (w, h) = self.config.frame_size();
        while let Some(cdr) = self.camera_info.take_cdr()? {
            match CameraInfo::decode(&cdr).map_err(Refusal::from).and_then(|i| check::camera_info(&i)) {
                Ok(camera) => match same_camera(&camera, &self.config.camera) {
                    Ok(()) => self.camera_ok = Some(true),
                    Err(why) => {
                        if self.camera_ok != Some(false) {
                            tracing::warn!(
                                "{}: {why} ({}); frames are refused until it matches",
                                self.config.camera_info_topic,
                                self.config.camera_file.display()
                            );
                        }
                        self.camera_ok = Some(false);
                        stats.add(Group::RejectedRos, "camera_mismatch", 1);
                    }
                },
                Err(r) => stats.add(Group::RejectedRos, r.label(), 1),
            }
        }
        while let Some(cdr) = self.pose.take_cdr()? {
            let poses: Vec<Result<(i64, Isometry3<f64>), Refusal>> = match &self.config.pose {
                PoseTopic::Tf(_) => match TfMessage::decode(&cdr) {
                    Ok(tf) => tf_poses(&tf, &self.config.world_frame, &self.config.body_frame),
                    Err(e) => vec![Err(Refusal::from(e))],
                },
                PoseTopic::Odometry(_) => match Odometry::decode(&cdr) {
                    Ok(o) => match odometry_pose(o, &self.config.world_frame, &self.config.body_frame) {
                        Some(pose) => vec![pose],
                        None => {
                            stats.add(Group::RejectedRos, "odometry_other_frames", 1);
                            Vec::new()
                        }
                    },
                    Err(e) => vec![Err(Refusal::from(e))],
                },
            };
            for pose in poses {
                match pose {
                    Ok((stamp, _)) if self.last_pose.is_some_and(|last| stamp <= last) => {
                        stats.add(Group::RejectedRos, "pose_out_of_order", 1);
                    }
                    Ok((stamp, X_WB)) => {
                        send_state(&io.state_out, self.state_seq, stamp - self.clock.offset_ns, &X_WB, cx.clock)?;
                        stats.count(Counter::States, 1);
                        self.state_seq += 1;
                        self.last_pose = Some(stamp);
                    }
                    Err(r) => stats.add(Group::RejectedRos, r.label(), 1),
                }
            }
        }
        for is_color in [true, false] {
            let reader = if is_color { &self.color } else { &self.depth };
            while let Some(cdr) = reader.take_cdr()? {
                let taken_ns = cx.clock.now_ns();
                self.last_image_ns = Some(taken_ns);
                let checked = Image::decode(&cdr).map_err(Refusal::from).and_then(|image| {
                    if is_color {
                        check::color(&image, w, h).map(|_| ())
                    } else {
                        check::depth(&image, w, h).map(|_| ())
                    }
                    .and_then(|()| Ok(image.header.stamp.to_nanos()?))
                });
                let stamp = match checked {
                    Ok(stamp) => stamp,
                    Err(r) => {
                        stats.add(Group::RejectedRos, r.label(), 1);
                        continue;
                    }
                };
                let received = Received { cdr, taken_ns };
                let queued = if is_color {
                    self.pairer.push_color(stamp, received)
                } else {
                    self.pairer.push_depth(stamp, received)
                };
                if let Err(Refused::OutOfOrder) = queued {
                    stats.add(Group::RejectedRos, "image_out_of_order", 1);
                }
            }
        }
        Ok(())
    }

    /// Moves the pairs the pairer can decide to the pending queue, refusing those too old or
    /// from the future.
    fn decide(&mut self, flush: bool, now: i64, stats: &mut Stats) {
        while let Some(decided) = self.pairer.next(flush) {
            match decided {
                Decided::UnpairedColor(_) => stats.count(Counter::UnpairedRgb, 1),
                Decided::Pair { color: (stamp, color), depth: (_, depth) } => {
                    let capture_ns = stamp - self.clock.offset_ns;
                    if now - capture_ns > self.config.max_age_ns {
                        stats.add(Group::RejectedRos, "stamp_too_old", 1);
                    } else if capture_ns - now > FUTURE_NS {
                        stats.add(Group::RejectedRos, "stamp_in_future", 1);
                    } else {
                        self.pending.push_back(Pending { color, depth, capture_ns, decided_ns: now });
                    }
                }
            }
        }
    }

    /// Copies a pair into the loaned frames and sends it.
    fn send(&mut self, pending: Pending, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        let clock = cx.clock;
        match self.camera_ok {
            Some(true) => {}
            Some(false) => {
                stats.add(Group::RejectedFrames, "camera_mismatch", 1);
                return Ok(());
            }
            None => {
                stats.add(Group::RejectedFrames, "no_camera_info", 1);
                return Ok(());
            }
        }
        let (w, h) = self.config.frame_size();
        let n = self.n;
        let _span = tracing::info_span!("ingest", seq = n).entered();
        // Checked when taken; the decode is a view of the same bytes.
        let (color, color_encoding, depth, depth_encoding) = decode_pair(&pending.color.cdr, &pending.depth.cdr, w, h)?;
        let header = Header::new(n, pending.capture_ns, self.optical);
        let (rgb_loan, depth_loan, valid) = copy_pair(io, header, (&color, color_encoding), (&depth, depth_encoding))?;
        let received_ns = pending.color.taken_ns.max(pending.depth.taken_ns);
        io.camera.send(rgb_loan, depth_loan, received_ns, clock)?;
        let sent_ns = clock.now_ns();
        stats.sample(Measure::DdsToShmUs, (sent_ns - received_ns) as f64 * 1e-3);
        stats.count(Counter::ValidDepthPixels, valid);
        stats.count(Counter::Frames, 1);
        self.n += 1;
        Ok(())
    }
}

impl Pending {
    /// The colour stamp, ns since the Unix epoch.
    fn color_stamp(&self, clock: &StampClock) -> i64 {
        self.capture_ns + clock.offset_ns
    }
}
