//! A tag family: its codes and how a tag's cells are laid out.

use crate::tag36h11;

/// A tag family reachline can draw and detect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// 36-bit codes, minimum Hamming distance 11: Kalibr's AprilGrid family.
    Tag36h11,
}

/// A family name or tag id that does not exist.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FamilyError {
    /// The family is not one reachline knows.
    #[error("unknown tag family '{0}' (reachline has tag36h11)")]
    Unknown(String),
    /// The id is past the family's last code.
    #[error("tag id {id} is not in {family} (ids 0 to {last})")]
    Id {
        /// The family's name.
        family: &'static str,
        /// The id asked for.
        id: u32,
        /// The family's largest id.
        last: u32,
    },
}

impl Family {
    /// The family by its AprilTag library name (`tag36h11`; Kalibr writes `t36h11`).
    pub fn from_name(name: &str) -> Result<Self, FamilyError> {
        match name {
            "tag36h11" | "t36h11" | "36h11" => Ok(Self::Tag36h11),
            _ => Err(FamilyError::Unknown(name.to_owned())),
        }
    }

    /// The AprilTag library's name for the family.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tag36h11 => "tag36h11",
        }
    }

    /// The codes, bit `nbits - 1` first.
    pub fn codes(self) -> &'static [u64] {
        match self {
            Self::Tag36h11 => &tag36h11::CODES,
        }
    }

    /// Cells along the black square's edge: the black border and the data inside it. A
    /// detector's corners are the black square's corners, and its size is Kalibr's `tagSize`.
    pub fn width_at_border(self) -> u32 {
        match self {
            Self::Tag36h11 => 8,
        }
    }

    /// Whether tag `id`'s cell at (`col`, `row`) of the black square is white: rows from the
    /// top of the upright tag, columns from its left, both `0..width_at_border()`. The outer ring
    /// is the black border; the library's `apriltag_to_image` draws the same cells (with one
    /// more white ring around them).
    pub fn cells(self, id: u32) -> Result<Cells, FamilyError> {
        let codes = self.codes();
        let last = codes.len() as u32 - 1;
        let code = *codes.get(id as usize).ok_or(FamilyError::Id { family: self.name(), id, last })?;
        let (bit_x, bit_y) = match self {
            Self::Tag36h11 => (&tag36h11::BIT_X, &tag36h11::BIT_Y),
        };
        let width = self.width_at_border();
        let nbits = bit_x.len();
        let mut white = vec![false; (width * width) as usize];
        for i in 0..nbits {
            if code & (1u64 << (nbits - i - 1)) != 0 {
                // The library counts bit cells from the black square's corner, as here.
                let (x, y) = (u32::from(bit_x[i]), u32::from(bit_y[i]));
                white[(y * width + x) as usize] = true;
            }
        }
        Ok(Cells { width, white })
    }
}

/// One tag's cells: which are white, row-major from the top-left of the upright tag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cells {
    width: u32,
    white: Vec<bool>,
}

impl Cells {
    /// Cells along an edge.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Whether the cell at (`col`, `row`) is white; outside the square is `None`.
    pub fn white(&self, col: u32, row: u32) -> Option<bool> {
        (col < self.width && row < self.width).then(|| self.white[(row * self.width + col) as usize])
    }
}

impl Family {
    #[cfg(test)]
    fn cells_of(self, code: u64) -> Vec<bool> {
        let mut white = vec![false; 64];
        for i in 0..36 {
            if code & (1u64 << (35 - i)) != 0 {
                let (x, y) = (u32::from(tag36h11::BIT_X[i]), u32::from(tag36h11::BIT_Y[i]));
                white[(y * 8 + x) as usize] = true;
            }
        }
        white
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_border_is_black_and_ids_past_the_end_are_refused() {
        let f = Family::Tag36h11;
        assert_eq!(f.codes().len(), 587);
        for id in [0, 1, 586] {
            let c = f.cells(id).unwrap();
            for k in 0..8 {
                for (col, row) in [(k, 0), (k, 7), (0, k), (7, k)] {
                    assert_eq!(c.white(col, row), Some(false), "tag {id} ({col}, {row})");
                }
            }
            assert_eq!(c.white(8, 0), None);
        }
        assert_eq!(f.cells(587), Err(FamilyError::Id { family: "tag36h11", id: 587, last: 586 }));
        assert_eq!(Family::from_name("t36h11"), Ok(Family::Tag36h11));
        assert!(matches!(Family::from_name("tag25h9"), Err(FamilyError::Unknown(_))));
    }

    /// Every pair of codes differs in at least 11 bits under every rotation: what the family's
    /// name promises, checked on the committed table.
    #[test]
    fn codes_are_11_bits_apart_under_rotation() {
        let f = Family::Tag36h11;
        let rotate = |code: u64| -> u64 {
            // A quarter turn of the 6 x 6 data square, as the library's rotate90 does.
            let cells = f.cells_of(code);
            let mut out = 0u64;
            for (i, (&x, &y)) in tag36h11::BIT_X.iter().zip(&tag36h11::BIT_Y).enumerate() {
                let (x, y) = (u32::from(x), u32::from(y));
                // The cell that a quarter turn clockwise brings to (x, y).
                let (sx, sy) = (y, 7 - x);
                if cells[(sy * 8 + sx) as usize] {
                    out |= 1 << (35 - i);
                }
            }
            out
        };
        let codes = f.codes();
        for (i, &a) in codes.iter().enumerate() {
            let mut r = a;
            for turn in 0..4 {
                for (j, &b) in codes.iter().enumerate() {
                    if i != j || turn != 0 {
                        assert!((r ^ b).count_ones() >= 11, "codes {i} (turned {turn}) and {j}");
                    }
                }
                r = rotate(r);
            }
            assert_eq!(r, a, "four turns of code {i}");
        }
    }
}
