//! The launcher's ear on the boundaries only outside producers publish (an external detector):
//! when each producer was heard, how long it went silent, and whether it ended its stream.
//!
//! A boundary the pipeline file opens (`external_inputs`) and no stage of the pipeline produces
//! has nobody the launcher can restart or wait for: a detector that never joins, stalls or is
//! killed never sends its end of stream, and its consumers (backproject) would wait for it
//! until the drain timeout. So the launcher listens on the boundary's event service (each
//! send's notification, and the end of stream) and, once the sources have ended, gives the
//! producer [`END_GRACE`] to end its stream before ending it on its behalf. What it heard goes
//! into the summary ([`OutsideProducer`]).

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::{EventId, ipc};
use reachline_pipeline::Pipeline;
use reachline_summary::{EndedBy, OutsideProducer};
use reachline_wire::TransportError;
use reachline_wire::service::{BoundaryId, DATA_EVENT, END_OF_STREAM};

/// How long after the sources end an outside producer has to end its stream: it answers what
/// is queued (newest first, one frame's work) and notifies. A dead one costs the run this long.
pub const END_GRACE: Duration = Duration::from_secs(2);

/// Every boundary only outside producers publish, listened to.
pub(crate) struct OutsideWatch {
    watched: Vec<Watched>,
}

struct Watched {
    boundary: BoundaryId,
    listener: Listener<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    first: Option<Instant>,
    last: Option<Instant>,
    longest_silence: Duration,
    ended: Option<EndedBy>,
    /// Said on stderr that the producer went silent (once per silence).
    said_silent: bool,
}

/// A producer silent this long while the run goes on is said to be absent, on stderr.
pub const SILENCE_SAID: Duration = Duration::from_secs(1);

impl OutsideWatch {
    /// Listens on each boundary of `pipeline` open to outside producers that none of its stages
    /// produces; `node` is the launcher's, which holds the services.
    pub(crate) fn open(pipeline: &Pipeline, node: &Node<ipc::Service>, instance: &str) -> Result<Self, TransportError> {
        let mut watched = Vec::new();
        for &boundary in &pipeline.external_inputs {
            if pipeline.stages.iter().any(|s| s.outputs.contains(&boundary)) {
                continue; // the pipeline's own producer ends it
            }
            let events = reachline_wire::open_event_service(node, instance, boundary)?;
            let listener = events
                .listener_builder()
                .create()
                .map_err(|e| TransportError::new(format!("listen on {boundary} for its outside producers"), e))?;
            let notifier = events
                .notifier_builder()
                .default_event_id(EventId::new(DATA_EVENT))
                .create()
                .map_err(|e| TransportError::new(format!("create the launcher's notifier on {boundary}"), e))?;
            watched.push(Watched {
                boundary,
                listener,
                notifier,
                first: None,
                last: None,
                longest_silence: Duration::ZERO,
                ended: None,
                said_silent: false,
            });
        }
        Ok(OutsideWatch { watched })
    }

    /// Takes the notifications that came since the last call (the launcher's tick: a send's
    /// time is known to within it). `since` is when the run began, the start of a first silence;
    /// with `say`, a producer that goes silent for [`SILENCE_SAID`] (and one that comes back) is
    /// said on stderr.
    pub(crate) fn hear(&mut self, since: Instant, say: bool) {
        let now = Instant::now();
        for w in &mut self.watched {
            let (mut data, mut end) = (false, false);
            // A failed wait (the service going away at shutdown) just hears nothing.
            let _ = w.listener.try_wait(|event| {
                data |= event.id.as_value() == DATA_EVENT;
                end |= event.id.as_value() == END_OF_STREAM;
            });
            if data {
                let silence = now - w.last.unwrap_or(since);
                if w.said_silent && say {
                    eprintln!(
                        "reachline run: {} heard from outside again after {:.1} s",
                        w.boundary,
                        silence.as_secs_f64()
                    );
                }
                w.said_silent = false;
                w.longest_silence = w.longest_silence.max(silence);
                w.first.get_or_insert(now);
                w.last = Some(now);
            } else if say && !w.said_silent && w.ended.is_none() && now - w.last.unwrap_or(since) >= SILENCE_SAID {
                w.said_silent = true;
                let who = if w.first.is_some() { "its outside producer stalled or died" } else { "nobody has joined" };
                eprintln!("reachline run: nothing on {} for {:.1} s ({who})", w.boundary, SILENCE_SAID.as_secs_f64());
            }
            if end && w.ended.is_none() {
                w.ended = Some(EndedBy::Producer);
            }
        }
    }

    /// Once the sources have ended (at `sources_ended`): waits up to [`END_GRACE`] for every
    /// outside producer to end its stream, then ends those that did not.
    pub(crate) fn end_streams(&mut self, since: Instant, sources_ended: Instant, tick: Duration) {
        while self.watched.iter().any(|w| w.ended.is_none()) && sources_ended.elapsed() < END_GRACE {
            std::thread::sleep(tick);
            self.hear(since, false);
        }
        for w in self.watched.iter_mut().filter(|w| w.ended.is_none()) {
            match w.notifier.notify_with_custom_event_id(EventId::new(END_OF_STREAM)) {
                Ok(_) => w.ended = Some(EndedBy::Launcher),
                Err(e) => eprintln!("reachline run: cannot end {} for its outside producer: {e:?}", w.boundary),
            }
        }
    }

    /// What was heard on each boundary, by boundary name; `since` the run's start, `until` the
    /// sources' end (the end of a last silence).
    pub(crate) fn report(&self, since: Instant, until: Instant) -> Vec<(BoundaryId, OutsideProducer)> {
        let s = |d: Duration| d.as_secs_f64();
        self.watched
            .iter()
            .map(|w| {
                // A producer that ended its own stream was not absent after its last send (the
                // sources may linger: ingest answers the last detections with truth).
                let tail = match w.ended {
                    Some(EndedBy::Producer) => Duration::ZERO,
                    _ => until.saturating_duration_since(w.last.unwrap_or(since)),
                };
                let report = OutsideProducer {
                    first_heard_s: w.first.map(|t| s(t.saturating_duration_since(since))),
                    last_heard_s: w.last.map(|t| s(t.saturating_duration_since(since))),
                    longest_silence_s: s(w.longest_silence.max(tail)),
                    ended_by: w.ended.unwrap_or(EndedBy::Nobody),
                    // Filled in from the consumers' reports.
                    received: 0,
                    answers: None,
                    unanswered: None,
                    publishers_seen: 0,
                };
                (w.boundary, report)
            })
            .collect()
    }
}
