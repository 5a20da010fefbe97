//! The detector on hand-made images whose answer is known exactly, its
//! input checks, and a property test against a plain flood fill.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use reachline_detect::{Blob, Class, ColourBlobs, ColourBlobsSpec, Connectivity, DetectError};

const GREY: [u8; 3] = [96, 96, 96];
const RED: [u8; 3] = [220, 30, 30];
const GREEN: [u8; 3] = [30, 200, 60];
const BLUE: [u8; 3] = [40, 70, 220];

fn shipped_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/detectors/colour_blobs.toml")
}

/// The shipped file at a fixed stride 2, what its `samples_across = 320` gives at 640x480: the
/// images here are far narrower, and their answers are worked out for stride 2.
fn shipped() -> ColourBlobsSpec {
    let spec = reachline_detect::file::load(&shipped_path()).unwrap();
    assert_eq!(spec.stride_for(640), 2);
    ColourBlobsSpec { stride: 2, samples_across: None, ..spec }
}

fn detector(edit: impl FnOnce(&mut ColourBlobsSpec)) -> ColourBlobs {
    let mut spec = shipped();
    edit(&mut spec);
    ColourBlobs::new(spec).unwrap()
}

/// A packed `w x h` image of one colour.
fn image(w: u32, h: u32, rgb: [u8; 3]) -> Vec<u8> {
    rgb.repeat((w * h) as usize)
}

/// Paints the pixels `u0..=u1`, `v0..=v1`.
fn paint(img: &mut [u8], w: u32, (u0, u1): (u32, u32), (v0, v1): (u32, u32), rgb: [u8; 3]) {
    for v in v0..=v1 {
        for u in u0..=u1 {
            let i = ((v * w + u) * 3) as usize;
            img[i..i + 3].copy_from_slice(&rgb);
        }
    }
}

fn run(det: &mut ColourBlobs, img: &[u8], w: u32, h: u32) -> Vec<Blob> {
    let mut out = Vec::new();
    det.detect(img, w, h, w * 3, &mut out).unwrap();
    out
}

fn boxed(b: &Blob) -> [f64; 6] {
    [b.u, b.v, b.box_min_u, b.box_min_v, b.box_max_u, b.box_max_v]
}

#[test]
fn blank_and_grey_images_give_nothing() {
    let mut det = detector(|_| {});
    let (w, h) = (160, 120);
    for fill in [[0, 0, 0], GREY, [255, 255, 255], [40, 44, 52], [112, 112, 112]] {
        assert!(run(&mut det, &image(w, h, fill), w, h).is_empty(), "{fill:?}");
    }
    // A checkerboard of the world's two floor greys on the world's background.
    let mut img = image(w, h, [40, 44, 52]);
    for k in 0..8 {
        paint(&mut img, w, (k * 20, k * 20 + 19), (60, 119), if k % 2 == 0 { GREY } else { [112, 112, 112] });
    }
    assert!(run(&mut det, &img, w, h).is_empty());
    // Reddish but too dark or too pale: chroma (max - min) 20 and 30, below the floor of 40.
    paint(&mut img, w, (10, 40), (10, 40), [30, 10, 10]);
    paint(&mut img, w, (50, 80), (10, 40), [200, 170, 170]);
    assert!(run(&mut det, &img, w, h).is_empty());
}

#[test]
fn two_squares_give_exact_centroids_and_boxes() {
    let (w, h) = (64, 48);
    let mut img = image(w, h, GREY);
    paint(&mut img, w, (4, 13), (6, 15), RED);
    paint(&mut img, w, (40, 49), (20, 29), [110, 15, 15]); // the same red at half brightness
    // Stride 2 samples the even pixels: columns 4, 6, .., 12 and rows 6, .., 14 of the first.
    let blobs = run(&mut detector(|_| {}), &img, w, h);
    assert_eq!(blobs.len(), 2, "{blobs:?}");
    assert_eq!(boxed(&blobs[0]), [8.0, 10.0, 4.0, 6.0, 12.0, 14.0]);
    assert_eq!(boxed(&blobs[1]), [44.0, 24.0, 40.0, 20.0, 48.0, 28.0]);
    for b in &blobs {
        assert_eq!((b.class, b.pixels), (1, 25));
        assert!(b.score > 0.999, "{b:?}"); // exactly the reference chromaticity
    }
    // Stride 1 sees every pixel: the centroid is the square's centre, between pixel centres.
    let blobs = run(&mut detector(|s| s.stride = 1), &img, w, h);
    assert_eq!(blobs.len(), 2);
    assert_eq!(boxed(&blobs[0]), [8.5, 10.5, 4.0, 6.0, 13.0, 15.0]);
    assert_eq!(boxed(&blobs[1]), [44.5, 24.5, 40.0, 20.0, 49.0, 29.0]);
    assert_eq!(blobs[0].pixels, 100);
}

