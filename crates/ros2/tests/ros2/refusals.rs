//! Every refusal, from a message that earns it; and CDR that lies never panics or allocates
//! what it claims.

use std::collections::BTreeSet;

use nalgebra::{Point3, Vector3};
use reachline_camera::Distortion;
use reachline_ros2::cdr::{CdrError, HEADER_LE, Reader, Writer};
use reachline_ros2::check::{self, ColorEncoding, DepthEncoding, Refusal};
use reachline_ros2::msg::{
    CameraInfo, Image, Marker, MarkerArray, Odometry, PointStamped, PoseArray, PoseStamped, RegionOfInterest,
    TfMessage, TransformStamped,
};
use reachline_ros2::pixels;

use crate::fixtures::*;

fn rgb() -> Image<'static> {
    Image::decode(IMAGE_RGB8).unwrap()
}

/// The golden CameraInfo with its ROI cleared (the full image), which check::camera_info takes.
fn info() -> CameraInfo {
    let mut info = CameraInfo::decode(CAMERA_INFO).unwrap();
    info.roi = RegionOfInterest::default();
    info
}

fn tf() -> TransformStamped {
    TfMessage::decode(TF_MESSAGE).unwrap().transforms[1].clone()
}

/// Asserts the refusal's label and that its message contains each of `words`; returns the label.
fn refused<T: std::fmt::Debug>(result: Result<T, Refusal>, label: &str, words: &[&str]) -> &'static str {
    let refusal = result.expect_err("should be refused");
    assert_eq!(refusal.label(), label, "{refusal}");
    let text = refusal.to_string();
    for w in words {
        assert!(text.contains(w), "{text:?} should mention {w:?}");
    }
    refusal.label()
}

#[test]
fn good_messages_pass() {
    assert_eq!(check::color(&rgb(), 3, 2), Ok(ColorEncoding::Rgb8));
    let depth = Image::decode(IMAGE_16UC1).unwrap();
    assert_eq!(check::depth(&depth, 4, 3), Ok(DepthEncoding::Mm16));
    let camera = check::camera_info(&info()).unwrap();
    assert_eq!((camera.width(), camera.height()), (640, 480));
    let k = camera.intrinsics();
    assert_eq!((k.fx, k.fy, k.cx, k.cy), (615.3, 615.9, 320.5, 240.25));
    assert_eq!(*camera.distortion(), Distortion::PlumbBob(CAMERA_D));
}

