//! Connected components of runs: each row of the sampled grid arrives as
//! runs of one class, a run is joined (union-find) with the previous row's
//! runs of the same class that touch it, and the runs' sums are gathered
//! per component at the end.
//!
//! Runs rather than pixels because objects cover a small part of a frame
//! and are wide: a few hundred runs stand for thousands of samples, and
//! there is no label image to clear or scan.

/// A horizontal run of samples of one class on sampled row `j`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Run {
    pub j: u32,
    /// First and last sample column, inclusive.
    pub start: u32,
    pub end: u32,
    /// Class index + 1 (0 is "no class" and never makes a run).
    pub label: u8,
    /// The samples' summed colour.
    pub sum: [u64; 3],
}

/// A component's sums, in sampled-grid coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Component {
    pub count: u32,
    pub sum_i: u64,
    pub sum_j: u64,
    pub min_i: u32,
    pub max_i: u32,
    pub min_j: u32,
    pub max_j: u32,
    pub sum: [u64; 3],
    pub label: u8,
}

impl Component {
    fn of(r: &Run) -> Self {
        let n = r.end - r.start + 1;
        Self {
            count: n,
            // start + .. + end; exact, one of (start + end) and n is even.
            sum_i: (u64::from(r.start) + u64::from(r.end)) * u64::from(n) / 2,
            sum_j: u64::from(r.j) * u64::from(n),
            min_i: r.start,
            max_i: r.end,
            min_j: r.j,
            max_j: r.j,
            sum: r.sum,
            label: r.label,
        }
    }

    fn add(&mut self, o: &Component) {
        self.count += o.count;
        self.sum_i += o.sum_i;
        self.sum_j += o.sum_j;
        self.min_i = self.min_i.min(o.min_i);
        self.max_i = self.max_i.max(o.max_i);
        self.min_j = self.min_j.min(o.min_j);
        self.max_j = self.max_j.max(o.max_j);
        self.sum = [self.sum[0] + o.sum[0], self.sum[1] + o.sum[1], self.sum[2] + o.sum[2]];
    }
}

/// Runs, their union-find forest and, after [`Labeller::finish`], the
/// components. Kept across frames so a frame allocates nothing once the
/// vectors have grown to the scene's size.
#[derive(Debug, Default)]
pub(crate) struct Labeller {
    runs: Vec<Run>,
    /// Union-find parents; a root is the component's first run in raster
    /// order (unions link the larger root to the smaller), so roots are
    /// also a deterministic tie-break.
    parent: Vec<u32>,
    comps: Vec<Component>,
    /// The previous row's runs: `prev_start..row_start`.
    prev_start: usize,
    row_start: usize,
    /// First run of the previous row that may still touch a run of this row.
    cursor: usize,
    /// How far apart (in columns) two runs of adjacent rows may end and
    /// still touch: 0 for 4-connectivity, 1 for 8.
    reach: u32,
}

impl Labeller {
    /// Forgets the last frame, keeping the capacity.
    pub fn reset(&mut self, reach: u32) {
        self.runs.clear();
        self.parent.clear();
        self.comps.clear();
        (self.prev_start, self.row_start, self.cursor, self.reach) = (0, 0, 0, reach);
    }

    /// Starts the next sampled row (rows must come in order, none skipped).
    #[inline]
    pub fn next_row(&mut self) {
        self.prev_start = self.row_start;
        self.row_start = self.runs.len();
        self.cursor = self.prev_start;
    }

    /// Adds a run of the current row; runs of a row must come left to right.
    #[inline]
    pub fn push(&mut self, run: Run) {
        let id = self.runs.len() as u32;
        self.parent.push(id);
        let reach = self.reach;
        // Runs of the previous row ending left of this one cannot touch it or any later one.
        while self.cursor < self.row_start && self.runs[self.cursor].end + reach < run.start {
            self.cursor += 1;
        }
        let mut q = self.cursor;
        while q < self.row_start && self.runs[q].start <= run.end + reach {
            if self.runs[q].label == run.label {
                self.union(q as u32, id);
            }
            q += 1;
        }
        self.runs.push(run);
    }

    #[inline]
    fn find(&mut self, mut x: u32) -> u32 {
        // Path halving: every other node on the way points to its grandparent.
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    #[inline]
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi as usize] = lo;
        }
    }

    /// Sums the runs per component. A root precedes its other runs, so its
    /// entry is set before they are added to it.
    pub fn finish(&mut self) {
        for k in 0..self.runs.len() {
            let c = Component::of(&self.runs[k]);
            let root = self.find(k as u32) as usize;
            self.parent[k] = root as u32;
            self.comps.push(c);
            if root != k {
                self.comps[root].add(&c);
            }
        }
    }

    /// After [`Self::finish`]: each component as (root run, sums), in raster order of the root.
    pub fn components(&self) -> impl Iterator<Item = (u32, &Component)> {
        self.comps.iter().enumerate().filter(|&(k, _)| self.parent[k] as usize == k).map(|(k, c)| (k as u32, c))
    }

    /// A component's sums by its root run.
    pub fn component(&self, root: u32) -> &Component {
        &self.comps[root as usize]
    }
}
