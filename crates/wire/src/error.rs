//! What can be wrong with a message read from shared memory, or with a name.

use thiserror::Error;

/// Why a message or a name was rejected.
///
/// Every read from shared memory goes through a `validate()` that returns one of these, so a
/// stage never acts on a message it has not checked. The variants name the field that is wrong
/// and its value; a zeroed (never written) message fails on its first code or count. A failed
/// transport call is a [`crate::TransportError`] instead.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WireError {
    /// A float field is NaN or infinite.
    #[error("field `{field}` is not finite ({value})")]
    NonFinite {
        /// The field's name, as in the layout table.
        field: &'static str,
        /// The value read.
        value: f64,
    },
    /// A value is outside the range the field allows.
    #[error("field `{field}` is {value}, outside {allowed}")]
    OutOfRange {
        /// The field's name, as in the layout table.
        field: &'static str,
        /// The value read.
        value: f64,
        /// The range or rule it breaks, in words.
        allowed: &'static str,
    },
    /// A count is larger than the fixed array it counts into.
    #[error("field `{field}` is {count}, more than the capacity {capacity}")]
    CountBeyondCapacity {
        /// The count field's name.
        field: &'static str,
        /// The count read.
        count: u64,
        /// The array's capacity.
        capacity: usize,
    },
    /// A code field holds a value that no known variant uses (0 is never valid).
    #[error("field `{field}` holds unknown code {code}")]
    UnknownCode {
        /// The code field's name.
        field: &'static str,
        /// The code read.
        code: u32,
    },
    /// A frame name is empty, too long, not UTF-8, holds a forbidden character, or is not
    /// NUL-padded.
    #[error("bad frame name: {reason}")]
    BadFrameName {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The latency trail already holds its maximum number of hops.
    #[error("the latency trail is full ({capacity} hops)")]
    TrailFull {
        /// How many hops a trail holds.
        capacity: usize,
    },
    /// The hop times in a latency trail go backwards or a hop has no stage.
    #[error("latency trail hop {hop}: {reason}")]
    BadTrail {
        /// The index of the first bad hop.
        hop: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// An image's geometry does not match its payload.
    #[error("image {width}x{height}, stride {stride_bytes} B: {reason} (payload {payload_len} B)")]
    BadImageGeometry {
        /// The width in pixels.
        width: u32,
        /// The height in rows.
        height: u32,
        /// The row stride in bytes.
        stride_bytes: u32,
        /// The payload length received.
        payload_len: usize,
        /// What does not match.
        reason: &'static str,
    },
    /// A pipeline instance or boundary name does not match `[a-z0-9_-]{1,32}`.
    #[error("bad {what} name {name:?}: expected 1 to 32 characters of [a-z0-9_-]")]
    BadName {
        /// `instance` or `boundary`.
        what: &'static str,
        /// The name given.
        name: String,
    },
}

impl WireError {
    /// A snake_case label of the kind of error, for counting rejected messages per reason.
    pub fn label(&self) -> &'static str {
        match self {
            WireError::NonFinite { .. } => "non_finite",
            WireError::OutOfRange { .. } => "out_of_range",
            WireError::CountBeyondCapacity { .. } => "count_beyond_capacity",
            WireError::UnknownCode { .. } => "unknown_code",
            WireError::BadFrameName { .. } => "bad_frame_name",
            WireError::TrailFull { .. } | WireError::BadTrail { .. } => "bad_trail",
            WireError::BadImageGeometry { .. } => "bad_image_geometry",
            WireError::BadName { .. } => "bad_name",
        }
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, WireError> {
    if value.is_finite() { Ok(value) } else { Err(WireError::NonFinite { field, value }) }
}