#[test]
fn every_label_is_produced_and_listed() {
    let mut seen = BTreeSet::new();
    let mut img = rgb();
    img.encoding = "yuv422";
    seen.insert(refused(check::color(&img, 3, 2), "unsupported_encoding", &["yuv422", "rgb8, bgr8, mono8"]));
    let mut img = Image::decode(IMAGE_16UC1).unwrap();
    img.encoding = "rgb8";
    refused(check::depth(&img, 4, 3), "unsupported_encoding", &["`rgb8`", "depth", "32FC1"]);
    seen.insert(refused(check::color(&rgb(), 640, 480), "size_mismatch", &["3x2", "640x480"]));
    let mut img = rgb();
    img.step = 8;
    seen.insert(refused(check::color(&img, 3, 2), "step_too_short", &["step = 8", "9 B"]));
    let mut img = rgb();
    img.data = &RGB[..19];
    seen.insert(refused(check::color(&img, 3, 2), "data_too_short", &["19 B", "10 * 2 = 20"]));
    let long = [RGB.as_slice(), &[0]].concat();
    let mut img = rgb();
    img.data = &long;
    seen.insert(refused(check::color(&img, 3, 2), "data_too_long", &["21 B"]));
    seen.insert(refused(pixels::copy_color(&rgb(), ColorEncoding::Rgb8, &mut [0; 17]), "output_size", &["17"]));
    let depth = Image::decode(IMAGE_16UC1).unwrap();
    seen.insert(refused(pixels::copy_depth(&depth, DepthEncoding::Mm16, 0, &mut [0; 12]), "bad_depth_units", &["0"]));

    let mut bad = info();
    bad.k[4] = f64::NAN;
    seen.insert(refused(check::camera_info(&bad), "non_finite_camera_info", &["k[4] = NaN"]));
    let mut bad = info();
    bad.d[2] = f64::INFINITY;
    refused(check::camera_info(&bad), "non_finite_camera_info", &["d[2] = inf"]);
    let mut bad = info();
    bad.k[0] = -615.3;
    seen.insert(refused(check::camera_info(&bad), "bad_intrinsics", &["fx = -615.3"]));
    let mut bad = info();
    bad.k[1] = 0.5;
    refused(check::camera_info(&bad), "bad_intrinsics", &["skew", "0.5"]);
    let mut bad = info();
    bad.k[8] = 0.0;
    refused(check::camera_info(&bad), "bad_intrinsics", &["pinhole"]);
    let mut bad = info();
    bad.k = [0.0; 9];
    refused(check::camera_info(&bad), "bad_intrinsics", &["not calibrated"]);
    let mut bad = info();
    bad.width = 0;
    refused(check::camera_info(&bad), "bad_intrinsics", &["0x480"]);
    let mut bad = info();
    bad.distortion_model = "foo".into();
    seen.insert(refused(check::camera_info(&bad), "unknown_distortion_model", &["`foo`"]));
    let mut bad = info();
    bad.distortion_model = "".into();
    refused(check::camera_info(&bad), "unknown_distortion_model", &["``"]);
    let mut bad = info();
    bad.d.pop();
    seen.insert(refused(check::camera_info(&bad), "distortion_length", &["4 coefficients", "plumb_bob has 5"]));
    let mut bad = info();
    bad.distortion_model = "rational_polynomial".into();
    refused(check::camera_info(&bad), "distortion_length", &["5 coefficients", "rational_polynomial has 8"]);
    let mut bad = info();
    bad.binning_y = 2;
    seen.insert(refused(check::camera_info(&bad), "unsupported_binning", &["0x2"]));
    // The golden message's ROI is a 624x472 window.
    let golden = CameraInfo::decode(CAMERA_INFO).unwrap();
    seen.insert(refused(check::camera_info(&golden), "unsupported_roi", &["624x472 at (8, 4)", "640x480"]));

    let mut t = tf();
    t.translation[1] = f64::NAN;
    seen.insert(refused(check::transform(&t), "non_finite_transform", &["translation.y = NaN", "base_link"]));
    let mut t = tf();
    t.rotation_xyzw = [0.0, 0.0, 0.0, 2.0];
    seen.insert(refused(check::transform(&t), "non_unit_quaternion", &["norm 2", "camera_color_optical_frame"]));
    let mut t = tf();
    t.rotation_xyzw = [0.0; 4];
    refused(check::transform(&t), "non_unit_quaternion", &["norm 0"]);
    let mut t = tf();
    t.child_frame_id.clear();
    seen.insert(refused(check::transform(&t), "empty_frame_id", &["child"]));
    let mut t = tf();
    t.child_frame_id = "base_link".into();
    seen.insert(refused(check::transform(&t), "self_transform", &["base_link"]));

    let mut cut = IMAGE_RGB8.to_vec();
    cut.pop();
    seen.insert(refused(Image::decode(&cut).map_err(Refusal::from), "malformed_cdr", &["truncated"]));
    let mut late = TfMessage::decode(TF_MESSAGE).unwrap().transforms[0].header.stamp;
    late.nanosec = 1_000_000_000;
    seen.insert(refused(late.to_nanos().map_err(Refusal::from), "bad_stamp", &["1000000000"]));

    assert_eq!(seen, Refusal::LABELS.iter().copied().collect(), "a label without a test, or a test without a label");
}

#[test]
fn accepted_distortion_models() {
    let mut i = info();
    i.distortion_model = "".into();
    i.d.clear();
    assert_eq!(*check::camera_info(&i).unwrap().distortion(), Distortion::None);
    i.d = vec![0.0; 5];
    assert_eq!(*check::camera_info(&i).unwrap().distortion(), Distortion::None);
    i.distortion_model = "rational_polynomial".into();
    i.d = vec![0.1, 0.01, 0.0, 0.0, 0.001, 0.2, 0.02, 0.002];
    assert!(matches!(check::camera_info(&i).unwrap().distortion(), Distortion::RationalPolynomial(_)));
    i.distortion_model = "equidistant".into();
    i.d = vec![0.1, 0.01, 0.001, 0.0001];
    assert!(matches!(check::camera_info(&i).unwrap().distortion(), Distortion::Equidistant(_)));
    // An alias the camera crate takes from files, but no ROS driver sends.
    i.distortion_model = "fisheye".into();
    assert_eq!(check::camera_info(&i).unwrap_err().label(), "unknown_distortion_model");
    // Full-image ROI spelled out, and binning 1, are the whole image.
    let mut i = info();
    i.roi = RegionOfInterest { x_offset: 0, y_offset: 0, height: 480, width: 640, do_rectify: false };
    (i.binning_x, i.binning_y) = (1, 1);
    assert!(check::camera_info(&i).is_ok());
}

