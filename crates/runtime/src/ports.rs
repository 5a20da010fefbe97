//! A stage's ports: typed publishers that wake their subscribers, subscribers with the listener
//! that wakes them, and the end-of-stream handshake that lets a pipeline drain before it stops.
//!
//! Every receive that finds a sample, every send and every wake-up of the wait loop is a
//! `tracing` span (`receive`/`send` with the `boundary`, `wake`; see `reachline-trace`).
//!
//! Every port counts its traffic per boundary ([`Ports::count_traffic`]): what a producer sent
//! less what a consumer received is what that consumer's queue overwrote (iceoryx2 keeps the
//! newest and does not count the oldest it drops), which is how the launcher reports drops per
//! boundary.

use core::cell::{Cell, RefCell};
use core::fmt::Debug;
use core::mem::MaybeUninit;
use core::time::Duration;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::rc::Rc;

use iceoryx2::node::Node;
use iceoryx2::port::ReceiveError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{CallbackProgression, EventId, IceoryxSend, WaitSetBuilder, ZeroCopySend, ipc};
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::port_factory::publisher::PortFactoryPublisher;
use iceoryx2::waitset::WaitSetRunResult;
use reachline_wire::service::{Boundary, BoundaryId, DATA_EVENT, END_OF_STREAM};
use reachline_wire::{ImageHeader, TransportError};
use tracing::field::Empty;

use crate::live::{self, Flow};
use crate::metric::Group;
use reachline_pipeline::StageSpec;

use crate::{RuntimeError, Stats};

/// One count of a port: in this process, and in the launcher's blackboard when there is one
/// ([`crate::live`]), so that it survives the process.
#[derive(Default)]
struct Count {
    n: Cell<u64>,
    live: Option<live::Entry>,
}

impl Count {
    fn get(&self) -> u64 {
        self.n.get()
    }
}

/// One boundary's traffic through this process's ports.
#[derive(Default)]
struct Traffic {
    sent: Count,
    received: Count,
    superseded: Count,
    /// The publishers samples came from (at most [`PUBLISHERS_KEPT`]): a boundary open to
    /// outside producers has more than the pipeline's own.
    publishers: RefCell<Vec<iceoryx2::identifiers::UniquePublisherId>>,
}

/// Publishers a port tells apart; a service allows a handful ([`reachline_wire::Qos`]).
const PUBLISHERS_KEPT: usize = 64;

impl Traffic {
    fn saw(&self, publisher: iceoryx2::identifiers::UniquePublisherId) {
        let mut seen = self.publishers.borrow_mut();
        // The newest is last: one comparison for a stream from one publisher.
        if seen.last() != Some(&publisher) && seen.len() < PUBLISHERS_KEPT {
            match seen.iter().position(|p| *p == publisher) {
                Some(k) => {
                    let p = seen.remove(k);
                    seen.push(p);
                }
                None => seen.push(publisher),
            }
        }
    }
}

fn bump(count: &Count) {
    let n = count.n.get() + 1;
    count.n.set(n);
    if let Some(live) = &count.live {
        live.update_with_copy(n);
    }
}

/// The iceoryx2 node of one stage process, and the instance its services belong to.
pub struct Ports {
    node: Node<ipc::Service>,
    instance: String,
    traffic: RefCell<BTreeMap<BoundaryId, Rc<Traffic>>>,
    /// The stage's entry's inputs and outputs; `None`: a process outside the pipeline.
    listed: Option<(Vec<BoundaryId>, Vec<BoundaryId>)>,
    live: Option<live::LiveWriter>,
    /// Where the stage's report goes, and when a snapshot of it was last written there.
    report: Option<(PathBuf, Cell<i64>)>,
    /// Inputs a stage of the same process publishes ([`Ports::hand_off`]): no listener.
    handed: Vec<BoundaryId>,
    /// In a composed process, the outputs' notifications wait for [`Ports::flush_notifications`].
    deferred: Option<RefCell<Vec<Rc<Deferred>>>>,
}

/// An output's notifier and whether a notification is owed.
struct Deferred {
    notifier: Notifier<ipc::Service>,
    owed: Cell<bool>,
    boundary: BoundaryId,
}

