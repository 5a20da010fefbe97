//! Recorded frames at 1/2 or 1/4 of their size, for recordings that must stay small: colour
//! averaged over each block, depth sampled (an average across an object's edge would invent a
//! depth between the object and what is behind it).

/// The frame `data` (`width` x `height`, rows `stride` bytes apart) at 1/`factor` of its size
/// into `out`; returns the new width and height. `bytes_per_px` is 3 (RGB8) or 2 (u16 depth).
pub fn downscale(
    data: &[u8],
    (width, height, stride): (u32, u32, u32),
    bytes_per_px: usize,
    factor: u32,
    out: &mut Vec<u8>,
) -> (u32, u32) {
    let (w, h, f) = (width / factor, height / factor, factor as usize);
    out.clear();
    out.reserve(w as usize * h as usize * bytes_per_px);
    for y in 0..h as usize {
        for x in 0..w as usize {
            let at = |dy: usize, dx: usize| (y * f + dy) * stride as usize + (x * f + dx) * bytes_per_px;
            if bytes_per_px == 2 {
                let i = at(0, 0);
                out.extend_from_slice(&data[i..i + 2]);
            } else {
                for c in 0..bytes_per_px {
                    let sum: usize = (0..f)
                        .flat_map(|dy| (0..f).map(move |dx| (dy, dx)))
                        .map(|(dy, dx)| usize::from(data[at(dy, dx) + c]))
                        .sum();
                    out.push(((sum + f * f / 2) / (f * f)) as u8);
                }
            }
        }
    }
    (w, h)
}

/// The pinhole intrinsics `[fx, fy, cx, cy]` of the downscaled image (pixel centres at +0.5).
pub fn scale_intrinsics([fx, fy, cx, cy]: [f64; 4], factor: u32) -> [f64; 4] {
    let f = f64::from(factor);
    [fx / f, fy / f, (cx + 0.5) / f - 0.5, (cy + 0.5) / f - 0.5]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_is_averaged_and_depth_sampled() {
        // 4x2 RGB with 2 bytes of row padding; halved: 2x1.
        let rgb: Vec<u8> = vec![
            0, 10, 20, 2, 10, 20, 100, 0, 0, 100, 0, 0, 9, 9, //
            2, 10, 20, 0, 10, 20, 100, 0, 0, 100, 0, 4, 9, 9,
        ];
        let mut out = Vec::new();
        assert_eq!(downscale(&rgb, (4, 2, 14), 3, 2, &mut out), (2, 1));
        assert_eq!(out, vec![1, 10, 20, 100, 0, 1]);
        let depth: Vec<u8> = [1000u16, 0, 3000, 4000, 5, 6, 7, 8].iter().flat_map(|d| d.to_ne_bytes()).collect();
        assert_eq!(downscale(&depth, (4, 2, 8), 2, 2, &mut out), (2, 1));
        let d: Vec<u16> = out.chunks(2).map(|b| u16::from_ne_bytes([b[0], b[1]])).collect();
        assert_eq!(d, vec![1000, 3000]);
    }

    #[test]
    fn intrinsics_follow_the_pixel_grid() {
        // The centre of pixel (1, 1) of a 2x-downscaled image is the corner shared by (2..4, 2..4).
        assert_eq!(scale_intrinsics([400.0, 400.0, 319.5, 239.5], 2), [200.0, 200.0, 159.5, 119.5]);
    }
}
