//! Shared by the camera integration tests: the shipped cameras and the OpenCV fixtures.

use std::path::{Path, PathBuf};

use reachline_camera::file::{self, CameraFile};
use reachline_camera::{Camera, ModelName};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every shipped camera with the model override it needs.
pub const CAMERAS: [(&str, Option<ModelName>); 5] = [
    ("tum_fr1_rgb", None),
    ("tum_fr2_rgb_opencv", None),
    ("realsense_d435i_ir_left", None),
    ("rational_polynomial_example", None),
    ("fisheye_image_pipeline_ost", Some(ModelName::Equidistant)),
];

pub fn camera(name: &str, model: Option<ModelName>) -> Camera {
    let f: CameraFile = file::load(&repo().join("config/cameras").join(format!("{name}.yaml")), model).unwrap();
    f.camera
}

/// Rows of an OpenCV fixture CSV as numbers.
#[allow(dead_code)] // not every test binary that includes this module reads fixtures
pub fn fixture(name: &str) -> Vec<Vec<f64>> {
    let path = repo().join("tests/data/opencv").join(name);
    let mut reader = csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    reader.records().map(|r| r.unwrap().iter().map(|v| v.parse::<f64>().unwrap()).collect()).collect()
}
