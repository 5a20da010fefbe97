//! Plane geometry for drawing: convex hulls, clipping to the view, and
//! the zero contour of a function on a grid (marching squares).

/// A point in the view plane (horizontal, vertical), metres.
pub(crate) type P2 = (f64, f64);

/// The view rectangle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    pub(crate) h0: f64,
    pub(crate) h1: f64,
    pub(crate) v0: f64,
    pub(crate) v1: f64,
}

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// The convex hull, counter-clockwise (Andrew's monotone chain).
pub(crate) fn hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut out: Vec<P2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &P2>> =
            if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], p) <= 0.0 {
                out.pop();
            }
            out.push(p);
        }
        out.pop();
    }
    out
}

/// Clips a closed polygon to the rectangle (Sutherland-Hodgman).
pub(crate) fn clip_polygon(poly: &[P2], r: &Rect) -> Vec<P2> {
    let mut out = poly.to_vec();
    // Signed distance inside each side of the rectangle.
    let sides: [fn(P2, &Rect) -> f64; 4] = [|p, r| p.0 - r.h0, |p, r| r.h1 - p.0, |p, r| p.1 - r.v0, |p, r| r.v1 - p.1];
    for inside in sides {
        if out.is_empty() {
            break;
        }
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (a, b) = (input[i], input[(i + 1) % input.len()]);
            let (da, db) = (inside(a, r), inside(b, r));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            }
        }
    }
    out
}

/// Clips a segment to the rectangle (Liang-Barsky); `None` when it misses.
pub(crate) fn clip_segment(a: P2, b: P2, r: &Rect) -> Option<(P2, P2)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - r.h0), (dx, r.h1 - a.0), (-dy, a.1 - r.v0), (dy, r.v1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// Segments of the zero contour of `f` sampled on an `n_h` x `n_v` grid over `r`.
pub(crate) fn zero_contour(f: impl Fn(P2) -> f64, r: &Rect, n_h: usize, n_v: usize) -> Vec<(P2, P2)> {
    let at = |i: usize, j: usize| {
        (r.h0 + (r.h1 - r.h0) * i as f64 / (n_h - 1) as f64, r.v0 + (r.v1 - r.v0) * j as f64 / (n_v - 1) as f64)
    };
    let values: Vec<f64> = (0..n_v).flat_map(|j| (0..n_h).map(move |i| (i, j))).map(|(i, j)| f(at(i, j))).collect();
    let val = |i: usize, j: usize| values[j * n_h + i];
    let mut segments = Vec::new();
    for j in 0..n_v - 1 {
        for i in 0..n_h - 1 {
            // Corners counter-clockwise from the lower left.
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v = c.map(|(a, b)| val(a, b));
            let p = c.map(|(a, b)| at(a, b));
            let mut crossings = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (k, (k + 1) % 4);
                if (v[a] >= 0.0) != (v[b] >= 0.0) {
                    let t = v[a] / (v[a] - v[b]);
                    crossings.push((p[a].0 + t * (p[b].0 - p[a].0), p[a].1 + t * (p[b].1 - p[a].1)));
                }
            }
            // Two crossings: one segment; four (a saddle): pair them around the cell.
            for pair in crossings.chunks_exact(2) {
                segments.push((pair[0], pair[1]));
            }
        }
    }
    segments
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_an_inner_point() {
        let h = hull(vec![(0.0, 0.0), (1.0, 0.0), (0.5, 0.5), (1.0, 1.0), (0.0, 1.0)]);
        assert_eq!(h, vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    }

    #[test]
    fn clipping_keeps_what_is_inside() {
        let r = Rect { h0: 0.0, h1: 1.0, v0: 0.0, v1: 1.0 };
        let c = clip_polygon(&[(-1.0, 0.5), (2.0, 0.5), (2.0, 0.6), (-1.0, 0.6)], &r);
        assert!(c.iter().all(|p| (0.0..=1.0).contains(&p.0)));
        assert_eq!(clip_segment((-1.0, 0.5), (2.0, 0.5), &r), Some(((0.0, 0.5), (1.0, 0.5))));
        assert_eq!(clip_segment((-1.0, 2.0), (2.0, 2.0), &r), None);
    }

    #[test]
    fn contour_of_a_circle_lies_on_it() {
        let r = Rect { h0: -1.0, h1: 1.0, v0: -1.0, v1: 1.0 };
        let segs = zero_contour(|(x, y)| 0.5 - (x * x + y * y).sqrt(), &r, 101, 101);
        assert!(segs.len() > 50);
        for (a, b) in segs {
            for p in [a, b] {
                assert!(((p.0 * p.0 + p.1 * p.1).sqrt() - 0.5).abs() < 1e-3);
            }
        }
    }
}