impl Deferred {
    fn notify(&self) -> Result<(), RuntimeError> {
        self.notifier.notify().map_err(|e| TransportError::new(format!("notify on {}", self.boundary), e))?;
        Ok(())
    }
}

impl Ports {
    /// Creates the node `<instance>/<name>` (cleaning up after dead nodes of the instance) for a
    /// process outside the pipeline (a controller, a test): it may open any boundary.
    pub fn new(instance: &str, name: &str) -> Result<Ports, RuntimeError> {
        Ok(Ports {
            node: reachline_wire::create_node(instance, name)?,
            instance: instance.to_string(),
            traffic: RefCell::default(),
            listed: None,
            live: None,
            report: None,
            handed: Vec::new(),
            deferred: None,
        })
    }

    /// [`Ports::new`] for a process that joins a running pipeline from outside (an external
    /// detector): waits, up to `timeout`, until every one of `boundaries` exists (the launcher
    /// creates them, with the publishers the pipeline file allows) before it creates its node.
    pub fn join(
        instance: &str,
        name: &str,
        boundaries: &[BoundaryId],
        timeout: Duration,
    ) -> Result<Ports, RuntimeError> {
        let start = std::time::Instant::now();
        for &boundary in boundaries {
            while !reachline_wire::service::boundary_exists(instance, boundary)? {
                if start.elapsed() >= timeout || iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
                    return Err(RuntimeError::NoPipeline { instance: instance.to_string(), boundary, timeout });
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        Ports::new(instance, name)
    }

    /// The ports of incarnation `incarnation` of the pipeline stage `spec`: it may open only the
    /// boundaries its entry lists, and counts its traffic in the launcher's blackboard too.
    pub fn for_stage(instance: &str, spec: &StageSpec, incarnation: u32) -> Result<Ports, RuntimeError> {
        let mut ports = Ports::new(instance, &spec.name)?;
        ports.listed = Some((spec.inputs.clone(), spec.outputs.clone()));
        ports.live = live::LiveWriter::open(&ports.node, instance, &spec.name, incarnation)?;
        Ok(ports)
    }

    /// Writes a snapshot of the stage's report to `path` at least every [`SNAPSHOT_EVERY_NS`]
    /// while it runs ([`run_until_end`] does), so a killed process leaves its counts and
    /// histograms of at most a second ago; the stage's last act overwrites it with the whole report.
    pub fn snapshot_to(&mut self, path: PathBuf) {
        // The first one is due a period after the ports opened, not at the first frame.
        self.report = Some((path, Cell::new(reachline_wire::monotonic_ns())));
    }

    /// Marks `boundaries` as handed on inside the process: a stage composed with their producer
    /// ([`crate::compose`]) is called right after it, so their inputs get no listener and wake
    /// nothing; the producer's notification still wakes every other process's subscriber.
    pub fn hand_off(&mut self, boundaries: &[BoundaryId]) {
        self.handed = boundaries.to_vec();
    }

    /// Makes every output opened from here on owe its notifications until
    /// [`Ports::flush_notifications`]: in a composed process the stage after a producer takes
    /// the sample without one, and the system calls that wake the other processes' subscribers
    /// (the recorder, ingest's truth, the bridge) wait until the pass's stages have run.
    pub fn defer_notifications(&mut self) {
        self.deferred = Some(RefCell::default());
    }

    /// Sends the notifications the outputs owe (see [`Ports::defer_notifications`]).
    pub fn flush_notifications(&self) -> Result<(), RuntimeError> {
        let Some(deferred) = &self.deferred else { return Ok(()) };
        for d in deferred.borrow().iter() {
            if d.owed.replace(false) {
                d.notify()?;
            }
        }
        Ok(())
    }

    /// Whether a snapshot of the report is due at `now_ns`.
    pub fn snapshot_due(&self, now_ns: i64) -> Due {
        let Some((_, last)) = &self.report else { return Due::No };
        match now_ns.saturating_sub(last.get()) {
            age if age >= 2 * SNAPSHOT_EVERY_NS => Due::Overdue,
            age if age >= SNAPSHOT_EVERY_NS => Due::Yes,
            _ => Due::No,
        }
    }

    /// Writes a snapshot of the stage's report (and its ports' traffic). A failed write is said
    /// on stderr and does not stop the stage (the report at its end is what counts).
    ///
    /// It is not cheap (every histogram's bins are written out, and publish has two dozen), which is
    /// why [`run_until_end`] writes it when the stage has been idle for [`SNAPSHOT_IDLE`].
    pub fn snapshot(&self, now_ns: i64, stats: &Stats) {
        let Some((path, last)) = &self.report else { return };
        last.set(now_ns);
        let mut report = stats.to_json();
        let mut traffic = Stats::default();
        self.count_traffic(&mut traffic);
        for (group, labels) in &traffic.labelled {
            report["labelled"][group.name()] = serde_json::json!(labels);
        }
        report["extra"]["snapshot"] = true.into();
        // Written beside it, then renamed over it: a reader sees the old snapshot or the new one.
        let tmp = path.with_extension("json.tmp");
        let written = std::fs::write(&tmp, report.to_string()).and_then(|()| std::fs::rename(&tmp, path));
        if let Err(e) = written {
            eprintln!("cannot write the report snapshot {}: {e}", path.display());
        }
    }

    /// Whether the stage's entry lists `boundary` as an input (`output`: as an output); a
    /// process outside the pipeline has every port.
    pub fn has(&self, output: bool, boundary: impl Into<BoundaryId>) -> bool {
        let b = boundary.into();
        self.listed.as_ref().is_none_or(|(i, o)| if output { o } else { i }.contains(&b))
    }

    fn check(&self, output: bool, boundary: BoundaryId) -> Result<(), RuntimeError> {
        if self.has(output, boundary) { Ok(()) } else { Err(RuntimeError::NotListed { boundary, output }) }
    }

    fn traffic(&self, boundary: BoundaryId) -> Rc<Traffic> {
        let live = |flow| self.live.as_ref().and_then(|l| l.entry(boundary, flow));
        self.traffic
            .borrow_mut()
            .entry(boundary)
            .or_insert_with(|| {
                let count = |flow| Count { n: Cell::new(0), live: live(flow) };
                Rc::new(Traffic {
                    sent: count(Flow::Sent),
                    received: count(Flow::Received),
                    superseded: count(Flow::Superseded),
                    publishers: RefCell::default(),
                })
            })
            .clone()
    }

    /// Adds this process's traffic to `stats`, per boundary: `sent` (published), `received`
    /// (taken from the queue), `superseded` (received, then skipped for a newer sample) and
    /// `publishers_seen` (how many publishers the samples came from).
    pub fn count_traffic(&self, stats: &mut Stats) {
        for (boundary, t) in self.traffic.borrow().iter() {
            for (group, n) in
                [(Group::Sent, &t.sent), (Group::Received, &t.received), (Group::Superseded, &t.superseded)]
            {
                if n.get() > 0 {
                    stats.add(group, boundary.name(), n.get());
                }
            }
            let publishers = t.publishers.borrow().len() as u64;
            if publishers > 0 {
                stats.add(Group::PublishersSeen, boundary.name(), publishers);
            }
        }
    }

    /// The instance name.
    pub fn instance(&self) -> &str {
        &self.instance
    }

    fn notifier(&self, boundary: BoundaryId) -> Result<Notifier<ipc::Service>, RuntimeError> {
        let events = reachline_wire::open_event_service(&self.node, &self.instance, boundary)?;
        Ok(events
            .notifier_builder()
            .default_event_id(EventId::new(DATA_EVENT))
            .create()
            .map_err(|e| TransportError::new(format!("create notifier on {boundary}"), e))?)
    }

    fn listener(&self, boundary: BoundaryId) -> Result<Listener<ipc::Service>, RuntimeError> {
        let events = reachline_wire::open_event_service(&self.node, &self.instance, boundary)?;
        Ok(events
            .listener_builder()
            .create()
            .map_err(|e| TransportError::new(format!("create listener on {boundary}"), e))?)
    }

    /// A publisher of fixed-size messages `T` at `boundary`.
    pub fn output<T: Payload<Header = ()> + ZeroCopySend + Copy>(
        &self,
        boundary: &Boundary<T>,
    ) -> Result<Output<T>, RuntimeError> {
        self.publisher(boundary, |b| b)
    }

    /// [`Ports::output`] when the stage's entry lists `boundary`, else `None`.
    pub fn optional_output<T: Payload<Header = ()> + ZeroCopySend + Copy>(
        &self,
        boundary: &Boundary<T>,
    ) -> Result<Option<Output<T>>, RuntimeError> {
        self.has(true, *boundary).then(|| self.output(boundary)).transpose()
    }

    /// A publisher of images at `boundary`, with room for `max_len` bytes per image.
    pub fn image_output(
        &self,
        boundary: &Boundary<[u8], ImageHeader>,
        max_len: usize,
    ) -> Result<ImageOutput, RuntimeError> {
        self.publisher(boundary, |b| b.initial_max_slice_len(max_len))
    }

    fn publisher<P: Payload + ?Sized>(
        &self,
        boundary: &Boundary<P, P::Header>,
        settings: impl for<'a> FnOnce(
            PortFactoryPublisher<'a, ipc::Service, P, P::Header>,
        ) -> PortFactoryPublisher<'a, ipc::Service, P, P::Header>,
    ) -> Result<Output<P>, RuntimeError> {
        let id = boundary.id();
        self.check(true, id)?;
        let service = P::open_service(&self.node, &self.instance, boundary)?;
        let publisher = settings(service.publisher_builder())
            .create()
            .map_err(|e| TransportError::new(format!("create publisher on {id}"), e))?;
        let notifier = Rc::new(Deferred { notifier: self.notifier(id)?, owed: Cell::new(false), boundary: id });
        let defer = match &self.deferred {
            Some(list) => {
                list.borrow_mut().push(notifier.clone());
                true
            }
            None => false,
        };
        Ok(Output { publisher, notifier, defer, boundary: id, traffic: self.traffic(id) })
    }

    /// A subscriber of `boundary`: fixed-size messages, or images ([`ImageInput`]).
    pub fn input<P: Payload + ?Sized>(&self, boundary: &Boundary<P, P::Header>) -> Result<Input<P>, RuntimeError> {
        let id = boundary.id();
        self.check(false, id)?;
        let service = P::open_service(&self.node, &self.instance, boundary)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(boundary.qos().buffer)
            .create()
            .map_err(|e| TransportError::new(format!("create subscriber on {id}"), e))?;
        let listener = if self.handed.contains(&id) { None } else { Some(self.listener(id)?) };
        Ok(Input { subscriber, listener, ended: Cell::new(false), boundary: id, traffic: self.traffic(id) })
    }

    /// [`Ports::input`] when the stage's entry lists `boundary`, else `None`.
    pub fn optional_input<P: Payload + ?Sized>(
        &self,
        boundary: &Boundary<P, P::Header>,
    ) -> Result<Option<Input<P>>, RuntimeError> {
        self.has(false, *boundary).then(|| self.input(boundary)).transpose()
    }
}

/// What a port carries: a fixed-size message (its user header `()`), or the bytes of an image
/// (its user header [`ImageHeader`]). iceoryx2 opens and receives the two shapes through
/// different calls; this is where the one generic [`Input`] and [`Output`] pick the right one.
pub trait Payload: Debug + IceoryxSend + 'static {
    /// The user header every sample carries.
    type Header: Debug + ZeroCopySend + 'static;

