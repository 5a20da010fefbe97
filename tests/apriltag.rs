//! reachline-apriltag against pupil-apriltags (PyPI), the Python bindings most robotics code
//! detects AprilTags with, on the same images: tags drawn here with exact area sampling, upright,
//! turned and in perspective, with and without sensor noise, written as PGM files that both read.
//!
//! - The same tags are found, and the library's own corners agree with pupil-apriltags' to
//!   0.1 px once the pixel conventions are matched (it puts the top-left pixel's centre at 0.5):
//!   this checks our binding, its options and the conversion.
//! - reachline's refined corners are within 0.1 px of where the tags were drawn, and closer than
//!   pupil-apriltags' (printed: how much the refinement buys).

mod support;

use std::process::Command;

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

fn write_pgm(path: &std::path::Path, img: &[u8]) {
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

    let python = venv_python("venv-apriltag", "requirements-apriltag.txt");
    let o = Command::new(&python)
        .arg(support::repo().join("tools/python/apriltag_detect.py"))
        .args(&paths)
        .output()
        .expect("run apriltag_detect.py");
    assert!(o.status.success(), "apriltag_detect.py failed: {}", show(&o));
    let theirs: Vec<Value> =
        String::from_utf8(o.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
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