#[test]
fn transforms_are_X_parent_child_and_refuse_rather_than_renormalise() {
    let [X_WB, X_BC] = [0, 1].map(|i| check::transform(&TfMessage::decode(TF_MESSAGE).unwrap().transforms[i]).unwrap());
    // The optical frame looks along base_link's x: its z is B's x, its x is B's -y.
    let R_BC = X_BC.rotation;
    assert!((R_BC * Vector3::z() - Vector3::x()).norm() < 1e-12);
    assert!((R_BC * Vector3::x() + Vector3::y()).norm() < 1e-12);
    assert_eq!(X_BC * Point3::origin(), Point3::new(0.1, 0.02, 0.3));
    // A yaw of 0.5 rad.
    assert!((X_WB.rotation.angle() - 0.5).abs() < 1e-12);
    // Within the tolerance: taken (and normalised); beyond it: refused.
    let mut t = tf();
    t.rotation_xyzw = t.rotation_xyzw.map(|c| c * (1.0 + 0.9e-6));
    assert!(check::transform(&t).is_ok());
    t.rotation_xyzw = tf().rotation_xyzw.map(|c| c * (1.0 + 1.1e-6));
    assert_eq!(check::transform(&t).unwrap_err().label(), "non_unit_quaternion");
}

fn decode_all(bytes: &[u8]) -> [bool; 10] {
    [
        Image::decode(bytes).is_ok(),
        CameraInfo::decode(bytes).is_ok(),
        TfMessage::decode(bytes).is_ok(),
        TransformStamped::decode(bytes).is_ok(),
        Odometry::decode(bytes).is_ok(),
        PoseStamped::decode(bytes).is_ok(),
        PointStamped::decode(bytes).is_ok(),
        PoseArray::decode(bytes).is_ok(),
        Marker::decode(bytes).is_ok(),
        MarkerArray::decode(bytes).is_ok(),
    ]
}

#[test]
fn every_truncation_of_every_golden_message_is_an_error() {
    for (name, bytes) in ALL {
        for len in 0..bytes.len() {
            let cut = &bytes[..len];
            let err = match *name {
                "image_rgb8" | "image_16uc1" => Image::decode(cut).err(),
                "camera_info" | "camera_info_be" => CameraInfo::decode(cut).err(),
                "tf_message" => TfMessage::decode(cut).err(),
                "odometry" => Odometry::decode(cut).err(),
                "pose_stamped" => PoseStamped::decode(cut).err(),
                "point_stamped" => PointStamped::decode(cut).err(),
                "pose_array" => PoseArray::decode(cut).err(),
                "marker_array" => MarkerArray::decode(cut).err(),
                "marker" => Marker::decode(cut).err(),
                other => unreachable!("{other}"),
            };
            let err = err.unwrap_or_else(|| panic!("{name} cut to {len} B decoded"));
            assert!(
                matches!(err, CdrError::NoHeader { .. } | CdrError::Truncated { .. }),
                "{name} cut to {len} B: {err}"
            );
        }
        // The wrong type for the bytes never panics either.
        decode_all(bytes);
    }
}

#[test]
fn lying_lengths_are_refused_before_allocating() {
    // An Image whose data claims 4 GiB.
    let mut w = Writer::new();
    w.i32(1);
    w.u32(2);
    w.string("f");
    w.u32(480);
    w.u32(640);
    w.string("rgb8");
    w.u8(0);
    w.u32(1920);
    w.u32(u32::MAX);
    w.bytes(&[1, 2, 3]);
    let e = Image::decode(&w.into_bytes()).unwrap_err();
    assert!(matches!(e, CdrError::Truncated { need: 4_294_967_295, remain: 3, .. }), "{e}");
    // A TFMessage claiming 4 billion transforms (a Vec of them would be ~500 GB).
    let mut bytes = HEADER_LE.to_vec();
    bytes.extend(u32::MAX.to_le_bytes());
    bytes.extend([0; 64]);
    assert!(matches!(TfMessage::decode(&bytes), Err(CdrError::Truncated { .. })));
    // A CameraInfo whose d claims 2^32 - 1 coefficients.
    let mut w = Writer::new();
    w.i32(1);
    w.u32(2);
    w.string("f");
    w.u32(480);
    w.u32(640);
    w.string("plumb_bob");
    w.u32(u32::MAX);
    w.bytes(&[0; 400]);
    let e = CameraInfo::decode(&w.into_bytes()).unwrap_err();
    assert!(matches!(e, CdrError::Truncated { need, .. } if need == u64::from(u32::MAX) * 8), "{e}");
    // A PoseArray claiming 2^32 - 1 poses, and a MarkerArray as many markers (each at least
    // 186 B on the wire, a Vec of them over a terabyte).
    let mut w = Writer::new();
    w.i32(1);
    w.u32(2);
    w.string("map");
    w.u32(u32::MAX);
    w.bytes(&[0; 112]);
    let e = PoseArray::decode(&w.into_bytes()).unwrap_err();
    assert!(matches!(e, CdrError::Truncated { need, remain: 112, .. } if need == u64::from(u32::MAX) * 56), "{e}");
    let mut bytes = HEADER_LE.to_vec();
    bytes.extend(u32::MAX.to_le_bytes());
    bytes.extend(&MARKER[4..]);
    let e = MarkerArray::decode(&bytes).unwrap_err();
    assert!(matches!(e, CdrError::Truncated { need, .. } if need == u64::from(u32::MAX) * 186), "{e}");
    // A Marker whose 3 points claim to be 2^32 - 1. Their count is at 176: stamp to 12, frame
    // id (4 + 27) to 43, ns (4 + 5, aligned) to 53, 3 i32 (aligned) to 68, pose, scale,
    // colour and lifetime to 172, frame_locked, 3 B of padding.
    let mut bytes = MARKER.to_vec();
    assert_eq!(bytes[176..180], 3u32.to_le_bytes());
    bytes[176..180].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = Marker::decode(&bytes).unwrap_err();
    assert!(matches!(e, CdrError::Truncated { need, .. } if need == u64::from(u32::MAX) * 24), "{e}");
    // A string claiming more than remains.
    let mut bytes = HEADER_LE.to_vec();
    bytes.extend([0; 8]);
    bytes.extend(1000u32.to_le_bytes());
    bytes.extend(b"abc\0");
    assert!(matches!(Image::decode(&bytes), Err(CdrError::Truncated { need: 1000, .. })));
}

