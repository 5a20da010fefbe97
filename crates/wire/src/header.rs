//! `Header`: what every message carries (sequence, capture time, frame, latency trail).

use iceoryx2::prelude::ZeroCopySend;

use crate::{FrameName, LatencyTrail, WireError};

/// The part every message starts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("reachline.Header.v3")]
#[repr(C)]
pub struct Header {
    /// The captured frame's sequence number, assigned by ingest and carried unchanged by every
    /// stage, so a target can be matched to the frame (and the detections) it came from.
    pub seq: u64,
    /// When the camera captured the frame, monotonic ns ([`crate::monotonic_ns`]); > 0.
    pub capture_ns: i64,
    /// The frame the message's geometry is expressed in (for an image: the camera's optical frame).
    pub frame: FrameName,
    /// When each stage received and sent the message.
    pub trail: LatencyTrail,
}

impl Header {
    /// A header with an empty trail.
    pub fn new(seq: u64, capture_ns: i64, frame: FrameName) -> Header {
        Header { seq, capture_ns, frame, trail: LatencyTrail::new() }
    }

    /// Checks the capture time (> 0), the frame name and the trail.
    pub fn validate(&self) -> Result<(), WireError> {
        if self.capture_ns <= 0 {
            return Err(WireError::OutOfRange {
                field: "header.capture_ns",
                value: self.capture_ns as f64,
                allowed: "> 0 (monotonic ns)",
            });
        }
        self.frame.validate()?;
        self.trail.validate(self.capture_ns)
    }

    /// From capture to the last hop's send, ns (0 for an empty trail).
    pub fn age_at_last_send_ns(&self) -> i64 {
        self.trail.last_send_ns().map_or(0, |send| send - self.capture_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::StageId;

    #[test]
    fn a_written_header_validates_and_a_zeroed_one_does_not() {
        let mut header = Header::new(7, 1_000, FrameName::new("camera_optical").unwrap());
        header.trail.push_hop(StageId::INGEST, 1_000, 1_500).unwrap();
        header.validate().unwrap();
        assert_eq!(header.age_at_last_send_ns(), 500);
        assert!(matches!(Header::default().validate(), Err(WireError::OutOfRange { field: "header.capture_ns", .. })));
        let unnamed = Header { frame: FrameName::default(), ..header };
        assert!(matches!(unnamed.validate(), Err(WireError::BadFrameName { .. })));
    }
}
