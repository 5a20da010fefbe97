//! Sub-pixel corners of a dark square on a light ground, from its four edges.
//!
//! The library's edge fit lands about 0.1 px outside a square's true edges. Here each edge is
//! sampled across, at points along it, and placed at the centroid of the profile's rising
//! gradient: a camera's pixel is the mean of the light over its area, and for such pixels,
//! interpolated linearly between centres, that centroid is the edge itself wherever it falls
//! between pixel centres (the halfway crossing is off by up to 0.1 px, and the amount of light
//! in the profile depends on how well the two levels are known). A line through those points
//! per edge, and the corners where neighbouring lines meet.

use crate::Gray;

/// Samples along each edge (away from its ends, where the neighbouring edges and, on an
/// AprilGrid, the corner squares are).
const ALONG: usize = 24;
/// The edge's middle part that is sampled.
const ALONG_FROM: f64 = 0.15;
/// A corner that moves further than this is left where the library put it.
const MAX_MOVE_PX: f64 = 1.5;
/// Less contrast than this between the sides of an edge sample, and it is not used.
const MIN_CONTRAST: f64 = 20.0;

/// The square's corners, refined; a corner whose edges cannot be measured (too short, too
/// little contrast, off the image) stays as given. `corners` go round the square in order.
pub fn corners(image: &Gray<'_>, corners: &[[f64; 2]; 4]) -> [[f64; 2]; 4] {
    let centre = corners.iter().fold([0.0, 0.0], |a, c| [a[0] + c[0] / 4.0, a[1] + c[1] / 4.0]);
    let lines: Vec<Option<Line>> = (0..4).map(|i| edge(image, corners[i], corners[(i + 1) % 4], centre)).collect();
    let mut out = *corners;
    for (i, c) in out.iter_mut().enumerate() {
        // Corner i is where the edge into it (i - 1 -> i) meets the edge out of it (i -> i + 1).
        if let (Some(a), Some(b)) = (&lines[(i + 3) % 4], &lines[i])
            && let Some(p) = a.meet(b)
            && (p[0] - c[0]).hypot(p[1] - c[1]) <= MAX_MOVE_PX
        {
            *c = p;
        }
    }
    out
}

/// A line `n · p = d` with a unit normal.
struct Line {
    n: [f64; 2],
    d: f64,
}

impl Line {
    fn meet(&self, o: &Line) -> Option<[f64; 2]> {
        let det = self.n[0] * o.n[1] - self.n[1] * o.n[0];
        if det.abs() < 1e-6 {
            return None;
        }
        Some([(self.d * o.n[1] - o.d * self.n[1]) / det, (self.n[0] * o.d - o.n[0] * self.d) / det])
    }
}

/// The edge from `a` to `b` of the square centred at `centre`: its half-intensity points,
/// fitted with a line (total least squares).
fn edge(image: &Gray<'_>, a: [f64; 2], b: [f64; 2], centre: [f64; 2]) -> Option<Line> {
    let t = [b[0] - a[0], b[1] - a[1]];
    let len = t[0].hypot(t[1]);
    if len < 8.0 {
        return None;
    }
    let t = [t[0] / len, t[1] / len];
    // The normal pointing out of the square, onto the light side.
    let mut n = [-t[1], t[0]];
    let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    if n[0] * (mid[0] - centre[0]) + n[1] * (mid[1] - centre[1]) < 0.0 {
        n = [-n[0], -n[1]];
    }
    // Far enough to reach both flat sides of the blurred step, near enough to stay in the
    // tag's border cell (an eighth of the edge) and in the light gap beside it.
    let reach = (len / 10.0).clamp(1.5, 4.0);
    let step = 0.25;
    let steps = (2.0 * reach / step) as usize;
    let mut points = Vec::with_capacity(ALONG);
    for k in 0..ALONG {
        let s = ALONG_FROM + (1.0 - 2.0 * ALONG_FROM) * (k as f64 + 0.5) / ALONG as f64;
        let p = [a[0] + t[0] * len * s, a[1] + t[1] * len * s];
        let at = |o: f64| image.sample(p[0] + n[0] * o, p[1] + n[1] * o);
        let profile: Option<Vec<f64>> = (0..=steps).map(|j| at(-reach + j as f64 * step)).collect();
        let Some(profile) = profile else { continue };
        let dark = profile[..4].iter().sum::<f64>() / 4.0;
        let light = profile[steps - 3..].iter().sum::<f64>() / 4.0;
        if light - dark < MIN_CONTRAST {
            continue;
        }
        // The centroid of the rising gradient: for a camera's pixels (each the mean of the
        // light over its area) interpolated linearly between centres, it is the edge itself,
        // wherever the edge falls between pixel centres and whatever the two levels are. Only
        // rising steps count, so a white data cell behind the border does not pull it inward.
        let (mut moment, mut mass) = (0.0, 0.0);
        for (j, w) in profile.windows(2).enumerate() {
            let g = (w[1] - w[0]).max(0.0);
            moment += g * (-reach + step * (j as f64 + 0.5));
            mass += g;
        }
        if mass <= 0.0 {
            continue;
        }
        let o = moment / mass;
        if o.abs() < reach - 1.0 {
            points.push([p[0] + n[0] * o, p[1] + n[1] * o]);
        }
    }
    if points.len() < ALONG / 2 {
        return None;
    }
    let m = points.len() as f64;
    let c = points.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0] / m, s[1] + p[1] / m]);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in &points {
        let (x, y) = (p[0] - c[0], p[1] - c[1]);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    // The direction of least spread is the normal.
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy) + std::f64::consts::FRAC_PI_2;
    let normal = [angle.cos(), angle.sin()];
    Some(Line { n: normal, d: normal[0] * c[0] + normal[1] * c[1] })
}
