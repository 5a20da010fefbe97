//! A stage process's `tracing` spans, recorded on the clock the wire headers use and written as
//! a Chrome trace-event file that Perfetto UI (ui.perfetto.dev) and `chrome://tracing` open.
//!
//! The stages open spans whether or not anything records them (with no subscriber, `tracing`
//! disables each callsite after its first use); `reachline run --trace` installs a [`Recorder`]
//! in every stage process. It is a `tracing::Subscriber` of its own rather than `tracing-chrome` because its
//! timestamps must be the shared `CLOCK_MONOTONIC` the latency trails carry, so a span and the
//! hop it covers can be compared to the nanosecond and the stages' files merged on one time
//! axis; `tracing-chrome` counts from its own start in each process.
//!
//! Span names and fields the stages use:
//!
//! | span | fields | covers |
//! |---|---|---|
//! | the stage's kind (`detect`, `reach`, …) | `seq` | one message, from before the hop's receive time is read to after its send |
//! | `receive` | `boundary` | one sample taken from a subscriber's queue |
//! | `send` | `boundary` | one sample written and its subscribers notified |
//! | `wake` | | one wake-up of the stage's wait loop, draining every input |
//! | `render`, `decode` | `seq` | the synthetic camera's ray casting, a TUM frame's PNG decoding |
//!
//! A span with the field `empty = true` (a receive that found the queue empty) is not recorded.
//! Past `max_spans` the recorder keeps counting but stops storing, and the file says how many
//! were dropped. Events (`tracing::info!`) are not recorded.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use serde_json::{Value, json};
use tracing::field::{Field, Visit};
use tracing::span::{Attributes, Id, Record};
use tracing::subscriber::Interest;
use tracing::{Event, Metadata, Subscriber};

/// Why a trace could not be recorded, written or merged.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// Another subscriber was already installed in this process.
    #[error("a tracing subscriber is already installed in this process")]
    AlreadyInstalled,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// A file to merge is not a trace this crate wrote.
    #[error("{path}: not a reachline trace file: {reason}")]
    NotATrace {
        /// The file.
        path: String,
        /// What was wrong.
        reason: String,
    },
}

/// One recorded span: a closed interval of the shared clock.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpanRecord {
    /// The span's name (`detect`, `receive`, ...).
    pub name: &'static str,
    /// Its `boundary` field, when it has one.
    pub boundary: Option<String>,
    /// Its `seq` field, when it has one.
    pub seq: Option<u64>,
    /// Entered, ns on the recorder's clock.
    pub start_ns: i64,
    /// Exited, ns on the recorder's clock.
    pub end_ns: i64,
    /// The thread (small numbers in order of first use).
    pub tid: u32,
}

/// A span that is open (created, maybe entered).
struct Open {
    name: &'static str,
    boundary: Option<u16>,
    seq: Option<u64>,
    empty: bool,
    start_ns: i64,
    refs: usize,
}

struct Recorded {
    name: &'static str,
    boundary: Option<u16>,
    seq: Option<u64>,
    start_ns: i64,
    end_ns: i64,
    tid: u32,
}

struct State {
    slots: Vec<Option<Open>>,
    free: Vec<usize>,
    boundaries: Vec<String>,
    spans: Vec<Recorded>,
    dropped: u64,
}

struct Inner {
    clock: fn() -> i64,
    max_spans: usize,
    state: Mutex<State>,
}

/// Records every span of the process it is installed in; see the crate docs.
#[derive(Clone)]
pub struct Recorder {
    inner: Arc<Inner>,
}

static NEXT_TID: AtomicU32 = AtomicU32::new(1);
thread_local! {
    static TID: u32 = NEXT_TID.fetch_add(1, Ordering::Relaxed);
}

/// Reads `seq`, `boundary` and `empty` out of a span's fields.
struct Fields<'a> {
    seq: &'a mut Option<u64>,
    boundary: &'a mut Option<u16>,
    empty: &'a mut bool,
    boundaries: &'a mut Vec<String>,
}