    /// Opens (or creates) the boundary's service with its QoS.
    fn open_service(
        node: &Node<ipc::Service>,
        instance: &str,
        boundary: &Boundary<Self, Self::Header>,
    ) -> Result<PortFactory<ipc::Service, Self, Self::Header>, TransportError>;

    /// The next queued sample, oldest first.
    fn receive(
        subscriber: &Subscriber<ipc::Service, Self, Self::Header>,
    ) -> Result<Option<Sample<ipc::Service, Self, Self::Header>>, ReceiveError>;
}

impl<T: Debug + ZeroCopySend + 'static> Payload for T {
    type Header = ();

    fn open_service(
        node: &Node<ipc::Service>,
        instance: &str,
        boundary: &Boundary<T>,
    ) -> Result<PortFactory<ipc::Service, T, ()>, TransportError> {
        reachline_wire::open_message_service(node, instance, boundary)
    }

    fn receive(
        subscriber: &Subscriber<ipc::Service, T, ()>,
    ) -> Result<Option<Sample<ipc::Service, T, ()>>, ReceiveError> {
        subscriber.receive()
    }
}

impl Payload for [u8] {
    type Header = ImageHeader;

    fn open_service(
        node: &Node<ipc::Service>,
        instance: &str,
        boundary: &Boundary<[u8], ImageHeader>,
    ) -> Result<PortFactory<ipc::Service, [u8], ImageHeader>, TransportError> {
        reachline_wire::open_image_service(node, instance, boundary)
    }

