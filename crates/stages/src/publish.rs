//! The publish stage: the gate between the pipeline and the robot's controllers, and the run's
//! scorer.
//!
//! A verdict becomes a published target only when it is reachable and younger than the latency
//! budget at the gate; everything else is counted under its failure label and never sent.
//! With `gated` among its outputs, every verdict it decided on (published or rejected, but not
//! one it refused as malformed or forged) goes out there too, after the targets, with publish's
//! hop on its trail and the gate's verdict: the recorder keeps each one's latency, so the report
//! can list the verdicts that missed the budget.
//! With a ground-truth input (a synthetic source), every placed point is scored against the
//! true surface point behind its pixel, per extrinsic version, so a calibration run shows the
//! accuracy before and after refinement.
//!
//! Config (`config/stages/publish.toml`):
//!
//! ```toml
//! score = true      # score against ground truth when the pipeline has a truth boundary
//! reach = "reach.toml"   # optional: reach's config, whose envelope bounds every target must lie in
//! ```

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use reachline_wire::service::{ALIVE, GATED, TARGETS, TRUTH, VERDICTS};
use reachline_wire::{FrameName, GroundTruth, Header, Liveness, Refusal, StageId, Target, Verdict};
use serde::Deserialize;

use crate::metric::{Counter, Group, Measure, SeriesId};

use crate::ports::{Input, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Checked, Checks, StageSpec};
use crate::{Kind, Ports, StageError, Stats};

/// The publish stage's config.
pub struct Config {
    /// Score against ground truth when it is available.
    pub score: bool,
    /// Reach's config (the workspace and the arm's mount), to re-check every target against.
    pub reach: Option<crate::reach::Config>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    score: Option<bool>,
    reach: Option<std::path::PathBuf>,
}

impl Config {
    /// Reads the config (and the reach config it names, relative to it).
    pub fn load(path: &Path) -> Result<Config, StageError> {
        let doc: Doc = reachline_config::from_toml(&reachline_config::read(path)?, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let reach = doc.reach.map(|r| crate::reach::Config::load(&dir.join(r))).transpose()?;
        Ok(Config { score: doc.score.unwrap_or(true), reach })
    }
}

/// A placed point waiting for its frame's ground truth.
struct Placed {
    detection_index: u32,
    p_WT: [f64; 3],
    extrinsic_version: u32,
}

/// How far in the future of publish's clock a capture time or a hop may lie before the verdict
/// is refused as `clock_error`. Every stage of a pipeline stamps with the host's
/// `CLOCK_MONOTONIC`, so a later stamp is a producer on another clock (or a forgery); the
/// tolerance covers nothing but the rounding of an outside producer's clock reads.
pub const CLOCK_TOLERANCE_NS: i64 = 1_000_000;

/// The publish stage.
pub struct Publish {
    latency_budget_ns: i64,
    /// The frames reach places targets in (`base_link`, `world`).
    body: FrameName,
    world: FrameName,
    /// The workspace every reachable target must lie within the envelope bounds of.
    reach: Option<crate::reach::Config>,
    placed: BTreeMap<u64, Vec<Placed>>,
    truths: BTreeMap<u64, GroundTruth>,
    /// The wake-up's targets with their verdicts, for [`Stage::postprocess`].
    done: Vec<(Target, Verdict)>,
    /// The detections with a verdict, per frame (capture time, `seq`): bit `i` for detection
    /// index `i` (the capacity is 128), the last [`WEIGHED_FRAMES`] frames. The capture time
    /// tells a copy from a camera that started over (another host's, come back), whose frame
    /// numbers repeat.
    weighed: BTreeMap<(i64, u64), u128>,
    /// What the next liveness announcement says, and when the last went out.
    alive: Liveness,
    last_alive_ns: i64,
}

/// How often publish announces that the pipeline is alive (on `alive`, when its entry lists it).
pub const ALIVE_PERIOD: Duration = Duration::from_millis(100);

/// How many frames back publish remembers the detections it weighed, to refuse a second verdict
/// of one: a few seconds at camera rates, far beyond any queue.
const WEIGHED_FRAMES: usize = 1024;

impl Publish {
    /// Announces on `alive` (when the entry lists it) how far the pipeline has got.
    fn announce(&mut self, io: &Io, now: i64) -> Result<(), StageError> {
        let Some(out) = &io.alive_out else { return Ok(()) };
        let mut alive = self.alive;
        alive.header.capture_ns = now;
        alive.header.trail.push_hop(StageId::PUBLISH, now, now)?;
        out.send(alive)?;
        self.alive.header.seq += 1;
        self.last_alive_ns = now;
        Ok(())
    }