impl Visit for Fields<'_> {
    fn record_u64(&mut self, field: &Field, value: u64) {
        if field.name() == "seq" {
            *self.seq = Some(value);
        }
    }

    fn record_i64(&mut self, field: &Field, value: i64) {
        if field.name() == "seq" {
            *self.seq = u64::try_from(value).ok();
        }
    }

    fn record_bool(&mut self, field: &Field, value: bool) {
        if field.name() == "empty" {
            *self.empty = value;
        }
    }

    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "boundary" {
            // A handful of boundaries per process: interned once, no allocation per span.
            let k = match self.boundaries.iter().position(|b| b == value) {
                Some(k) => k,
                None => {
                    self.boundaries.push(value.to_string());
                    self.boundaries.len() - 1
                }
            };
            *self.boundary = u16::try_from(k).ok();
        }
    }

    fn record_debug(&mut self, _field: &Field, _value: &dyn std::fmt::Debug) {}
}

impl Recorder {
    /// A recorder reading `clock` (ns) that stores at most `max_spans` spans.
    pub fn new(clock: fn() -> i64, max_spans: usize) -> Recorder {
        let state = State {
            slots: Vec::new(),
            free: Vec::new(),
            boundaries: Vec::new(),
            spans: Vec::with_capacity(max_spans.min(1 << 16)),
            dropped: 0,
        };
        Recorder { inner: Arc::new(Inner { clock, max_spans, state: Mutex::new(state) }) }
    }

    /// Makes this recorder the process's subscriber.
    pub fn install(&self) -> Result<(), TraceError> {
        tracing::subscriber::set_global_default(self.inner.clone()).map_err(|_| TraceError::AlreadyInstalled)
    }

    /// Every span recorded so far, in the order they closed.
    pub fn spans(&self) -> Vec<SpanRecord> {
        let state = self.inner.lock();
        state
            .spans
            .iter()
            .map(|r| SpanRecord {
                name: r.name,
                boundary: r.boundary.and_then(|b| state.boundaries.get(usize::from(b)).cloned()),
                seq: r.seq,
                start_ns: r.start_ns,
                end_ns: r.end_ns,
                tid: r.tid,
            })
            .collect()
    }

    /// Spans not stored because `max_spans` was reached.
    pub fn dropped(&self) -> u64 {
        self.inner.lock().dropped
    }

    /// Writes the spans as a Chrome trace-event file, as process `process` (`pid`).
    pub fn write_chrome(&self, path: &Path, process: &str, pid: u32) -> Result<(), TraceError> {
        let doc = chrome_trace(&self.spans(), process, pid, self.dropped());
        let io = |source| TraceError::Io { path: path.display().to_string(), source };
        std::fs::write(path, serde_json::to_vec(&doc).map_err(|e| io(std::io::Error::other(e)))?).map_err(io)
    }
}

impl Inner {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding it cannot leave the state torn: every update is one push or store.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn slot(id: &Id) -> usize {
    (id.into_u64() - 1) as usize
}

impl Subscriber for Inner {
    fn register_callsite(&self, _: &'static Metadata<'static>) -> Interest {
        Interest::always()
    }

    fn enabled(&self, _: &Metadata<'_>) -> bool {
        true
    }

    fn new_span(&self, attrs: &Attributes<'_>) -> Id {
        let mut guard = self.lock();
        let state = &mut *guard;
        let mut open =
            Open { name: attrs.metadata().name(), boundary: None, seq: None, empty: false, start_ns: 0, refs: 1 };
        attrs.record(&mut Fields {
            seq: &mut open.seq,
            boundary: &mut open.boundary,
            empty: &mut open.empty,
            boundaries: &mut state.boundaries,
        });
        let k = match state.free.pop() {
            Some(k) => {
                state.slots[k] = Some(open);
                k
            }
            None => {
                state.slots.push(Some(open));
                state.slots.len() - 1
            }
        };
        Id::from_u64(k as u64 + 1)
    }

    fn record(&self, span: &Id, values: &Record<'_>) {
        let mut guard = self.lock();
        let state = &mut *guard;
        if let Some(Some(open)) = state.slots.get_mut(slot(span)) {
            values.record(&mut Fields {
                seq: &mut open.seq,
                boundary: &mut open.boundary,
                empty: &mut open.empty,
                boundaries: &mut state.boundaries,
            });
        }
    }