    fn receive(
        subscriber: &Subscriber<ipc::Service, [u8], ImageHeader>,
    ) -> Result<Option<Sample<ipc::Service, [u8], ImageHeader>>, ReceiveError> {
        subscriber.receive()
    }
}

/// Publishes on a boundary and wakes its subscribers; every send is counted.
pub struct Output<P: Payload + ?Sized> {
    publisher: Publisher<ipc::Service, P, P::Header>,
    notifier: Rc<Deferred>,
    /// Notifications wait for [`Ports::flush_notifications`] (a composed process).
    defer: bool,
    boundary: BoundaryId,
    traffic: Rc<Traffic>,
}

/// Publishes images loaned from shared memory ([`Output::loan_zeroed`], [`Output::loan_copied`]).
pub type ImageOutput = Output<[u8]>;

impl<P: Payload + ?Sized> Output<P> {
    /// Wakes the subscribers to what was sent (in a composed process, once the pass is over:
    /// [`Ports::defer_notifications`]).
    pub fn notify(&self) -> Result<(), RuntimeError> {
        if self.defer {
            self.notifier.owed.set(true);
            return Ok(());
        }
        self.notifier.notify()
    }

    /// Tells the subscribers nothing more will come (after any notification still owed).
    pub fn end(&self) -> Result<(), RuntimeError> {
        if self.notifier.owed.replace(false) {
            self.notifier.notify()?;
        }
        self.notifier
            .notifier
            .notify_with_custom_event_id(EventId::new(END_OF_STREAM))
            .map_err(|e| TransportError::new(format!("notify end of stream on {}", self.boundary), e))?;
        Ok(())
    }

