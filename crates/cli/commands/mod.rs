//! One module per subcommand, each a `run` over readers and writers.

pub mod calibrate;
pub mod export_tum;
pub mod pipeline;
pub mod project;
pub mod reach;
pub mod replay;
pub mod report;
pub mod targets;
pub mod tf;
pub mod unproject;

/// What a row-by-row command did, for the summary line and the exit code.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Summary {
    /// Rows written.
    pub written: usize,
    /// Written rows whose status was `ok`.
    pub ok: usize,
    /// Input lines skipped as unreadable.
    pub skipped: Vec<u64>,
}