    fn record_follows_from(&self, _: &Id, _: &Id) {}

    fn event(&self, _: &Event<'_>) {}

    fn enter(&self, span: &Id) {
        let now = (self.clock)();
        if let Some(Some(open)) = self.lock().slots.get_mut(slot(span)) {
            open.start_ns = now;
        }
    }

    fn exit(&self, span: &Id) {
        let now = (self.clock)();
        let mut guard = self.lock();
        let state = &mut *guard;
        let Some(Some(open)) = state.slots.get(slot(span)) else { return };
        if open.empty {
            return;
        }
        if state.spans.len() >= self.max_spans {
            state.dropped += 1;
            return;
        }
        let record = Recorded {
            name: open.name,
            boundary: open.boundary,
            seq: open.seq,
            start_ns: open.start_ns,
            end_ns: now,
            tid: TID.with(|t| *t),
        };
        state.spans.push(record);
    }

    fn clone_span(&self, span: &Id) -> Id {
        if let Some(Some(open)) = self.lock().slots.get_mut(slot(span)) {
            open.refs += 1;
        }
        span.clone()
    }

    fn try_close(&self, span: Id) -> bool {
        let mut state = self.lock();
        let k = slot(&span);
        let closed = match state.slots.get_mut(k) {
            Some(Some(open)) => {
                open.refs -= 1;
                open.refs == 0
            }
            _ => false,
        };
        if closed {
            state.slots[k] = None;
            state.free.push(k);
        }
        closed
    }
}

/// The Chrome trace-event document of one process's spans: a `process_name` metadata event,
/// then one complete (`"ph": "X"`) event per span, `ts` and `dur` in µs of the shared clock.
pub fn chrome_trace(spans: &[SpanRecord], process: &str, pid: u32, dropped: u64) -> Value {
    let mut events =
        vec![json!({ "name": "process_name", "ph": "M", "pid": pid, "tid": 0, "args": { "name": process } })];
    for s in spans {
        let name = match &s.boundary {
            Some(b) => format!("{} {b}", s.name),
            None => s.name.to_string(),
        };
        let mut args = serde_json::Map::new();
        if let Some(seq) = s.seq {
            args.insert("seq".into(), json!(seq));
        }
        if let Some(b) = &s.boundary {
            args.insert("boundary".into(), json!(b));
        }
        events.push(json!({
            "name": name,
            "cat": s.name,
            "ph": "X",
            "ts": s.start_ns as f64 * 1e-3,
            "dur": (s.end_ns - s.start_ns) as f64 * 1e-3,
            "pid": pid,
            "tid": s.tid,
            "args": args,
        }));
    }
    json!({
        "traceEvents": events,
        "displayTimeUnit": "ns",
        "otherData": { "clock": "CLOCK_MONOTONIC", "process": process, "spans": spans.len(), "dropped_spans": dropped },
    })
}

/// What [`merge`] put together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merged {
    /// The processes merged, in file order.
    pub processes: Vec<String>,
    /// Spans in the merged file.
    pub spans: u64,
    /// Spans the processes dropped.
    pub dropped: u64,
}

/// Merges per-process trace files into one (`out`), each process sorted in file order.
pub fn merge(files: &[PathBuf], out: &Path) -> Result<Merged, TraceError> {
    let mut events: Vec<Value> = Vec::new();
    let mut merged = Merged { processes: Vec::new(), spans: 0, dropped: 0 };
    for (index, file) in files.iter().enumerate() {
        let path = file.display().to_string();
        let text = std::fs::read(file).map_err(|source| TraceError::Io { path: path.clone(), source })?;
        let bad = |reason: &str| TraceError::NotATrace { path: path.clone(), reason: reason.to_string() };
        let mut doc: Value = serde_json::from_slice(&text).map_err(|e| bad(&e.to_string()))?;
        let other = doc["otherData"].clone();
        let (Some(process), Some(pid)) = (other["process"].as_str(), doc["traceEvents"][0]["pid"].as_u64()) else {
            return Err(bad("no otherData.process or no first event's pid"));
        };
        let Some(list) = doc["traceEvents"].as_array_mut() else { return Err(bad("no traceEvents array")) };
        merged.processes.push(process.to_string());
        merged.spans += other["spans"].as_u64().unwrap_or(0);
        merged.dropped += other["dropped_spans"].as_u64().unwrap_or(0);
        events.push(
            json!({ "name": "process_sort_index", "ph": "M", "pid": pid, "tid": 0, "args": { "sort_index": index } }),
        );
        events.append(list);
    }
    let doc = json!({
        "traceEvents": events,
        "displayTimeUnit": "ns",
        "otherData": { "clock": "CLOCK_MONOTONIC", "processes": merged.processes, "spans": merged.spans, "dropped_spans": merged.dropped },
    });
    let io = |source| TraceError::Io { path: out.display().to_string(), source };
    std::fs::write(out, serde_json::to_vec(&doc).map_err(|e| io(std::io::Error::other(e)))?).map_err(io)?;
    Ok(merged)
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicI64;

    use super::*;

    static NOW: AtomicI64 = AtomicI64::new(1_000);

    fn tick() -> i64 {
        NOW.fetch_add(10, Ordering::Relaxed)
    }

    #[test]
    fn spans_are_recorded_with_their_fields_on_the_given_clock() {
        let recorder = Recorder::new(tick, 3);
        tracing::subscriber::with_default(recorder.inner.clone(), || {
            let outer = tracing::info_span!("detect", seq = tracing::field::Empty).entered();
            outer.record("seq", 7u64);
            {
                let _send = tracing::info_span!("send", boundary = "out").entered();
            }
            {
                let _nothing = tracing::info_span!("receive", boundary = "in", empty = true).entered();
            }
            drop(outer);
            for _ in 0..3 {
                let _s = tracing::info_span!("wake").entered();
            }
        });
        let spans = recorder.spans();
        assert_eq!(spans.len(), 3, "{spans:?}");
        assert_eq!((spans[0].name, spans[0].boundary.as_deref()), ("send", Some("out")));
        assert_eq!((spans[1].name, spans[1].seq), ("detect", Some(7)));
        assert!(spans[1].start_ns < spans[0].start_ns && spans[0].end_ns < spans[1].end_ns, "nested: {spans:?}");
        assert!(spans.iter().all(|s| s.end_ns > s.start_ns && s.start_ns >= 1_000));
        assert_eq!(spans[2].name, "wake");
        assert_eq!(recorder.dropped(), 2, "two wake spans past max_spans");
        // Closed spans' slots are reused: no growth with the number of messages.
        assert!(recorder.inner.lock().slots.len() <= 3);
    }

    #[test]
    fn files_merge_into_one_trace_with_each_process_named() {
        let dir = std::env::temp_dir().join(format!("reachline-trace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let span =
            |name, seq| SpanRecord { name, boundary: None, seq: Some(seq), start_ns: 5_000, end_ns: 7_500, tid: 1 };
        let files: Vec<PathBuf> = [("detect", 11u32), ("reach", 12)]
            .iter()
            .map(|&(p, pid)| {
                let f = dir.join(format!("{p}.json"));
                std::fs::write(&f, chrome_trace(&[span(p, 3)], p, pid, 1).to_string()).unwrap();
                f
            })
            .collect();
        let out = dir.join("trace.json");
        let m = merge(&files, &out).unwrap();
        assert_eq!(m, Merged { processes: vec!["detect".into(), "reach".into()], spans: 2, dropped: 2 });
        let doc: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        let events = doc["traceEvents"].as_array().unwrap();
        let x: Vec<&Value> = events.iter().filter(|e| e["ph"] == "X").collect();
        assert_eq!(x.len(), 2);
        assert_eq!((x[0]["ts"].as_f64(), x[0]["dur"].as_f64()), (Some(5.0), Some(2.5)));
        assert_eq!(x[1]["pid"], 12);
        assert!(events.iter().any(|e| e["name"] == "process_name" && e["args"]["name"] == "reach"));
        std::fs::write(dir.join("bad.json"), "{}").unwrap();
        let err = merge(&[dir.join("bad.json")], &out).unwrap_err().to_string();
        assert!(err.contains("bad.json") && err.contains("not a reachline trace"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