    /// The boundary.
    pub fn boundary(&self) -> BoundaryId {
        self.boundary
    }
}

impl<T: Payload<Header = ()> + ZeroCopySend + Copy> Output<T> {
    /// Writes `value` once into shared memory, sends it and notifies.
    pub fn send(&self, value: T) -> Result<(), RuntimeError> {
        self.send_unnotified(value)?;
        self.notify()
    }

    /// Writes `value` once into shared memory and sends it, without waking the subscribers:
    /// a stage sending several messages at once wakes them once, with [`Output::notify`], and
    /// does not pay a notification (a system call) between one message and the next.
    pub fn send_unnotified(&self, value: T) -> Result<(), RuntimeError> {
        let _span = tracing::trace_span!("send", boundary = self.boundary.name()).entered();
        let sample =
            self.publisher.loan_uninit().map_err(|e| TransportError::new(format!("loan on {}", self.boundary), e))?;
        sample.write_payload(value).send().map_err(|e| TransportError::new(format!("send on {}", self.boundary), e))?;
        bump(&self.traffic.sent);
        Ok(())
    }
}

impl Output<[u8]> {
    /// Loans an image of `len` bytes from shared memory, every byte zero.
    pub fn loan_zeroed(&self, len: usize) -> Result<ImageLoan<'_>, RuntimeError> {
        let sample = self.loan_uninit(len)?.write_from_fn(|_| 0);
        Ok(ImageLoan { sample, output: self })
    }

    /// Loans an image from shared memory holding a copy of `bytes`: one write of each byte,
    /// where [`Output::loan_zeroed`] and then filling it writes each twice.
    pub fn loan_copied(&self, bytes: &[u8]) -> Result<ImageLoan<'_>, RuntimeError> {
        let sample = self.loan_uninit(bytes.len())?.write_from_slice(bytes);
        Ok(ImageLoan { sample, output: self })
    }

    fn loan_uninit(
        &self,
        len: usize,
    ) -> Result<SampleMutUninit<ipc::Service, [MaybeUninit<u8>], ImageHeader>, RuntimeError> {
        Ok(self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| TransportError::new(format!("loan {len} bytes on {}", self.boundary), e))?)
    }
}

