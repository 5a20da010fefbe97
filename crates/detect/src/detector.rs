//! [`ColourBlobs`]: the detector and its per-frame scan.

use std::cmp::Reverse;
use std::path::Path;

use crate::label::{Labeller, Run};
use crate::spec::{ColourBlobsSpec, Connectivity};
use crate::{Blob, DetectError, file};

/// A colour blob detector: a validated spec plus scratch buffers reused
/// from frame to frame, so [`ColourBlobs::detect`] allocates only until
/// they have grown to the scene's size. One per thread (`detect` takes
/// `&mut self` for the scratch).
#[derive(Debug)]
pub struct ColourBlobs {
    spec: ColourBlobsSpec,
    classifier: Classifier,
    labeller: Labeller,
    /// Kept components as (samples, root run), before truncation.
    order: Vec<(u32, u32)>,
}

/// The per-sample test: a table lookup for almost every colour, the exact
/// test (a distance per class) for the few in cells that straddle a
/// boundary. The table holds for any stride, so it is built once.
#[derive(Debug)]
struct Classifier {
    min_chroma: u8,
    /// Reference chromaticities, class order.
    refs: Vec<[f32; 3]>,
    tolerance_sq: f32,
    /// The class of every colour, by cells of 4 levels a channel (see [`Classifier::fill_table`]).
    table: Box<[u8; TABLE_LEN]>,
}

/// Bits of each channel that index the table: 64 cells a channel, 256 KiB.
const TABLE_BITS: u32 = 6;
const TABLE_LEN: usize = 1 << (3 * TABLE_BITS);
/// A table entry whose cell holds colours of different answers.
const MIXED: u8 = u8::MAX;

#[inline(always)]
fn cell(r: u8, g: u8, b: u8) -> usize {
    const SHIFT: u32 = 8 - TABLE_BITS;
    (usize::from(r >> SHIFT) << (2 * TABLE_BITS)) | (usize::from(g >> SHIFT) << TABLE_BITS) | usize::from(b >> SHIFT)
}

impl Classifier {
    fn new(spec: &ColourBlobsSpec) -> Self {
        let refs: Vec<[f32; 3]> = spec
            .classes
            .iter()
            .map(|c| {
                let [r, g, b] = c.rgb.map(f32::from);
                let s = r + g + b; // > 0: validation made its chroma >= 1
                [r / s, g / s, b / s]
            })
            .collect();
        let tolerance = spec.tolerance as f32;
        let mut c =
            Self { min_chroma: spec.min_chroma, refs, tolerance_sq: tolerance * tolerance, table: table_of_zeros() };
        c.fill_table(spec);
        c
    }

    /// A sample's class: index + 1, or 0 for none.
    #[inline(always)]
    fn class_of(&self, r: u8, g: u8, b: u8) -> u8 {
        match self.table[cell(r, g, b)] {
            MIXED => self.classify(r, g, b),
            label => label,
        }
    }

    /// The exact test: the chroma floor, then the nearest class within
    /// tolerance (index + 1, or 0 for none; ties go to the earlier class).
    /// Distances are taken scaled by `s = r + g + b`, `|p - s q| = s |p / s - q|`,
    /// so no division.
    fn classify(&self, r: u8, g: u8, b: u8) -> u8 {
        if r.max(g).max(b) - r.min(g).min(b) < self.min_chroma {
            return 0;
        }
        let p = [f32::from(r), f32::from(g), f32::from(b)];
        let s = p[0] + p[1] + p[2];
        let (mut best, mut best_d2) = (0u8, f32::INFINITY);
        for (k, q) in self.refs.iter().enumerate() {
            let d2 = (p[0] - s * q[0]).powi(2) + (p[1] - s * q[1]).powi(2) + (p[2] - s * q[2]).powi(2);
            if d2 < best_d2 {
                (best, best_d2) = (k as u8 + 1, d2);
            }
        }
        if best_d2 <= self.tolerance_sq * s * s { best } else { 0 }
    }