    /// Whether the target lies within the bounds of the arm's envelope (true without a reach
    /// config): a few comparisons, so a forged verdict placed far away is never sent.
    fn within_workspace(&self, target: &Target) -> bool {
        let Some(reach) = &self.reach else { return true };
        let p_A = reach.X_AB * nalgebra::Point3::from(target.p_BT);
        // Slack for the rounding of the transform reach applied to the same point.
        reach.workspace.within_envelope_bounds(&reachline_frames::Point::new(p_A.x, p_A.y, p_A.z), 1e-9)
    }

    /// Records that detection `index` of the frame captured at `capture_ns` as `seq` has its
    /// verdict; false if it already had.
    fn first_verdict(&mut self, capture_ns: i64, seq: u64, index: u32) -> bool {
        let bit = 1u128 << (index % 128);
        let seen = self.weighed.entry((capture_ns, seq)).or_default();
        let first = *seen & bit == 0;
        *seen |= bit;
        while self.weighed.len() > WEIGHED_FRAMES {
            self.weighed.pop_first();
        }
        first
    }
}

/// Publish's ports.
pub struct Io {
    verdicts_in: Input<Target>,
    truth_in: Option<Input<GroundTruth>>,
    targets_out: Output<Target>,
    alive_out: Option<Output<Liveness>>,
    gated_out: Option<Output<Target>>,
}

impl Checks for Publish {
    /// The workspace file it re-checks targets against.
    fn check(config: &Config, _: &StageSpec) -> Result<Checked, StageError> {
        Ok(Checked { gate_workspace: config.reach.as_ref().map(|r| r.workspace_file.clone()), ..Checked::default() })
    }
}

impl Stage for Publish {
    const KIND: Kind = Kind::Publish;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, cx: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), StageError> {
        let io = Io {
            verdicts_in: ports.input(&VERDICTS)?,
            truth_in: if config.score { ports.optional_input(&TRUTH)? } else { None },
            targets_out: ports.output(&TARGETS)?,
            alive_out: ports.optional_output(&ALIVE)?,
            gated_out: ports.optional_output(&GATED)?,
        };
        let publish = Publish {
            latency_budget_ns: cx.limits.latency_budget_ns,
            reach: config.reach,
            body: FrameName::new("base_link")?,
            world: FrameName::new("world")?,
            placed: BTreeMap::new(),
            truths: BTreeMap::new(),
            done: Vec::new(),
            weighed: BTreeMap::new(),
            alive: Liveness {
                header: Header::new(0, 0, FrameName::new("world")?),
                period_ns: ALIVE_PERIOD.as_nanos() as i64,
                ..Liveness::default()
            },
            last_alive_ns: i64::MIN,
        };
        Ok((publish, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        let mut inputs: Vec<&dyn Wake> = vec![&io.verdicts_in];
        if let Some(t) = &io.truth_in {
            inputs.push(t);
        }
        inputs
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        let mut outputs: Vec<&dyn Ending> = vec![&io.targets_out];
        if let Some(out) = &io.alive_out {
            outputs.push(out);
        }
        if let Some(out) = &io.gated_out {
            outputs.push(out);
        }
        outputs
    }

    fn wake_within(&self) -> Option<Duration> {
        Some(ALIVE_PERIOD)
    }

    /// Targets go out here; their statistics wait for [`Stage::postprocess`], so no target
    /// waits for another's bookkeeping (the first sample of each of publish's series allocates
    /// its histogram).
    fn process(&mut self, io: &Io, cx: &Context<'_>, woke: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let clock = cx.clock;
        while let Some(sample) = io.verdicts_in.receive()? {
            let _span = tracing::info_span!("publish", seq = sample.payload().header.seq).entered();
            let recv = clock.now_ns();
            let target = sample.payload();
            if let Err(e) = target.validate() {
                stats.label(Group::Rejected, &format!("malformed_{}", e.label()));
                continue;
            }
            let mut verdict = target.verdict()?;
            // A capture (or a hop) later than now is a clock this host does not share, or a
            // forgery: refused, and its trail kept out of the latency histograms.
            let latest = target.header.trail.last_send_ns().unwrap_or(target.header.capture_ns);
            if target.header.capture_ns.max(latest) > recv + CLOCK_TOLERANCE_NS {
                stats.label(Group::Rejected, Refusal::ClockError.as_str());
                continue;
            }
            let mut out = *target;
            out.header.trail.push_woken_hop(StageId::PUBLISH, woke, recv, clock.now_ns())?;
            // What a controller checks of the trail, publish's own hop included.
            if out.header.trail.validate(out.header.capture_ns).is_err() {
                stats.label(Group::Rejected, Refusal::BadTrail.as_str());
                continue;
            }
            if verdict == Verdict::Reachable && (out.header.frame != self.body || out.world_frame != self.world) {
                stats.label(Group::Rejected, Refusal::WrongFrame.as_str());
                continue;
            }
            if verdict == Verdict::Reachable && !self.within_workspace(&out) {
                stats.label(Group::Rejected, Refusal::OutsideWorkspace.as_str());
                continue;
            }
            // Only a claim the gate believes can be stale: the checks above refuse a forged one
            // however old it is.
            if verdict == Verdict::Reachable && recv - target.header.capture_ns > self.latency_budget_ns {
                verdict = Verdict::Stale;
            }
            // A detection gets one verdict: a second is a copy (a rogue, a replay), refused
            // whatever it says, so it is neither a second target nor a second latency sample.
            if !self.first_verdict(out.header.capture_ns, out.header.seq, out.detection_index) {
                stats.label(Group::Rejected, Refusal::Duplicate.as_str());
                continue;
            }
            if verdict == Verdict::Reachable {
                io.targets_out.send(out)?;
            }
            self.done.push((out, verdict));
        }
        Ok(Progress::Continue)
    }

    fn postprocess(&mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        for (target, verdict) in &self.done {
            let alive = &mut self.alive;
            alive.verdicts += 1;
            alive.targets_published += u64::from(*verdict == Verdict::Reachable);
            if target.header.capture_ns >= alive.last_frame_capture_ns {
                (alive.last_frame_seq, alive.last_frame_capture_ns) = (target.header.seq, target.header.capture_ns);
            }
        }
        let now = cx.clock.now_ns();
        if now.saturating_sub(self.last_alive_ns) >= ALIVE_PERIOD.as_nanos() as i64 {
            self.announce(io, now)?;
        }
        for (mut target, verdict) in self.done.drain(..) {
            if io.truth_in.is_some()
                && !matches!(verdict, Verdict::InvalidDepth | Verdict::UnresolvedTransform | Verdict::InvalidInput)
            {
                self.placed.entry(target.header.seq).or_default().push(Placed {
                    detection_index: target.detection_index,
                    p_WT: target.p_WT,
                    extrinsic_version: target.extrinsic_version,
                });
            }
            if let Some(out) = &io.gated_out {
                // The gate's verdict, its hop on the trail: the fate and latency of each.
                target.verdict = verdict.code();
                out.send(target)?;
            }
            // The stages' work after ingest's send: what `pipeline_us` would be if every hop
            // cost nothing.
            let mut work_ns = 0;
            for (k, hop) in target.header.trail.per_hop(target.header.capture_ns).enumerate() {
                work_ns += if k > 0 { hop.work_ns } else { 0 };
                sample_hop(stats, hop);
            }
            if verdict != Verdict::Reachable {
                stats.label(Group::Rejected, verdict.as_str());
                continue;
            }
            stats.count(Counter::Published, 1);
            let send_ns = target.header.trail.last_send_ns().unwrap_or(target.header.capture_ns);
            stats.sample(Measure::E2eUs, (send_ns - target.header.capture_ns) as f64 * 1e-3);
            let first_send = target.header.trail.hops().first().map_or(target.header.capture_ns, |h| h.send_ns);
            stats.sample(Measure::PipelineUs, (send_ns - first_send) as f64 * 1e-3);
            stats.sample(Measure::PipelineWorkUs, work_ns as f64 * 1e-3);
        }
        if let Some(input) = &io.truth_in {
            while let Some(sample) = input.receive()? {
                let truth = sample.payload();
                match truth.validate() {
                    Ok(()) => {
                        self.truths.insert(truth.header.seq, *truth);
                    }
                    Err(e) => stats.label(Group::RejectedTruth, e.label()),
                }
            }
        }
        score(&mut self.placed, &mut self.truths, stats);
        Ok(())
    }

    /// The last announcement has the final counts; then the outputs end.
    fn finish(mut self, io: &Io, cx: &Context<'_>, stats: &mut Stats) -> Result<(), StageError> {
        self.announce(io, cx.clock.now_ns())?;
        score(&mut self.placed, &mut self.truths, stats);
        stats.count(Counter::UnscoredFrames, self.placed.len() as u64);
        Ok(())
    }
}

/// Scores every frame that has both its placed points and its truth; forgets old unmatched ones.
fn score(placed: &mut BTreeMap<u64, Vec<Placed>>, truths: &mut BTreeMap<u64, GroundTruth>, stats: &mut Stats) {
    let ready: Vec<u64> = placed.keys().filter(|s| truths.contains_key(s)).copied().collect();
    for seq in ready {
        // Truth stays (bounded below): a frame's verdicts may still be arriving after it.
        let (points, Some(truth)) = (placed.remove(&seq).unwrap_or_default(), truths.get(&seq)) else { continue };
        for p in points {
            let Some(t) = truth.as_slice().iter().find(|t| t.detection_index == p.detection_index) else { continue };
            if t.surface == -2 {
                continue;
            }
            let e = ((p.p_WT[0] - t.p_W[0]).powi(2) + (p.p_WT[1] - t.p_W[1]).powi(2) + (p.p_WT[2] - t.p_W[2]).powi(2))
                .sqrt();
            stats.sample(Measure::WorldErrorM, e);
            stats.sample(SeriesId::WorldErrorWithExtrinsic(p.extrinsic_version), e);
        }
    }
    // Truth for frames with no placed points, and points whose truth never came, expire.
    while truths.len() > 512 {
        truths.pop_first();
    }
    while placed.len() > 512 {
        placed.pop_first();
        stats.count(Counter::UnscoredFrames, 1);
    }
}

/// A hop's transit into its stage and its work, µs; with the stage's wake-up on the trail also
/// the transit's two parts: until the stage woke (`wake_us`) and after (`after_wake_us`).
fn sample_hop(stats: &mut Stats, hop: reachline_wire::HopLatency) {
    // Every producer the pipeline does not define counts as one outside stage.
    let stage = if hop.stage.name().is_some() { hop.stage } else { StageId::EXTERNAL };
    stats.sample(SeriesId::Transit(stage), hop.transit_ns as f64 * 1e-3);
    stats.sample(SeriesId::Work(stage), hop.work_ns as f64 * 1e-3);
    if let Some(wake) = hop.wake_ns {
        stats.sample(SeriesId::Wake(stage), wake as f64 * 1e-3);
        stats.sample(SeriesId::AfterWake(stage), (hop.transit_ns - wake) as f64 * 1e-3);
    }
}