/// An image being written in shared memory. [`ImageLoan::send`] sends, counts and wakes the
/// subscribers in one step, so no caller can send an image that is not counted or not
/// notified; dropped unsent, the memory goes back to the publisher.
pub struct ImageLoan<'a> {
    sample: SampleMut<ipc::Service, [u8], ImageHeader>,
    output: &'a Output<[u8]>,
}

impl ImageLoan<'_> {
    /// The image's bytes.
    pub fn payload_mut(&mut self) -> &mut [u8] {
        self.sample.payload_mut()
    }

    /// The image's header.
    pub fn header(&self) -> &ImageHeader {
        self.sample.user_header()
    }

    /// The image's header, to write.
    pub fn header_mut(&mut self) -> &mut ImageHeader {
        self.sample.user_header_mut()
    }

    /// Sends the image, counts it and wakes the subscribers.
    pub fn send(self) -> Result<(), RuntimeError> {
        let out = self.output;
        let _span = tracing::trace_span!("send", boundary = out.boundary.name()).entered();
        self.sample.send().map_err(|e| TransportError::new(format!("send on {}", out.boundary), e))?;
        bump(&out.traffic.sent);
        out.notify()
    }
}

/// Something a stage waits on: a listener, and whether its producer said it has ended.
pub trait Wake {
    /// The listener to attach to the wait set; `None` for an input handed on in the process.
    fn listener(&self) -> Option<&Listener<ipc::Service>>;
    /// Consumes pending notifications; remembers an end of stream.
    fn take_events(&self) -> Result<(), RuntimeError>;
    /// Whether a sample is queued (an error counts as one: the receive will say what it is).
    fn queued(&self) -> bool;
    /// Remembers the end of a stream handed on in the process: its producer has finished.
    fn end_handed(&self);
    /// True once the producer has said it ended.
    fn ended(&self) -> bool;
    /// Samples received so far.
    fn received(&self) -> u64;
    /// The boundary.
    fn boundary_id(&self) -> BoundaryId;
}

impl<P: Payload + ?Sized> Wake for Input<P> {
    fn listener(&self) -> Option<&Listener<ipc::Service>> {
        self.listener.as_ref()
    }
    fn take_events(&self) -> Result<(), RuntimeError> {
        let ended = &self.ended;
        let Some(listener) = &self.listener else { return Ok(()) };
        listener
            .try_wait(|event| {
                if event.id.as_value() == END_OF_STREAM {
                    ended.set(true);
                }
            })
            .map_err(|e| TransportError::new(format!("wait on {}", self.boundary), e))?;
        Ok(())
    }
    fn queued(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
    fn end_handed(&self) {
        self.ended.set(true);
    }
    fn ended(&self) -> bool {
        self.ended.get()
    }
    fn received(&self) -> u64 {
        self.traffic.received.get()
    }
    fn boundary_id(&self) -> BoundaryId {
        self.boundary
    }
}

/// Receives from a boundary: fixed-size messages, or images ([`ImageInput`]).
pub struct Input<P: Payload + ?Sized> {
    subscriber: Subscriber<ipc::Service, P, P::Header>,
    listener: Option<Listener<ipc::Service>>,
    ended: Cell<bool>,
    boundary: BoundaryId,
    traffic: Rc<Traffic>,
}

/// Receives images.
pub type ImageInput = Input<[u8]>;

impl<P: Payload + ?Sized> Input<P> {
    /// The next queued sample, oldest first; `None` when the queue is empty. The receive is a
    /// `receive` span (marked `empty` when the queue was), and a sample found is counted.
    pub fn receive(&self) -> Result<Option<Sample<ipc::Service, P, P::Header>>, RuntimeError> {
        let boundary = self.boundary;
        let span = tracing::trace_span!("receive", boundary = boundary.name(), empty = Empty).entered();
        let sample =
            P::receive(&self.subscriber).map_err(|e| TransportError::new(format!("receive on {boundary}"), e))?;
        match &sample {
            Some(s) => {
                bump(&self.traffic.received);
                self.traffic.saw(s.origin());
            }
            None => {
                span.record("empty", true);
            }
        }
        Ok(sample)
    }

