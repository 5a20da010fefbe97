//! The hand-written protobuf encoder against the reference implementation.
//!
//! Each sample is encoded here and by Python protobuf with Foxglove's published classes
//! (`python3 tools/python/gen_foxglove_descriptors.py --golden`, which builds the same
//! samples); the bytes must be identical, so a wrong field number, wire type or default
//! handling fails here rather than in Foxglove.

use reachline_record::Encode;
use reachline_record::foxglove::{
    CameraCalibration, DeletionKind, FrameTransform, FrameTransforms, ImageEncoding, Log, LogLevel, Primitive,
    RawImage, SceneEntity, SceneEntityDeletion, SceneUpdate,
};

fn hex(message: &impl Encode) -> String {
    let mut buf = Vec::new();
    message.encode(&mut buf).unwrap();
    buf.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn raw_image_matches_python_protobuf() {
    let data: Vec<u8> = (0..8).collect();
    let image = RawImage {
        timestamp_ns: 1_500_000_000,
        frame_id: "camera_optical",
        width: 2,
        height: 2,
        encoding: ImageEncoding::Depth16,
        step: 4,
        data: &data,
    };
    assert_eq!(hex(&image), RAW_IMAGE);
}

#[test]
fn camera_calibration_matches_python_protobuf() {
    let mut calibration =
        CameraCalibration::pinhole(2_000_000_001, "camera_optical", 640, 480, [600.0, 600.0, 320.0, 240.0]);
    calibration.distortion_model = "plumb_bob";
    calibration.d = &[0.1, -0.2, 0.0, 0.0, 0.01];
    assert_eq!(hex(&calibration), CAMERA_CALIBRATION);
}

#[test]
fn frame_transforms_match_python_protobuf() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let transforms = [
        FrameTransform {
            timestamp_ns: 3_000_000_000,
            parent_frame_id: "world",
            child_frame_id: "base_link",
            translation: [1.0, 2.0, 0.0],
            rotation: [0.0, 0.0, h, h],
        },
        FrameTransform {
            timestamp_ns: 3_000_000_000,
            parent_frame_id: "base_link",
            child_frame_id: "camera_optical",
            translation: [0.3, 0.0, 0.8],
            rotation: [-0.5, 0.5, -0.5, 0.5],
        },
    ];
    assert_eq!(hex(&FrameTransforms { transforms: &transforms }), FRAME_TRANSFORMS);
}

#[test]
fn scene_update_matches_python_protobuf() {
    let cubes = [Primitive::at([0.0, 0.0, 0.5], [1.0, 1.0, 1.0], [0.0, 0.0, 1.0, 0.2])];
    let spheres = [Primitive::at([0.5, -0.1, 0.3], [0.05, 0.05, 0.05], [0.0, 1.0, 0.0, 1.0])];
    let entity = SceneEntity {
        timestamp_ns: 4_000_000_000,
        frame_id: "base_link",
        id: "target-7",
        lifetime_ns: 0,
        frame_locked: true,
        metadata: &[("verdict", "reachable")],
        spheres: &spheres,
        cubes: &cubes,
    };
    let deletion = SceneEntityDeletion { timestamp_ns: 4_000_000_000, kind: DeletionKind::All, id: "" };
    assert_eq!(hex(&SceneUpdate { deletions: &[deletion], entities: &[entity] }), SCENE_UPDATE);
}

#[test]
fn log_matches_python_protobuf() {
    let log = Log {
        timestamp_ns: 5_000_000_000,
        level: LogLevel::Warning,
        message: "depth hole",
        name: "backproject",
        file: "backproject.rs",
        line: 42,
    };
    assert_eq!(hex(&log), LOG);
}

const RAW_IMAGE: &str = concat!(
    "0a0808011080cab5ee0115020000001d02000000220531365543312d04000000320800010203040506073a0e63616d65",
    "72615f6f70746963616c",
);
const CAMERA_CALIBRATION: &str = concat!(
    "0a040802100115800200001de00100002209706c756d625f626f622a289a9999999999b93f9a9999999999c9bf000000",
    "000000000000000000000000007b14ae47e17a843f32480000000000c082400000000000000000000000000000744000",
    "000000000000000000000000c082400000000000006e4000000000000000000000000000000000000000000000f03f3a",
    "48000000000000f03f000000000000000000000000000000000000000000000000000000000000f03f00000000000000",
    "0000000000000000000000000000000000000000000000f03f42600000000000c0824000000000000000000000000000",
    "007440000000000000000000000000000000000000000000c082400000000000006e4000000000000000000000000000",
    "0000000000000000000000000000000000f03f00000000000000004a0e63616d6572615f6f70746963616c",
);
const FRAME_TRANSFORMS: &str = concat!(
    "0a3e0a0208031205776f726c641a09626173655f6c696e6b221209000000000000f03f1100000000000000402a1219cd",
    "3b7f669ea0e63f21cd3b7f669ea0e63f0a590a0208031209626173655f6c696e6b1a0e63616d6572615f6f7074696361",
    "6c221209333333333333d33f199a9999999999e93f2a2409000000000000e0bf11000000000000e03f19000000000000",
    "e0bf21000000000000e03f",
);
const SCENE_UPDATE: &str = concat!(
    "0a060a020804100112db010a0208041209626173655f6c696e6b1a087461726765742d372200280132140a0776657264",
    "6963741209726561636861626c6542490a160a0919000000000000e03f120921000000000000f03f121b090000000000",
    "00f03f11000000000000f03f19000000000000f03f1a1219000000000000f03f219a9999999999c93f4a5b0a280a1b09",
    "000000000000e03f119a9999999999b9bf19333333333333d33f120921000000000000f03f121b099a9999999999a93f",
    "119a9999999999a93f199a9999999999a93f1a1211000000000000f03f21000000000000f03f",
);
const LOG: &str = concat!(
    "0a02080510031a0a646570746820686f6c65220b6261636b70726f6a6563742a0e6261636b70726f6a6563742e727335",
    "2a000000",
);
