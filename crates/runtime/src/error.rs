//! What a stage's ports and its wait loop can fail with.

use reachline_wire::{BoundaryId, TransportError};
use thiserror::Error;

/// Why a port could not be opened or used, or the wait loop could not wait.
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// An iceoryx2 call failed; iceoryx2's error is the source.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A stage opened a port its pipeline entry does not list.
    #[error("the stage opened {} {boundary}, which its pipeline entry does not list", direction(.output))]
    NotListed {
        /// The boundary.
        boundary: BoundaryId,
        /// An output (else an input).
        output: bool,
    },
    /// A stage of a composed process panicked ([`crate::compose`]); the process ends with it.
    #[error("stage {stage} panicked: {message}")]
    Panicked {
        /// The stage.
        stage: String,
        /// The panic's message.
        message: String,
    },
    /// A process joining from outside found no running pipeline.
    #[error(
        "no pipeline {instance:?} after {timeout:?}: service {boundary} does not exist (is `reachline run` running with --instance {instance}?)"
    )]
    NoPipeline {
        /// The instance looked for.
        instance: String,
        /// The boundary whose service was missing.
        boundary: BoundaryId,
        /// How long it looked.
        timeout: core::time::Duration,
    },
}

fn direction(output: &bool) -> &'static str {
    if *output { "output" } else { "input" }
}
