//! The gstreamer source, running: the pipeline on the monotonic clock, its appsinks, and the
//! frames and poses it sends.

use std::collections::VecDeque;

use gst::prelude::*;
use gst_video::prelude::*;
use gstreamer as gst;
use gstreamer_app as gst_app;
use gstreamer_video as gst_video;
use reachline_runtime::heartbeat;
use reachline_wire::{FrameName, Header};

use super::super::{Io, Rows, send_state};
use super::{Config, Depth, FIXED_DEPTH_UNITS_PER_M, FUTURE_NS, GstError, check_ports};
use crate::metric::{Counter, Group, Measure};
use crate::stage::{Context, Progress};
use crate::{Ports, StageError, Stats};

/// The longest one pull waits: the stage beats its heartbeat, reads the bus and sees a signal
/// between pulls.
const PULL_SLICE: gst::ClockTime = gst::ClockTime::from_mseconds(50);

/// How long a playing pipeline has to give its first frame (a camera opening, a file prerolling).
const FIRST_FRAME_NS: i64 = 5_000_000_000;

/// Samples an appsink holds before it drops the oldest: one being handled, one arriving.
const MAX_BUFFERS: u32 = 2;

/// How far the pipeline's clock may read from `CLOCK_MONOTONIC` (two reads a moment apart).
const CLOCK_TOLERANCE_NS: i64 = 1_000_000;

/// Parses a gst-launch description into a pipeline; the error is GStreamer's.
fn parse(description: &str) -> Result<gst::Pipeline, String> {
    gst::init().map_err(|e| format!("GStreamer cannot start: {e}"))?;
    // FATAL_ERRORS: a missing element is an error, not a pipeline built without it.
    let element = gst::parse::launch_full(description, None, gst::ParseFlags::FATAL_ERRORS)
        .map_err(|e| format!("GStreamer cannot parse it: {e}"))?;
    // One element alone parses to itself, not to a pipeline.
    match element.downcast::<gst::Pipeline>() {
        Ok(pipeline) => Ok(pipeline),
        Err(element) => {
            let pipeline = gst::Pipeline::new();
            pipeline.add(&element).map_err(|e| format!("GStreamer cannot put it in a pipeline: {e}"))?;
            Ok(pipeline)
        }
    }
}

/// A pipeline that is set to NULL when dropped, however the source ends (an error while it
/// starts included): its streaming threads stop and the device (a camera, a file) is released.
struct Stopping(gst::Pipeline);

impl Drop for Stopping {
    fn drop(&mut self) {
        let _ = self.0.set_state(gst::State::Null);
    }
}

/// The pipeline's `appsink name=color`, and its `appsink name=depth` if it has one.
fn appsinks(pipeline: &gst::Pipeline) -> Result<(gst_app::AppSink, Option<gst_app::AppSink>), String> {
    let sink = |name: &str| match pipeline.by_name(name) {
        None => Ok(None),
        Some(element) => element.downcast::<gst_app::AppSink>().map(Some).map_err(|element| {
            let kind = element.factory().map_or_else(|| element.type_().name().to_string(), |f| f.name().to_string());
            format!("its element `{name}` is a {kind}, not an appsink")
        }),
    };
    let color = sink("color")?.ok_or_else(|| {
        "it has no `appsink name=color` (the RGB frames: end the colour branch in `! videoconvert ! appsink \
         name=color`)"
            .to_string()
    })?;
    Ok((color, sink("depth")?))
}

/// Parses the pipeline and finds its appsinks (the config's check): whether it has a depth one.
pub(crate) fn check_pipeline(description: &str) -> Result<bool, String> {
    let pipeline = parse(description)?;
    Ok(appsinks(&pipeline)?.1.is_some())
}

/// A sample and where it sits on the pipeline's running time.
struct Timed {
    sample: gst::Sample,
    /// Its PTS as running time, ns: the capture is the pipeline's base time plus this.
    running_ns: i64,
    /// The buffer's offset, when the source numbers its buffers (videotestsrc, v4l2src do).
    offset: Option<u64>,
}