    /// Fills the table so that [`Classifier::class_of`] equals
    /// [`Classifier::classify`] for every colour: a cell (4 x 4 x 4
    /// colours) gets an answer only when it is provably every colour's,
    /// else [`MIXED`], which sends its colours to the exact test.
    ///
    /// - No class when every colour is below the chroma floor (the largest
    ///   chroma in the cell, `max(hi_i - lo_j)`, is below it), or when the
    ///   cell's chromaticities, which lie in the box
    ///   `[lo_c / (lo_c + hi_others), hi_c / (hi_c + lo_others)]`, are all
    ///   farther than the tolerance from every class.
    /// - Class k when every colour reaches the floor (`max(lo_i - hi_j)`
    ///   does), the 8 corners lie within tolerance of k, and the box is
    ///   beyond tolerance of every other class. "Within tolerance" is the
    ///   cone `|p - (r + g + b) q| <= t (r + g + b)`, which is convex, so
    ///   the corners bound the whole cell.
    ///
    /// Both bounds keep a 0.1 % margin, far above `f32` rounding, so the
    /// exact test cannot disagree on a colour near a cell's edge. About
    /// 260 000 cells, a few milliseconds once per detector.
    fn fill_table(&mut self, spec: &ColourBlobsSpec) {
        let t = spec.tolerance;
        let refs: Vec<[f64; 3]> = self.refs.iter().map(|q| q.map(f64::from)).collect();
        let m = i32::from(self.min_chroma);
        let side = (1i32 << (8 - TABLE_BITS)) - 1;
        for (index, entry) in self.table.iter_mut().enumerate() {
            let mask = (1 << TABLE_BITS) - 1;
            let lo = [(index >> (2 * TABLE_BITS)) & mask, (index >> TABLE_BITS) & mask, index & mask]
                .map(|x| (x as i32) << (8 - TABLE_BITS));
            let hi = lo.map(|x| x + side);
            let pairs = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
            if pairs.iter().all(|&(i, j)| hi[i] - lo[j] < m) {
                *entry = 0;
                continue;
            }
            let floor_sure = pairs.iter().any(|&(i, j)| lo[i] - hi[j] >= m);
            let (lo_f, hi_f) = (lo.map(f64::from), hi.map(f64::from));
            let bounds: [(f64, f64); 3] = std::array::from_fn(|c| {
                let (o1, o2) = ((c + 1) % 3, (c + 2) % 3);
                (lo_f[c] / (lo_f[c] + hi_f[o1] + hi_f[o2]), hi_f[c] / (hi_f[c] + lo_f[o1] + lo_f[o2]))
            });
            let box_distance = |q: &[f64; 3]| {
                (0..3).map(|c| (bounds[c].0 - q[c]).max(q[c] - bounds[c].1).max(0.0).powi(2)).sum::<f64>().sqrt()
            };
            let mut near = (0..refs.len()).filter(|&k| box_distance(&refs[k]) <= t * 1.001);
            *entry = match (near.next(), near.next()) {
                (None, _) => 0,
                (Some(k), None) if floor_sure && corners_within(&lo_f, &hi_f, &refs[k], t * 0.999) => k as u8 + 1,
                _ => MIXED,
            };
        }
    }
}

/// All 8 corners of the cell `[lo, hi]` within `t` of chromaticity `q`.
fn corners_within(lo: &[f64; 3], hi: &[f64; 3], q: &[f64; 3], t: f64) -> bool {
    (0..8).all(|corner: usize| {
        let p: [f64; 3] = std::array::from_fn(|c| if corner >> c & 1 == 0 { lo[c] } else { hi[c] });
        let s = p[0] + p[1] + p[2];
        (0..3).map(|c| (p[c] - s * q[c]).powi(2)).sum::<f64>() <= (t * s).powi(2)
    })
}

fn table_of_zeros() -> Box<[u8; TABLE_LEN]> {
    vec![0u8; TABLE_LEN].into_boxed_slice().try_into().expect("TABLE_LEN entries")
}

