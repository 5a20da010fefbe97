//! The shipped detector on frames of the shipped default world, scored
//! against the world's own geometry: every sampled pixel is labelled by
//! casting its ray (`World::cast`, f64, independent of the rendered
//! colours), the labels are grouped by a plain flood fill, and the
//! detector's blobs must be exactly those groups; every visible object
//! whose silhouette is whole must be found at its true centre pixel.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use reachline_camera::Pixel;
use reachline_detect::{Blob, ColourBlobs};
use reachline_frames::{CameraOptical, Point, Stamp};
use reachline_world::{Shape, Surface, Trajectory, World};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One connected group of samples of one object, from the cast labels.
#[derive(Debug)]
struct Group {
    object: usize,
    samples: u32,
    u: f64,
    v: f64,
    /// Touches the image edge, or an 8-neighbour shows a nearer other object.
    cut: bool,
}

/// Per sample: the object its ray meets first (or none) and the depth there.
fn cast_labels(world: &World, t: Stamp, stride: u32) -> (Vec<Option<(usize, f64)>>, u32, u32) {
    let (w, h) = (world.camera().width(), world.camera().height());
    let (gw, gh) = (w.div_ceil(stride), h.div_ceil(stride));
    let mut labels = Vec::with_capacity((gw * gh) as usize);
    for j in 0..gh {
        for i in 0..gw {
            let px = Pixel::new(f64::from(i * stride), f64::from(j * stride));
            labels.push(world.cast(t, px).and_then(|hit| match hit.surface {
                Surface::Object(k) => Some((k, hit.depth_m)),
                Surface::Ground | Surface::Plate(_) => None,
            }));
        }
    }
    (labels, gw, gh)
}

/// 8-connected flood fill of the cast labels (the shipped config is 8-connected).
fn groups(labels: &[Option<(usize, f64)>], gw: u32, gh: u32, stride: u32) -> Vec<Group> {
    let (gw, gh) = (gw as i64, gh as i64);
    let at = |i: i64, j: i64| (i >= 0 && j >= 0 && i < gw && j < gh).then(|| labels[(j * gw + i) as usize]).flatten();
    let mut seen = vec![false; labels.len()];
    let mut out = Vec::new();
    for start in 0..labels.len() {
        let Some((object, _)) = labels[start] else { continue };
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut queue = VecDeque::from([start]);
        let (mut n, mut su, mut sv, mut cut) = (0u32, 0f64, 0f64, false);
        while let Some(p) = queue.pop_front() {
            let (i, j) = (p as i64 % gw, p as i64 / gw);
            let depth = labels[p].unwrap().1;
            n += 1;
            su += (i * stride as i64) as f64;
            sv += (j * stride as i64) as f64;
            cut |= i == 0 || j == 0 || i == gw - 1 || j == gh - 1;
            for (di, dj) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                match at(i + di, j + dj) {
                    Some((k, _)) if k == object => {
                        let q = ((j + dj) * gw + i + di) as usize;
                        if !seen[q] {
                            seen[q] = true;
                            queue.push_back(q);
                        }
                    }
                    Some((_, d)) if d < depth => cut = true, // another object in front of this one
                    _ => {}
                }
            }
        }
        out.push(Group { object, samples: n, u: su / f64::from(n), v: sv / f64::from(n), cut });
    }
    out
}

fn centre_error(b: &Blob, px: Pixel) -> f64 {
    (b.u - px.u).hypot(b.v - px.v)
}

/// Where a whole silhouette's centroid should be, and how far from it the
/// blob's may lie.
///
/// A sphere's outline is an ellipse whose centre is not the projection of
/// the sphere's centre: with the centre at `c` (optical frame) and radius
/// `r`, the cone of tangent rays `(x.c)^2 = (|c|^2 - r^2) |x|^2` is centred
/// at `(c_x c_z, c_y c_z) / (c_z^2 - r^2)` on the plane `z = 1`, the
/// centre's `(c_x, c_y) / c_z` pushed outwards by `1 / (1 - r^2 / c_z^2)`:
/// up to 2 px for a near ball at the image's side. The blob's centroid must
/// lie within `0.5 + stride / 4` px of that ellipse centre (1 px at stride
/// 2: the sampled lattice and the silhouette's pixel edges), so within that
/// plus the bias of the true centre pixel.
///
/// A box shows its top and one or two sides, and the centroid of that
/// outline is the projection of the box's centroid only in a symmetric
/// view; looking down at a yawed box it moves towards the near faces by
/// several percent of the box's size, so a box gets 10 % of its blob's
/// larger side about the true centre pixel.
fn expected_centre(
    world: &World,
    stride: u32,
    shape: &Shape,
    centre_c: Point<CameraOptical>,
    truth: Pixel,
    b: &Blob,
) -> (Pixel, f64) {
    match *shape {
        Shape::Sphere { radius_m } => {
            let c = centre_c.coords();
            let scale = c.z / (c.z * c.z - radius_m * radius_m);
            let ellipse = world.camera().project(&Point::<CameraOptical>::new(c.x * scale, c.y * scale, 1.0)).unwrap();
            (ellipse, 0.5 + f64::from(stride) / 4.0)
        }
        Shape::Box { .. } => (truth, 0.1 * (b.box_max_u - b.box_min_u).max(b.box_max_v - b.box_min_v)),
    }
}