/// A sample with its running time, or why it has none (a label of `rejected_frames`).
fn timed(sample: gst::Sample) -> Result<Timed, &'static str> {
    let buffer = sample.buffer().ok_or("no_buffer")?;
    let pts = buffer.pts().ok_or("no_pts")?;
    let offset = Some(buffer.offset()).filter(|&o| o != gst::ffi::GST_BUFFER_OFFSET_NONE);
    let running = match sample.segment().and_then(|s| s.downcast_ref::<gst::ClockTime>()) {
        Some(segment) => segment.to_running_time(pts).ok_or("pts_outside_segment")?,
        None => pts,
    };
    let running_ns = i64::try_from(running.nseconds()).map_err(|_| "pts_outside_segment")?;
    Ok(Timed { sample, running_ns, offset })
}

/// The layout of an appsink's samples, read from their caps when the caps change.
#[derive(Default)]
struct Layout(Option<(gst::Caps, gst_video::VideoInfo)>);

impl Layout {
    /// The video info of `sample`, checked to be `format` at the frames' size.
    fn of(
        &mut self,
        sample: &gst::Sample,
        sink: &'static str,
        format: gst_video::VideoFormat,
        (w, h): (u32, u32),
    ) -> Result<&gst_video::VideoInfo, GstError> {
        let bad = |why: String| GstError::Sample { sink, why };
        let caps = sample.caps().ok_or_else(|| bad("no caps".into()))?;
        // The same caps object from sample to sample: a pointer comparison, not a parse.
        let same = matches!(&self.0, Some((known, _)) if std::ptr::eq(known.as_ref(), caps));
        if !same {
            let info = gst_video::VideoInfo::from_caps(caps).map_err(|e| bad(format!("caps {caps}: {e}")))?;
            if info.format() != format || (info.width(), info.height()) != (w, h) {
                return Err(bad(format!("caps {caps}, not the {format:?} {w}x{h} the appsink asked for")));
            }
            return Ok(&self.0.insert((caps.to_owned(), info)).1);
        }
        self.0.as_ref().map(|(_, info)| info).ok_or_else(|| bad("no layout".into()))
    }

    /// The frame period from the caps' frame rate, ns (`None`: variable or unknown).
    fn period_ns(&self) -> Option<f64> {
        let fps = self.0.as_ref()?.1.fps();
        (fps.numer() > 0 && fps.denom() > 0).then(|| 1e9 * f64::from(fps.denom()) / f64::from(fps.numer()))
    }
}

/// A sample's buffer mapped readable as a video frame of its (checked) layout.
fn map<'s>(
    sample: &'s gst::Sample,
    layout: &mut Layout,
    sink: &'static str,
    format: gst_video::VideoFormat,
    size: (u32, u32),
) -> Result<gst_video::VideoFrameRef<&'s gst::BufferRef>, GstError> {
    let info = layout.of(sample, sink, format, size)?;
    let buffer = sample.buffer().ok_or_else(|| GstError::Sample { sink, why: "no buffer".into() })?;
    gst_video::VideoFrameRef::from_buffer_ref_readable(buffer, info)
        .map_err(|e| GstError::Sample { sink, why: format!("cannot map it readable: {e}") })
}

/// A mapped frame's first plane as rows.
fn rows<'a>(frame: &'a gst_video::VideoFrameRef<&gst::BufferRef>, sink: &'static str) -> Result<Rows<'a>, GstError> {
    let bad = |why: String| GstError::Sample { sink, why };
    let bytes = frame.plane_data(0).map_err(|e| bad(format!("plane 0: {e}")))?;
    let stride = frame.plane_stride()[0];
    let stride = usize::try_from(stride).map_err(|_| bad(format!("a row stride of {stride} B (flipped rows)")))?;
    Ok(Rows { bytes, stride })
}