/// With `samples_across`, a frame twice as wide is sampled twice as sparsely:
/// the same scene at 64x48 and 128x96 gives the same samples per blob, and
/// the result is that of the stride it derives.
#[test]
fn samples_across_keeps_the_samples_per_blob_whatever_the_resolution() {
    let mut across = detector(|s| s.samples_across = Some(32));
    let mut found = Vec::new();
    for scale in [1u32, 2] {
        let (w, h) = (64 * scale, 48 * scale);
        let mut img = image(w, h, GREY);
        paint(&mut img, w, (4 * scale, 14 * scale - 1), (6 * scale, 16 * scale - 1), RED);
        let blobs = run(&mut across, &img, w, h);
        let fixed = run(&mut detector(|s| s.stride = 2 * scale), &img, w, h);
        assert_eq!(blobs, fixed, "{w}x{h}");
        assert_eq!(blobs.len(), 1, "{w}x{h}: {blobs:?}");
        found.push((blobs[0].pixels, blobs[0].u / f64::from(scale), blobs[0].v / f64::from(scale)));
    }
    assert_eq!(found[0], found[1]);
}

#[test]
fn classes_ids_and_scores() {
    let (w, h) = (96, 32);
    let mut img = image(w, h, GREY);
    paint(&mut img, w, (0, 9), (0, 9), GREEN);
    paint(&mut img, w, (10, 19), (0, 9), BLUE); // touching the green square: still two blobs
    paint(&mut img, w, (40, 49), (0, 9), [220, 36, 24]); // red, off its reference by 0.03 in chromaticity
    paint(&mut img, w, (60, 69), (0, 9), [220, 60, 30]); // orange: 0.12 from red, beyond the 0.05 tolerance
    let blobs = run(&mut detector(|_| {}), &img, w, h);
    let classes: Vec<u16> = blobs.iter().map(|b| b.class).collect();
    assert_eq!(classes, [2, 3, 1], "{blobs:?}");
    assert!(blobs[0].score > 0.999 && blobs[1].score > 0.999);
    // d = |(220, 36, 24) / 280 - (220, 30, 30) / 280| = sqrt(72) / 280: score 1 - d / 0.05.
    let d = 72f64.sqrt() / 280.0;
    assert!((f64::from(blobs[2].score) - (1.0 - d / 0.05)).abs() < 1e-4, "{}", blobs[2].score);
}

#[test]
fn connectivity_decides_whether_diagonal_neighbours_join() {
    let (w, h) = (32, 32);
    let mut img = image(w, h, GREY);
    paint(&mut img, w, (0, 9), (0, 9), RED);
    paint(&mut img, w, (10, 19), (10, 19), RED); // touches the first at a corner only
    let eight = run(&mut detector(|s| s.stride = 1), &img, w, h);
    assert_eq!(eight.len(), 1);
    assert_eq!((eight[0].pixels, eight[0].u, eight[0].v), (200, 9.5, 9.5));
    let four = run(
        &mut detector(|s| {
            s.stride = 1;
            s.connectivity = Connectivity::Four;
        }),
        &img,
        w,
        h,
    );
    assert_eq!(four.len(), 2);
}

