//! Processes: the stages a pipeline file composes into one (`process = "perception"` on each),
//! or a stage alone. A composed process runs its stages on one thread in data-flow order, so a
//! message between two of them is handed on without waking another process.

use std::collections::BTreeSet;

use reachline_wire::BoundaryId;

use crate::StageSpec;

/// One process of a pipeline: a stage alone, or the stages composed under one name.
#[derive(Debug, Clone)]
pub struct Process {
    /// The process's name: its stage's, or the `process` its stages name.
    pub name: String,
    /// Its stages, in data-flow order (each after every stage of the process it reads from).
    pub stages: Vec<StageSpec>,
    /// Whether the file composed it (`process = ...`), even of one stage.
    pub composed: bool,
}

impl Process {
    /// The boundaries `stage` reads that a stage of this process publishes: handed on in the
    /// process, with no wake-up (they are still published, for the recorder and the outside).
    pub fn handed(&self, stage: &StageSpec) -> Vec<BoundaryId> {
        stage.inputs.iter().copied().filter(|b| self.stages.iter().any(|s| s.outputs.contains(b))).collect()
    }

    /// The stage the process's restart policy, priority and incarnations are read from (all of
    /// its stages agree on them: [`group`] checks).
    pub fn lead(&self) -> &StageSpec {
        &self.stages[0]
    }
}

/// Why a process could not be formed: the stage's entry, the key, and what was wrong.
pub(crate) type Refusal = (usize, &'static str, String);

/// Groups `stages` into processes, in the order of their first stage in the file.
pub(crate) fn group(stages: &[StageSpec]) -> Result<Vec<Process>, Refusal> {
    let names: BTreeSet<&str> = stages.iter().map(|s| s.name.as_str()).collect();
    let mut processes: Vec<(Process, Vec<usize>)> = Vec::new();
    for (i, s) in stages.iter().enumerate() {
        let Some(p) = &s.process else {
            processes.push((Process { name: s.name.clone(), stages: vec![s.clone()], composed: false }, vec![i]));
            continue;
        };
        if reachline_wire::service::validate_name("process", p).is_err() {
            return Err((i, "process", format!("{p:?}: expected 1 to 32 of [a-z0-9_-]")));
        }
        if names.contains(p.as_str()) {
            return Err((i, "process", format!("{p:?} is a stage's name: name the process apart from its stages")));
        }
        if s.kind.is_source() {
            return Err((
                i,
                "process",
                format!("a {} stage is a source, which paces itself: it runs in a process of its own", s.kind.as_str()),
            ));
        }
        match processes.iter_mut().find(|(q, _)| q.composed && q.name == *p) {
            Some((q, at)) => {
                let lead = &q.stages[0];
                let differs = [
                    ("restart", lead.restart != s.restart),
                    ("max_restarts", lead.max_restarts != s.max_restarts),
                    ("nice", lead.nice != s.nice),
                    ("idle", lead.idle != s.idle),
                    ("host", lead.host != s.host),
                ];
                if let Some((key, _)) = differs.iter().find(|(_, d)| *d) {
                    return Err((
                        i,
                        key,
                        format!(
                            "differs from stage {:?}'s in process {p:?}: its stages share one process, and one `{key}`",
                            lead.name
                        ),
                    ));
                }
                q.stages.push(s.clone());
                at.push(i);
            }
            None => {
                processes.push((Process { name: p.clone(), stages: vec![s.clone()], composed: true }, vec![i]));
            }
        }
    }
    processes.into_iter().map(|(p, at)| in_flow_order(p, &at)).collect()
}

/// `p`'s stages reordered so each comes after every stage of `p` it reads from (file order
/// among the rest); a cycle is refused.
fn in_flow_order(mut p: Process, at: &[usize]) -> Result<Process, Refusal> {
    let reads_from = |a: &StageSpec, b: &StageSpec| a.inputs.iter().any(|x| b.outputs.contains(x));
    let mut left: Vec<(usize, StageSpec)> = at.iter().copied().zip(p.stages.drain(..)).collect();
    while !left.is_empty() {
        let first =
            (0..left.len()).find(|&k| !left.iter().enumerate().any(|(j, (_, o))| j != k && reads_from(&left[k].1, o)));
        let Some(k) = first else {
            let names: Vec<&str> = left.iter().map(|(_, s)| s.name.as_str()).collect();
            return Err((
                left[0].0,
                "process",
                format!("stages {} of process {:?} read from each other in a cycle", names.join(", "), p.name),
            ));
        };
        p.stages.push(left.remove(k).1);
    }
    Ok(p)
}
