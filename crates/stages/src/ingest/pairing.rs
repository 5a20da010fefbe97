//! Live approximate-time pairing of colour and depth images by stamp, for a source that
//! receives them as they come (the `ros2` source; a recording is paired whole by
//! `reachline_tum::associate_times`, which this rule agrees with on in-order streams).
//!
//! Each stream is in stamp order, so once a depth image at or after a colour image's stamp has
//! come, no later one can be nearer: the colour image is then paired with the nearest depth
//! image within the window, or given up as unpaired. A colour image whose depth never comes is
//! decided when [`QUEUE`] newer colour images wait behind it. Each depth image is used once.

use std::collections::VecDeque;

/// Images kept per stream while they wait for their partner.
pub(crate) const QUEUE: usize = 5;

/// What the pairer decided about the oldest colour image.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Decided<T> {
    /// The colour image and the depth image nearest its stamp, each with its stamp.
    Pair { color: (i64, T), depth: (i64, T) },
    /// A colour image with no depth image within the window.
    UnpairedColor(i64),
}

/// Why an image was not queued.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Refused {
    /// Its stamp is not after the stream's last one.
    OutOfOrder,
}

/// Colour and depth images waiting to be paired.
#[derive(Debug)]
pub(crate) struct Pairer<T> {
    max_difference_ns: i64,
    color: VecDeque<(i64, T)>,
    depth: VecDeque<(i64, T)>,
    last_color: Option<i64>,
    last_depth: Option<i64>,
    /// Depth images dropped unused.
    pub(crate) unpaired_depth: u64,
}

impl<T> Pairer<T> {
    pub(crate) fn new(max_difference_ns: i64) -> Pairer<T> {
        Pairer {
            max_difference_ns,
            color: VecDeque::new(),
            depth: VecDeque::new(),
            last_color: None,
            last_depth: None,
            unpaired_depth: 0,
        }
    }

    pub(crate) fn push_color(&mut self, stamp: i64, image: T) -> Result<(), Refused> {
        if self.last_color.is_some_and(|last| stamp <= last) {
            return Err(Refused::OutOfOrder);
        }
        self.last_color = Some(stamp);
        self.color.push_back((stamp, image));
        Ok(())
    }

    pub(crate) fn push_depth(&mut self, stamp: i64, image: T) -> Result<(), Refused> {
        if self.last_depth.is_some_and(|last| stamp <= last) {
            return Err(Refused::OutOfOrder);
        }
        self.last_depth = Some(stamp);
        self.depth.push_back((stamp, image));
        if self.depth.len() > 2 * QUEUE {
            self.depth.pop_front();
            self.unpaired_depth += 1;
        }
        Ok(())
    }