#[test]
fn a_u_shape_is_one_blob() {
    // Two arms that only meet at the bottom: the labelling must merge them late.
    let (w, h) = (40, 40);
    let mut img = image(w, h, GREY);
    paint(&mut img, w, (2, 5), (2, 30), RED);
    paint(&mut img, w, (20, 23), (2, 30), RED);
    paint(&mut img, w, (2, 23), (31, 34), RED);
    let blobs = run(&mut detector(|s| s.stride = 1), &img, w, h);
    assert_eq!(blobs.len(), 1, "{blobs:?}");
    assert_eq!(blobs[0].pixels, 2 * 4 * 29 + 22 * 4);
    assert_eq!(
        [blobs[0].box_min_u, blobs[0].box_min_v, blobs[0].box_max_u, blobs[0].box_max_v],
        [2.0, 2.0, 23.0, 34.0]
    );
}

#[test]
fn max_detections_keeps_the_largest_in_a_fixed_order() {
    let (w, h) = (200, 40);
    let mut img = image(w, h, GREY);
    // Side lengths 4, 12, 8, 12, 6 (stride 1): pixels 16, 144, 64, 144, 36.
    for (k, side) in [4u32, 12, 8, 12, 6].into_iter().enumerate() {
        let u0 = 2 + k as u32 * 30;
        paint(&mut img, w, (u0, u0 + side - 1), (2, 1 + side), if k % 2 == 0 { RED } else { BLUE });
    }
    let all = run(&mut detector(|s| s.stride = 1), &img, w, h);
    let sizes: Vec<u32> = all.iter().map(|b| b.pixels).collect();
    assert_eq!(sizes, [144, 144, 64, 36, 16]);
    // Equal sizes: the one whose first pixel comes first in raster order (here the leftmost).
    assert!(all[0].u < all[1].u);
    let three = run(
        &mut detector(|s| {
            s.stride = 1;
            s.max_detections = 3;
        }),
        &img,
        w,
        h,
    );
    assert_eq!(three, all[..3]);
    // min_pixels drops the small ones before the cut.
    let big = run(
        &mut detector(|s| {
            s.stride = 1;
            s.min_pixels = 64;
        }),
        &img,
        w,
        h,
    );
    assert_eq!(big, all[..3]);
}

#[test]
fn a_region_of_a_larger_buffer_and_odd_sizes() {
    // 63 x 31 at stride 2: the last sampled column is 62 and the last row 30.
    let (w, h) = (63u32, 31u32);
    let mut img = image(w, h, GREY);
    paint(&mut img, w, (50, 62), (20, 30), RED);
    let mut det = detector(|_| {});
    let packed = run(&mut det, &img, w, h);
    assert_eq!(packed.len(), 1);
    assert_eq!(boxed(&packed[0])[2..], [50.0, 20.0, 62.0, 30.0]);
    // The same rows 200 bytes apart with red padding, which must not be read; the
    // buffer ends where the last row does.
    let stride_bytes = 200u32;
    let mut roi = vec![0u8; ((h - 1) * stride_bytes + w * 3) as usize];
    for (k, b) in roi.iter_mut().enumerate() {
        *b = RED[k % 3];
    }
    for v in 0..h as usize {
        let row = &img[v * w as usize * 3..][..w as usize * 3];
        roi[v * stride_bytes as usize..][..w as usize * 3].copy_from_slice(row);
    }
    let mut out = Vec::new();
    det.detect(&roi, w, h, stride_bytes, &mut out).unwrap();
    assert_eq!(out, packed);
}

#[test]
fn scratch_is_reset_between_frames() {
    let (w, h) = (64, 48);
    let mut a = image(w, h, GREY);
    paint(&mut a, w, (4, 13), (6, 15), RED);
    let mut b = image(w, h, GREEN);
    paint(&mut b, w, (20, 30), (20, 30), BLUE);
    let mut det = detector(|_| {});
    let first = run(&mut det, &a, w, h);
    assert_eq!(run(&mut det, &b, w, h).len(), 2);
    assert_eq!(run(&mut det, &a, w, h), first);
}

