use std::path::{Path, PathBuf};

use super::*;
use crate::Distortion;

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cameras").join(name)
}

fn err(text: &str) -> String {
    parse(text, Path::new("cam.yaml"), None).unwrap_err().to_string()
}

const ROS: &str = "image_width: 640
image_height: 480
camera_name: test
camera_matrix:
  rows: 3
  cols: 3
  data: [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.1, -0.2, 0.0, 0.0, 0.05]
";

#[test]
fn reads_every_shipped_camera() {
    let tum = load(&config("tum_fr1_rgb.yaml"), None).unwrap();
    assert_eq!(tum.format, FileFormat::RosCameraInfo);
    assert_eq!(tum.name.as_deref(), Some("tum_fr1_rgb"));
    assert_eq!(*tum.camera.distortion(), Distortion::PlumbBob([0.262383, -0.953104, -0.005358, 0.002628, 1.163314]));
    assert_eq!(tum.camera.intrinsics().fx, 517.306408);
    assert!(tum.notes.is_empty(), "{:?}", tum.notes);

    let fr2 = load(&config("tum_fr2_rgb_opencv.yaml"), None).unwrap();
    assert_eq!(fr2.format, FileFormat::OpenCvFileStorage);
    assert_eq!(fr2.camera.intrinsics().cy, 249.701764);
    assert_eq!(fr2.camera.width(), 640);

    let rs = load(&config("realsense_d435i_ir_left.yaml"), None).unwrap();
    assert_eq!(*rs.camera.distortion(), Distortion::PlumbBob([0.0; 5]));

    let rational = load(&config("rational_polynomial_example.yaml"), None).unwrap();
    assert!(matches!(rational.camera.distortion(), Distortion::RationalPolynomial(_)));
}

#[test]
fn fisheye_file_needs_the_model_stated() {
    let path = config("fisheye_image_pipeline_ost.yaml");
    let msg = load(&path, None).unwrap_err().to_string();
    assert!(msg.contains("plumb_bob takes 5 coefficients"), "{msg}");
    assert!(msg.contains("--model equidistant"), "{msg}");
    let f = load(&path, Some(ModelName::Equidistant)).unwrap();
    assert_eq!(*f.camera.distortion(), Distortion::Equidistant([-0.030464, -0.019695, 0.002098, 0.001030]));
    assert!(f.notes.iter().any(|n| n.contains("using equidistant")), "{:?}", f.notes);
    assert!(f.notes.iter().any(|n| n.contains("projection_matrix")), "{:?}", f.notes);
}

#[test]
fn rejects_invalid_intrinsics_naming_key_and_value() {
    let m = err(&ROS.replace("data: [500.0, 0.0, 320.0", "data: [-500.0, 0.0, 320.0"));
    assert!(m.contains("cam.yaml") && m.contains("camera_matrix (fx)") && m.contains("-500"), "{m}");
    let m = err(&ROS.replace("500.0, 240.0", ".nan, 240.0"));
    assert!(m.contains("camera_matrix.data[4]") && m.contains("finite"), "{m}");
    let m = err(&ROS.replace("0.0, 500.0, 240.0, 0.0, 0.0, 1.0", "0.0, 500.0, 240.0, 0.0, 0.0, 2.0"));
    assert!(m.contains("camera_matrix.data[8]"), "{m}");
    let m = err(&ROS.replace("[500.0, 0.0, 320.0", "[500.0, 0.5, 320.0"));
    assert!(m.contains("skew"), "{m}");
    let m = err(&ROS.replace("cols: 5\n  data: [0.1, -0.2, 0.0, 0.0, 0.05]", "cols: 3\n  data: [0.1, -0.2, 0.0]"));
    assert!(m.contains("plumb_bob takes 5 coefficients"), "{m}");
    let m = err(&ROS.replace("cols: 5", "cols: 6"));
    assert!(m.contains("rows x cols = 1 x 6 needs 6 values"), "{m}");
    let m = err(&ROS.replace("plumb_bob", "pinhole_magic"));
    assert!(m.contains("distortion_model") && m.contains("pinhole_magic") && m.contains("accepted"), "{m}");
    let m = err(&ROS.replace("image_width: 640", "image_width: 0"));
    assert!(m.contains("image_width"), "{m}");
    let m = err(&ROS.replace("image_height: 480\n", ""));
    assert!(m.contains("missing key `image_height`"), "{m}");
    let m = err(&ROS.replace("0.1, -0.2", "oops, -0.2"));
    assert!(m.contains("distortion_coefficients.data[0]") && m.contains("'oops'"), "{m}");
    let m = err("image_width: [640\n");
    assert!(m.contains("not valid YAML"), "{m}");
}

#[test]
fn opencv_counts_decide_the_model() {
    let base = std::fs::read_to_string(config("tum_fr2_rgb_opencv.yaml")).unwrap();
    let four = base.replace("cols: 5", "cols: 4").replace(", 0.917205 ]", " ]");
    let f = parse(&four, Path::new("four.yaml"), None).unwrap();
    assert_eq!(*f.camera.distortion(), Distortion::PlumbBob([0.231222, -0.784899, -0.003257, -0.000105, 0.0]));
    let twelve = base.replace("cols: 5", "cols: 12").replace(", 0.917205 ]", ", 0.9, 0., 0., 0., 0., 0., 0., 0.1 ]");
    let m = parse(&twelve, Path::new("twelve.yaml"), None).unwrap_err().to_string();
    assert!(m.contains("thin-prism"), "{m}");
}