impl ColourBlobs {
    /// Loads a detector file (see [`file`](mod@crate::file)).
    pub fn load(path: &Path) -> Result<Self, DetectError> {
        file::load(path).and_then(Self::new)
    }

    /// Parses detector TOML; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, DetectError> {
        file::parse(text, path).and_then(Self::new)
    }

    /// A detector from a spec, validated ([`DetectError::Spec`] names the entry and key).
    pub fn new(spec: ColourBlobsSpec) -> Result<Self, DetectError> {
        spec.validate()?;
        let classifier = Classifier::new(&spec);
        Ok(Self { spec, classifier, labeller: Labeller::default(), order: Vec::new() })
    }

    /// The spec the detector was built from.
    pub fn spec(&self) -> &ColourBlobsSpec {
        &self.spec
    }

    /// Finds the blobs in a packed RGB8 image: `height` rows of `width`
    /// pixels, row `v` starting at byte `v * stride_bytes` (so a region of
    /// a larger image works: the buffer needs only reach the last row's
    /// end, `(height - 1) * stride_bytes + width * 3` bytes).
    ///
    /// `out` is cleared, then holds at most `max_detections` blobs, the
    /// largest first (ties: the one whose first sample comes first in
    /// raster order), so the same image always gives the same list. An
    /// error leaves `out` empty.
    pub fn detect(
        &mut self,
        rgb: &[u8],
        width: u32,
        height: u32,
        stride_bytes: u32,
        out: &mut Vec<Blob>,
    ) -> Result<(), DetectError> {
        out.clear();
        let s = self.spec.stride_for(width);
        check_image(rgb.len(), width, height, stride_bytes, s)?;
        let reach = match self.spec.connectivity {
            Connectivity::Four => 0,
            Connectivity::Eight => 1,
        };
        self.labeller.reset(reach);
        let row_bytes = width as usize * 3;
        for j in 0..height.div_ceil(s) {
            let start = (j as usize * s as usize) * stride_bytes as usize;
            self.labeller.next_row();
            let row = &rgb[start..start + row_bytes];
            // The common strides get their own copy with the step a constant.
            match s {
                1 => scan_row::<1>(&self.classifier, &mut self.labeller, row, s, j),
                2 => scan_row::<2>(&self.classifier, &mut self.labeller, row, s, j),
                4 => scan_row::<4>(&self.classifier, &mut self.labeller, row, s, j),
                _ => scan_row::<0>(&self.classifier, &mut self.labeller, row, s, j),
            }
        }
        self.labeller.finish();

        let min_pixels = self.spec.min_pixels;
        self.order.clear();
        self.order.extend(self.labeller.components().filter(|(_, c)| c.count >= min_pixels).map(|(k, c)| (c.count, k)));
        self.order.sort_unstable_by_key(|&(count, root)| (Reverse(count), root));
        self.order.truncate(self.spec.max_detections);
        let sf = f64::from(s);
        out.extend(self.order.iter().map(|&(_, root)| {
            let c = self.labeller.component(root);
            let n = f64::from(c.count);
            let k = usize::from(c.label) - 1;
            Blob {
                class: self.spec.classes[k].id,
                u: c.sum_i as f64 / n * sf,
                v: c.sum_j as f64 / n * sf,
                box_min_u: f64::from(c.min_i) * sf,
                box_min_v: f64::from(c.min_j) * sf,
                box_max_u: f64::from(c.max_i) * sf,
                box_max_v: f64::from(c.max_j) * sf,
                score: score(c.sum, self.classifier.refs[k], self.spec.tolerance),
                pixels: c.count,
            }
        }));
        Ok(())
    }
}

