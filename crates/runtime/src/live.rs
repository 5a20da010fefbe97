//! Traffic counts that outlive a stage process.
//!
//! A stage's report is written when it stops, so a stage killed mid-run (SIGKILL, the OOM
//! killer, a hung stage the launcher kills) takes its counts with it. Its ports' traffic (what
//! it sent, received and skipped per boundary) is what the summary needs to account for every
//! message, so it also lives in shared memory the stage does not own: before starting each
//! incarnation of a stage, the launcher creates an iceoryx2 blackboard
//! `reachline/<instance>/live/<stage>/<incarnation>` with one `u64` entry per boundary of the
//! stage and per [`Flow`]; the stage's ports write their counts into it as they go (a store to
//! shared memory per message, no system call), and the launcher reads it after the process has
//! ended, however it ended. The summary adds up every incarnation.

use std::collections::BTreeMap;

use iceoryx2::node::Node;
use iceoryx2::port::reader::Reader;
use iceoryx2::port::writer::{EntryHandleMut, Writer};
use iceoryx2::prelude::ipc;
use iceoryx2::service::builder::blackboard::BlackboardOpenError;
use iceoryx2::service::port_factory::blackboard::PortFactory;
use iceoryx2::service::service_name::ServiceName;
use reachline_wire::{BoundaryId, TransportError};

use reachline_pipeline::StageSpec;

/// One direction of a port's traffic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Flow {
    /// Published by the stage.
    Sent,
    /// Taken from the stage's queue.
    Received,
    /// Received, then skipped for a newer sample.
    Superseded,
}

impl Flow {
    /// Every flow.
    pub const ALL: [Flow; 3] = [Flow::Sent, Flow::Received, Flow::Superseded];

    /// Its name in reports.
    pub const fn name(self) -> &'static str {
        match self {
            Flow::Sent => "sent",
            Flow::Received => "received",
            Flow::Superseded => "superseded",
        }
    }
}

/// One stage incarnation's counts, per boundary and flow.
pub type Counts = BTreeMap<(BoundaryId, Flow), u64>;

fn key(boundary: BoundaryId, flow: Flow) -> u32 {
    boundary as u32 * 4 + flow as u32
}

fn name(instance: &str, stage: &str, incarnation: u32) -> Result<ServiceName, TransportError> {
    let name = format!("reachline/{instance}/live/{stage}/{incarnation}");
    let op = || format!("name service {name}");
    reachline_wire::service::validate_name("instance", instance).map_err(|e| TransportError::new(op(), e))?;
    reachline_wire::service::validate_name("stage", stage).map_err(|e| TransportError::new(op(), e))?;
    ServiceName::new(&name).map_err(|e| TransportError::new(op(), e))
}