    /// The newest queued sample, releasing the older ones unread (counted as `superseded`):
    /// for a stage slower than its camera, the frame closest to now is the only one worth its
    /// work, and its latency stays one work time however far behind the camera is.
    pub fn receive_newest(&self) -> Result<Option<Sample<ipc::Service, P, P::Header>>, RuntimeError> {
        let mut newest = self.receive()?;
        if newest.is_some() {
            while let Some(next) = self.receive()? {
                bump(&self.traffic.superseded);
                newest = Some(next);
            }
        }
        Ok(newest)
    }

    /// The boundary.
    pub fn boundary(&self) -> BoundaryId {
        self.boundary
    }

    /// Sleeps until the input is notified (the events are consumed, an end of stream is not
    /// remembered) or `timeout` passes, outside the wait loop (a stage's open, or its finish). A
    /// handed-on input's producer runs on this thread and sent what it had: only sleeps.
    pub fn wait_for(&self, timeout: Duration) -> Result<(), RuntimeError> {
        match &self.listener {
            Some(l) => {
                l.timed_wait(|_| {}, timeout)
                    .map_err(|e| TransportError::new(format!("wait on {}", self.boundary), e))?;
            }
            None => std::thread::sleep(timeout),
        }
        Ok(())
    }
}

/// Why a stage's wait loop stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Every input said it ended, and everything queued was handled.
    EndOfStream,
    /// SIGINT or SIGTERM: everything already queued was handled.
    Signal,
}

/// How often a running stage writes a snapshot of its report ([`Ports::snapshot`]).
pub const SNAPSHOT_EVERY_NS: i64 = 1_000_000_000;

/// A due snapshot waits until the stage has had no input for this long, so that writing it
/// does not hold a message or take a core while the stages after it work on a frame; one
/// overdue by a whole period is written after the next wake-up however busy the stage is.
pub const SNAPSHOT_IDLE: Duration = Duration::from_millis(3);

/// Whether a report snapshot is due ([`Ports::snapshot_due`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Due {
    /// The last one is fresh, or the stage writes no report.
    No,
    /// Due: written at the next idle moment.
    Yes,
    /// Two periods old: written now.
    Overdue,
}

/// Runs a stage's event loop: sleeps until any input is notified (no polling), then calls
/// `step` with the time it woke (on `clock`) and the stage's `stats` to drain every input, and
/// keeps the report's snapshot fresh ([`Ports::snapshot`]). Returns once every input has ended
/// and `step` has drained them, or on SIGINT/SIGTERM after a last `step`.
///
/// The wake-up time goes on each hop ([`reachline_wire::LatencyTrail::push_woken_hop`]), so a
/// hop's transit splits into waking the stage and what it did after waking before the receive.
pub fn run_until_end<E: From<RuntimeError>>(
    clock: &dyn crate::Clock,
    ports: &Ports,
    inputs: &[&dyn Wake],
    stats: &mut Stats,
    step: impl FnMut(i64, &mut Stats) -> Result<(), E>,
) -> Result<Stop, E> {
    run_until_end_waking(clock, ports, inputs, stats, IDLE_WAKE, step)
}

/// How long an idle stage sleeps at most: a safety net against a lost wake-up.
pub const IDLE_WAKE: Duration = Duration::from_millis(500);