/// `1 - d / tolerance`, `d` the distance from the chromaticity of the
/// blob's summed colour to the class's; in [0, 1] because every sample is
/// within tolerance and that region (a cone) is convex.
fn score(sum: [u64; 3], q: [f32; 3], tolerance: f64) -> f32 {
    let total = (sum[0] + sum[1] + sum[2]) as f64;
    let d = (0..3).map(|c| (sum[c] as f64 / total - f64::from(q[c])).powi(2)).sum::<f64>().sqrt();
    (1.0 - d / tolerance).clamp(0.0, 1.0) as f32
}

/// The image's numbers against each other and the buffer, without overflow.
fn check_image(len: usize, width: u32, height: u32, stride_bytes: u32, stride: u32) -> Result<(), DetectError> {
    if width == 0 || height == 0 {
        return Err(DetectError::EmptyImage { width, height });
    }
    let row_bytes = u64::from(width) * 3;
    if u64::from(stride_bytes) < row_bytes {
        return Err(DetectError::RowStride { stride_bytes, width, row_bytes });
    }
    let needed = u64::from(height - 1) * u64::from(stride_bytes) + row_bytes;
    if (len as u64) < needed {
        return Err(DetectError::BufferTooShort { len, needed, width, height, stride_bytes });
    }
    let samples = u64::from(width.div_ceil(stride)) * u64::from(height.div_ceil(stride));
    if samples > u64::from(u32::MAX) {
        return Err(DetectError::TooLarge { width, height, stride, samples });
    }
    Ok(())
}

/// Samples per block of the chroma prefilter: a block of grey is skipped
/// at SIMD speed, a block with colour in it is scanned sample by sample.
const BLOCK: u32 = 32;

/// Above this stride the prefilter reads more unsampled bytes than the
/// per-sample test it saves costs.
const PREFILTER_MAX_STRIDE: u32 = 8;

/// Bytes the prefilter folds at once: 6 SSE2 registers, 32 pixels (a
/// block's bytes at stride 1).
const LANES: usize = 96;

/// One sampled row (`row` is the row's `width * 3` bytes, every
/// `stride`-th pixel sampled), cut into runs of one class. `STRIDE` is
/// `stride` when the caller knows it at compile time, else 0.
///
/// Most of a frame is floor or background, so a whole row is first put
/// to [`quiet`], then each block of [`BLOCK`] samples: where no pixel can
/// reach the chroma floor, it is done. A block that fails goes sample by
/// sample through [`Classifier::class_of`]. (Without the row test, the
/// per-block reductions cost more than the folding itself.)
#[inline]
fn scan_row<const STRIDE: usize>(c: &Classifier, lab: &mut Labeller, row: &[u8], stride: u32, j: u32) {
    let prefilter = stride <= PREFILTER_MAX_STRIDE;
    if prefilter && quiet(row, c.min_chroma) {
        return;
    }
    let step = if STRIDE == 0 { stride as usize * 3 } else { STRIDE * 3 };
    let samples = (row.len() / 3).div_ceil(stride as usize) as u32;
    let mut run = Open { label: 0, start: 0, sum: [0; 3] };
    let mut i0 = 0u32;
    while i0 < samples {
        let i1 = (i0 + BLOCK).min(samples);
        let bytes = &row[i0 as usize * step..(i1 - 1) as usize * step + 3];
        if prefilter && quiet(bytes, c.min_chroma) {
            run.close(lab, j, i0);
            i0 = i1;
            continue;
        }
        // Every chunk starts on a sampled pixel and holds all of it.
        for (i, px) in (i0..).zip(bytes.chunks(step)) {
            let &[r, g, b, ..] = px else { unreachable!("a chunk is at least one pixel") };
            let label = c.class_of(r, g, b);
            if label != run.label {
                run.close(lab, j, i);
                run = Open { label, start: i, sum: [0; 3] };
            }
            // Summed for every sample, without a branch; a run of no class is never kept.
            run.sum = [run.sum[0] + u64::from(r), run.sum[1] + u64::from(g), run.sum[2] + u64::from(b)];
        }
        i0 = i1;
    }
    run.close(lab, j, samples);
}

