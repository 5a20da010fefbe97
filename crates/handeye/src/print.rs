//! What is printed on a target: the AprilGrid's tags as a grey image, for a renderer to put on
//! a plate (the synthetic world's calibration target) or for a test to draw.

use reachline_apriltag::Family;

use crate::board::{Board, Layout};

/// A grey image of a target in its own frame: texel (`i`, `j`) covers
/// `x ∈ origin_x + [i, i + 1) texel_m`, `y ∈ origin_y + [j, j + 1) texel_m`; row 0 is the
/// lowest `y`. Black is 0, the paper 255.
#[derive(Debug, Clone, PartialEq)]
pub struct Print {
    /// Texel edge, metres: a whole fraction of a tag cell and of the gap, so every edge falls
    /// on a texel boundary and the picture is exact.
    pub texel_m: f64,
    /// The image's lower-left corner in the target frame, metres.
    pub origin_m: [f64; 2],
    /// Texels a row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Row-major grey levels, `width * height`.
    pub grey: Vec<u8>,
}

/// The most texels across a tag cell before a spacing counts as not representable.
const MAX_TEXELS_PER_CELL: u32 = 64;

impl Board {
    /// The target as printed, with `margin_m` of white paper around the tags. AprilGrids only
    /// (reachline detects nothing else). Kalibr's printouts also draw small squares where the
    /// gaps cross; they are left out here, as they are not needed to find the tags' corners.
    pub fn print(&self, margin_m: f64) -> Result<Print, String> {
        let Layout::AprilGrid { rows, cols, size_m, spacing } = self.layout() else {
            return Err(format!("{}: only an AprilGrid can be printed", self.describe()));
        };
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(format!("margin {margin_m} m: must be 0 or more"));
        }
        let family = Family::Tag36h11;
        let cells = family.width_at_border();
        // Texels per cell such that the gap (spacing * cells cells) is whole texels too.
        let gap_cells = spacing * f64::from(cells);
        let k = (1..=MAX_TEXELS_PER_CELL)
            .find(|&k| {
                let g = gap_cells * f64::from(k);
                (g - g.round()).abs() < 1e-6
            })
            .ok_or_else(|| {
                format!(
                    "tagSpacing {spacing}: the gap is not a whole number of 1/{MAX_TEXELS_PER_CELL} tag cells, so it cannot be printed exactly"
                )
            })?;
        let texel_m = size_m / f64::from(cells * k);
        let tag = cells * k;
        let gap = (gap_cells * f64::from(k)).round() as u32;
        let margin = (margin_m / texel_m).round() as u32;
        let width = 2 * margin + cols * tag + (cols - 1) * gap;
        let height = 2 * margin + rows * tag + (rows - 1) * gap;
        if u64::from(width) * u64::from(height) > 1 << 26 {
            return Err(format!("{width} x {height} texels: too large to print; use a coarser spacing"));
        }
        let mut grey = vec![255u8; width as usize * height as usize];
        for t in 0..rows * cols {
            let (r, c) = (t / cols, t % cols);
            let cells_of = family.cells(t).map_err(|e| e.to_string())?;
            let (x0, y0) = (margin + c * (tag + gap), margin + r * (tag + gap));
            for dy in 0..tag {
                for dx in 0..tag {
                    // The tag's rows count down from its top edge (the highest y).
                    let (col, row) = (dx / k, cells - 1 - dy / k);
                    if cells_of.white(col, row) == Some(false) {
                        grey[(y0 + dy) as usize * width as usize + (x0 + dx) as usize] = 0;
                    }
                }
            }
        }
        let origin = -f64::from(margin) * texel_m;
        Ok(Print { texel_m, origin_m: [origin, origin], width, height, grey })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tag_corners_fall_on_texel_edges_and_the_border_is_black() {
        let b =
            Board::parse("target_type: 'aprilgrid'\ntagCols: 3\ntagRows: 2\ntagSize: 0.04\ntagSpacing: 0.3\n").unwrap();
        let p = b.print(0.02).unwrap();
        assert!((p.texel_m - 0.001).abs() < 1e-15, "5 texels a cell: {}", p.texel_m);
        let at = |x: f64, y: f64| {
            let (i, j) = (((x - p.origin_m[0]) / p.texel_m).floor(), ((y - p.origin_m[1]) / p.texel_m).floor());
            p.grey[j as usize * p.width as usize + i as usize]
        };
        // Just inside and just outside each tag's corners (the board's points).
        for t in 0..6 {
            let ids = b.tag_corners(t).unwrap();
            let [bl, _, tr, _] = ids.map(|i| b.point(i).unwrap());
            assert_eq!(at(bl.x + 1e-4, bl.y + 1e-4), 0, "tag {t} inside its bottom-left corner");
            assert_eq!(at(bl.x - 1e-4, bl.y - 1e-4), 255, "tag {t} outside its bottom-left corner");
            assert_eq!(at(tr.x - 1e-4, tr.y - 1e-4), 0, "tag {t} inside its top-right corner");
            assert_eq!(at(tr.x + 1e-4, tr.y + 1e-4), 255, "tag {t} outside its top-right corner");
        }
        let checker =
            Board::parse("target_type: 'checkerboard'\ntargetCols: 6\ntargetRows: 7\nrowSpacingMeters: 0.06\ncolSpacingMeters: 0.06\n")
                .unwrap();
        assert!(checker.print(0.0).unwrap_err().contains("only an AprilGrid"));
        let odd = Board::parse("target_type: 'aprilgrid'\ntagCols: 3\ntagRows: 2\ntagSize: 0.04\ntagSpacing: 0.3001\n")
            .unwrap();
        assert!(odd.print(0.0).unwrap_err().contains("tagSpacing 0.3001"));
    }
}