#[test]
fn bad_images_are_typed_errors_and_leave_out_empty() {
    let mut det = detector(|_| {});
    let img = image(8, 4, RED);
    let stale = run(&mut det, &img, 8, 4);
    assert_eq!(stale.len(), 1);
    let mut out = stale.clone();
    let e = det.detect(&img, 0, 4, 24, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::EmptyImage { width: 0, height: 4 }), "{e}");
    assert!(out.is_empty());
    let e = det.detect(&img, 8, 0, 24, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::EmptyImage { width: 8, height: 0 }), "{e}");
    let e = det.detect(&img, 8, 4, 23, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::RowStride { stride_bytes: 23, width: 8, row_bytes: 24 }), "{e}");
    assert!(e.to_string().contains("row stride 23"), "{e}");
    let e = det.detect(&img[..95], 8, 4, 24, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::BufferTooShort { len: 95, needed: 96, .. }), "{e}");
    assert!(e.to_string().contains("needs 96"), "{e}");
    // A huge claimed size is a typed error, not an overflow or an allocation.
    let e = det.detect(&img, u32::MAX, u32::MAX, u32::MAX, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::RowStride { .. }), "{e}");
    let e = det.detect(&img, u32::MAX / 3, u32::MAX, u32::MAX, &mut out).unwrap_err();
    assert!(matches!(e, DetectError::BufferTooShort { .. }), "{e}");
    assert!(out.is_empty());
}

#[test]
fn a_bad_spec_names_its_key() {
    fn class(name: &str, id: u16, rgb: [u8; 3]) -> Class {
        Class { name: name.into(), id, rgb }
    }
    type Edit = Box<dyn Fn(&mut ColourBlobsSpec)>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(|s| s.classes.clear()), "top level", "class"),
        (Box::new(|s| s.stride = 0), "top level", "stride"),
        (Box::new(|s| s.min_pixels = 0), "top level", "min_pixels"),
        (Box::new(|s| s.tolerance = 0.0), "top level", "tolerance"),
        (Box::new(|s| s.tolerance = f64::NAN), "top level", "tolerance"),
        (Box::new(|s| s.tolerance = 0.6), "top level", "tolerance"),
        (Box::new(|s| s.min_chroma = 0), "top level", "min_chroma"),
        (Box::new(|s| s.max_detections = 0), "top level", "max_detections"),
        (Box::new(|s| s.max_detections = 129), "top level", "max_detections"),
        (Box::new(|s| s.classes.push(class("red_ball", 9, RED))), "class[5] (red_ball)", "name"),
        (Box::new(|s| s.classes.push(class("extra", 2, RED))), "class[5] (extra)", "id"),
        (Box::new(|s| s.classes[1].id = 0), "class[1] (green_ball)", "id"),
        (Box::new(|s| s.classes[0].name.clear()), "class[0] ()", "name"),
        (Box::new(|s| s.classes[2].rgb = [120, 100, 90]), "class[2] (blue_box)", "rgb"),
        (Box::new(|s| s.classes = (1..=65).map(|k| class(&format!("c{k}"), k, RED)).collect()), "top level", "class"),
    ];
    for (edit, entry, key) in cases {
        let mut spec = shipped();
        edit(&mut spec);
        let e = ColourBlobs::new(spec).unwrap_err();
        match &e {
            DetectError::Spec { entry: got_entry, key: got_key, .. } => {
                assert_eq!((got_entry.as_str(), *got_key), (entry, key), "{e}");
            }
            other => panic!("expected a spec error for {key}, got {other}"),
        }
        assert!(e.to_string().contains(&format!("key `{key}`")), "{e}");
    }
}

