//! Errors of building and querying a frame tree.

use thiserror::Error;

use crate::Stamp;

/// Why an edge could not be added.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TreeError {
    /// Parent and child are the same frame.
    #[error("edge '{0}' -> '{0}' connects a frame to itself")]
    SelfLoop(String),
    /// The child already hangs from another parent; a tree gives each frame one parent.
    #[error("frame '{child}' already has parent '{existing}', cannot also hang it from '{parent}'")]
    SecondParent {
        /// The child frame.
        child: String,
        /// Its existing parent.
        existing: String,
        /// The parent that was asked for.
        parent: String,
    },
    /// The edge would close a loop: the parent already descends from the child.
    #[error("edge '{parent}' -> '{child}' would create a cycle: '{parent}' already descends from '{child}'")]
    Cycle {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// The pose has NaN or infinite elements.
    #[error("edge '{parent}' -> '{child}' has a non-finite pose")]
    NonFinite {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// A sample was pushed to an edge that does not exist or is static.
    #[error("no dynamic edge '{parent}' -> '{child}' to add a sample to")]
    NotDynamic {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
}

/// Why a lookup failed. A lookup never guesses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LookupError {
    /// The frame is not in the tree.
    #[error("unknown frame '{0}'")]
    UnknownFrame(String),
    /// Both frames exist but share no root.
    #[error("frames '{target}' and '{source_frame}' are not connected (roots '{target_root}' and '{source_root}')")]
    Disconnected {
        /// The target frame.
        target: String,
        /// The source frame.
        source_frame: String,
        /// The root above the target.
        target_root: String,
        /// The root above the source.
        source_root: String,
    },
    /// A dynamic edge on the path has no samples yet.
    #[error("edge '{parent}' -> '{child}' has no samples yet")]
    NoSamples {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// The requested time lies outside an edge's buffer by more than the tolerance.
    #[error(
        "edge '{parent}' -> '{child}': time {at} is outside its samples [{oldest}, {newest}] by {gap_ms:.3} ms (tolerance {tolerance_ms:.3} ms)"
    )]
    OutsideBuffer {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// The requested time.
        at: Stamp,
        /// The oldest sample.
        oldest: Stamp,
        /// The newest sample.
        newest: Stamp,
        /// How far outside, milliseconds.
        gap_ms: f64,
        /// The configured tolerance, milliseconds.
        tolerance_ms: f64,
    },
}
