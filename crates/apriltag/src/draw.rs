//! Tags drawn into an image as a camera would see them, with their true corners: test images
//! for the detector, and for anyone who wants to check one.

use crate::{Family, FamilyError};

/// A plane-to-image homography, row-major: sheet pixels to image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Homography(pub [[f64; 3]; 3]);

/// A drawn tag: its id and its black square's corners in the detector's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn {
    /// The tag's id.
    pub id: u32,
    /// Corners, pixels `[u, v]`, reachline's convention.
    pub corners: [[f64; 2]; 4],
}

/// A sheet of tag36h11 tags `ids`, three to a row (black squares of `side` pixels, a gap of `side / 2`), mapped into the
/// image by the homography `h` from sheet pixels; each image pixel is the mean of 64
/// samples, so edges are shaded as a camera's pixels would be. Returns the image and every
/// tag's true corners in the detector's order (bottom-left, bottom-right, top-right,
/// top-left of the upright tag) in reachline's pixel convention.
pub fn sheet(ids: &[u32], side: f64, h: &Homography, w: u32, ht: u32) -> Result<(Vec<u8>, Vec<Drawn>), FamilyError> {
    let family = Family::Tag36h11;
    let cells = ids.iter().map(|&id| family.cells(id)).collect::<Result<Vec<_>, _>>()?;
    let h = &h.0;
    let pitch = side * 1.5;
    let rows = ids.len().div_ceil(3) as f64;
    let origin = side; // the sheet's first tag starts here, inside a white margin
    let inv = invert(h);
    let shade = |x: f64, y: f64| -> f64 {
        let (cx, cy) = ((x - origin) / pitch, (y - origin) / pitch);
        if cx < 0.0 || cy < 0.0 || cx >= 3.0 || cy >= rows {
            return 1.0;
        }
        let k = cy as usize * 3 + cx as usize;
        let (fx, fy) = ((cx.fract() * pitch) / side, (cy.fract() * pitch) / side);
        if k >= cells.len() || fx >= 1.0 || fy >= 1.0 {
            return 1.0;
        }
        let c = &cells[k];
        let n = f64::from(c.width());
        if c.white((fx * n) as u32, (fy * n) as u32).unwrap() { 1.0 } else { 0.0 }
    };
    let mut img = vec![0u8; (w * ht) as usize];
    const S: u32 = 8;
    for v in 0..ht {
        for u in 0..w {
            let mut sum = 0.0;
            for sy in 0..S {
                for sx in 0..S {
                    // Pixel (u, v)'s centre is at (u, v): it spans u - 0.5 to u + 0.5.
                    // An n-rooks pattern: 64 distinct columns and rows, so an edge near a pixel
                    // axis is not quantised to eighths of a pixel, as a square grid would.
                    let pu = f64::from(u) - 0.5 + (f64::from(S * sx + sy) + 0.5) / f64::from(S * S);
                    let pv = f64::from(v) - 0.5 + (f64::from(S * sy + sx) + 0.5) / f64::from(S * S);
                    let (x, y) = apply(&inv, pu, pv);
                    sum += shade(x, y);
                }
            }
            img[(v * w + u) as usize] = (30.0 + 200.0 * sum / f64::from(S * S)).round() as u8;
        }
    }
    let truth: Vec<Drawn> = ids
        .iter()
        .enumerate()
        .map(|(k, &id)| {
            let (x0, y0) = (origin + (k % 3) as f64 * pitch, origin + (k / 3) as f64 * pitch);
            let corner = |x: f64, y: f64| {
                let (u, v) = apply(h, x, y);
                [u, v]
            };
            Drawn {
                id,
                corners: [corner(x0, y0 + side), corner(x0 + side, y0 + side), corner(x0 + side, y0), corner(x0, y0)],
            }
        })
        .collect();
    Ok((img, truth))
}

fn apply(h: &[[f64; 3]; 3], x: f64, y: f64) -> (f64, f64) {
    let w = h[2][0] * x + h[2][1] * y + h[2][2];
    ((h[0][0] * x + h[0][1] * y + h[0][2]) / w, (h[1][0] * x + h[1][1] * y + h[1][2]) / w)
}

fn invert(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let [[a, b, c], [d, e, f], [g, h, i]] = *m;
    let det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    [
        [(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
        [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
        [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det],
    ]
}
