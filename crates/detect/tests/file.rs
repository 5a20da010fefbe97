//! Detector files: every shipped one loads, the default one matches the
//! default world, and every bad value is refused with an error naming the
//! file, the entry and the key.

use std::path::{Path, PathBuf};

use reachline_config::ConfigError;
use reachline_detect::{ColourBlobs, Connectivity, DetectError, file};

fn detectors_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/detectors")
}

fn shipped_text() -> String {
    std::fs::read_to_string(detectors_dir().join("colour_blobs.toml")).unwrap()
}

#[test]
fn every_shipped_detector_file_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(detectors_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            ColourBlobs::load(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 1);
}

#[test]
fn the_shipped_classes_are_the_default_worlds_objects_in_order() {
    let spec = file::load(&detectors_dir().join("colour_blobs.toml")).unwrap();
    let world = reachline_world::World::load(&detectors_dir().join("../worlds/default.toml")).unwrap();
    let objects = &world.spec().objects;
    assert_eq!(spec.classes.len(), objects.len());
    for (k, (c, o)) in spec.classes.iter().zip(objects).enumerate() {
        assert_eq!((c.name.as_str(), c.id, c.rgb), (o.name.as_str(), k as u16 + 1, o.rgb));
    }
    assert_eq!((spec.samples_across, spec.max_detections, spec.connectivity), (Some(320), 32, Connectivity::Eight));
    // The default world's 640x480 camera is sampled at stride 2.
    assert_eq!(spec.stride_for(640), 2);
}

#[test]
fn defaults_apply_when_keys_are_left_out() {
    let text = shipped_text()
        .replace("samples_across = 320 ", "")
        .replace("max_detections = 32", "")
        .replace("connectivity = 8", "");
    let spec = file::parse(&text, Path::new("d.toml")).unwrap();
    assert_eq!((spec.stride, spec.max_detections, spec.connectivity), (2, 32, Connectivity::Eight));
    let four = file::parse(&shipped_text().replace("connectivity = 8", "connectivity = 4"), Path::new("d.toml"));
    assert_eq!(four.unwrap().connectivity, Connectivity::Four);
}

#[test]
fn samples_across_derives_the_stride_from_the_frame_width() {
    let spec = file::parse(&shipped_text(), Path::new("d.toml")).unwrap();
    assert_eq!(spec.samples_across, Some(320));
    let strides: Vec<u32> = [160, 320, 640, 1000, 1280, 1920].map(|w| spec.stride_for(w)).to_vec();
    assert_eq!(strides, [1, 1, 2, 3, 4, 6]);
    // Without it, the stride is the file's whatever the width.
    let fixed = shipped_text().replace("samples_across = 320 ", "stride = 2 ");
    assert_eq!(file::parse(&fixed, Path::new("d.toml")).unwrap().stride_for(1280), 2);
}

/// Replaces `from` (which must occur) in the shipped file and parses the result as `bad.toml`.
fn parse_with(from: &str, to: &str) -> DetectError {
    let text = shipped_text();
    assert!(text.contains(from), "the shipped file has no {from:?}");
    file::parse(&text.replacen(from, to, 1), Path::new("bad.toml")).unwrap_err()
}

#[test]
fn every_bad_value_names_the_file_entry_and_key() {
    let cases = [
        ("samples_across = 320", "stride = 0", "top level", "stride"),
        ("min_pixels = 8", "min_pixels = 0", "top level", "min_pixels"),
        ("tolerance = 0.05", "tolerance = 0.0", "top level", "tolerance"),
        ("tolerance = 0.05", "tolerance = -0.1", "top level", "tolerance"),
        ("tolerance = 0.05", "tolerance = 0.7", "top level", "tolerance"),
        ("tolerance = 0.05", "tolerance = nan", "top level", "tolerance"),
        ("tolerance = 0.05", "tolerance = inf", "top level", "tolerance"),
        ("min_chroma = 40", "min_chroma = 0", "top level", "min_chroma"),
        ("min_chroma = 40", "min_chroma = 256", "top level", "min_chroma"),
        ("max_detections = 32", "max_detections = 0", "top level", "max_detections"),
        ("max_detections = 32", "max_detections = 129", "top level", "max_detections"),
        ("connectivity = 8", "connectivity = 6", "top level", "connectivity"),
        ("samples_across = 320", "samples_across = 0", "top level", "samples_across"),
        ("samples_across = 320", "stride = 2\nsamples_across = 320", "top level", "samples_across"),
        ("name = \"green_ball\"", "name = \"red_ball\"", "class[1] (red_ball)", "name"),
        ("name = \"green_ball\"", "name = \"\"", "class[1] ()", "name"),
        ("id = 3", "id = 1", "class[2] (blue_box)", "id"),
        ("id = 4", "id = 0", "class[3] (yellow_box)", "id"),
        ("rgb = [210, 40, 200]", "rgb = [128, 128, 128]", "class[4] (magenta_ball)", "rgb"),
    ];
    for (from, to, entry, key) in cases {
        let e = parse_with(from, to);
        match &e {
            DetectError::Config(ConfigError::Value { path, entry: got_entry, key: got_key, .. }) => {
                assert_eq!(
                    (path.as_path(), got_entry.as_str(), *got_key),
                    (Path::new("bad.toml"), entry, key),
                    "{to}: {e}"
                );
            }
            other => panic!("{to}: expected a value error, got {other:?}"),
        }
        let message = e.to_string();
        assert!(message.starts_with(&format!("bad.toml: {entry} key `{key}`: ")), "{to}: {message}");
    }
}

#[test]
fn a_file_without_classes_is_refused() {
    let text = shipped_text();
    let head = &text[..text.find("[[class]]").unwrap()];
    let e = file::parse(head, Path::new("bad.toml")).unwrap_err();
    assert!(matches!(&e, DetectError::Config(ConfigError::Value { key: "class", .. })), "{e}");
    assert!(e.to_string().contains("at least one [[class]]"), "{e}");
}

#[test]
fn unknown_missing_and_mistyped_keys_are_syntax_errors_naming_the_key() {
    for (from, to, word) in [
        ("min_chroma = 40", "min_chroma = 40\nmin_saturation = 0.3", "min_saturation"),
        ("id = 2", "id = 2\ncolour = [1, 2, 3]", "colour"),
        ("min_pixels = 8", "", "min_pixels"),
        ("samples_across = 320", "stride = -2", "stride"),
        ("id = 5", "id = 70000", "id"),
        ("rgb = [220, 30, 30]", "rgb = [220, 30]", "rgb"),
        ("rgb = [220, 30, 30]", "rgb = [300, 30, 30]", "rgb"),
    ] {
        let e = parse_with(from, to);
        assert!(matches!(&e, DetectError::Config(ConfigError::Syntax { .. })), "{to}: {e:?}");
        let message = e.to_string();
        assert!(message.starts_with("bad.toml: ") && message.contains(word), "{to}: {message}");
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let e = ColourBlobs::load(Path::new("/no/such/detector.toml")).unwrap_err();
    assert!(matches!(&e, DetectError::Config(ConfigError::Io { .. })), "{e:?}");
    assert!(e.to_string().starts_with("/no/such/detector.toml: "), "{e}");
}