/// The error an error message on the bus says: the caps the appsinks asked for when it is a
/// failed negotiation, else the element's error.
fn bus_error(msg: &gst::Message, e: &gst::message::Error, config: &Config) -> GstError {
    let element = msg.src().map_or_else(|| "(no element)".to_string(), |s| s.path_string().to_string());
    let (error, debug) = (e.error(), e.debug().map(|d| d.to_string()).unwrap_or_default());
    let not_negotiated = error.matches(gst::CoreError::Negotiation)
        || error.matches(gst::StreamError::Format)
        || e.details().and_then(|d| d.get::<i32>("flow-return").ok()) == Some(gst::ffi::GST_FLOW_NOT_NEGOTIATED)
        || debug.contains("not-negotiated");
    if not_negotiated {
        let caps = match config.depth {
            Depth::Appsink { .. } => format!("{} and {}", config.color_caps(), config.depth_caps()),
            Depth::Fixed { .. } => config.color_caps(),
        };
        GstError::Caps { caps, camera_file: config.camera_file.clone(), element, message: error.to_string(), debug }
    } else {
        GstError::Element { element, message: error.to_string(), debug }
    }
}

/// The first error on the bus (warnings are logged on the way).
fn check_bus(bus: &gst::Bus, config: &Config) -> Result<(), GstError> {
    while let Some(msg) = bus.pop_filtered(&[gst::MessageType::Error, gst::MessageType::Warning]) {
        match msg.view() {
            gst::MessageView::Error(e) => return Err(bus_error(&msg, e, config)),
            gst::MessageView::Warning(w) => {
                let element = msg.src().map(|s| s.path_string().to_string()).unwrap_or_default();
                tracing::warn!("GStreamer element {element}: {} ({:?})", w.error(), w.debug());
            }
            _ => {}
        }
    }
    Ok(())
}

/// Sets the pipeline's state; a refusal is the error its bus says, if it says one.
fn set_state(
    pipeline: &gst::Pipeline,
    bus: &gst::Bus,
    state: gst::State,
    config: &Config,
) -> Result<gst::StateChangeSuccess, GstError> {
    pipeline.set_state(state).map_err(|_| {
        match bus.timed_pop_filtered(gst::ClockTime::from_mseconds(100), &[gst::MessageType::Error]) {
            Some(msg) => match msg.view() {
                gst::MessageView::Error(e) => bus_error(&msg, e, config),
                _ => GstError::Setup(format!("it could not be set to {state:?}")),
            },
            None => GstError::Setup(format!("it could not be set to {state:?} (no error on its bus)")),
        }
    })
}

/// Waits for an appsink's first sample, until `deadline_ns`, reading the bus between pulls.
fn first_sample(
    sink: &gst_app::AppSink,
    name: &'static str,
    bus: &gst::Bus,
    config: &Config,
    deadline_ns: i64,
) -> Result<gst::Sample, GstError> {
    loop {
        check_bus(bus, config)?;
        if let Some(sample) = sink.try_pull_sample(PULL_SLICE) {
            return Ok(sample);
        }
        if sink.is_eos() {
            // The stream ended; an error that ended it says more.
            check_bus(bus, config)?;
            return Err(GstError::EndedBeforeFirstFrame { sink: name });
        }
        if reachline_wire::monotonic_ns() >= deadline_ns {
            return Err(GstError::NoFirstFrame { sink: name, waited_ms: (FIRST_FRAME_NS / 1_000_000) as u64 });
        }
    }
}

/// The gstreamer source, running.
pub struct Live {
    config: Config,
    bus: gst::Bus,
    color: gst_app::AppSink,
    depth: Option<gst_app::AppSink>,
    optical: FrameName,
    /// The pipeline's base time on `CLOCK_MONOTONIC`, ns: a capture is this plus a running time.
    base_ns: i64,
    /// Frames captured before this are not sent (the subscribers are still connecting), ns.
    start_ns: i64,
    /// The colour sample pulled when the pipeline started, and when.
    first: Option<(gst::Sample, i64)>,
    /// Depth samples pulled, waiting for their colour, oldest first.
    depths: VecDeque<Timed>,
    /// Every depth pixel at the fixed distance, packed (empty with a depth appsink).
    fixed_depth: Vec<u8>,
    color_layout: Layout,
    depth_layout: Layout,
    /// The last colour sample's offset and running time: a gap is frames dropped.
    last_color: Option<(Option<u64>, i64)>,
    /// Frames sent.
    n: u64,
    frames: Option<u64>,
    /// Set to NULL when the source is dropped.
    _pipeline: Stopping,
}

