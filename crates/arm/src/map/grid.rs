//! The voxel grid: a cube of `dims` voxels of edge `voxel_m` whose corner G is at `p_BG` in the
//! base frame, and the reach ball (centred on the base origin) outside which nothing is solved.

use nalgebra::{Point3, Vector3};

/// Voxel `[i, j, k]` along x, y, z; x varies fastest in every array.
pub type Cell = [usize; 3];

/// Where the voxels are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// The corner G of voxel `[0, 0, 0]` (its lowest x, y, z), base frame.
    pub p_BG: Vector3<f64>,
    /// Voxel edge, metres.
    pub voxel_m: f64,
    /// Voxels along x, y, z.
    pub dims: [usize; 3],
    /// The reach ball's radius about the base origin, metres.
    pub reach_m: f64,
}

impl Grid {
    /// The cube of `voxel_m` voxels centred on the base origin that covers the ball of `reach_m`.
    pub(crate) fn around_ball(reach_m: f64, voxel_m: f64) -> Grid {
        let n = ((2.0 * reach_m / voxel_m).ceil() as usize).max(1);
        Grid { p_BG: Vector3::repeat(-(n as f64) * voxel_m / 2.0), voxel_m, dims: [n; 3], reach_m }
    }

    /// How many voxels.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Whether there are none (never, for a built or loaded map).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index of `cell` in a voxel array.
    #[inline]
    pub fn index(&self, [i, j, k]: Cell) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// The cell at `index`.
    pub fn cell(&self, index: usize) -> Cell {
        let [nx, ny, _] = self.dims;
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// The centre of `cell`, base frame.
    #[inline]
    pub fn centre(&self, [i, j, k]: Cell) -> Point3<f64> {
        let h = self.voxel_m;
        Point3::from(self.p_BG + Vector3::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h, (k as f64 + 0.5) * h))
    }

    /// The voxel holding `p_B`, or `None` outside the grid (or for a non-finite point).
    #[inline]
    pub fn cell_of(&self, p_B: &Point3<f64>) -> Option<Cell> {
        let f = (p_B.coords - self.p_BG) / self.voxel_m;
        let mut c = [0; 3];
        for a in 0..3 {
            // Written so that NaN fails the test.
            if !(f[a] >= 0.0 && f[a] < self.dims[a] as f64) {
                return None;
            }
            c[a] = f[a] as usize;
        }
        Some(c)
    }

    /// Whether `p_B` is within the reach ball.
    #[inline]
    pub fn in_ball(&self, p_B: &Point3<f64>) -> bool {
        p_B.coords.norm_squared() <= self.reach_m * self.reach_m
    }
}
