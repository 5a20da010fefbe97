//! Pipeline files (`pipelines/*.toml`): which stages run, the boundaries between them, each
//! stage's config file, the latency budget and the restart policy.
//!
//! ```toml
//! instance = "default"          # service prefix reachline/<instance>/...; [a-z0-9_-]{1,32}
//! latency_budget_ms = 20.0      # capture to publish; older targets are rejected as stale
//! frames = 300                  # run length when `reachline run` is given neither --frames nor --duration
//! heartbeat_timeout_ms = 3000   # a ready stage silent this long is hung: killed, then restarted per its policy (0: off)
//! external_inputs = ["detections"]   # optional: boundaries processes outside the pipeline may publish on
//!                               # (an external detector); every other boundary refuses a second publisher
//!
//! [[stage]]
//! name = "detect"               # the process's name, [a-z0-9_-]{1,32}, unique
//! kind = "detect"               # ingest, detect, backproject, refine, reach, publish or record
//! config = "../config/detectors/colour_blobs.toml"   # relative to this file
//! inputs = ["frames"]           # the boundaries it subscribes to
//! outputs = ["detections"]      # the boundaries it publishes
//! restart = "never"             # never (default), on-failure or always
//! max_restarts = 3              # with on-failure / always
//! budget_ms = 1.0               # optional: the stage's own work (receive to send) per message;
//!                               # `reachline report` counts and lists the messages over it
//! nice = 10                     # optional, 0 (default) to 19: run the process at this lower CPU
//!                               # priority (`nice -n`), so it yields the cores to the stages that
//!                               # carry a frame (the default pipeline's recorder)
//! process = "perception"        # optional: run it in one process with the other stages that name
//!                               # it, on one thread, each message handed on with no wake-up
//!                               # (docs/composition.md); not a source, and the stages must agree
//!                               # on restart, max_restarts, nice and idle
//! host = "camera"               # optional: the [[host]] that runs it (docs/two_hosts.md), on
//!                               # every stage once the file names one
//! idle = true                   # optional, default false: run it under SCHED_IDLE (`chrt --idle 0`):
//!                               # it gets a core only when no other process wants one, so it never
//!                               # delays a frame, but it falls behind, and a recorder loses frames,
//!                               # whenever other work loads the machine (not together with `nice`,
//!                               # which it ignores)
//! ```
//!
//! [`Pipeline::load`] refuses unknown keys and stage kinds, a stage whose inputs or outputs are
//! not its kind's ports, an input nobody produces (unless listed in `external_inputs`), two
//! producers of one boundary, a duplicate name and a missing config file; each error names the
//! file, the entry and the key. Each stage's own config is checked by
//! `reachline_stages::check_stage`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use reachline_config::ConfigError;
use reachline_wire::service::{self, Boundary, BoundaryId};
use serde::Deserialize;

mod hosts;
pub mod kinds;
mod process;

pub use hosts::HostSpec;
pub use process::Process;

/// A stage kind: which program a stage process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// Camera frames, robot state and (synthetic) ground truth and observations.
    Ingest,
    /// Detections from RGB frames.
    Detect,
    /// Detection pixels and depth to points in the body frame.
    Backproject,
    /// A calibration target's points found in RGB frames (AprilTag).
    Target,
    /// The camera extrinsic: the configured one, then hand-eye refinements.
    Refine,
    /// Reachability verdicts against the workspace.
    Reach,
    /// The gate that publishes targets to controllers, and the run's scorer.
    Publish,
    /// The MCAP recorder of the boundaries it subscribes to.
    Record,
    /// The ROS 2 bridge: targets, verdicts, the body's pose and the extrinsic to DDS.
    Bridge,
}

impl Kind {
    /// Every kind, in the order the data flows.
    pub const ALL: [Kind; 9] = [
        Kind::Ingest,
        Kind::Detect,
        Kind::Backproject,
        Kind::Target,
        Kind::Refine,
        Kind::Reach,
        Kind::Publish,
        Kind::Record,
        Kind::Bridge,
    ];

