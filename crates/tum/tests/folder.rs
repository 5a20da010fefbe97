//! A sequence written by [`Writer`] reads back frame for frame through [`Sequence`], and broken
//! folders are refused with the file and line named.
#![allow(non_snake_case)] // monogram names (X_WC) are the point

use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use reachline_tum::{Sequence, TumError, Writer, read_depth, read_rgb};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reachline-tum-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

const T0: i64 = 1_305_031_102_175_304_000;

fn write_sequence(dir: &std::path::Path, frames: i64) -> (Vec<Vec<u8>>, Vec<Vec<u16>>) {
    let (w, h) = (8u32, 6u32);
    let mut writer = Writer::create(dir, "test").unwrap();
    let (mut rgbs, mut depths) = (Vec::new(), Vec::new());
    for k in 0..frames {
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i as i64 * 7 + k) as u8).collect();
        let depth: Vec<u16> = (0..w * h).map(|i| (i as i64 * 1000 + k) as u16).collect();
        writer.frame(T0 + k * 33_333_000, w, h, &rgb, &depth).unwrap();
        rgbs.push(rgb);
        depths.push(depth);
    }
    for k in 0..frames * 3 {
        let X_WC = Isometry3::from_parts(
            Translation3::new(k as f64 * 0.01, 0.0, 1.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, k as f64 * 0.01),
        );
        writer.pose(T0 + k * 11_111_000, &X_WC).unwrap();
    }
    writer.finish().unwrap();
    (rgbs, depths)
}

#[test]
fn a_written_sequence_reads_back_pixel_for_pixel() {
    let dir = scratch("roundtrip");
    let (rgbs, depths) = write_sequence(&dir, 5);
    let seq = Sequence::open(&dir, 20_000_000).unwrap();
    assert_eq!((seq.pairs.len(), seq.unpaired_rgb), (5, 0));
    for k in 0..5 {
        assert_eq!(seq.pairs[k].rgb.time_ns, T0 + k as i64 * 33_333_000);
        let mut rgb = vec![0u8; 8 * 6 * 3];
        let mut depth = vec![0u16; 8 * 6];
        read_rgb(&seq.rgb_path(k), 8, 6, &mut rgb).unwrap();
        read_depth(&seq.depth_path(k), 8, 6, &mut depth).unwrap();
        assert_eq!((&rgb, &depth), (&rgbs[k], &depths[k]), "frame {k}");
    }
    let traj = seq.trajectory.as_ref().unwrap();
    assert_eq!(traj.samples.len(), 15);
    let X_WC = traj.at(T0 + 22_222_000, 0, 100_000_000).unwrap();
    assert!((X_WC.translation.x - 0.02).abs() < 1e-6, "{X_WC}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_frame_of_the_wrong_size_or_format_is_refused_by_name() {
    let dir = scratch("wrong");
    write_sequence(&dir, 2);
    let seq = Sequence::open(&dir, 20_000_000).unwrap();
    let mut rgb = vec![0u8; 10 * 6 * 3];
    let e = read_rgb(&seq.rgb_path(0), 10, 6, &mut rgb).unwrap_err().to_string();
    assert!(e.contains("8x6 pixels, but the camera is 10x6"), "{e}");
    let mut depth = vec![0u16; 8 * 6];
    let e = read_depth(&seq.rgb_path(0), 8, 6, &mut depth).unwrap_err().to_string();
    assert!(e.contains("expected a 16-bit grey depth frame"), "{e}");
    std::fs::write(seq.depth_path(1), b"not a png").unwrap();
    let e = read_depth(&seq.depth_path(1), 8, 6, &mut depth).unwrap_err().to_string();
    assert!(e.contains("not a readable PNG"), "{e}");
    // Cut short: the rows that are missing are an error, not zeros.
    let bytes = std::fs::read(seq.rgb_path(1)).unwrap();
    std::fs::write(seq.rgb_path(1), &bytes[..bytes.len() / 2]).unwrap();
    let mut rgb = vec![0u8; 8 * 6 * 3];
    assert!(read_rgb(&seq.rgb_path(1), 8, 6, &mut rgb).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_with_a_missing_frame_or_list_is_refused_before_any_frame_is_read() {
    let dir = scratch("missing");
    write_sequence(&dir, 3);
    std::fs::remove_file(dir.join("depth").join(format!("{}.png", reachline_tum::format_time(T0 + 33_333_000))))
        .unwrap();
    match Sequence::open(&dir, 20_000_000) {
        Err(TumError::Line { path, line, message }) => {
            assert!(path.ends_with("depth.txt") && line == 5, "{path:?}:{line}");
            assert!(message.contains("no such file"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_file(dir.join("rgb.txt")).unwrap();
    let e = Sequence::open(&dir, 20_000_000).unwrap_err().to_string();
    assert!(e.contains("rgb.txt"), "{e}");
    let e = Sequence::open(&dir.join("nope"), 20_000_000).unwrap_err().to_string();
    assert!(e.contains("not a folder"), "{e}");
    let fresh = scratch("fresh");
    Writer::create(&fresh, "x").unwrap();
    let e = Writer::create(&fresh, "x").err().unwrap().to_string();
    assert!(e.contains("already holds a sequence"), "{e}");
    let _ = std::fs::remove_dir_all(&fresh);
    let _ = std::fs::remove_dir_all(&dir);
}