/// Sixteen frames around the lap at stride 2 (the shipped file's at 640x480) and, for a few,
/// other strides: 1 (its own compiled copy), 3 (the generic one) and 9
/// (sample by sample, no prefilter).
fn cases(world: &World) -> Vec<(u64, u32)> {
    let lap_s = match world.spec().trajectory {
        Trajectory::Circle { period_s, .. } => period_s,
        _ => 24.0,
    };
    let frames = (lap_s * world.spec().frame_rate_hz).round() as u64;
    let at = |k: u64| k * frames / 16;
    let mut cases: Vec<(u64, u32)> = (0..16).map(|k| (at(k), 2)).collect();
    cases.extend([(at(0), 1), (at(6), 1), (at(3), 3), (at(10), 9)]);
    cases
}

#[test]
fn default_world_objects_are_found_at_their_true_centres() {
    let world = World::load(&root().join("config/worlds/default.toml")).unwrap();
    let shipped = reachline_detect::file::load(&root().join("config/detectors/colour_blobs.toml")).unwrap();
    let (w, h) = (world.camera().width(), world.camera().height());
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let mut blobs: Vec<Blob> = Vec::new();
    let objects = &world.spec().objects;
    // The shipped classes are the world's objects in order, ids from 1 (tests/file.rs checks it).
    let class_of = |object: usize| u16::try_from(object + 1).unwrap();
    let mut checked = vec![0usize; objects.len()];
    for (n, stride) in cases(&world) {
        let mut detector =
            ColourBlobs::new(reachline_detect::ColourBlobsSpec { stride, samples_across: None, ..shipped.clone() })
                .unwrap();
        let min_pixels = detector.spec().min_pixels;
        let t = world.frame_time(n);
        world.render(t, &mut rgb, &mut depth).unwrap();
        detector.detect(&rgb, w, h, w * 3, &mut blobs).unwrap();
        let (labels, gw, gh) = cast_labels(&world, t, stride);
        let all = groups(&labels, gw, gh, stride);

        // The blobs are exactly the objects' groups big enough to report: nothing
        // on the floor or the background, nothing missing. The rendered image
        // uses the camera's f32 ray table where `cast` uses f64, so a silhouette
        // pixel could in principle differ: allow 1 % of the samples.
        let mut expected: Vec<&Group> = all.iter().filter(|g| g.samples >= min_pixels).collect();
        assert_eq!(blobs.len(), expected.len(), "frame {n} stride {stride}: blobs {blobs:?}\ngroups {expected:?}");
        for b in &blobs {
            let slack = 1.0 + 0.01 * f64::from(b.pixels);
            let k = expected
                .iter()
                .position(|g| {
                    class_of(g.object) == b.class
                        && f64::from(g.samples.abs_diff(b.pixels)) <= slack
                        && (g.u - b.u).hypot(g.v - b.v) <= 0.5
                })
                .unwrap_or_else(|| panic!("frame {n} stride {stride}: blob {b:?} is no object's group: {expected:?}"));
            expected.swap_remove(k);
            assert!(b.score > 0.8 && b.score <= 1.0, "frame {n}: {b:?}");
        }

        // Every visible object whose silhouette is whole (one group, not cut by
        // the image edge or a nearer object) is one blob at its true centre.
        for o in world.truth(t).objects {
            let Some(view) = o.view() else { continue };
            let mine: Vec<&Group> = all.iter().filter(|g| g.object == o.index).collect();
            if mine.len() != 1 || mine[0].cut {
                continue;
            }
            let found: Vec<&Blob> = blobs.iter().filter(|b| b.class == class_of(o.index)).collect();
            assert_eq!(found.len(), 1, "frame {n}: {} should be one blob: {found:?}", objects[o.index].name);
            let shape = &objects[o.index].shape;
            let (expected, tolerance) = expected_centre(&world, stride, shape, o.centre_C, view.pixel, found[0]);
            let error = centre_error(found[0], expected);
            let bias = (expected.u - view.pixel.u).hypot(expected.v - view.pixel.v);
            assert!(
                error <= tolerance,
                "frame {n} stride {stride}: {} found at ({}, {}), {error:.2} px from {expected:?} (allowed \
                 {tolerance:.2}); the true centre pixel {:?} is {bias:.2} px from there",
                objects[o.index].name,
                found[0].u,
                found[0].v,
                view.pixel
            );
            checked[o.index] += 1;
        }
    }
    // Not vacuous: every object was whole and checked in several frames.
    for (o, n) in objects.iter().zip(&checked) {
        assert!(*n >= 5, "{} checked in only {n} frames", o.name);
    }
}