    /// The kind's name in pipeline files.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Ingest => "ingest",
            Kind::Detect => "detect",
            Kind::Backproject => "backproject",
            Kind::Target => "target",
            Kind::Refine => "refine",
            Kind::Reach => "reach",
            Kind::Publish => "publish",
            Kind::Record => "record",
            Kind::Bridge => "bridge",
        }
    }

    /// Parses a kind name.
    pub fn parse(s: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// True for a source (ingest): it paces itself rather than being woken by inputs, starts
    /// last, is never restarted (its clock and frame numbers would start over) and runs alone.
    pub fn is_source(self) -> bool {
        self == Kind::Ingest
    }

    /// The ports the kind declares ([`kinds`]); the stage's `run` opens those its entry lists.
    pub fn ports(self) -> &'static StagePorts {
        match self {
            Kind::Ingest => &kinds::INGEST,
            Kind::Detect => &kinds::DETECT,
            Kind::Backproject => &kinds::BACKPROJECT,
            Kind::Target => &kinds::TARGET,
            Kind::Refine => &kinds::REFINE,
            Kind::Reach => &kinds::REACH,
            Kind::Publish => &kinds::PUBLISH,
            Kind::Record => &kinds::RECORD,
            Kind::Bridge => &kinds::BRIDGE,
        }
    }
}

/// One port a stage kind declares: a boundary, and whether every stage of the kind must have it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PortDecl {
    /// The boundary.
    pub boundary: BoundaryId,
    /// Whether the pipeline file must give it to every stage of the kind.
    pub required: bool,
}

/// A port every stage of the kind has.
pub const fn needs<P: ?Sized, H>(boundary: Boundary<P, H>) -> PortDecl {
    PortDecl { boundary: boundary.id(), required: true }
}

/// A port a stage of the kind may be given.
pub const fn may<P: ?Sized, H>(boundary: Boundary<P, H>) -> PortDecl {
    PortDecl { boundary: boundary.id(), required: false }
}

/// The ports a stage kind declares. The pipeline file gives each stage a subset, which must hold
/// every required one; the stage opens only what its entry lists (`reachline_stages::Ports::input`
/// refuses anything else), so the declaration, the file and the running process cannot disagree.
#[derive(Debug, Clone, Copy)]
pub struct StagePorts {
    /// What it may subscribe to.
    pub inputs: &'static [PortDecl],
    /// What it may publish.
    pub outputs: &'static [PortDecl],
    /// It may subscribe to any boundary (the recorder).
    pub any_input: bool,
}

impl StagePorts {
    fn allows(&self, output: bool, b: BoundaryId) -> bool {
        let list = if output { self.outputs } else { self.inputs };
        list.iter().any(|p| p.boundary == b) || (!output && self.any_input)
    }

    fn allowed(&self, output: bool) -> Vec<&'static str> {
        if !output && self.any_input {
            return BoundaryId::ALL.iter().map(|b| b.name()).collect();
        }
        let list = if output { self.outputs } else { self.inputs };
        list.iter().map(|p| p.boundary.name()).collect()
    }
}

/// When the launcher restarts a stage that exited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restart {
    /// Never: the run fails when the stage fails.
    Never,
    /// When it exits with an error or a signal.
    OnFailure,
    /// Whenever it exits before the run ends.
    Always,
}

/// One stage of a pipeline.
#[derive(Debug, Clone)]
pub struct StageSpec {
    /// The process's name, unique in the pipeline.
    pub name: String,
    /// What it runs.
    pub kind: Kind,
    /// Its config file, resolved against the pipeline file's directory.
    pub config: PathBuf,
    /// The boundaries it subscribes to.
    pub inputs: Vec<BoundaryId>,
    /// The boundaries it publishes.
    pub outputs: Vec<BoundaryId>,
    /// The restart policy.
    pub restart: Restart,
    /// The most restarts allowed.
    pub max_restarts: u32,
    /// The stage's work budget per message (receive to send), ns, when the file sets one.
    pub budget_ns: Option<i64>,
    /// How much lower than the launcher's the process's CPU priority is (`nice -n`, 0 to 19).
    pub nice: u8,
    /// Whether the process runs under the SCHED_IDLE policy (`chrt --idle 0`), below any nice level.
    pub idle: bool,
    /// The process the file composes it into with other stages (`None`: a process of its own).
    pub process: Option<String>,
    /// The host that runs it (`None`: the file names no hosts; every stage runs on this one).
    pub host: Option<String>,
}

impl StageSpec {
    /// True when the stage subscribes to `boundary`.
    pub fn has_input(&self, boundary: impl Into<BoundaryId>) -> bool {
        self.inputs.contains(&boundary.into())
    }

    /// True when the stage publishes `boundary`.
    pub fn has_output(&self, boundary: impl Into<BoundaryId>) -> bool {
        self.outputs.contains(&boundary.into())
    }
}