/// What the detector should report, by brute force: classes from a palette
/// whose answer is known, flood fill on the sampled grid, stats per group.
fn reference(img: &[u8], w: u32, h: u32, spec: &ColourBlobsSpec, class_of: impl Fn([u8; 3]) -> u16) -> Vec<Blob> {
    let s = spec.stride;
    let (gw, gh) = (w.div_ceil(s) as i64, h.div_ceil(s) as i64);
    let label = |i: i64, j: i64| {
        let p = (((j * i64::from(s)) * i64::from(w) + i * i64::from(s)) * 3) as usize;
        class_of([img[p], img[p + 1], img[p + 2]])
    };
    let mut seen = vec![false; (gw * gh) as usize];
    let mut out = Vec::new();
    let neighbours: &[(i64, i64)] = match spec.connectivity {
        Connectivity::Four => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
        Connectivity::Eight => &[(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)],
    };
    for j0 in 0..gh {
        for i0 in 0..gw {
            let class = label(i0, j0);
            if class == 0 || seen[(j0 * gw + i0) as usize] {
                continue;
            }
            seen[(j0 * gw + i0) as usize] = true;
            let mut stack = vec![(i0, j0)];
            let (mut n, mut su, mut sv) = (0u32, 0i64, 0i64);
            let mut bx = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
            while let Some((i, j)) = stack.pop() {
                n += 1;
                su += i;
                sv += j;
                bx = [bx[0].min(i), bx[1].min(j), bx[2].max(i), bx[3].max(j)];
                for (di, dj) in neighbours {
                    let (a, b) = (i + di, j + dj);
                    if a >= 0 && b >= 0 && a < gw && b < gh && !seen[(b * gw + a) as usize] && label(a, b) == class {
                        seen[(b * gw + a) as usize] = true;
                        stack.push((a, b));
                    }
                }
            }
            if n >= spec.min_pixels {
                let sf = f64::from(s);
                out.push(Blob {
                    class,
                    u: su as f64 / f64::from(n) * sf,
                    v: sv as f64 / f64::from(n) * sf,
                    box_min_u: bx[0] as f64 * sf,
                    box_min_v: bx[1] as f64 * sf,
                    box_max_u: bx[2] as f64 * sf,
                    box_max_v: bx[3] as f64 * sf,
                    score: 1.0,
                    pixels: n,
                });
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Random rectangles and scattered pixels of reference colours (at full or
    /// reduced brightness) and of floor greys: the detector's blobs are the
    /// flood fill's, for every stride and connectivity.
    #[test]
    fn blobs_match_a_flood_fill(
        w in 1u32..140,
        h in 1u32..40,
        stride in 1u32..5,
        eight in any::<bool>(),
        min_pixels in 1u32..4,
        rects in prop::collection::vec((0u32..140, 0u32..40, 1u32..30, 1u32..12, 0usize..6), 0..8),
        dots in prop::collection::vec((0u32..140, 0u32..40, 0usize..6), 0..40),
    ) {
        // Palette: grey, red, half red, green, blue, the lighter floor grey.
        let palette = [GREY, RED, [110, 15, 15], GREEN, BLUE, [112, 112, 112]];
        let class_of = |p: [u8; 3]| match p {
            [220, 30, 30] | [110, 15, 15] => 1,
            [30, 200, 60] => 2,
            [40, 70, 220] => 3,
            _ => 0,
        };
        let mut img = image(w, h, GREY);
        for (u, v, rw, rh, c) in rects {
            if u < w && v < h {
                paint(&mut img, w, (u, (u + rw - 1).min(w - 1)), (v, (v + rh - 1).min(h - 1)), palette[c]);
            }
        }
        for (u, v, c) in dots {
            if u < w && v < h {
                paint(&mut img, w, (u, u), (v, v), palette[c]);
            }
        }
        let spec = ColourBlobsSpec {
            stride,
            min_pixels,
            connectivity: if eight { Connectivity::Eight } else { Connectivity::Four },
            ..shipped()
        };
        let mut det = ColourBlobs::new(spec.clone()).unwrap();
        let mut got = Vec::new();
        det.detect(&img, w, h, w * 3, &mut got).unwrap();
        // The reference finds groups in raster order of their first sample, the
        // detector's tie-break, so a stable sort gives the detector's order.
        let mut want = reference(&img, w, h, &spec, class_of);
        want.sort_by_key(|b| std::cmp::Reverse(b.pixels));
        want.truncate(spec.max_detections);
        prop_assert!(got.len() == want.len(), "got {:?}\nwant {:?}", got, want);
        for (g, r) in got.iter().zip(&want) {
            prop_assert_eq!(boxed(g), boxed(r));
            prop_assert_eq!((g.class, g.pixels), (r.class, r.pixels));
            prop_assert!(g.score > 0.999);
        }
    }
}
