//! Two stages composed on one thread over real shared memory ([`reachline_runtime::compose`]):
//! `first` relays verdicts to targets, `second` relays targets to gated. Targets are handed on
//! in the process (no listener), yet still published: a subscriber outside the process gets
//! every one. A panic in `second` ends the run naming it.

use std::path::{Path, PathBuf};

use reachline_pipeline::{Kind, Restart, StageSpec};
use reachline_runtime::compose::{self, Composed};
use reachline_runtime::metric::Group;
use reachline_runtime::ports::{Input, Output, Wake};
use reachline_runtime::stage::{Context, Ending, Progress, Stage};
use reachline_runtime::{MonotonicClock, Ports, RunLimits, RuntimeError, Stats};
use reachline_wire::service::{GATED, TARGETS, VERDICTS};
use reachline_wire::{BoundaryId, FrameName, Header, Target};

/// A stage that copies every message of `IN` to `OUT`; with `PANIC_AT` > 0 it panics on that
/// message.
struct Relay<const K: u8, const PANIC_AT: u64> {
    seen: u64,
}

struct Io {
    input: Input<Target>,
    output: Output<Target>,
}

impl<const K: u8, const PANIC_AT: u64> Stage for Relay<K, PANIC_AT> {
    const KIND: Kind = if K == 0 { Kind::Reach } else { Kind::Publish };
    type Config = ();
    type Io = Io;
    type Error = RuntimeError;

    fn load(_: &Path) -> Result<(), RuntimeError> {
        Ok(())
    }

    fn open(_: (), ports: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), RuntimeError> {
        let (input, output) = if K == 0 { (&VERDICTS, &TARGETS) } else { (&TARGETS, &GATED) };
        Ok((Relay { seen: 0 }, Io { input: ports.input(input)?, output: ports.output(output)? }))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        vec![&io.input]
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        vec![&io.output]
    }

    fn process(&mut self, io: &Io, _: &Context<'_>, _: i64, _: &mut Stats) -> Result<Progress, RuntimeError> {
        while let Some(sample) = io.input.receive()? {
            self.seen += 1;
            assert!(self.seen != PANIC_AT, "message {} is one too many", self.seen);
            io.output.send(*sample.payload())?;
        }
        Ok(Progress::Continue)
    }
}

fn spec(name: &str, kind: Kind, input: BoundaryId, output: BoundaryId) -> StageSpec {
    StageSpec {
        name: name.into(),
        kind,
        config: PathBuf::new(),
        inputs: vec![input],
        outputs: vec![output],
        restart: Restart::Never,
        max_restarts: 0,
        budget_ns: None,
        nice: 0,
        idle: false,
        process: Some("p".into()),
        host: None,
    }
}

fn limits() -> RunLimits {
    RunLimits {
        frames: None,
        latency_budget_ns: 20_000_000,
        pipeline: PathBuf::new(),
        out_dir: PathBuf::new(),
        incarnation: 0,
        report: None,
    }
}

fn target(seq: u64) -> Target {
    Target {
        header: Header::new(seq, 10, FrameName::new("base_link").unwrap()),
        world_frame: FrameName::new("world").unwrap(),
        p_BT: [0.5, -0.1, 0.3],
        q_BT: [0.0, 0.0, 0.0, 1.0],
        p_WT: [1.5, 2.0, 0.3],
        q_WT: [0.0, 0.0, 0.0, 1.0],
        cov_p_BT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
        cov_p_WT: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4],
        sigma_m: 0.0,
        margin_m: 0.2,
        clearance_m: 0.1,
        score: 0.8,
        class: 2,
        reserved: 0,
        verdict: 0,
        detection_index: 0,
        extrinsic_version: 1,
        reserved2: 0,
    }
}

/// Opens `first` and `second` (with `second` panicking at message `panic_at`, 0: never), sends
/// `n` verdicts from outside, ends them, and runs the process; what the run returned and what
/// the outside subscriber of gated received.
fn run<const PANIC_AT: u64>(instance: &str, n: u64) -> (Result<Vec<Stats>, Option<String>>, Vec<u64>, bool) {
    let clock = MonotonicClock;
    let outside = Ports::new(instance, "outside").unwrap();
    let verdicts = outside.output(&VERDICTS).unwrap();
    let gated = outside.input(&GATED).unwrap();
    let first_spec = spec("first", Kind::Reach, BoundaryId::Verdicts, BoundaryId::Targets);
    let second_spec = spec("second", Kind::Publish, BoundaryId::Targets, BoundaryId::Gated);
    let first = compose::open::<Relay<0, 0>>(&first_spec, &[], instance, limits(), &clock).unwrap();
    let second =
        compose::open::<Relay<1, PANIC_AT>>(&second_spec, &[BoundaryId::Targets], instance, limits(), &clock).unwrap();
    let handed_has_no_listener = second.inputs()[0].listener().is_none() && first.inputs()[0].listener().is_some();
    for seq in 1..=n {
        verdicts.send(target(seq)).unwrap();
    }
    verdicts.end().unwrap();
    let stages: [&dyn Composed<RuntimeError>; 2] = [&first, &second];
    let result = compose::run(&clock, &stages).map_err(|f| {
        let said = f.error.to_string();
        f.stage.map(|s| format!("{s}: {said}"))
    });
    let mut got = Vec::new();
    while let Some(s) = gated.receive().unwrap() {
        got.push(s.payload().header.seq);
    }
    (result, got, handed_has_no_listener)
}

#[test]
fn a_handed_on_message_reaches_the_next_stage_and_every_outside_subscriber() {
    let instance = format!("t-compose-{}", std::process::id());
    let (result, got, handed_has_no_listener) = run::<0>(&instance, 5);
    let reports = result.expect("both stages end with their input");
    assert!(handed_has_no_listener, "the handed-on input has no listener, the outside one has");
    assert_eq!(got, [1, 2, 3, 4, 5], "the outside subscriber of the second stage's output got all, in order");
    let sent_received = |r: &Stats, group: Group, b: &str| r.labelled.get(&group).and_then(|l| l.get(b)).copied();
    assert_eq!(sent_received(&reports[0], Group::Received, "verdicts"), Some(5));
    assert_eq!(sent_received(&reports[0], Group::Sent, "targets"), Some(5));
    assert_eq!(sent_received(&reports[1], Group::Received, "targets"), Some(5), "handed on, every one");
    assert_eq!(sent_received(&reports[1], Group::Sent, "gated"), Some(5));
    reachline_wire::service::remove_instance_leftovers(&instance).unwrap();
}

#[test]
fn a_panic_in_a_composed_stage_ends_the_process_naming_the_stage() {
    let instance = format!("t-compose-panic-{}", std::process::id());
    let (result, got, _) = run::<3>(&instance, 5);
    let said = result.expect_err("the second stage panics").expect("a stage is named");
    assert!(said.starts_with("second: stage second panicked: message 3 is one too many"), "{said}");
    assert_eq!(got, [1, 2], "what the stage sent before it panicked went out");
    reachline_wire::service::remove_instance_leftovers(&instance).unwrap();
}