impl Live {
    /// Opens the ports, builds the pipeline on the monotonic clock and plays it until its first
    /// frames: a source that cannot give the camera file's caps is refused here, before the
    /// stage is ready. The first capture sent is `start_delay_ns` from now or later.
    pub(crate) fn open(
        config: Config,
        start_delay_ns: i64,
        ports: &Ports,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(Live, Io), StageError> {
        check_ports(cx.spec)?;
        let (w, h) = config.frame_size();
        let io = Io::open(ports, w, h, false)?;
        let pipeline = Stopping(parse(&config.pipeline).map_err(GstError::Setup)?);
        let (color, depth) = appsinks(&pipeline.0).map_err(GstError::Setup)?;
        if depth.is_some() != matches!(config.depth, Depth::Appsink { .. }) {
            return Err(GstError::Setup("its depth appsink came or went since the config was loaded".into()).into());
        }
        let bus = pipeline.0.bus().ok_or_else(|| GstError::Setup("it has no bus".into()))?;
        let sinks = || [Some(&color), depth.as_ref()].into_iter().flatten();
        for (sink, caps) in sinks().zip([config.color_caps(), config.depth_caps()]) {
            let caps: gst::Caps = caps.parse().map_err(|e| GstError::Setup(format!("caps {caps}: {e}")))?;
            sink.set_caps(Some(&caps));
            sink.set_max_buffers(MAX_BUFFERS);
            sink.set_drop(true);
            // No sample kept back for `last-sample`: a camera's buffer pool is small.
            sink.set_enable_last_sample(false);
        }
        // Buffer times on CLOCK_MONOTONIC, every stage's clock (GStreamer's default system clock
        // is monotonic too; this says so rather than relying on it).
        let clock =
            gst::glib::Object::builder::<gst::SystemClock>().property("clock-type", gst::ClockType::Monotonic).build();
        pipeline.0.use_clock(Some(&clock));
        // PAUSED first says whether the pipeline is live (no preroll). A live one hands frames
        // over as they come; waiting for its latency (`sync`) would only add it to every frame.
        let live = set_state(&pipeline.0, &bus, gst::State::Paused, &config)? == gst::StateChangeSuccess::NoPreroll;
        for sink in sinks() {
            sink.set_sync(!live);
        }
        set_state(&pipeline.0, &bus, gst::State::Playing, &config)?;
        let deadline_ns = reachline_wire::monotonic_ns() + FIRST_FRAME_NS;
        let first = first_sample(&color, "color", &bus, &config, deadline_ns)?;
        let first_ns = cx.clock.now_ns();
        let mut depths = VecDeque::new();
        if let Some(sink) = &depth {
            depths.extend(timed(first_sample(sink, "depth", &bus, &config, deadline_ns)?).ok());
        }

        let (clock_ns, monotonic_ns) = (clock.time(), reachline_wire::monotonic_ns());
        let offset_ns = clock_ns.map_or(i64::MAX, |t| (t.nseconds() as i64).saturating_sub(monotonic_ns));
        if offset_ns.abs() > CLOCK_TOLERANCE_NS {
            return Err(GstError::Clock { offset_ns }.into());
        }
        let base_ns = pipeline
            .0
            .base_time()
            .and_then(|t| i64::try_from(t.nseconds()).ok())
            .ok_or_else(|| GstError::Setup("it has no base time while playing".into()))?;
        stats.extra.insert("pipeline_live".into(), live.into());
        if let Some(caps) = first.caps() {
            stats.extra.insert("color_caps".into(), caps.to_string().into());
        }
        let fixed_depth = match config.depth {
            Depth::Fixed { mm } => mm.to_le_bytes().repeat(w as usize * h as usize),
            Depth::Appsink { .. } => Vec::new(),
        };
        let live = Live {
            bus,
            color,
            depth,
            optical: FrameName::new("camera_optical")?,
            base_ns,
            start_ns: cx.clock.now_ns() + start_delay_ns,
            first: Some((first, first_ns)),
            depths,
            fixed_depth,
            color_layout: Layout::default(),
            depth_layout: Layout::default(),
            last_color: None,
            n: 0,
            frames: cx.limits.frames,
            config,
            _pipeline: pipeline,
        };
        Ok((live, io))
    }

    /// Pulls the next colour sample (waiting a slice at most) and its depth, and sends them
    /// with the body's pose unless they are too old or came before the start.
    pub(crate) fn frame(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<Progress, StageError> {
        if self.frames.is_some_and(|f| self.n >= f) {
            return Ok(Progress::Done);
        }
        heartbeat::beat();
        check_bus(&self.bus, &self.config)?;
        let (sample, pulled_ns) = match self.first.take() {
            Some(first) => first,
            None => match self.color.try_pull_sample(PULL_SLICE) {
                Some(sample) => (sample, cx.clock.now_ns()),
                // Everything queued before the end of stream has been pulled; an error that
                // ended it (an element's flow error pushes an end of stream too) says more.
                None if self.color.is_eos() => {
                    check_bus(&self.bus, &self.config)?;
                    return Ok(Progress::Done);
                }
                None => return Ok(Progress::Continue),
            },
        };
        let color = match timed(sample) {
            Ok(color) => color,
            Err(label) => {
                stats.add(Group::RejectedFrames, label, 1);
                return Ok(Progress::Continue);
            }
        };
        let size = self.config.frame_size();
        self.color_layout.of(&color.sample, "color", gst_video::VideoFormat::Rgb, size)?;
        self.count_dropped(&color, stats);
        let capture_ns = self.base_ns + color.running_ns;
        let counted = capture_ns >= self.start_ns;
        let depth = if self.depth.is_some() {
            let Some(depth) = self.take_depth(color.running_ns, capture_ns, counted, cx, stats)? else {
                if counted {
                    stats.count(Counter::UnpairedRgb, 1);
                }
                return Ok(Progress::Continue);
            };
            Some(depth)
        } else {
            None
        };
        let delivered_ns = if depth.is_some() { cx.clock.now_ns() } else { pulled_ns };
        if !counted {
            stats.count(Counter::FramesBeforeStart, 1);
            return Ok(Progress::Continue);
        }
        if delivered_ns - capture_ns > self.config.max_age_ns {
            stats.count(Counter::LateFrames, 1);
            return Ok(Progress::Continue);
        }
        if capture_ns - delivered_ns > FUTURE_NS {
            stats.add(Group::RejectedFrames, "capture_in_future", 1);
            return Ok(Progress::Continue);
        }
        self.send(&color, depth.as_ref(), capture_ns, delivered_ns, io, cx, stats)?;
        Ok(Progress::Continue)
    }

    /// Counts the frames missing between the last colour sample and `color`: a gap in the
    /// buffers' offsets, or in their times at the caps' frame rate when they are not numbered.
    fn count_dropped(&mut self, color: &Timed, stats: &mut Stats) {
        if let Some((offset, running_ns)) = self.last_color {
            let gap = match (offset, color.offset) {
                (Some(last), Some(this)) => this.saturating_sub(last).saturating_sub(1),
                _ => self.color_layout.period_ns().map_or(0, |period| {
                    (((color.running_ns - running_ns) as f64 / period).round() as i64 - 1).max(0) as u64
                }),
            };
            if gap > 0 {
                stats.count(Counter::DroppedFrames, gap);
            }
        }
        self.last_color = Some((color.offset, color.running_ns));
    }

    /// The depth sample of the colour at `running_ns`, from the queue or pulled, waiting at
    /// most until the colour would be late. Depth older than the colour's window has lost its
    /// colour (dropped by the colour appsink) and is discarded, counted as unpaired if `count`.
    fn take_depth(
        &mut self,
        running_ns: i64,
        capture_ns: i64,
        count: bool,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<Option<Timed>, StageError> {
        let Some(sink) = &self.depth else { return Ok(None) };
        let window = self.config.max_difference_ns;
        let until_ns = capture_ns + self.config.max_age_ns;
        loop {
            while self.depths.front().is_some_and(|d| d.running_ns < running_ns - window) {
                self.depths.pop_front();
                if count {
                    stats.count(Counter::UnpairedDepth, 1);
                }
            }
            if let Some(next) = self.depths.front() {
                // The next depth is this colour's, or newer: then this colour has none.
                return Ok(if next.running_ns <= running_ns + window { self.depths.pop_front() } else { None });
            }
            if cx.clock.now_ns() >= until_ns {
                return Ok(None);
            }
            match sink.try_pull_sample(PULL_SLICE) {
                Some(sample) => match timed(sample) {
                    Ok(depth) => {
                        self.depth_layout.of(
                            &depth.sample,
                            "depth",
                            gst_video::VideoFormat::Gray16Le,
                            self.config.frame_size(),
                        )?;
                        self.depths.push_back(depth);
                    }
                    Err(label) => stats.add(Group::RejectedDepth, label, 1),
                },
                None if sink.is_eos() => return Ok(None),
                None => {
                    heartbeat::beat();
                    check_bus(&self.bus, &self.config)?;
                }
            }
        }
    }

    /// Copies a frame's buffers once into the loaned frames and sends them after the body's pose.
    #[allow(clippy::too_many_arguments)]
    fn send(
        &mut self,
        color: &Timed,
        depth: Option<&Timed>,
        capture_ns: i64,
        delivered_ns: i64,
        io: &Io,
        cx: &Context<'_>,
        stats: &mut Stats,
    ) -> Result<(), StageError> {
        let clock = cx.clock;
        let n = self.n;
        let _span = tracing::info_span!("ingest", seq = n).entered();
        let header = Header::new(n, capture_ns, self.optical);
        let (w, h) = self.config.frame_size();
        let copy_start = clock.now_ns();
        let color_frame = map(&color.sample, &mut self.color_layout, "color", gst_video::VideoFormat::Rgb, (w, h))?;
        let rgb = rows(&color_frame, "color")?;
        let (rgb_loan, mut depth_loan) = match (depth, self.config.depth) {
            (Some(depth), Depth::Appsink { units_per_m }) => {
                let depth_frame =
                    map(&depth.sample, &mut self.depth_layout, "depth", gst_video::VideoFormat::Gray16Le, (w, h))?;
                io.camera.loan_rows(header, units_per_m, rgb, rows(&depth_frame, "depth")?)?
            }
            _ => {
                let fixed = Rows { bytes: &self.fixed_depth, stride: w as usize * 2 };
                io.camera.loan_rows(header, FIXED_DEPTH_UNITS_PER_M, rgb, fixed)?
            }
        };
        drop(color_frame);
        stats.sample(Measure::BufferCopyUs, (clock.now_ns() - copy_start) as f64 * 1e-3);
        let valid = match self.config.depth {
            Depth::Appsink { .. } => depth_loan.payload_mut().chunks_exact(2).filter(|d| d != &[0, 0]).count() as u64,
            Depth::Fixed { .. } => u64::from(w) * u64::from(h),
        };
        send_state(&io.state_out, n, capture_ns, &self.config.X_WB, clock)?;
        stats.count(Counter::States, 1);
        io.camera.send(rgb_loan, depth_loan, delivered_ns, clock)?;
        stats.sample(Measure::CaptureToDeliveryUs, (delivered_ns - capture_ns) as f64 * 1e-3);
        stats.count(Counter::ValidDepthPixels, valid);
        stats.count(Counter::Frames, 1);
        self.n += 1;
        Ok(())
    }

    /// Counts the depth samples left without their colour; the pipeline stops when dropped.
    pub(crate) fn finish(self, stats: &mut Stats) {
        if !self.depths.is_empty() {
            stats.count(Counter::UnpairedDepth, self.depths.len() as u64);
        }
    }
}
