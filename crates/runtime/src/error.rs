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
}

fn direction(output: &bool) -> &'static str {
    if *output { "output" } else { "input" }
}