fn entries(spec: &StageSpec) -> Vec<(BoundaryId, Flow)> {
    let mut out: Vec<_> = spec
        .inputs
        .iter()
        .flat_map(|&b| [(b, Flow::Received), (b, Flow::Superseded)])
        .chain(spec.outputs.iter().map(|&b| (b, Flow::Sent)))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// The launcher's side: the blackboard of one incarnation, created before the process starts.
pub struct Board {
    _service: PortFactory<ipc::Service, u32>,
    reader: Reader<ipc::Service, u32>,
    entries: Vec<(BoundaryId, Flow)>,
}

impl Board {
    /// Creates the blackboard for incarnation `incarnation` of `spec`, every count at 0.
    pub fn create(
        node: &Node<ipc::Service>,
        instance: &str,
        spec: &StageSpec,
        incarnation: u32,
    ) -> Result<Board, TransportError> {
        let name = name(instance, &spec.name, incarnation)?;
        let entries = entries(spec);
        let mut creator = node.service_builder(&name).blackboard_creator::<u32>();
        for &(b, f) in &entries {
            creator = creator.add::<u64>(key(b, f), 0);
        }
        let service = creator.create().map_err(|e| TransportError::new(format!("create blackboard {name}"), e))?;
        let reader =
            service.reader_builder().create().map_err(|e| TransportError::new(format!("read blackboard {name}"), e))?;
        Ok(Board { _service: service, reader, entries })
    }

    /// The counts as the stage left them.
    pub fn read(&self) -> Result<Counts, TransportError> {
        let mut out = Counts::new();
        for &(b, f) in &self.entries {
            let entry = self
                .reader
                .entry::<u64>(&key(b, f))
                .map_err(|e| TransportError::new(format!("read the {} count of {b}", f.name()), e))?;
            out.insert((b, f), *entry.get());
        }
        Ok(out)
    }
}

/// The stage's side: the writer of its incarnation's blackboard.
pub struct LiveWriter {
    writer: Writer<ipc::Service, u32>,
}

/// One count in shared memory.
pub type Entry = EntryHandleMut<ipc::Service, u32, u64>;

impl LiveWriter {
    /// Opens the blackboard the launcher created for this incarnation; `None` when there is none
    /// (a stage started by hand, outside `reachline run`), in which case only the report counts.
    pub fn open(
        node: &Node<ipc::Service>,
        instance: &str,
        stage: &str,
        incarnation: u32,
    ) -> Result<Option<LiveWriter>, TransportError> {
        let name = name(instance, stage, incarnation)?;
        let service = match node.service_builder(&name).blackboard_opener::<u32>().open() {
            Ok(s) => s,
            Err(BlackboardOpenError::DoesNotExist) => return Ok(None),
            Err(e) => return Err(TransportError::new(format!("open blackboard {name}"), e)),
        };
        let writer = service
            .writer_builder()
            .create()
            .map_err(|e| TransportError::new(format!("write blackboard {name}"), e))?;
        Ok(Some(LiveWriter { writer }))
    }

    /// The entry of `boundary`'s `flow`; `None` when the launcher made none for it (the port is
    /// not in the stage's pipeline entry).
    pub fn entry(&self, boundary: BoundaryId, flow: Flow) -> Option<Entry> {
        self.writer.entry::<u64>(&key(boundary, flow)).ok()
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use reachline_pipeline::Restart;

    /// Over real shared memory: counts written by a writer are read by the launcher's board
    /// after the writer is gone, and a board exists per incarnation.
    #[test]
    fn counts_outlive_their_writer() {
        let instance = format!("t-live-{}", std::process::id());
        let spec = StageSpec {
            name: "reach".into(),
            kind: reachline_pipeline::Kind::Reach,
            config: PathBuf::new(),
            inputs: vec![BoundaryId::Points],
            outputs: vec![BoundaryId::Verdicts],
            restart: Restart::Never,
            max_restarts: 0,
            budget_ns: None,
            nice: 0,
            idle: false,
            process: None,
            host: None,
        };
        let launcher = reachline_wire::create_node(&instance, "launcher").unwrap();
        let board = Board::create(&launcher, &instance, &spec, 1).unwrap();
        {
            let node = reachline_wire::create_node(&instance, "reach").unwrap();
            assert!(LiveWriter::open(&node, &instance, "reach", 0).unwrap().is_none(), "no board for incarnation 0");
            let writer = LiveWriter::open(&node, &instance, "reach", 1).unwrap().expect("the launcher's board");
            writer.entry(BoundaryId::Points, Flow::Received).unwrap().update_with_copy(7);
            writer.entry(BoundaryId::Verdicts, Flow::Sent).unwrap().update_with_copy(5);
            assert!(writer.entry(BoundaryId::Frames, Flow::Received).is_none());
        }
        let counts = board.read().unwrap();
        assert_eq!(counts[&(BoundaryId::Points, Flow::Received)], 7);
        assert_eq!(counts[&(BoundaryId::Points, Flow::Superseded)], 0);
        assert_eq!(counts[&(BoundaryId::Verdicts, Flow::Sent)], 5);
        assert_eq!(counts.len(), 3);
        drop((board, launcher));
        reachline_wire::service::remove_instance_leftovers(&instance).unwrap();
    }
}
