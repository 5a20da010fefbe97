//! `Liveness`: publish's announcement, at a fixed rate, that the pipeline is alive and how far
//! it has got, so a controller can tell "no target" (the gate refused them, or nothing is in
//! reach) from "pipeline dead" (no announcement for a few periods).

use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, WireError};

/// One announcement. A controller that has had none for a few `period_ns` should treat the
/// pipeline as dead; one whose `last_frame_capture_ns` stops advancing while announcements go
/// on has a live gate and a stalled camera or stage before it.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.Liveness.v3")]
#[repr(C)]
pub struct Liveness {
    /// `seq`: the announcement's number from 0; `capture_ns`: when it was sent; `frame`: the
    /// world frame; the trail: publish's hop.
    pub header: Header,
    /// The newest frame publish weighed a verdict of: its `seq` (0 before the first) ...
    pub last_frame_seq: u64,
    /// ... and its capture time, ns (0 before the first).
    pub last_frame_capture_ns: i64,
    /// Verdicts weighed at the gate so far, published or not.
    pub verdicts: u64,
    /// Targets published so far.
    pub targets_published: u64,
    /// The announcement period, ns.
    pub period_ns: i64,
}

impl Liveness {
    /// Checks the header, the period and the counts.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        if self.period_ns <= 0 {
            let value = self.period_ns as f64;
            return Err(WireError::OutOfRange { field: "liveness.period_ns", value, allowed: "> 0" });
        }
        if self.last_frame_capture_ns < 0 {
            let value = self.last_frame_capture_ns as f64;
            return Err(WireError::OutOfRange { field: "liveness.last_frame_capture_ns", value, allowed: ">= 0" });
        }
        if self.targets_published > self.verdicts {
            let value = self.targets_published as f64;
            return Err(WireError::OutOfRange {
                field: "liveness.targets_published",
                value,
                allowed: "no more than the verdicts weighed",
            });
        }
        Ok(())
    }
}
