//! `LatencyTrail`: when each stage received and sent a message, up to 8 hops.

use iceoryx2::prelude::ZeroCopySend;

use crate::WireError;

/// Which stage a hop belongs to. 0 is never a stage, so a zeroed hop fails validation.
///
/// The pipeline's own stages have the constants below; an external producer (a Python detector,
/// a marker detector) picks any other non-zero value, and [`StageId::EXTERNAL`] is there for one
/// that does not care.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, ZeroCopySend)]
#[type_name("reachline.StageId.v3")]
#[repr(C)]
pub struct StageId(pub u16);

impl StageId {
    /// The camera source (synthetic world, TUM folder, MCAP replay).
    pub const INGEST: StageId = StageId(1);
    /// The detector.
    pub const DETECT: StageId = StageId(2);
    /// Pixel + depth to points in camera, body and world frames.
    pub const BACKPROJECT: StageId = StageId(3);
    /// Extrinsic refinement.
    pub const REFINE: StageId = StageId(4);
    /// The reachability check.
    pub const REACH: StageId = StageId(5);
    /// The gate that publishes targets to controllers.
    pub const PUBLISH: StageId = StageId(6);
    /// The MCAP recorder.
    pub const RECORD: StageId = StageId(7);
    /// The calibration target finder.
    pub const TARGET: StageId = StageId(8);
    /// A producer outside the pipeline.
    pub const EXTERNAL: StageId = StageId(100);

    /// The stage's snake_case name, or `None` for a value the pipeline does not define.
    pub fn name(self) -> Option<&'static str> {
        Some(match self {
            StageId::INGEST => "ingest",
            StageId::DETECT => "detect",
            StageId::BACKPROJECT => "backproject",
            StageId::REFINE => "refine",
            StageId::REACH => "reach",
            StageId::PUBLISH => "publish",
            StageId::RECORD => "record",
            StageId::TARGET => "target",
            StageId::EXTERNAL => "external",
            _ => return None,
        })
    }
}

/// One stage's pass over a message: when it received its input and when it sent this message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("reachline.Hop.v3")]
#[repr(C)]
pub struct Hop {
    /// When the stage received its input (for ingest: the capture time), monotonic ns.
    pub recv_ns: i64,
    /// When the stage sent its output, monotonic ns.
    pub send_ns: i64,
    /// The stage.
    pub stage: StageId,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u16,
    /// How long before `recv_ns` the stage's wait set woke it, ns (0: not recorded). It splits
    /// the transit into waking the stage and what it did between waking and this receive.
    pub woke_before_recv_ns: u32,
}

/// A hop's share of the end-to-end latency, from [`LatencyTrail::per_hop`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HopLatency {
    /// The stage.
    pub stage: StageId,
    /// From the previous hop's send (or the capture, for the first hop) to this hop's receive:
    /// the transport and wake-up cost, ns.
    pub transit_ns: i64,
    /// From this hop's receive to its send: the stage's own work, ns.
    pub work_ns: i64,
    /// The part of `transit_ns` before the stage woke: the notification and the scheduler
    /// (0 when the stage was already awake when the message came); `None` when the stage did
    /// not record its wake-up. The rest of the transit is spent between waking and this receive
    /// (the wait set's dispatch, other inputs drained first).
    pub wake_ns: Option<i64>,
}

/// The hops a message has passed through, oldest first; the last stage to send it is last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("reachline.LatencyTrail.v3")]
#[repr(C)]
pub struct LatencyTrail {
    pub(crate) hops: [Hop; LatencyTrail::CAPACITY],
    pub(crate) len: u32,
    pub(crate) reserved: u32,
}

impl LatencyTrail {
    /// The most hops a trail holds (six stages, a recorder and an external producer).
    pub const CAPACITY: usize = 8;

    /// An empty trail.
    pub fn new() -> LatencyTrail {
        LatencyTrail::default()
    }