#[test]
fn cdr_framing_errors() {
    assert_eq!(Reader::new(&[0, 1, 0]).unwrap_err(), CdrError::NoHeader { len: 3 });
    for id in [[0x00, 0x02], [0x00, 0x07], [0x00, 0x11], [0x01, 0x00]] {
        let bytes = [id[0], id[1], 0, 0];
        let e = Reader::new(&bytes).unwrap_err();
        assert_eq!(e, CdrError::Encapsulation { id: u16::from_be_bytes(id) });
        assert!(e.to_string().contains("plain CDR"), "{e}");
    }
    // Up to 3 bytes of end padding are taken; 4 are a different message.
    let padded = [IMAGE_RGB8, &[0, 0, 0]].concat();
    assert_eq!(Image::decode(&padded).unwrap(), rgb());
    let e = Image::decode(&[IMAGE_RGB8, &[0, 0, 0, 0]].concat()).unwrap_err();
    assert_eq!(e, CdrError::TrailingBytes { offset: IMAGE_RGB8.len(), count: 4 });
    // ROI's do_rectify is a bool: only 0 or 1.
    let mut bytes = CAMERA_INFO.to_vec();
    let last = bytes.len() - 1;
    bytes[last] = 2;
    assert_eq!(CameraInfo::decode(&bytes).unwrap_err(), CdrError::BadBool { offset: last, value: 2 });
    // frame_id's NUL replaced, then a non-UTF-8 byte in it.
    let mut bytes = IMAGE_RGB8.to_vec();
    bytes[16 + 26] = b'x';
    assert_eq!(Image::decode(&bytes).unwrap_err(), CdrError::StringNotTerminated { offset: 16, len: 27 });
    let mut bytes = IMAGE_RGB8.to_vec();
    bytes[16] = 0xFF;
    assert_eq!(Image::decode(&bytes).unwrap_err(), CdrError::NotUtf8 { offset: 16 });
}

#[test]
fn alignment_is_measured_after_the_header() {
    let mut w = Writer::new();
    w.u8(7);
    w.f64(1.5);
    w.u8(8);
    w.u32(9);
    w.string("ab");
    w.u16(10);
    let bytes = w.into_bytes();
    // u8 at 4, padding to 12 (8 past the header), f64, u8 at 20, padding to 24, u32, string.
    let mut expected = HEADER_LE.to_vec();
    expected.push(7);
    expected.extend([0; 7]);
    expected.extend(1.5f64.to_le_bytes());
    expected.push(8);
    expected.extend([0; 3]);
    expected.extend(9u32.to_le_bytes());
    expected.extend(3u32.to_le_bytes());
    expected.extend(b"ab\0");
    expected.push(0);
    expected.extend(10u16.to_le_bytes());
    assert_eq!(bytes, expected);
    let mut r = Reader::new(&bytes).unwrap();
    assert_eq!(
        (r.u8(), r.f64(), r.u8(), r.u32(), r.string(), r.u16()),
        (Ok(7), Ok(1.5), Ok(8), Ok(9), Ok("ab"), Ok(10))
    );
    assert_eq!(r.remaining(), 0);
}