/// A validated pipeline file.
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// The file it was read from.
    pub path: PathBuf,
    /// The instance name (service and file prefix).
    pub instance: String,
    /// Capture-to-publish budget, ns.
    pub latency_budget_ns: i64,
    /// The default run length in frames.
    pub frames: Option<u64>,
    /// Boundaries processes outside the pipeline may publish on (an external detector, beside
    /// or instead of a stage); every other boundary allows one publisher, the stage that
    /// produces it (the launcher creates each service so).
    pub external_inputs: Vec<BoundaryId>,
    /// The stages, in file order.
    pub stages: Vec<StageSpec>,
    /// The processes the stages run in, in the order of their first stage in the file: each
    /// stage alone, but for those the file composes (`process = "perception"`).
    pub processes: Vec<Process>,
    /// A ready stage that prints no heartbeat for this long is treated as crashed (killed, then
    /// its restart policy applies); `None`: not watched.
    pub heartbeat_timeout_ns: Option<i64>,
    /// The computers the stages run on (`[[host]]`, [`Pipeline::crossing`]); empty: one.
    pub hosts: Vec<HostSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    instance: String,
    latency_budget_ms: f64,
    frames: Option<u64>,
    #[serde(default)]
    external_inputs: Vec<String>,
    #[serde(default)]
    stage: Vec<StageDoc>,
    heartbeat_timeout_ms: Option<f64>,
    #[serde(default)]
    host: Vec<hosts::HostDoc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageDoc {
    name: String,
    kind: String,
    config: PathBuf,
    #[serde(default)]
    inputs: Vec<String>,
    #[serde(default)]
    outputs: Vec<String>,
    restart: Option<String>,
    max_restarts: Option<u32>,
    budget_ms: Option<f64>,
    nice: Option<i64>,
    idle: Option<bool>,
    process: Option<String>,
    host: Option<String>,
}

impl Pipeline {
    /// Reads and checks a pipeline file (not the stages' own config files: see
    /// `reachline_stages::check_stage`).
    pub fn load(path: &Path) -> Result<Pipeline, ConfigError> {
        Pipeline::parse(&reachline_config::read(path)?, path)
    }

