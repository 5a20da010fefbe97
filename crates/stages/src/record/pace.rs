//! When the recorder wakes: in the gap between two frames, once the pipeline is through the
//! last one.
//!
//! A recorded 1280x720 frame costs the recorder several milliseconds (copied into the chunk,
//! compressed, written). Even at idle priority that work takes memory bandwidth and cache from
//! the stages. Woken every `batch_ms` it lands at any point in the frame period, and when that
//! point is the few hundred microseconds a frame spends in the pipeline, that frame's targets
//! come late: it showed as the recorder's cost at p99. So the recorder learns the camera's
//! period from ingest's send times on the frames' trails, and wakes `after_frame_ms` after a
//! send instead.

use std::collections::VecDeque;

/// Frame send times seen, and the period they give.
#[derive(Debug, Default)]
pub(crate) struct Pace {
    last_send_ns: Option<i64>,
    /// The last few intervals between frames; the period is their median, so neither a frame
    /// the recorder's queue lost (an interval of two periods) nor a late one counts.
    intervals: VecDeque<i64>,
}

/// Intervals the period is taken over.
const INTERVALS: usize = 8;

/// The longest period wake-ups are timed to (a camera at 5 Hz): waiting for a slower camera's
/// gap could hold the small messages' queues past their depth, and its frames are seldom in the
/// pipeline anyway.
const MAX_PERIOD_NS: i64 = 200_000_000;

impl Pace {
    /// Notes a frame that ingest sent at `send_ns` (in any order; an older one is ignored).
    pub(crate) fn frame(&mut self, send_ns: i64) {
        match self.last_send_ns {
            Some(last) if send_ns <= last => {}
            Some(last) => {
                self.intervals.push_back(send_ns - last);
                if self.intervals.len() > INTERVALS {
                    self.intervals.pop_front();
                }
                self.last_send_ns = Some(send_ns);
            }
            None => self.last_send_ns = Some(send_ns),
        }
    }

    /// The camera's period, once two frames have been seen.
    pub(crate) fn period_ns(&self) -> Option<i64> {
        let mut v: Vec<i64> = self.intervals.iter().copied().collect();
        v.sort_unstable();
        v.get(v.len() / 2).copied()
    }

    /// The first time at or after `earliest` that lies `after_ns` past a frame's send, by the
    /// frames seen and their period; `earliest` itself while the period is unknown, when the
    /// gap between frames is too short to fit in (under twice `after_ns`), when it is longer
    /// than [`MAX_PERIOD_NS`], or when the frames have stopped (none for four periods).
    pub(crate) fn wake_at(&self, earliest: i64, after_ns: i64) -> i64 {
        let (Some(last), Some(period)) = (self.last_send_ns, self.period_ns()) else { return earliest };
        if after_ns <= 0 || period < 2 * after_ns || period > MAX_PERIOD_NS || earliest - last > 4 * period {
            return earliest;
        }
        let first = last + after_ns;
        if earliest <= first {
            return first;
        }
        first + (earliest - first + period - 1) / period * period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    #[test]
    fn wakes_just_after_a_frame() {
        let mut p = Pace::default();
        assert_eq!(p.wake_at(5 * MS, 3 * MS), 5 * MS, "no frame yet");
        p.frame(100 * MS);
        assert_eq!(p.wake_at(105 * MS, 3 * MS), 105 * MS, "one frame: no period");
        p.frame(133 * MS);
        p.frame(166 * MS);
        p.frame(199 * MS);
        p.frame(265 * MS); // the frame at 232 was lost from the queue: the period stays 33
        p.frame(298 * MS);
        assert_eq!(p.period_ns(), Some(33 * MS));
        // 50 ms after the last frame: the next gap starts at 298 + 66 + 3.
        assert_eq!(p.wake_at(348 * MS, 3 * MS), 367 * MS);
        assert_eq!(p.wake_at(296 * MS, 3 * MS), 301 * MS, "before the last frame's gap: that gap");
        assert_eq!(p.wake_at(367 * MS, 3 * MS), 367 * MS, "exactly at a gap");
        p.frame(200 * MS); // older than the last: ignored
        assert_eq!(p.wake_at(348 * MS, 3 * MS), 367 * MS);
    }

    #[test]
    fn no_alignment_when_it_cannot_help() {
        let mut p = Pace::default();
        for k in 0..5 {
            p.frame(k * 4 * MS); // 250 Hz
        }
        assert_eq!(p.wake_at(50 * MS, 3 * MS), 50 * MS, "a gap shorter than twice the wait");
        assert_eq!(p.wake_at(50 * MS, 0), 50 * MS, "after_frame_ms = 0");
        let mut p = Pace::default();
        p.frame(0);
        p.frame(33 * MS);
        assert_eq!(p.wake_at(33 * MS + 200 * MS, 3 * MS), 233 * MS, "the camera stopped");
        let mut p = Pace::default();
        p.frame(0);
        p.frame(500 * MS);
        assert_eq!(p.wake_at(550 * MS, 3 * MS), 550 * MS, "a 2 Hz camera");
    }
}
