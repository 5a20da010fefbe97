//! The one place a stage [`Kind`] becomes the type that implements it.

use reachline_pipeline::Process;
use reachline_runtime::compose::{self, Composed, Fault};
use reachline_runtime::stage::{self, Stage};

use crate::validate::Checked;
use crate::{Clock, Kind, RunLimits, StageError, StageSpec, Stats};

/// What `reachline validate` checks of a stage beyond loading its config.
pub trait Checks: Stage<Error = StageError> + 'static {
    /// What the config says about image sizes, and whether the source can serve the ports
    /// `spec` gives it.
    fn check(_config: &Self::Config, _spec: &StageSpec) -> Result<Checked, StageError> {
        Ok(Checked::default())
    }
}

/// Work to do with a stage kind's type, whichever kind it is ([`dispatch`]).
pub trait WithKind {
    /// What the work returns.
    type Out;
    /// Does the work with `S`.
    fn with<S: Checks>(self) -> Self::Out;
}

/// Does `work` with the type of the stage kind `kind`.
pub fn dispatch<W: WithKind>(kind: Kind, work: W) -> W::Out {
    match kind {
        Kind::Ingest => work.with::<crate::ingest::Ingest>(),
        Kind::Detect => work.with::<crate::detect::Detect>(),
        Kind::Backproject => work.with::<crate::backproject::Backproject>(),
        Kind::Target => work.with::<crate::target::Target>(),
        Kind::Refine => work.with::<crate::refine::Refine>(),
        Kind::Reach => work.with::<crate::reach::Reach>(),
        Kind::Publish => work.with::<crate::publish::Publish>(),
        Kind::Record => work.with::<crate::record::Record>(),
        Kind::Bridge => work.with::<crate::bridge::Bridge>(),
    }
}

/// Runs the stage `spec` of a pipeline until its inputs end, it is done or a signal arrives;
/// `ready` is called once every port is open.
pub fn run_stage(
    spec: &StageSpec,
    instance: &str,
    limits: &RunLimits,
    clock: &dyn Clock,
    ready: &mut dyn FnMut(),
) -> Result<Stats, StageError> {
    struct Run<'a> {
        spec: &'a StageSpec,
        instance: &'a str,
        limits: &'a RunLimits,
        clock: &'a dyn Clock,
        ready: &'a mut dyn FnMut(),
    }
    impl WithKind for Run<'_> {
        type Out = Result<Stats, StageError>;
        fn with<S: Checks>(self) -> Self::Out {
            stage::run::<S>(self.spec, self.instance, self.limits, self.clock, self.ready)
        }
    }
    dispatch(spec.kind, Run { spec, instance, limits, clock, ready })
}

/// Runs the stages of `process`, composed on this thread ([`compose::run`]), until every one has
/// ended or a signal arrives; `limits` is each stage's, in the process's order, and `ready` is
/// called once every stage has opened its ports (in data-flow order). Each stage's report, in
/// the same order; a failure names the stage.
pub fn run_process(
    process: &Process,
    instance: &str,
    limits: Vec<RunLimits>,
    clock: &dyn Clock,
    ready: &mut dyn FnMut(),
) -> Result<Vec<Stats>, Box<Fault<StageError>>> {
    struct Open<'a> {
        spec: &'a StageSpec,
        handed: Vec<reachline_wire::BoundaryId>,
        instance: &'a str,
        limits: RunLimits,
        clock: &'a dyn Clock,
    }
    impl<'a> WithKind for Open<'a> {
        type Out = Result<Box<dyn Composed<StageError> + 'a>, StageError>;
        fn with<S: Checks>(self) -> Self::Out {
            Ok(Box::new(compose::open::<S>(self.spec, &self.handed, self.instance, self.limits, self.clock)?))
        }
    }
    assert_eq!(limits.len(), process.stages.len(), "one RunLimits per stage of the process");
    let mut opened = Vec::new();
    for (spec, limits) in process.stages.iter().zip(limits) {
        let open = Open { spec, handed: process.handed(spec), instance, limits, clock };
        opened.push(
            dispatch(spec.kind, open).map_err(|error| Box::new(Fault { stage: Some(spec.name.clone()), error }))?,
        );
    }
    ready();
    let stages: Vec<&dyn Composed<StageError>> = opened.iter().map(|s| &**s).collect();
    compose::run(clock, &stages).map_err(Box::new)
}