    /// Appends a hop. Fails when the trail is full; the times are checked by [`Self::validate`].
    pub fn push_hop(&mut self, stage: StageId, recv_ns: i64, send_ns: i64) -> Result<(), WireError> {
        let len = self.len as usize;
        if len >= Self::CAPACITY {
            return Err(WireError::TrailFull { capacity: Self::CAPACITY });
        }
        self.hops[len] = Hop { recv_ns, send_ns, stage, reserved: 0, woke_before_recv_ns: 0 };
        self.len += 1;
        Ok(())
    }

    /// Appends a hop of a stage that woke at `woke_ns` and then received its input at
    /// `recv_ns` (a wake-up more than 4.29 s earlier, or after the receive, is stored as not
    /// recorded; a wake-up in the same nanosecond as the receive is stored as 1 ns, since 0
    /// means not recorded).
    pub fn push_woken_hop(
        &mut self,
        stage: StageId,
        woke_ns: i64,
        recv_ns: i64,
        send_ns: i64,
    ) -> Result<(), WireError> {
        self.push_hop(stage, recv_ns, send_ns)?;
        let before = match u32::try_from(recv_ns.saturating_sub(woke_ns)) {
            Ok(ns) => ns.max(1),
            Err(_) => 0,
        };
        self.hops[self.len as usize - 1].woke_before_recv_ns = before;
        Ok(())
    }

    /// How many hops the trail holds (unchecked: call [`Self::validate`] on a received trail).
    pub fn len(&self) -> usize {
        (self.len as usize).min(Self::CAPACITY)
    }

    /// Whether the trail holds no hops.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The hops, oldest first.
    pub fn hops(&self) -> &[Hop] {
        &self.hops[..self.len()]
    }

    /// The hops, oldest first.
    pub fn iter(&self) -> core::slice::Iter<'_, Hop> {
        self.hops().iter()
    }

    /// The last hop's send time, or `None` for an empty trail.
    pub fn last_send_ns(&self) -> Option<i64> {
        self.hops().last().map(|h| h.send_ns)
    }

    /// Each hop's transit and work time; the first hop's transit counts from `capture_ns`.
    pub fn per_hop(&self, capture_ns: i64) -> impl Iterator<Item = HopLatency> + '_ {
        let mut previous_send = capture_ns;
        self.iter().map(move |hop| {
            let transit_ns = hop.recv_ns - previous_send;
            let woke_ns = hop.recv_ns - i64::from(hop.woke_before_recv_ns);
            let latency = HopLatency {
                stage: hop.stage,
                transit_ns,
                work_ns: hop.send_ns - hop.recv_ns,
                wake_ns: (hop.woke_before_recv_ns > 0).then(|| (woke_ns - previous_send).clamp(0, transit_ns.max(0))),
            };
            previous_send = hop.send_ns;
            latency
        })
    }

    /// Checks the count, that every hop names a stage, and that time never goes backwards:
    /// `capture_ns <= recv_ns <= send_ns <= next hop's recv_ns`.
    pub fn validate(&self, capture_ns: i64) -> Result<(), WireError> {
        if self.len as usize > Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "trail.len",
                count: u64::from(self.len),
                capacity: Self::CAPACITY,
            });
        }
        let mut previous = capture_ns;
        for (i, hop) in self.iter().enumerate() {
            if hop.stage.0 == 0 {
                return Err(WireError::BadTrail { hop: i, reason: "stage id 0" });
            }
            if hop.recv_ns < previous {
                return Err(WireError::BadTrail {
                    hop: i,
                    reason: "received before the previous hop sent (or before capture)",
                });
            }
            if hop.send_ns < hop.recv_ns {
                return Err(WireError::BadTrail { hop: i, reason: "sent before it was received" });
            }
            previous = hop.send_ns;
        }
        Ok(())
    }
}