/// True when no pixel in `bytes` can reach the chroma floor because all
/// the bytes, of every channel and pixel, lie within less than
/// `min_chroma` of each other: a pixel's chroma is at most that spread.
/// It holds for a block of the (checkered) floor or of the background
/// and fails near anything else, which is then tested pixel by pixel, so
/// the answer is exact either way. A running max and min, one load and two
/// instructions per 16 bytes once auto-vectorised (baseline SSE2; `unsafe`
/// is forbidden, so no intrinsics); false when `bytes` is shorter than
/// [`LANES`].
#[inline]
fn quiet(bytes: &[u8], min_chroma: u8) -> bool {
    let Some(tail) = bytes.len().checked_sub(LANES) else { return false };
    let (mut hi, mut lo) = ([0u8; LANES], [u8::MAX; LANES]);
    let mut fold = |w: &[u8]| {
        let w: &[u8; LANES] = w.try_into().expect("a window is LANES bytes");
        for k in 0..LANES {
            hi[k] = hi[k].max(w[k]);
            lo[k] = lo[k].min(w[k]);
        }
    };
    let mut windows = bytes.chunks_exact(LANES);
    windows.by_ref().for_each(&mut fold);
    if !windows.remainder().is_empty() {
        fold(&bytes[tail..]); // overlaps the last whole window: harmless for a max and a min
    }
    let (hi, lo) = (hi.iter().fold(0, |m, &x| m.max(x)), lo.iter().fold(u8::MAX, |m, &x| m.min(x)));
    hi.saturating_sub(lo) < min_chroma
}

/// The run being built on the current row (label 0: none).
struct Open {
    label: u8,
    start: u32,
    sum: [u64; 3],
}

impl Open {
    /// Ends the run, if any, just before sample `i`.
    #[inline]
    fn close(&mut self, lab: &mut Labeller, j: u32, i: u32) {
        if self.label != 0 {
            lab.push(Run { j, start: self.start, end: i - 1, label: self.label, sum: self.sum });
            self.label = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Class, Connectivity};

    fn shipped() -> ColourBlobsSpec {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/detectors/colour_blobs.toml");
        crate::file::load(&path).unwrap()
    }

    /// The table is a shortcut, never a different answer: for every one of
    /// the 16.7 million colours it gives what the exact test gives.
    #[test]
    fn the_table_agrees_with_the_exact_test_on_every_colour() {
        let c = Classifier::new(&shipped());
        let mut mixed = 0;
        for r in 0..=255u8 {
            for g in 0..=255u8 {
                for b in 0..=255u8 {
                    let exact = c.classify(r, g, b);
                    assert_eq!(c.class_of(r, g, b), exact, "({r}, {g}, {b})");
                    mixed += usize::from(c.table[cell(r, g, b)] == MIXED);
                }
            }
        }
        // And it is a shortcut: few colours need the exact test.
        assert!(mixed < (1 << 24) / 20, "{mixed} colours in mixed cells");
    }

    /// The same where classes overlap (nearest wins), the floor is low and
    /// the tolerance wide, on every 3rd level of each channel.
    #[test]
    fn the_table_agrees_where_classes_overlap() {
        let spec = ColourBlobsSpec {
            classes: vec![
                Class { name: "orange".into(), id: 7, rgb: [230, 120, 20] },
                Class { name: "red".into(), id: 8, rgb: [230, 60, 30] },
                Class { name: "teal".into(), id: 9, rgb: [20, 160, 150] },
            ],
            stride: 1,
            samples_across: None,
            min_pixels: 1,
            tolerance: 0.3,
            min_chroma: 3,
            max_detections: 32,
            connectivity: Connectivity::Eight,
        };
        let c = Classifier::new(&spec);
        for r in (0..=255u8).step_by(3) {
            for g in (0..=255u8).step_by(3) {
                for b in (0..=255u8).step_by(3) {
                    assert_eq!(c.class_of(r, g, b), c.classify(r, g, b), "({r}, {g}, {b})");
                }
            }
        }
    }
}
