//! reachline-apriltag against pupil-apriltags (PyPI), the Python bindings most robotics code
//! detects AprilTags with, on the same images: tags drawn here with exact area sampling, upright,
//! turned and in perspective, with and without sensor noise, written as PGM files that both read.
//!
//! - The same tags are found, and the library's own corners agree with pupil-apriltags' to
//!   0.1 px once the pixel conventions are matched (it puts the top-left pixel's centre at 0.5):
//!   this checks our binding, its options and the conversion.
//! - reachline's refined corners are within 0.1 px of where the tags were drawn, and closer than
//!   pupil-apriltags' (printed: how much the refinement buys).
//! - On frames the synthetic world renders of its calibration target (the AprilGrid printed on a
//!   plate on the floor, seen from the image calibration's lap), every tag both detectors find
//!   is the same, their corners agree, and ours land where the camera model projects the
//!   board's points.

#![allow(non_snake_case)] // monogram names (X_CT) are the convention

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use reachline_frames::{CameraOptical, Point};
use reachline_handeye::Board;
use reachline_world::{Plate, Texture, World};

use reachline_apriltag::detector::{Detector, DetectorOptions};
use reachline_apriltag::draw::{Homography, sheet};
use reachline_apriltag::{Family, Gray};
use serde_json::Value;
use support::{scratch, show, venv_python};

const W: u32 = 640;
const H: u32 = 480;

