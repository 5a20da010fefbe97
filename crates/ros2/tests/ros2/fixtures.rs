//! The files `tests/data/make_fixtures.py` wrote with rosbags, and the values it wrote into them.

use std::path::PathBuf;

pub const IMAGE_RGB8: &[u8] = include_bytes!("../data/image_rgb8.cdr");
pub const IMAGE_16UC1: &[u8] = include_bytes!("../data/image_16uc1.cdr");
pub const CAMERA_INFO: &[u8] = include_bytes!("../data/camera_info.cdr");
pub const CAMERA_INFO_BE: &[u8] = include_bytes!("../data/camera_info_be.cdr");
pub const TF_MESSAGE: &[u8] = include_bytes!("../data/tf_message.cdr");
pub const ODOMETRY: &[u8] = include_bytes!("../data/odometry.cdr");
pub const POSE_STAMPED: &[u8] = include_bytes!("../data/pose_stamped.cdr");
pub const POINT_STAMPED: &[u8] = include_bytes!("../data/point_stamped.cdr");
pub const POSE_ARRAY: &[u8] = include_bytes!("../data/pose_array.cdr");
pub const MARKER_ARRAY: &[u8] = include_bytes!("../data/marker_array.cdr");
pub const MARKER: &[u8] = include_bytes!("../data/marker.cdr");

/// Every golden message, named.
pub const ALL: &[(&str, &[u8])] = &[
    ("image_rgb8", IMAGE_RGB8),
    ("image_16uc1", IMAGE_16UC1),
    ("camera_info", CAMERA_INFO),
    ("camera_info_be", CAMERA_INFO_BE),
    ("tf_message", TF_MESSAGE),
    ("odometry", ODOMETRY),
    ("pose_stamped", POSE_STAMPED),
    ("point_stamped", POINT_STAMPED),
    ("pose_array", POSE_ARRAY),
    ("marker_array", MARKER_ARRAY),
    ("marker", MARKER),
];

/// `RGB` in make_fixtures.py: 3x2 rgb8, step 10, each row padded with 0xEE.
pub const RGB: [u8; 20] = [10, 11, 12, 20, 21, 22, 30, 31, 32, 0xEE, 40, 41, 42, 50, 51, 52, 60, 61, 62, 0xEE];
/// `DEPTH_MM` in make_fixtures.py: 4x3, row-major.
pub const DEPTH_MM: [u16; 12] = [0, 1000, 1234, 65535, 1, 2, 3, 4, 500, 0, 13107, 7];

pub const CAMERA_D: [f64; 5] = [0.1, -0.25, 0.001, -0.0005, 0.08];
pub const CAMERA_K: [f64; 9] = [615.3, 0.0, 320.5, 0.0, 615.9, 240.25, 0.0, 0.0, 1.0];
pub const CAMERA_R: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
pub const CAMERA_P: [f64; 12] = [615.3, 0.0, 320.5, 0.0, 0.0, 615.9, 240.25, 0.0, 0.0, 0.0, 1.0, 0.0];

pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// A fresh, empty directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reachline-ros2").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