/// [`run_until_end`] for a stage with a periodic duty (publish's liveness): without input it
/// sleeps at most `max_sleep` before `step` is called again.
pub fn run_until_end_waking<E: From<RuntimeError>>(
    clock: &dyn crate::Clock,
    ports: &Ports,
    inputs: &[&dyn Wake],
    stats: &mut Stats,
    max_sleep: Duration,
    mut step: impl FnMut(i64, &mut Stats) -> Result<(), E>,
) -> Result<Stop, E> {
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| RuntimeError::from(TransportError::new("create wait set", e)))?;
    let guards = inputs
        .iter()
        .map(|i| i.listener().map(|l| waitset.attach_notification(l)).transpose())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| RuntimeError::from(TransportError::new("attach listener to wait set", e)))?;
    let mut fired = vec![false; inputs.len()];
    loop {
        crate::heartbeat::beat();
        // A timeout only as a safety net against a lost wake-up (an idle stage sleeps), or to
        // find an idle moment for a due snapshot.
        let timeout = match ports.snapshot_due(clock.now_ns()) {
            Due::No => max_sleep,
            Due::Yes | Due::Overdue => SNAPSHOT_IDLE.min(max_sleep),
        };
        fired.fill(false);
        let result = waitset
            .wait_and_process_once_with_timeout(
                |id| {
                    for (f, g) in fired.iter_mut().zip(&guards) {
                        *f |= g.as_ref().is_some_and(|g| id.has_event_from(g));
                    }
                    CallbackProgression::Continue
                },
                timeout,
            )
            .map_err(|e| RuntimeError::from(TransportError::new("wait", e)))?;
        let woke_ns = clock.now_ns();
        // Only the inputs that woke the stage have events to take (a system call each, one
        // more per event): backproject, woken by one of its four, no longer asks the other
        // three. After a timeout every input is asked, in case a wake-up was lost.
        let timed_out = !fired.contains(&true);
        for (input, &f) in inputs.iter().zip(&fired) {
            if f || timed_out {
                input.take_events()?;
            }
        }
        // Drain after taking the events: a sample is queued before its producer's end of
        // stream is notified, so this step sees everything an ended input will ever send.
        tracing::trace_span!("wake").in_scope(|| step(woke_ns, stats))?;
        match ports.snapshot_due(woke_ns) {
            Due::Overdue => ports.snapshot(woke_ns, stats),
            Due::Yes if timed_out => ports.snapshot(woke_ns, stats),
            _ => {}
        }
        match result {
            WaitSetRunResult::TerminationRequest => return Ok(Stop::Signal),
            // The wait was interrupted by a signal: a stop only for SIGINT or SIGTERM. Linux's
            // epoll_wait also fails with EINTR when a stopped process is continued (SIGSTOP,
            // then SIGCONT: a debugger, `kill -STOP`, Ctrl-Z and `fg`), and a stage resumed
            // that way must go on, not end its outputs.
            WaitSetRunResult::Interrupt if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() => {
                return Ok(Stop::Signal);
            }
            _ => {}
        }
        if inputs.iter().all(|i| i.ended()) {
            return Ok(Stop::EndOfStream);
        }
    }
}

#[cfg(test)]
mod tests {
    use reachline_wire::service::FRAMES;
    use reachline_wire::{Encoding, FrameName, Header};

    use super::*;

    /// Over real shared memory: three frames queued behind a busy consumer; it gets the
    /// newest, the two older ones are counted as superseded, and every port's count adds up.
    #[test]
    fn receive_newest_takes_the_last_frame_queued_and_counts_the_rest() {
        let instance = format!("t-newest-{}", std::process::id());
        let ports = Ports::new(&instance, "stage").unwrap();
        let input = ports.input(&FRAMES).unwrap();
        let output = ports.image_output(&FRAMES, 12).unwrap();
        let optical = FrameName::new("camera_optical").unwrap();
        for seq in 1..=3u64 {
            let bytes: Vec<u8> = (0..12).map(|i| (seq as usize + i) as u8).collect();
            let mut frame = output.loan_copied(&bytes).unwrap();
            *frame.header_mut() = ImageHeader::packed(Header::new(seq, 0, optical), 2, 2, Encoding::Rgb8, 0.0);
            frame.send().unwrap();
        }
        let newest = input.receive_newest().unwrap().expect("a frame");
        assert_eq!(newest.user_header().header.seq, 3);
        assert_eq!(newest.payload()[0], 3);
        drop(newest);
        assert!(input.receive_newest().unwrap().is_none(), "the older frames were released, not kept");
        let mut stats = Stats::default();
        ports.count_traffic(&mut stats);
        assert_eq!(stats.labelled[&Group::Sent][FRAMES.name()], 3);
        assert_eq!(stats.labelled[&Group::Received][FRAMES.name()], 3);
        assert_eq!(stats.labelled[&Group::Superseded][FRAMES.name()], 2);
        drop((input, output, ports));
        reachline_wire::service::remove_instance_leftovers(&instance).unwrap();
    }
}
