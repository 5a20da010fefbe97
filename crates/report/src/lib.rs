//! The latency-budget report of a recorded run: where every microsecond between capture and
//! target went, hop by hop, read from the recording alone.
//!
//! Each published target's latency trail is in the recording (`…/targets/latency`, one
//! `reachline.LatencyRecord` per target: the receive and send time of every stage it passed).
//! [`analyze`] turns them into, per stage, the *transit* into it (the previous stage's send to
//! its receive: transport and wake-up; for ingest, the camera's capture-to-delivery) and its
//! *work* (receive to send), and the end-to-end capture-to-publish latency, each with exact
//! percentiles over the raw records; and checks every target against the pipeline's latency
//! budget (from the recording's `reachline.run` metadata), naming for each violation the part
//! of the trail that took longest. [`write()`] puts it in `report.md` and `report.json` with two
//! plots. With ground truth in the recording, [`Accuracy`] scores every placed point against
//! the true surface point behind its pixel, over the run and per extrinsic version. A recording cut off by a crash is reported up to its last whole chunk, and says so.
//! [`evidence`] is the run's saved artifact (`evidence.json`: inputs, outputs, units, metrics
//! with their definitions, failure labels), and [`compare`] puts two of them side by side.
//! [`verdict_diff`] compares a recording's verdicts with its replay's, detection by detection.
#![forbid(unsafe_code)]

mod accuracy;
mod analyze;
mod compare;
pub mod evidence;
mod plot;
mod replay_diff;
mod write;

pub use accuracy::Accuracy;
pub use analyze::{Component, Fate, Percentiles, Report, SLOWEST, Slow, StageBudget, Violation, Window, analyze};
pub use compare::{compare, input_note};
pub use evidence::{Evidence, read_evidence};
pub use replay_diff::{Difference, VerdictDiff, verdict_diff};
pub use write::{table, write};

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The recording could not be read.
    #[error(transparent)]
    Record(#[from] reachline_record::RecordError),
    /// A latency record did not parse.
    #[error("{file}: latency record {index} on {topic}: {message}")]
    BadRecord {
        /// The recording.
        file: String,
        /// The channel.
        topic: String,
        /// The record's index on it.
        index: usize,
        /// What was wrong.
        message: String,
    },
    /// The recording has no latency records to report on.
    #[error(
        "{file}: no `…/targets/latency` channel with records: was the run recorded with `targets` among the recorder's inputs, and did it publish any target?"
    )]
    NoLatency {
        /// The recording.
        file: String,
    },
    /// Writing the report failed.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// An evidence record is not what `reachline run` writes.
    #[error("{file}: {message}")]
    BadSummary {
        /// The file.
        file: String,
        /// What was wrong.
        message: String,
    },
    /// Drawing a plot failed.
    #[error(transparent)]
    Plot(#[from] reachline_plot::PlotError),
}