    /// Checks the text of a pipeline file read from `path` (its stages' config files are
    /// named relative to `path`'s folder, and must exist).
    pub fn parse(text: &str, path: &Path) -> Result<Pipeline, ConfigError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |entry: String, key: &'static str, message: String| ConfigError::value(path, entry, key, message);
        if service::validate_name("instance", &doc.instance).is_err() {
            return Err(bad(
                "pipeline".into(),
                "instance",
                format!("{:?}: expected 1 to 32 of [a-z0-9_-]", doc.instance),
            ));
        }
        if !(doc.latency_budget_ms.is_finite() && doc.latency_budget_ms > 0.0) {
            return Err(bad(
                "pipeline".into(),
                "latency_budget_ms",
                format!("{}: expected a finite number of milliseconds > 0", doc.latency_budget_ms),
            ));
        }
        if doc.frames == Some(0) {
            return Err(bad("pipeline".into(), "frames", "0: expected at least 1 frame".into()));
        }
        if doc.stage.is_empty() {
            return Err(bad("pipeline".into(), "stage", "no [[stage]] entries".into()));
        }
        let mut stages = Vec::new();
        let mut names = BTreeSet::new();
        let mut producers: BTreeMap<BoundaryId, String> = BTreeMap::new();
        let mut external_inputs = Vec::new();
        for name in &doc.external_inputs {
            let b = BoundaryId::parse(name).ok_or_else(|| {
                let all: Vec<_> = BoundaryId::ALL.iter().map(|b| b.name()).collect();
                bad(
                    "pipeline".into(),
                    "external_inputs",
                    format!("unknown boundary {name:?} (accepted: {})", all.join(", ")),
                )
            })?;
            external_inputs.push(b);
        }
        for (i, s) in doc.stage.into_iter().enumerate() {
            let entry = format!("stage[{i}] {:?}", s.name);
            if service::validate_name("stage", &s.name).is_err() {
                return Err(bad(entry, "name", format!("{:?}: expected 1 to 32 of [a-z0-9_-]", s.name)));
            }
            if !names.insert(s.name.clone()) {
                return Err(bad(entry, "name", format!("{:?} is used by an earlier stage", s.name)));
            }
            let kind = Kind::parse(&s.kind).ok_or_else(|| {
                bad(
                    entry.clone(),
                    "kind",
                    format!("unknown stage kind {:?} (accepted: {})", s.kind, Kind::ALL.map(Kind::as_str).join(", ")),
                )
            })?;
            let declared = kind.ports();
            let mut lists = [Vec::new(), Vec::new()];
            for (output, key, listed) in [(false, "inputs", &s.inputs), (true, "outputs", &s.outputs)] {
                for name in listed {
                    let accepted = || declared.allowed(output).join(", ");
                    let b = BoundaryId::parse(name).filter(|&b| declared.allows(output, b)).ok_or_else(|| {
                        bad(
                            entry.clone(),
                            key,
                            format!("{name:?} is not a port of a {} stage (accepted: {})", kind.as_str(), accepted()),
                        )
                    })?;
                    lists[usize::from(output)].push(b);
                }
                let list = if output { declared.outputs } else { declared.inputs };
                for r in list.iter().filter(|p| p.required) {
                    if !lists[usize::from(output)].contains(&r.boundary) {
                        return Err(bad(
                            entry.clone(),
                            key,
                            format!("a {} stage needs {:?}", kind.as_str(), r.boundary.name()),
                        ));
                    }
                }
            }
            let [inputs, outputs] = lists;
            for &b in &outputs {
                if let Some(other) = producers.insert(b, s.name.clone()) {
                    return Err(bad(
                        entry,
                        "outputs",
                        format!("{:?} is already published by stage {other:?}", b.name()),
                    ));
                }
            }
            let config = dir.join(&s.config);
            if !config.is_file() {
                return Err(bad(entry, "config", format!("{} does not exist", config.display())));
            }
            let restart = match s.restart.as_deref() {
                None | Some("never") => Restart::Never,
                Some("on-failure") => Restart::OnFailure,
                Some("always") => Restart::Always,
                Some(other) => {
                    return Err(bad(entry, "restart", format!("{other:?} (accepted: never, on-failure, always)")));
                }
            };
            let budget_ns = match s.budget_ms {
                Some(ms) if ms.is_finite() && ms > 0.0 && ms < 60_000.0 => Some((ms * 1e6).round() as i64),
                Some(ms) => {
                    return Err(bad(entry, "budget_ms", format!("{ms}: expected milliseconds, > 0 and < 60000")));
                }
                None => None,
            };
            let nice = match s.nice {
                None => 0,
                Some(n @ 0..=19) => n as u8,
                Some(n) => {
                    return Err(bad(entry, "nice", format!("{n}: expected 0 to 19 (a stage may only be lowered)")));
                }
            };
            let idle = s.idle.unwrap_or(false);
            if idle && nice > 0 {
                return Err(bad(
                    entry,
                    "idle",
                    format!("given with nice = {nice}: SCHED_IDLE ignores nice levels; give one of the two"),
                ));
            }
            stages.push(StageSpec {
                name: s.name,
                kind,
                config,
                inputs,
                outputs,
                restart,
                max_restarts: s.max_restarts.unwrap_or(3),
                budget_ns,
                nice,
                idle,
                process: s.process,
                host: s.host,
            });
        }
        for (i, s) in stages.iter().enumerate() {
            for b in &s.inputs {
                if !producers.contains_key(b) && !external_inputs.contains(b) {
                    return Err(bad(
                        format!("stage[{i}] {:?}", s.name),
                        "inputs",
                        format!(
                            "nothing publishes {:?}: add the stage that does, or list it in external_inputs",
                            b.name()
                        ),
                    ));
                }
            }
        }
        if !stages.iter().any(|s| s.kind == Kind::Ingest) {
            return Err(bad("pipeline".into(), "stage", "no ingest stage: nothing would produce frames".into()));
        }
        let heartbeat_timeout_ns = match doc.heartbeat_timeout_ms.unwrap_or(3000.0) {
            0.0 => None,
            ms if ms.is_finite() && (500.0..=600_000.0).contains(&ms) => Some((ms * 1e6).round() as i64),
            ms => {
                let m = format!("{ms}: expected 500 to 600000 ms, or 0 to not watch the stages");
                return Err(bad("pipeline".into(), "heartbeat_timeout_ms", m));
            }
        };
        let hosts = hosts::parse(doc.host).map_err(|(entry, key, message)| bad(entry, key, message))?;
        hosts::check_stages(&hosts, &stages)
            .map_err(|(i, message)| bad(format!("stage[{i}] {:?}", stages[i].name), "host", message))?;
        let processes = process::group(&stages)
            .map_err(|(i, key, message)| bad(format!("stage[{i}] {:?}", stages[i].name), key, message))?;
        Ok(Pipeline {
            processes,
            heartbeat_timeout_ns,
            hosts,
            path: path.to_owned(),
            instance: doc.instance,
            latency_budget_ns: (doc.latency_budget_ms * 1e6).round() as i64,
            frames: doc.frames,
            external_inputs,
            stages,
        })
    }

    /// The stage named `name`.
    pub fn stage(&self, name: &str) -> Option<&StageSpec> {
        self.stages.iter().find(|s| s.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> (String, PathBuf) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/default.toml");
        (std::fs::read_to_string(&path).unwrap(), path)
    }

    /// The shipped recorder runs at nice 10 and nothing else is lowered; `idle` puts a stage under
    /// SCHED_IDLE. A priority above the launcher's, beyond 19, or `idle` together with `nice` is
    /// refused with the stage and the key named.
    #[test]
    fn nice_and_idle_lower_a_stage_and_nothing_else() {
        let (text, path) = shipped();
        let p = Pipeline::parse(&text, &path).unwrap();
        assert_eq!(p.stage("record").map(|s| (s.idle, s.nice)), Some((false, 10)));
        assert!(p.stages.iter().filter(|s| s.name != "record").all(|s| !s.idle && s.nice == 0));
        let idle = text.replace("nice = 10", "idle = true");
        assert_eq!(Pipeline::parse(&idle, &path).unwrap().stage("record").map(|s| (s.idle, s.nice)), Some((true, 0)));
        for bad in ["nice = -5", "nice = 20"] {
            let e = Pipeline::parse(&text.replace("nice = 10", bad), &path).unwrap_err().to_string();
            assert!(e.contains("stage[6] \"record\"") && e.contains("key `nice`") && e.contains("0 to 19"), "{e}");
        }
        let both = text.replace("nice = 10", "idle = true\nnice = 5");
        let e = Pipeline::parse(&both, &path).unwrap_err().to_string();
        assert!(e.contains("stage[6] \"record\"") && e.contains("key `idle`") && e.contains("nice = 5"), "{e}");
    }

    /// `process = "perception"` composes detect, backproject, reach and publish into one
    /// process in data-flow order, whatever their order in the file; every other stage stays
    /// alone. A source, a name a stage has, disagreeing policies and a bad name are refused with
    /// the stage and the key named.
    #[test]
    fn stages_that_name_one_process_run_in_it_in_data_flow_order() {
        let (text, path) = shipped();
        let p = Pipeline::parse(&text, &path).unwrap();
        assert_eq!(p.processes.len(), p.stages.len());
        assert!(p.processes.iter().all(|q| !q.composed && q.stages.len() == 1));
        let composed = |text: &str, stages: &[&str]| {
            let mut out = text.to_string();
            for s in stages {
                let at = format!("name = \"{s}\"\n");
                out = out.replacen(&at, &format!("{at}process = \"perception\"\n"), 1);
            }
            out
        };
        // publish first in the file: still after reach, which it reads from.
        let text = text.replacen("[[stage]]\nname = \"publish\"", "[[stage]]\nname = \"publish_\"", 1);
        let moved = {
            let start = text.find("[[stage]]\nname = \"publish_\"").unwrap();
            let end = start + text[start + 1..].find("[[stage]]").unwrap() + 1;
            let block = text[start..end].replace("publish_", "publish");
            let at = text.find("[[stage]]\nname = \"detect\"").unwrap();
            format!("{}{block}{}{}", &text[..at], &text[at..start], &text[end..])
        };
        let p = Pipeline::parse(&composed(&moved, &["detect", "backproject", "reach", "publish"]), &path).unwrap();
        let q = p.processes.iter().find(|q| q.name == "perception").expect("the composed process");
        let order: Vec<&str> = q.stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(order, ["detect", "backproject", "reach", "publish"]);
        assert!(q.composed);
        assert_eq!(q.handed(&q.stages[1]), [BoundaryId::Detections], "depth, state and extrinsic come from outside");
        assert_eq!(p.processes.len(), p.stages.len() - 3);

        let refused = |text: String, stage: &str, key: &str, says: &str| {
            let e = Pipeline::parse(&text, &path).unwrap_err().to_string();
            assert!(e.contains(stage) && e.contains(&format!("key `{key}`")) && e.contains(says), "{e}");
        };
        let base = shipped().0;
        refused(composed(&base, &["ingest", "detect"]), "\"ingest\"", "process", "source");
        refused(
            composed(&base, &["detect"]).replace("\"perception\"", "\"reach\""),
            "\"detect\"",
            "process",
            "a stage's name",
        );
        refused(
            composed(&base, &["detect"]).replace("\"perception\"", "\"Perception!\""),
            "\"detect\"",
            "process",
            "[a-z0-9_-]",
        );
        refused(composed(&base, &["reach", "record"]), "\"record\"", "nice", "differs from stage \"reach\"");
    }
}