impl<'a> IntoIterator for &'a LatencyTrail {
    type Item = &'a Hop;
    type IntoIter = core::slice::Iter<'a, Hop>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trail_of(hops: &[(StageId, i64, i64)]) -> LatencyTrail {
        let mut trail = LatencyTrail::new();
        for &(stage, recv, send) in hops {
            trail.push_hop(stage, recv, send).unwrap();
        }
        trail
    }

    #[test]
    fn per_hop_splits_transit_from_work() {
        let trail = trail_of(&[(StageId::INGEST, 100, 110), (StageId::DETECT, 150, 400)]);
        trail.validate(100).unwrap();
        let hops: Vec<_> = trail.per_hop(100).collect();
        assert_eq!(
            hops,
            [
                HopLatency { stage: StageId::INGEST, transit_ns: 0, work_ns: 10, wake_ns: None },
                HopLatency { stage: StageId::DETECT, transit_ns: 40, work_ns: 250, wake_ns: None },
            ]
        );
        assert_eq!(trail.last_send_ns(), Some(400));
        assert_eq!((&trail).into_iter().count(), 2);
    }

    #[test]
    fn a_woken_hop_splits_its_transit_at_the_wake_up() {
        let mut trail = LatencyTrail::new();
        trail.push_hop(StageId::INGEST, 100, 110).unwrap();
        // Asleep when the message came at 110: woke at 140, received at 150.
        trail.push_woken_hop(StageId::DETECT, 140, 150, 400).unwrap();
        // Busy since 300 (before the send at 400): no wake-up share.
        trail.push_woken_hop(StageId::REACH, 300, 450, 460).unwrap();
        // Woke in the same nanosecond it received: still recorded (as 1 ns before, so 9 not 10).
        trail.push_woken_hop(StageId::PUBLISH, 470, 470, 480).unwrap();
        trail.validate(100).unwrap();
        let wake: Vec<_> = trail.per_hop(100).map(|h| h.wake_ns).collect();
        assert_eq!(wake, [None, Some(30), Some(0), Some(9)]);
        assert_eq!(trail.hops()[3].woke_before_recv_ns, 1);
        let mut late = LatencyTrail::new();
        late.push_woken_hop(StageId::DETECT, 0, 5_000_000_000, 5_000_000_000).unwrap();
        assert_eq!(late.per_hop(0).next().unwrap().wake_ns, None, "beyond u32 ns is not recorded");
    }

    #[test]
    fn a_full_trail_refuses_another_hop() {
        let mut trail = LatencyTrail::new();
        for i in 0..LatencyTrail::CAPACITY as i64 {
            trail.push_hop(StageId::EXTERNAL, i, i).unwrap();
        }
        assert_eq!(trail.push_hop(StageId::PUBLISH, 9, 9), Err(WireError::TrailFull { capacity: 8 }));
        assert_eq!(trail.len(), 8);
    }

    #[test]
    fn validation_rejects_time_going_backwards_and_missing_stages() {
        let backwards = trail_of(&[(StageId::INGEST, 100, 110), (StageId::DETECT, 105, 120)]);
        assert!(matches!(backwards.validate(100), Err(WireError::BadTrail { hop: 1, .. })));
        let inverted = trail_of(&[(StageId::INGEST, 100, 90)]);
        assert!(matches!(inverted.validate(100), Err(WireError::BadTrail { hop: 0, .. })));
        let before_capture = trail_of(&[(StageId::INGEST, 99, 110)]);
        assert!(matches!(before_capture.validate(100), Err(WireError::BadTrail { hop: 0, .. })));
        let no_stage = trail_of(&[(StageId(0), 100, 110)]);
        assert!(matches!(no_stage.validate(100), Err(WireError::BadTrail { hop: 0, reason: "stage id 0" })));
    }

    #[test]
    fn validation_rejects_a_count_beyond_capacity() {
        let mut trail = LatencyTrail::new();
        trail.len = 9;
        assert!(matches!(trail.validate(0), Err(WireError::CountBeyondCapacity { count: 9, capacity: 8, .. })));
        assert_eq!(trail.hops().len(), 8, "reads stay in bounds even before validation");
    }
}
