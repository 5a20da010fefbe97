//! Pairing colour frames with depth frames, as TUM's `associate.py` does.

use crate::Entry;

/// A colour frame and the depth frame captured closest to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pair {
    /// The colour frame (its time is the pair's capture time).
    pub rgb: Entry,
    /// The depth frame.
    pub depth: Entry,
}

/// Pairs each colour frame with the closest depth frame within `max_difference_ns`, each depth
/// frame used at most once, closest pairs first (`associate.py`'s greedy rule); the pairs come
/// back in colour-time order. Frames left without a partner are dropped.
pub fn associate(rgb: &[Entry], depth: &[Entry], max_difference_ns: i64) -> Vec<Pair> {
    let times = |e: &[Entry]| e.iter().map(|e| e.time_ns).collect::<Vec<_>>();
    associate_times(&times(rgb), &times(depth), max_difference_ns)
        .into_iter()
        .map(|(i, j)| Pair { rgb: rgb[i].clone(), depth: depth[j].clone() })
        .collect()
}

/// [`associate`] on bare capture times (sorted, ns): the index pairs `(colour, depth)`, in
/// colour order. Any RGB-D source pairs its streams with it (a ROS 2 bag's approximate time).
pub fn associate_times(rgb: &[i64], depth: &[i64], max_difference_ns: i64) -> Vec<(usize, usize)> {
    // Both lists are sorted: only depth frames within the window of each colour frame qualify.
    let mut candidates: Vec<(i64, usize, usize)> = Vec::new();
    let mut lo = 0;
    for (i, &r) in rgb.iter().enumerate() {
        while lo < depth.len() && depth[lo] < r - max_difference_ns {
            lo += 1;
        }
        for (j, &d) in depth.iter().enumerate().skip(lo) {
            if d > r + max_difference_ns {
                break;
            }
            candidates.push(((d - r).abs(), i, j));
        }
    }
    candidates.sort_unstable();
    let (mut rgb_used, mut depth_used) = (vec![false; rgb.len()], vec![false; depth.len()]);
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (_, i, j) in candidates {
        if !rgb_used[i] && !depth_used[j] {
            rgb_used[i] = true;
            depth_used[j] = true;
            pairs.push((i, j));
        }
    }
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn entries(ms: &[i64]) -> Vec<Entry> {
        ms.iter()
            .enumerate()
            .map(|(k, &t)| Entry { time_ns: t * 1_000_000, file: PathBuf::from(format!("{t}.png")), line: k + 1 })
            .collect()
    }

    #[test]
    fn closest_pairs_win_and_each_depth_frame_is_used_once() {
        // Colour at 0, 33, 66, 100 ms; depth at 5, 30, 31, 140 ms; window 20 ms.
        let pairs = associate(&entries(&[0, 33, 66, 100]), &entries(&[5, 30, 31, 140]), 20_000_000);
        let times: Vec<(i64, i64)> =
            pairs.iter().map(|p| (p.rgb.time_ns / 1_000_000, p.depth.time_ns / 1_000_000)).collect();
        // 33 takes 31 (2 ms) before 30 (3 ms); 0 takes 5; 66 and 100 have nothing within 20 ms.
        assert_eq!(times, vec![(0, 5), (33, 31)]);
    }

    #[test]
    fn identical_timestamps_pair_one_to_one() {
        let t = entries(&[0, 33, 66]);
        assert_eq!(associate(&t, &t, 0).len(), 3);
        assert!(associate(&t, &entries(&[200]), 20_000_000).is_empty());
    }
}
