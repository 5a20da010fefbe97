//! The detector on tags drawn here from the committed code table: the library must decode
//! every id, and its corners must land where the drawing put them.
#![cfg(feature = "detector")]

use reachline_apriltag::detector::{Detector, DetectorOptions};
use reachline_apriltag::draw::{Homography, sheet};
use reachline_apriltag::{Family, Gray};

#[test]
fn the_committed_code_table_is_the_librarys() {
    let d = Detector::new(Family::Tag36h11, DetectorOptions::default()).unwrap();
    assert_eq!(d.library_codes(), Family::Tag36h11.codes());
}

#[test]
fn finds_every_tag_with_its_corners_where_they_were_drawn() {
    let ids = [0, 1, 42, 300, 585, 586];
    let (w, h) = (640, 480);
    let mut d = Detector::new(Family::Tag36h11, DetectorOptions::default()).unwrap();
    let mut worst = 0.0f64;
    // Upright, turned, and seen obliquely (a perspective homography).
    for (name, hm) in [
        ("upright", [[1.0, 0.0, 40.0], [0.0, 1.0, 60.0], [0.0, 0.0, 1.0]]),
        ("turned 30°", {
            let (s, c) = 30f64.to_radians().sin_cos();
            [[c, -s, 200.0], [s, c, 20.0], [0.0, 0.0, 1.0]]
        }),
        ("turned 180°", [[-1.0, 0.0, 600.0], [0.0, -1.0, 440.0], [0.0, 0.0, 1.0]]),
        ("oblique", [[0.9, 0.15, 60.0], [-0.05, 0.8, 70.0], [0.0004, 0.0002, 1.0]]),
    ] {
        let (img, truth) = sheet(&ids, 60.0, &Homography(hm), w, h).unwrap();
        let found = d.detect(&Gray::new(w, h, w, &img).unwrap());
        assert_eq!(found.len(), ids.len(), "{name}: found {:?}", found.iter().map(|f| f.id).collect::<Vec<_>>());
        for drawn in &truth {
            let (id, corners) = (&drawn.id, &drawn.corners);
            let f = found.iter().find(|f| f.id == *id).unwrap_or_else(|| panic!("{name}: tag {id} not found"));
            assert_eq!(f.hamming, 0, "{name}: tag {id}");
            for (k, (got, want)) in f.corners.iter().zip(corners).enumerate() {
                let e = (got[0] - want[0]).hypot(got[1] - want[1]);
                worst = worst.max(e);
                assert!(e < 0.1, "{name}: tag {id} corner {k} at {got:?}, drawn at {want:?} ({e:.3} px)");
            }
        }
    }
    println!("worst corner error {worst:.4} px");
}

#[test]
fn refuses_bad_options_and_short_images() {
    let bad = DetectorOptions { quad_decimate: 0.5, ..DetectorOptions::default() };
    let e = Detector::new(Family::Tag36h11, bad).unwrap_err().to_string();
    assert!(e.contains("quad_decimate = 0.5"), "{e}");
    let bad = DetectorOptions { max_hamming: 4, ..DetectorOptions::default() };
    assert!(Detector::new(Family::Tag36h11, bad).unwrap_err().to_string().contains("max_hamming"));
    let e = Gray::new(640, 480, 640, &[0u8; 1000]).unwrap_err().to_string();
    assert!(e.contains("1000 bytes, expected at least 307200"), "{e}");
    assert!(Gray::new(640, 480, 600, &[0u8; 307200]).is_err(), "stride below width");
}