    /// The next decision about the oldest colour image, once it can be made; `flush`: decide
    /// with what has come (the streams have ended).
    pub(crate) fn next(&mut self, flush: bool) -> Option<Decided<T>> {
        let &(stamp, _) = self.color.front()?;
        let depth_after = self.last_depth.is_some_and(|d| d >= stamp);
        if !flush && !depth_after && self.color.len() <= QUEUE {
            return None;
        }
        let (color_stamp, color) = self.color.pop_front()?;
        let nearest = (0..self.depth.len())
            .min_by_key(|&i| (self.depth[i].0 - color_stamp).abs())
            .filter(|&i| (self.depth[i].0 - color_stamp).abs() <= self.max_difference_ns);
        let Some(i) = nearest else {
            // Too old for this colour image is too old for every later one.
            while self.depth.front().is_some_and(|&(d, _)| d < color_stamp - self.max_difference_ns) {
                self.depth.pop_front();
                self.unpaired_depth += 1;
            }
            return Some(Decided::UnpairedColor(color_stamp));
        };
        self.unpaired_depth += i as u64;
        self.depth.drain(..i);
        let depth = self.depth.pop_front()?;
        Some(Decided::Pair { color: (color_stamp, color), depth })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs(p: &mut Pairer<()>) -> Vec<Result<(i64, i64), i64>> {
        std::iter::from_fn(|| p.next(false))
            .map(|d| match d {
                Decided::Pair { color, depth } => Ok((color.0, depth.0)),
                Decided::UnpairedColor(c) => Err(c),
            })
            .collect()
    }

    #[test]
    fn a_colour_image_waits_for_a_depth_image_at_or_after_it_then_takes_the_nearest() {
        let mut p = Pairer::new(20);
        p.push_color(100, ()).unwrap();
        p.push_depth(90, ()).unwrap();
        assert_eq!(pairs(&mut p), vec![], "a nearer depth image may still come");
        p.push_depth(103, ()).unwrap();
        assert_eq!(pairs(&mut p), vec![Ok((100, 103))]);
        assert_eq!(p.unpaired_depth, 1, "90 went unused");
        // Depth first, then colour: decided at once.
        p.push_depth(133, ()).unwrap();
        p.push_color(131, ()).unwrap();
        assert_eq!(pairs(&mut p), vec![Ok((131, 133))]);
    }

    #[test]
    fn outside_the_window_a_colour_image_is_unpaired_and_each_depth_image_is_used_once() {
        let mut p = Pairer::new(20);
        p.push_color(100, ()).unwrap();
        p.push_color(110, ()).unwrap();
        p.push_depth(150, ()).unwrap();
        assert_eq!(pairs(&mut p), vec![Err(100), Err(110)]);
        p.push_color(140, ()).unwrap();
        p.push_color(145, ()).unwrap();
        p.push_depth(160, ()).unwrap();
        // 150 goes to 140 (nearest within 20), 160 to 145.
        assert_eq!(pairs(&mut p), vec![Ok((140, 150)), Ok((145, 160))]);
    }

    #[test]
    fn a_colour_image_whose_depth_never_comes_is_given_up_behind_a_full_queue() {
        let mut p = Pairer::new(20);
        for i in 0..=QUEUE as i64 {
            p.push_color(100 * i, ()).unwrap();
        }
        assert_eq!(pairs(&mut p), vec![Err(0)]);
        assert_eq!(p.push_color(100, ()), Err(Refused::OutOfOrder));
        assert_eq!(p.push_depth(7, ()), Ok(()));
        assert_eq!(p.push_depth(7, ()), Err(Refused::OutOfOrder));
    }

    #[test]
    fn in_order_streams_pair_as_the_recording_rule_does() {
        // Colour at 30 Hz, depth at 30 Hz offset by a jittered few ms, one depth image missing.
        let color: Vec<i64> = (0..40).map(|i| i * 33_333).collect();
        let depth: Vec<i64> =
            (0..40).filter(|&i| i != 17).map(|i| i * 33_333 + [-4_000, 2_500, 9_000][i as usize % 3]).collect();
        let want = reachline_tum::associate_times(&color, &depth, 20_000);
        let mut p = Pairer::new(20_000);
        let (mut got, mut di) = (Vec::new(), 0);
        for &c in &color {
            // Depth images arrive when due, interleaved with colour.
            while di < depth.len() && depth[di] <= c + 10_000 {
                p.push_depth(depth[di], di).unwrap();
                di += 1;
            }
            p.push_color(c, color.binary_search(&c).unwrap()).unwrap();
            while let Some(d) = p.next(false) {
                if let Decided::Pair { color, depth } = d {
                    got.push((color.1, depth.1));
                }
            }
        }
        for (i, &d) in depth.iter().enumerate().skip(di) {
            p.push_depth(d, i).unwrap();
        }
        // The last colour image came after the last depth image: decided once the streams end.
        while let Some(d) = p.next(true) {
            if let Decided::Pair { color, depth } = d {
                got.push((color.1, depth.1));
            }
        }
        assert_eq!(got, want);
    }
}