/// Gaussian noise of `sigma` grey levels, from a fixed seed (xorshift and Box-Muller).
fn add_noise(img: &mut [u8], sigma: f64, mut seed: u64) {
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for p in img.iter_mut() {
        let (a, b) = (uniform().max(1e-300), uniform());
        let n = (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos();
        *p = (f64::from(*p) + sigma * n).round().clamp(0.0, 255.0) as u8;
    }
}

fn write_pgm(path: &Path, img: &[u8]) {
    let mut bytes = format!("P5\n{W} {H}\n255\n").into_bytes();
    bytes.extend_from_slice(img);
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn agrees_with_pupil_apriltags_on_the_same_images() {
    let dir = scratch("apriltag-pupil");
    let ids = [0, 7, 42, 128, 300, 586];
    let turned = |deg: f64, tx: f64, ty: f64| {
        let (s, c) = deg.to_radians().sin_cos();
        [[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]]
    };
    let views = [
        ("upright", [[1.0, 0.0, 40.0], [0.0, 1.0, 60.0], [0.0, 0.0, 1.0]], 0.0),
        ("turned_30", turned(30.0, 200.0, 20.0), 0.0),
        ("turned_200", turned(200.0, 520.0, 420.0), 0.0),
        ("oblique", [[0.9, 0.15, 60.0], [-0.05, 0.8, 70.0], [0.0004, 0.0002, 1.0]], 0.0),
        ("upright_noisy", [[1.1, 0.02, 30.0], [-0.01, 1.1, 50.0], [0.0, 0.0, 1.0]], 2.0),
        ("upright_clean", [[1.1, 0.02, 30.0], [-0.01, 1.1, 50.0], [0.0, 0.0, 1.0]], 0.0),
        ("oblique_noisy", [[0.8, -0.2, 150.0], [0.1, 0.9, 40.0], [-0.0003, 0.0004, 1.0]], 2.0),
    ];
    let mut detector = Detector::new(Family::Tag36h11, DetectorOptions::default()).unwrap();
    let mut ours = vec![];
    let mut paths = vec![];
    for (k, (name, h, noise)) in views.iter().enumerate() {
        let (mut img, truth) = sheet(&ids, 60.0, &Homography(*h), W, H).unwrap();
        if *noise > 0.0 {
            add_noise(&mut img, *noise, 0x9e37_79b9_7f4a_7c15 ^ k as u64);
        }
        let path = dir.join(format!("{name}.pgm"));
        write_pgm(&path, &img);
        paths.push(path);
        ours.push((name, truth, detector.detect(&Gray::new(W, H, W, &img).unwrap())));
    }

    let theirs = pupil(&paths);
    assert_eq!(theirs.len(), views.len());

    let (mut binding, mut refined, mut pupil) = (0.0f64, 0.0f64, 0.0f64);
    println!("image | tags (ours, pupil) | library vs pupil (px) | refined vs drawn | pupil vs drawn");
    for ((name, truth, found), their) in ours.iter().zip(&theirs) {
        let tags = their["tags"].as_array().unwrap();
        assert_eq!(found.len(), ids.len(), "{name}: we found {:?}", found.iter().map(|d| d.id).collect::<Vec<_>>());
        assert_eq!(tags.len(), ids.len(), "{name}: pupil-apriltags found {tags:?}");
        let (mut b, mut r, mut p) = (0.0f64, 0.0f64, 0.0f64);
        for drawn in truth {
            let d = found.iter().find(|d| d.id == drawn.id).unwrap_or_else(|| panic!("{name}: no tag {}", drawn.id));
            let t = tags
                .iter()
                .find(|t| t["id"] == drawn.id)
                .unwrap_or_else(|| panic!("{name}: pupil-apriltags has no tag {}", drawn.id));
            for c in 0..4 {
                // pupil-apriltags' corners in reachline's convention.
                let pc = [t["corners"][c][0].as_f64().unwrap() - 0.5, t["corners"][c][1].as_f64().unwrap() - 0.5];
                let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
                b = b.max(dist(d.library_corners[c], pc));
                r = r.max(dist(d.corners[c], drawn.corners[c]));
                p = p.max(dist(pc, drawn.corners[c]));
            }
        }
        println!("{name} | {}, {} | {b:.2e} | {r:.3} | {p:.3}", found.len(), tags.len());
        (binding, refined, pupil) = (binding.max(b), refined.max(r), pupil.max(p));
    }
    println!(
        "worst: library vs pupil {binding:.2e} px, refined vs drawn {refined:.3} px, pupil vs drawn {pupil:.3} px"
    );
    assert!(binding < 0.1, "the library's corners and pupil-apriltags' differ by {binding} px");
    assert!(refined < 0.1, "a refined corner is {refined} px from where it was drawn");
    assert!(refined < pupil, "refined {refined} px is no closer than pupil-apriltags' {pupil} px");
}

/// The image calibration's world with its target: the 6 x 6 AprilGrid of 8 cm tags printed on a
/// plate whose centre is on the world origin, on the floor, its printed face up (as
/// `config/stages/ingest_calibration_images.toml` places it). The board, `X_WT` and the world.
fn board_world() -> (Board, Isometry3<f64>, World) {
    let repo = support::repo();
    let board = Board::load(&repo.join("config/targets/aprilgrid_6x6_80mm.yaml")).unwrap();
    let print = board.print(0.03).unwrap();
    let texture = Texture::new(print.texel_m, print.origin_m, print.width, print.height, print.grey).unwrap();
    let X_WT = Isometry3::from_parts(Translation3::new(-0.3, -0.3, 0.005), UnitQuaternion::identity());
    let world = World::load(&repo.join("config/worlds/calibration_board.toml"))
        .unwrap()
        .with_plate(Plate { name: "calibration_target".into(), X_WT, texture, back_grey: 90 })
        .unwrap();
    (board, X_WT, world)
}

/// An RGB frame as the camera's grey output.
fn grey_of(rgb: &[u8]) -> Vec<u8> {
    rgb.chunks_exact(3).map(reachline_apriltag::luma).collect()
}

/// pupil-apriltags' detections of each PGM file, with our detector's options.
fn pupil(paths: &[PathBuf]) -> Vec<Value> {
    let python = venv_python("venv-apriltag", "requirements-apriltag.txt");
    let o = Command::new(&python)
        .arg(support::repo().join("tools/python/apriltag_detect.py"))
        .args(paths)
        .output()
        .expect("run apriltag_detect.py");
    assert!(o.status.success(), "apriltag_detect.py failed: {}", show(&o));
    String::from_utf8(o.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn the_synthetic_worlds_target_is_detected_where_the_camera_projects_it() {
    let (board, X_WT, world) = board_world();
    let cam = world.camera().clone();
    let (w, h) = (cam.width(), cam.height());
    let mut detector = Detector::new(Family::Tag36h11, DetectorOptions::default()).unwrap();
    let dir = scratch("apriltag-world");
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let (mut paths, mut ours) = (vec![], vec![]);
    let (mut worst, mut sum2, mut library_sum2, mut n) = (0.0f64, 0.0, 0.0, 0usize);
    let mut tags_seen = vec![];
    for k in 0..32u64 {
        let t = reachline_frames::Stamp::from_nanos(k as i64 * 500_000_000);
        world.render(t, &mut rgb, &mut depth).unwrap();
        let grey = grey_of(&rgb);
        let found = detector.detect(&Gray::new(w, h, w, &grey).unwrap());
        let X_CT = world.X_WC(t).isometry().inverse() * X_WT;
        let tags: Vec<(u32, [[f64; 2]; 4])> = found.iter().map(|d| (d.id, d.corners)).collect();
        let library: Vec<(u32, [[f64; 2]; 4])> = found.iter().map(|d| (d.id, d.library_corners)).collect();
        let (corners, unknown) = board.corners_of_tags(&tags);
        assert!(unknown.is_empty(), "frame {k}: tags {unknown:?} are not on the board");
        for (c, l) in corners.iter().zip(board.corners_of_tags(&library).0) {
            let p = X_CT * board.point(c.point).unwrap();
            let px = cam.project(&Point::<CameraOptical>::new(p.x, p.y, p.z)).unwrap();
            let e = (px.u - c.px.u).hypot(px.v - c.px.v);
            worst = worst.max(e);
            sum2 += e * e;
            library_sum2 += (px.u - l.px.u).powi(2) + (px.v - l.px.v).powi(2);
            n += 1;
        }
        tags_seen.push(found.len());
        let path = dir.join(format!("world_{k:02}.pgm"));
        let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
        bytes.extend_from_slice(&grey);
        std::fs::write(&path, bytes).unwrap();
        paths.push(path);
        ours.push(found);
    }
    let (rms, library_rms) = ((sum2 / n as f64).sqrt(), (library_sum2 / n as f64).sqrt());
    println!("tags found per frame: {tags_seen:?}");
    println!(
        "{n} corners against the projection: refined rms {rms:.3} px, worst {worst:.3} px; the library's rms {library_rms:.3} px"
    );
    assert!(rms < 0.1 && worst < 0.3, "refined corners: rms {rms} px, worst {worst} px");
    assert!(rms < library_rms, "refining made the corners worse: {rms} against {library_rms} px");
    assert!(tags_seen.iter().filter(|&&c| c >= 12).count() >= 24, "too few frames see the board: {tags_seen:?}");

    let theirs = pupil(&paths);
    let mut binding = 0.0f64;
    for (k, (found, their)) in ours.iter().zip(&theirs).enumerate() {
        let tags = their["tags"].as_array().unwrap();
        let mut a: Vec<u32> = found.iter().map(|d| d.id).collect();
        let mut b: Vec<u32> = tags.iter().map(|t| t["id"].as_u64().unwrap() as u32).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "frame {k}: the tags found differ");
        for d in found {
            let t = tags.iter().find(|t| t["id"] == d.id).unwrap();
            for c in 0..4 {
                let (u, v) = (t["corners"][c][0].as_f64().unwrap() - 0.5, t["corners"][c][1].as_f64().unwrap() - 0.5);
                binding = binding.max((d.library_corners[c][0] - u).hypot(d.library_corners[c][1] - v));
            }
        }
    }
    println!("the library's corners vs pupil-apriltags': worst {binding:.2e} px");
    assert!(binding < 0.1, "{binding} px");
}

/// The calibration pipeline from pixels: the synthetic camera renders the AprilGrid on the
/// floor, the target stage finds its points, refine solves the reprojection bundle adjustment
/// from them and serves the result, and backproject places targets with it. The configured
/// extrinsic is 27 mm and 1.9° off; the refined one must be within 2 mm and 0.1° of the truth.
#[test]
fn the_calibration_pipeline_refines_the_extrinsic_from_image_points() {
    let instance = format!("t-calib-img-{}", std::process::id());
    let out = scratch("calibration-images-run");
    let status = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--quiet", "--frames", "150", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(support::repo().join("pipelines/calibration_images.toml"))
        .status()
        .expect("start reachline run");
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    assert!(status.success(), "reachline run failed: {status}\n{text}");
    let s: Value = serde_json::from_str(&text).unwrap();
    for (name, exit) in s["stage_exits"].as_object().expect("stage_exits") {
        assert_eq!(exit["code"], 0, "stage {name} did not exit cleanly: {exit}");
    }
    let target = &s["stages"]["target"]["counters"];
    let views = s["stages"]["refine"]["counters"]["views"].as_u64().unwrap_or(0);
    println!("target: {target}; refine: {views} views");
    assert!(target["target_seen"].as_u64().unwrap_or(0) >= 10, "{target}");
    let versions = s["calibration"]["extrinsics"].as_array().expect("extrinsics");
    for v in versions {
        let (mm, deg) = (v["translation_error_mm"].as_f64().unwrap(), v["rotation_error_deg"].as_f64().unwrap());
        println!("v{} {} from {} views: {mm:.3} mm, {deg:.4}°", v["version"], v["source"], v["pairs"]);
    }
    let (first, last) = (&versions[0], &versions[versions.len() - 1]);
    assert_eq!(first["source"], "config");
    assert!(first["translation_error_mm"].as_f64().unwrap() > 20.0, "{first}");
    assert_eq!(last["source"], "refined", "refine never published a solve from the image points: {text}");
    let (mm, deg) = (last["translation_error_mm"].as_f64().unwrap(), last["rotation_error_deg"].as_f64().unwrap());
    assert!(mm < 2.0 && deg < 0.1, "the refined extrinsic is {mm} mm and {deg}° off");
    let by = s["accuracy"]["by_extrinsic"].as_object().expect("by_extrinsic");
    let before = by["v1"]["p50"].as_f64().unwrap();
    let after_key = format!("v{}", last["version"]);
    if let Some(after) = by.get(&after_key) {
        println!("world error p50: {before} m with the configured extrinsic, {} m with {after_key}", after["p50"]);
        assert!(after["p50"].as_f64().unwrap() < before, "{before} -> {after}");
    }
}

/// `reachline calibrate --images`: frames the synthetic world renders of its target, written
/// as PNG files named by pose, with the body poses of their capture; the command finds the
/// tags, solves from the points and lands on the true mount. An image without the target and
/// one that is not an image are reported and left out; one view alone is refused.
#[test]
fn calibrate_from_a_folder_of_images() {
    let repo = support::repo();
    let (_, _, world) = board_world();
    let dir = scratch("calibrate-images");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).unwrap();
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let (w, h) = (world.camera().width(), world.camera().height());
    let mut poses = String::from("pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw\n");
    for k in 0..16u64 {
        let t = world.frame_time(k * 30);
        world.render(t, &mut rgb, &mut depth).unwrap();
        let file = std::fs::File::create(images.join(format!("{k}.png"))).unwrap();
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header().unwrap().write_image_data(&rgb).unwrap();
        let X_WB = world.X_WB(t);
        let (p, q) = (X_WB.isometry().translation.vector, X_WB.isometry().rotation);
        poses += &format!("{k},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n", p.x, p.y, p.z, q.i, q.j, q.k, q.w);
    }
    // The floor alone, and a file that is not an image.
    std::fs::write(
        images.join("blank.pgm"),
        [format!("P5\n{w} {h}\n255\n").into_bytes(), vec![96u8; (w * h) as usize]].concat(),
    )
    .unwrap();
    std::fs::write(images.join("broken.png"), b"not a png").unwrap();
    std::fs::write(dir.join("poses.csv"), &poses).unwrap();
    let json = dir.join("calibration.json");
    let corners = dir.join("corners.csv");
    let run = |images: &Path, poses: &Path| {
        Command::new(env!("CARGO_BIN_EXE_reachline"))
            .args(["calibrate", "--setup", "eye-in-hand", "--images"])
            .arg(images)
            .arg("--poses")
            .arg(poses)
            .arg("--camera")
            .arg(repo.join("config/cameras/realsense_d435i_ir_left.yaml"))
            .arg("--target")
            .arg(repo.join("config/targets/aprilgrid_6x6_80mm.yaml"))
            .arg("--json")
            .arg(&json)
            .arg("--write-corners")
            .arg(&corners)
            .output()
            .unwrap()
    };
    let o = run(&images, &dir.join("poses.csv"));
    let err = String::from_utf8_lossy(&o.stderr);
    // The two bad files are reported, so the exit status says something was left out.
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    assert!(err.contains("blank.pgm") && err.contains("no tag of the target found"), "{err}");
    assert!(err.contains("broken.png") && err.contains("not a PNG"), "{err}");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["method"], "reprojection");
    let numbers = |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
    let (p, q) = (numbers(&doc["transform"]["translation"]), numbers(&doc["transform"]["quaternion_xyzw"]));
    let X = Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
    );
    let (deg, m) = reachline_handeye::pose_error(&X, world.X_BC_true().isometry());
    println!("16 images: X is {:.4} mm and {deg:.5}° off the true mount", m * 1e3);
    assert!(m < 0.001 && deg < 0.05, "{m} m, {deg}°");
    // The corners written are the ones solved from: 16 poses, 4 points a tag.
    let text = std::fs::read_to_string(&corners).unwrap();
    assert!(text.starts_with("pose,point,u,v\n") && text.lines().count() > 16 * 40, "{}", text.lines().count());

    // One view alone: refused, saying how many are needed.
    let one = dir.join("one");
    std::fs::create_dir_all(&one).unwrap();
    std::fs::copy(images.join("3.png"), one.join("3.png")).unwrap();
    let o = run(&one, &dir.join("poses.csv"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("needs at least 3"), "{}", show(&o));
}

/// The panel of the issue, from rendered images: the world's target seen from the image
/// calibration lap at random times, each frame with Gaussian sensor noise of 3 or 8 grey levels
/// and the robot's poses perturbed by 0.002° and 0.02 mm; our detector's corners go to the
/// image solve, and the PnP poses of the same corners to every pose-pair method. Median errors
/// over 5 seeds at 10, 20 and 30 views, against the best pose-pair method, printed; the test
/// holds the image solve to 0.02° and 0.3 mm in every row (it does not beat the best pose-pair
/// method here, see docs/calibration_images.md). Slow (about a minute), so it is a record, not
/// a CI test: `cargo test --features apriltag --test apriltag -- --ignored --nocapture`.
#[test]
#[ignore = "the record panel from rendered images; run with --ignored"]
fn rendered_panel_against_the_pose_pair_methods() {
    use reachline_handeye::{
        ImageOptions, Method, NoProgress, Options, PosePair, Setup, View, calibrate, calibrate_images, pose_error,
    };

    let (board, _, world) = board_world();
    let cam = world.camera().clone();
    let (w, h) = (cam.width(), cam.height());
    let X_true = *world.X_BC_true().isometry();
    let mut detector = Detector::new(Family::Tag36h11, DetectorOptions::default()).unwrap();
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!("image noise | views | image solve (°, mm) | best pose-pair (°, mm) | ratios");
    let mut rows: Vec<(f64, f64)> = vec![];
    for noise in [3.0, 8.0] {
        // Per view count: the image solve's rotation and translation errors, and each seed's
        // pose-pair errors per method.
        type Errors = (Vec<f64>, Vec<f64>, Vec<Vec<(f64, f64)>>);
        let mut by_n: Vec<Errors> = vec![(vec![], vec![], vec![]); 3];
        for seed in 0..5u64 {
            let mut rng = reachline_handeye::rng::SplitMix64::new(0x2545_f491_4f6c_dd1d ^ seed);
            let mut views = vec![];
            while views.len() < 30 {
                let t = reachline_frames::Stamp::from_nanos(rng.range(0.0, 16e9) as i64);
                world.render(t, &mut rgb, &mut depth).unwrap();
                let grey: Vec<u8> = rgb
                    .chunks_exact(3)
                    .map(|p| {
                        let l = (299.0 * f64::from(p[0]) + 587.0 * f64::from(p[1]) + 114.0 * f64::from(p[2])) / 1000.0;
                        (l + noise * rng.normal()).round().clamp(0.0, 255.0) as u8
                    })
                    .collect();
                let found = detector.detect(&Gray::new(w, h, w, &grey).unwrap());
                let tags: Vec<(u32, [[f64; 2]; 4])> = found.iter().map(|d| (d.id, d.corners)).collect();
                let (corners, _) = board.corners_of_tags(&tags);
                if corners.len() < 40 {
                    continue;
                }
                let robot = UnitQuaternion::from_scaled_axis(
                    nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.002f64.to_radians(),
                );
                let dt = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.00002;
                let X_WB = *world.X_WB(t).isometry() * Isometry3::from_parts(Translation3::from(dt), robot);
                views.push(View {
                    id: views.len().to_string(),
                    X_BG: reachline_frames::Transform::from_isometry(X_WB),
                    corners,
                });
            }
            for (k, n) in [10usize, 20, 30].into_iter().enumerate() {
                let cal = calibrate_images(
                    &views[..n],
                    &board,
                    &cam,
                    Setup::EyeInHand,
                    &ImageOptions::default(),
                    &mut NoProgress,
                )
                .unwrap();
                let (r, t) = pose_error(&cal.X, &X_true);
                by_n[k].0.push(r);
                by_n[k].1.push(t);
                let pairs: Vec<PosePair> = views[..n]
                    .iter()
                    .zip(&cal.views)
                    .map(|(v, r)| PosePair {
                        id: v.id.clone(),
                        X_BG: v.X_BG,
                        X_CT: reachline_frames::Transform::from_isometry(r.pnp_X_CT),
                    })
                    .collect();
                let methods: Vec<(f64, f64)> = Method::ALL
                    .iter()
                    .map(|m| {
                        let c = calibrate(
                            &pairs,
                            Setup::EyeInHand,
                            &Options { method: *m, ..Options::default() },
                            &mut NoProgress,
                        )
                        .unwrap();
                        pose_error(&c.X, &X_true)
                    })
                    .collect();
                by_n[k].2.push(methods);
            }
        }
        for (k, n) in [10usize, 20, 30].into_iter().enumerate() {
            let (r, t) = (median(by_n[k].0.clone()), median(by_n[k].1.clone()));
            let best = |f: fn(&(f64, f64)) -> f64| {
                (0..Method::ALL.len())
                    .map(|m| median(by_n[k].2.iter().map(|s| f(&s[m])).collect()))
                    .fold(f64::MAX, f64::min)
            };
            let (br, bt) = (best(|e| e.0), best(|e| e.1));
            println!(
                "{noise} | {n} | {r:.4}, {:.3} | {br:.4}, {:.3} | {:.2}, {:.2}",
                t * 1e3,
                bt * 1e3,
                r / br,
                t / bt
            );
            rows.push((r / br, t / bt));
            assert!(r < 0.02 && t < 0.0003, "{noise} grey levels, {n} views: {r}° {t} m");
        }
    }
    let range =
        |f: fn(&(f64, f64)) -> f64| rows.iter().map(f).fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    println!("ratios to the best pose-pair method: rotation {:?}, translation {:?}", range(|r| r.0), range(|r| r.1));
}
