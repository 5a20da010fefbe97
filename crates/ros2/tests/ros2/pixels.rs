//! The copies into the pipeline's buffers: row padding skipped, channels reordered, depth
//! scaled, with the rosbags-written images and hand-made ones.

use reachline_ros2::check::{self, ColorEncoding, DepthEncoding};
use reachline_ros2::msg::{Header, Image};
use reachline_ros2::pixels::{DepthCopy, copy_color, copy_depth};

use crate::fixtures::*;

fn image<'a>(width: u32, height: u32, encoding: &'a str, step: u32, data: &'a [u8]) -> Image<'a> {
    Image { header: Header::default(), height, width, encoding, is_bigendian: false, step, data }
}

#[test]
fn rgb8_rows_lose_their_padding() {
    let img = Image::decode(IMAGE_RGB8).unwrap();
    let mut out = [0; 18];
    copy_color(&img, check::color(&img, 3, 2).unwrap(), &mut out).unwrap();
    assert_eq!(out, [10, 11, 12, 20, 21, 22, 30, 31, 32, 40, 41, 42, 50, 51, 52, 60, 61, 62]);
}

#[test]
fn bgr8_is_swapped_to_rgb() {
    let img = image(3, 2, "bgr8", 10, &RGB);
    let mut out = [0; 18];
    copy_color(&img, check::color(&img, 3, 2).unwrap(), &mut out).unwrap();
    assert_eq!(out, [12, 11, 10, 22, 21, 20, 32, 31, 30, 42, 41, 40, 52, 51, 50, 62, 61, 60]);
}

#[test]
fn mono8_fills_all_three_channels() {
    let data = [1, 2, 3, 0xEE, 0xEE, 4, 5, 6, 0xEE, 0xEE];
    let img = image(3, 2, "mono8", 5, &data);
    let mut out = [0; 18];
    copy_color(&img, check::color(&img, 3, 2).unwrap(), &mut out).unwrap();
    assert_eq!(out, [1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 6, 6, 6]);
}

#[test]
fn millimetres_copied_at_1000_and_scaled_at_5000() {
    let img = Image::decode(IMAGE_16UC1).unwrap();
    let enc = check::depth(&img, 4, 3).unwrap();
    let mut out = [0; 12];
    assert_eq!(copy_depth(&img, enc, 1000, &mut out), Ok(DepthCopy { valid: 10, out_of_range: 0 }));
    assert_eq!(out, DEPTH_MM);
    // TUM's 5000 per metre: mm * 5; 65535 mm (65.5 m) no longer fits, 13107 mm just does.
    assert_eq!(copy_depth(&img, enc, 5000, &mut out), Ok(DepthCopy { valid: 9, out_of_range: 1 }));
    assert_eq!(out, [0, 5000, 6170, 0, 5, 10, 15, 20, 2500, 0, 65535, 35]);
    // Coarser units round to the nearest: 1234 mm at 100 per metre is 123.4 -> 123, 7 mm -> 1,
    // 1..4 mm round to 0 and are counted.
    assert_eq!(copy_depth(&img, enc, 100, &mut out), Ok(DepthCopy { valid: 6, out_of_range: 4 }));
    assert_eq!(out, [0, 100, 123, 6554, 0, 0, 0, 0, 50, 0, 1311, 1]);
}

#[test]
fn big_endian_millimetres_are_swapped() {
    let data: Vec<u8> = [1000u16, 0x0102, 0, 7].iter().flat_map(|v| v.to_be_bytes()).collect();
    let mut img = image(2, 2, "mono16", 4, &data);
    img.is_bigendian = true;
    let enc = check::depth(&img, 2, 2).unwrap();
    assert_eq!(enc, DepthEncoding::Mm16);
    let mut out = [0; 4];
    assert_eq!(copy_depth(&img, enc, 1000, &mut out), Ok(DepthCopy { valid: 3, out_of_range: 0 }));
    assert_eq!(out, [1000, 0x0102, 0, 7]);
    copy_depth(&img, enc, 2000, &mut out).unwrap();
    assert_eq!(out, [2000, 0x0204, 0, 14]);
}

#[test]
fn metres_with_nan_inf_and_out_of_range() {
    let metres = [f32::NAN, 1.0, 0.0, -1.0, f32::INFINITY, 1.2345, 14.0, 0.00001, 0.0001, f32::NEG_INFINITY];
    let mut data: Vec<u8> = Vec::new();
    for row in metres.chunks(5) {
        data.extend(row.iter().flat_map(|v| v.to_le_bytes()));
        data.extend([0xEE; 4]);
    }
    let img = image(5, 2, "32FC1", 24, &data);
    let enc = check::depth(&img, 5, 2).unwrap();
    assert_eq!(enc, DepthEncoding::M32F);
    let mut out = [9; 10];
    // 14 m is 70000 units: too far for u16; 0.01 mm rounds to 0: both counted. The rounding is
    // of the f32's exact value: 0.0001 is 0.0000999999997..., 0.49999998 units -> 0 (counted),
    // where an f32 product rounds to 0.5 and so up to 1.
    assert_eq!(copy_depth(&img, enc, 5000, &mut out), Ok(DepthCopy { valid: 2, out_of_range: 3 }));
    assert_eq!(out, [0, 5000, 0, 0, 0, 6173, 0, 0, 0, 0]);
    assert_eq!(copy_depth(&img, enc, 1000, &mut out), Ok(DepthCopy { valid: 3, out_of_range: 2 }));
    assert_eq!(out, [0, 1000, 0, 0, 0, 1235, 14000, 0, 0, 0]);
    // Big-endian floats.
    let be: Vec<u8> = data.chunks(4).flat_map(|b| [b[3], b[2], b[1], b[0]]).collect();
    let mut img = image(5, 2, "32FC1", 24, &be);
    img.is_bigendian = true;
    copy_depth(&img, enc, 1000, &mut out).unwrap();
    assert_eq!(out, [0, 1000, 0, 0, 0, 1235, 14000, 0, 0, 0]);
}

#[test]
fn copies_recheck_the_layout_whatever_encoding_they_are_given() {
    let img = Image::decode(IMAGE_16UC1).unwrap();
    // 16UC1 bytes copied as if rgb8: 4 pixels of 3 B need 12 of the 10-byte step.
    let e = copy_color(&img, ColorEncoding::Rgb8, &mut [0; 36]).unwrap_err();
    assert_eq!(e.label(), "step_too_short");
    let e = copy_depth(&img, DepthEncoding::M32F, 1000, &mut [0; 12]).unwrap_err();
    assert_eq!(e.label(), "step_too_short");
    let empty = image(0, 0, "rgb8", 0, &[]);
    assert_eq!(copy_color(&empty, ColorEncoding::Rgb8, &mut []), Ok(()));
}
