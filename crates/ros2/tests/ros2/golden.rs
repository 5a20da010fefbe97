//! Each rosbags-written message decodes to the values make_fixtures.py gave it, and encodes
//! back to rosbags' bytes.

use reachline_ros2::msg::{
    CameraInfo, ColorRgba, CompressedImage, Duration, Header, Image, Marker, MarkerArray, MeshFile, Odometry, Point,
    PointStamped, Pose, PoseArray, PoseStamped, Quaternion, RegionOfInterest, TfMessage, Time, TransformStamped,
    UvCoordinate, Vector3,
};

use crate::fixtures::*;

fn header(sec: i32, nanosec: u32, frame_id: &str) -> Header {
    Header { stamp: Time { sec, nanosec }, frame_id: frame_id.into() }
}

/// `pose(p, q)` in make_fixtures.py.
fn pose([x, y, z]: [f64; 3], [qx, qy, qz, qw]: [f64; 4]) -> Pose {
    Pose { position: Point { x, y, z }, orientation: Quaternion { x: qx, y: qy, z: qz, w: qw } }
}

fn rgba(r: f32, g: f32, b: f32, a: f32) -> ColorRgba {
    ColorRgba { r, g, b, a }
}

/// A yaw of 0.5 rad, as in tf_message.
const YAW_HALF: [f64; 4] = [0.0, 0.0, 0.24740395925452294, 0.9689124217106447];

#[test]
fn rgb8_image_with_padded_rows_and_odd_string_lengths() {
    let image = Image::decode(IMAGE_RGB8).unwrap();
    assert_eq!(image.header, header(1_700_000_000, 123_456_789, "camera_color_optical_frame"));
    assert_eq!(image.header.stamp.to_nanos(), Ok(1_700_000_000_123_456_789));
    assert_eq!((image.height, image.width, image.encoding, image.is_bigendian, image.step), (2, 3, "rgb8", false, 10));
    assert_eq!(image.data, RGB);
    // Borrowed, not copied: the pixels are the message's last 20 bytes.
    assert!(std::ptr::eq(image.data.as_ptr(), IMAGE_RGB8[IMAGE_RGB8.len() - 20..].as_ptr()));
    assert_eq!(image.encode(), IMAGE_RGB8);
}

#[test]
fn depth_16uc1_image() {
    let image = Image::decode(IMAGE_16UC1).unwrap();
    assert_eq!(image.header, header(1_700_000_001, 5, "depth_optical"));
    assert_eq!((image.height, image.width, image.encoding, image.is_bigendian, image.step), (3, 4, "16UC1", false, 10));
    let mut expected = Vec::new();
    for row in DEPTH_MM.chunks(4) {
        expected.extend(row.iter().flat_map(|v| v.to_le_bytes()));
        expected.extend([0xEE, 0xEE]);
    }
    assert_eq!(image.data, expected);
    assert_eq!(image.encode(), IMAGE_16UC1);
}

fn expected_camera_info() -> CameraInfo {
    CameraInfo {
        header: header(1_700_000_000, 123_456_789, "camera_color_optical_frame"),
        height: 480,
        width: 640,
        distortion_model: "plumb_bob".into(),
        d: CAMERA_D.to_vec(),
        k: CAMERA_K,
        r: CAMERA_R,
        p: CAMERA_P,
        binning_x: 0,
        binning_y: 0,
        roi: RegionOfInterest { x_offset: 8, y_offset: 4, height: 472, width: 624, do_rectify: true },
    }
}

#[test]
fn camera_info_little_and_big_endian() {
    let info = CameraInfo::decode(CAMERA_INFO).unwrap();
    assert_eq!(info, expected_camera_info());
    assert_eq!(info.encode(), CAMERA_INFO);
    // Big-endian CDR decodes to the same message; the writer writes little-endian.
    assert_ne!(CAMERA_INFO_BE, CAMERA_INFO);
    assert_eq!(CameraInfo::decode(CAMERA_INFO_BE).unwrap(), info);
}

#[test]
fn tf_message_with_two_transforms() {
    let tf = TfMessage::decode(TF_MESSAGE).unwrap();
    assert_eq!(
        tf.transforms,
        [
            TransformStamped {
                header: header(1_700_000_000, 5_000_000, "world"),
                child_frame_id: "base_link".into(),
                translation: [1.5, -0.25, 0.0],
                rotation_xyzw: [0.0, 0.0, 0.24740395925452294, 0.9689124217106447],
            },
            TransformStamped {
                header: header(1_700_000_000, 6_000_000, "base_link"),
                child_frame_id: "camera_color_optical_frame".into(),
                translation: [0.1, 0.02, 0.3],
                rotation_xyzw: [-0.5, 0.5, -0.5, 0.5],
            },
        ]
    );
    assert_eq!(tf.encode(), TF_MESSAGE);
}

#[test]
fn odometry() {
    let odom = Odometry::decode(ODOMETRY).unwrap();
    assert_eq!(odom.header, header(1_700_000_002, 999_999_999, "odom"));
    assert_eq!(odom.child_frame_id, "base_link");
    assert_eq!(odom.pose.pose, pose([1.0, 2.0, 3.0], [0.0, 0.0, 0.6, 0.8]));
    assert_eq!(odom.twist.twist.linear, Vector3 { x: 0.5, y: 0.0, z: -0.125 });
    assert_eq!(odom.twist.twist.angular, Vector3 { x: 0.0, y: 0.0, z: 0.1 });
    for i in 0..36 {
        // The same products Python computed (i * 0.01, i * -0.5), bit for bit.
        assert_eq!(odom.pose.covariance[i], i as f64 * 0.01, "pose covariance {i}");
        assert_eq!(odom.twist.covariance[i], i as f64 * -0.5, "twist covariance {i}");
    }
    assert_eq!(odom.encode(), ODOMETRY);
}

#[test]
fn pose_stamped() {
    let p = PoseStamped::decode(POSE_STAMPED).unwrap();
    assert_eq!(
        p,
        PoseStamped {
            header: header(1_700_000_003, 250_000_000, "world"),
            pose: pose([0.4, -0.3, 0.85], [0.0, 0.0, 0.6, 0.8])
        }
    );
    assert_eq!(p.encode(), POSE_STAMPED);
}

#[test]
fn point_stamped() {
    let p = PointStamped::decode(POINT_STAMPED).unwrap();
    assert_eq!(
        p,
        PointStamped { header: header(1_700_000_004, 1, "base_link"), point: Point { x: 1.25, y: -2.5, z: 0.125 } }
    );
    assert_eq!(p.encode(), POINT_STAMPED);
}

#[test]
fn pose_array_with_padding_after_its_count() {
    let a = PoseArray::decode(POSE_ARRAY).unwrap();
    assert_eq!(a.header, header(1_700_000_005, 0, "map"));
    assert_eq!(a.poses, [pose([0.5, -0.25, 1.125], YAW_HALF), pose([-1.0, 0.0, 0.0], [-0.5, 0.5, -0.5, 0.5])]);
    // Stamp, "map\0" and the count end 20 B after the encapsulation header: 4 B of padding
    // before the first f64.
    assert_eq!(POSE_ARRAY[20..24], 2u32.to_le_bytes());
    assert_eq!(POSE_ARRAY[24..28], [0; 4]);
    assert_eq!(POSE_ARRAY[28..36], 0.5f64.to_le_bytes());
    assert_eq!(a.encode(), POSE_ARRAY);
}

/// The Marker make_fixtures.py's `marker()` builds: every sequence, texture and mesh empty.
fn simple_marker(
    ns: &str,
    id: i32,
    type_: i32,
    at: Pose,
    scale: [f64; 3],
    color: ColorRgba,
    lifetime: Duration,
) -> Marker {
    let [x, y, z] = scale;
    Marker {
        header: header(1_700_000_006, 123_000_000, "world"),
        ns: ns.into(),
        id,
        type_,
        action: Marker::ADD,
        pose: at,
        scale: Vector3 { x, y, z },
        color,
        lifetime,
        frame_locked: false,
        points: vec![],
        colors: vec![],
        texture_resource: String::new(),
        texture: CompressedImage::default(),
        uv_coordinates: vec![],
        text: String::new(),
        mesh_resource: String::new(),
        mesh_file: MeshFile::default(),
        mesh_use_embedded_materials: false,
    }
}

#[test]
fn marker_array_of_a_sphere_and_its_text() {
    let array = MarkerArray::decode(MARKER_ARRAY).unwrap();
    let sphere = simple_marker(
        "reach",
        7,
        Marker::SPHERE,
        pose([0.5, -0.25, 1.125], YAW_HALF),
        [0.1, 0.2, 0.3],
        rgba(0.25, 0.5, 1.0, 0.75),
        Duration { sec: 2, nanosec: 500_000_000 },
    );
    let text = Marker {
        text: "outside_workspace".into(),
        ..simple_marker(
            "reach_label",
            8,
            Marker::TEXT_VIEW_FACING,
            pose([0.5, -0.25, 1.375], [0.0, 0.0, 0.0, 1.0]),
            [0.0, 0.0, 0.05],
            rgba(1.0, 0.125, 0.0, 1.0),
            Duration { sec: 0, nanosec: 100_000_000 },
        )
    };
    assert_eq!(array.markers, [sphere, text]);
    // The empty strings are written as rosbags writes them: length 1, the NUL alone.
    assert_eq!(array.encode(), MARKER_ARRAY);
}

#[test]
fn marker_with_every_field_filled() {
    let marker = Marker::decode(MARKER).unwrap();
    let expected = Marker {
        header: header(1_700_000_007, 42, "camera_color_optical_frame"),
        ns: "mesh".into(),
        id: -3,
        type_: Marker::TRIANGLE_LIST,
        action: Marker::DELETE,
        pose: pose([0.0; 3], [0.0, 0.0, 0.0, 1.0]),
        scale: Vector3 { x: 1.0, y: 1.0, z: 1.0 },
        color: rgba(0.5, 0.5, 0.5, 1.0),
        lifetime: Duration { sec: -1, nanosec: 999_999_999 },
        frame_locked: true,
        points: vec![
            Point { x: 0.0, y: 0.0, z: 1.0 },
            Point { x: 0.5, y: 0.0, z: 1.0 },
            Point { x: 0.0, y: 0.5, z: 1.5 },
        ],
        colors: vec![rgba(1.0, 0.0, 0.0, 1.0), rgba(0.0, 1.0, 0.0, 0.5), rgba(0.0, 0.0, 1.0, 0.25)],
        texture_resource: "embedded://tex".into(),
        texture: CompressedImage {
            header: header(1_700_000_007, 41, "tex"),
            format: "png".into(),
            data: vec![0x89, 0x50, 0x4E, 0x47, 0x0D],
        },
        uv_coordinates: vec![
            UvCoordinate { u: 0.0, v: 0.0 },
            UvCoordinate { u: 1.0, v: 0.0 },
            UvCoordinate { u: 0.0, v: 0.75 },
        ],
        text: String::new(),
        mesh_resource: "package://reachline/arm.dae".into(),
        mesh_file: MeshFile { filename: "arm.stl".into(), data: vec![1, 2, 3] },
        mesh_use_embedded_materials: true,
    };
    assert_eq!(marker, expected);
    assert_eq!(marker.encode(), MARKER);
}

#[test]
fn type_names_are_the_schema_names_rosbags_writes() {
    assert_eq!(Image::TYPE, "sensor_msgs/msg/Image");
    assert_eq!(CameraInfo::TYPE, "sensor_msgs/msg/CameraInfo");
    assert_eq!(TfMessage::TYPE, "tf2_msgs/msg/TFMessage");
    assert_eq!(TransformStamped::TYPE, "geometry_msgs/msg/TransformStamped");
    assert_eq!(Odometry::TYPE, "nav_msgs/msg/Odometry");
    assert_eq!(PoseStamped::TYPE, "geometry_msgs/msg/PoseStamped");
    assert_eq!(PointStamped::TYPE, "geometry_msgs/msg/PointStamped");
    assert_eq!(PoseArray::TYPE, "geometry_msgs/msg/PoseArray");
    assert_eq!(Marker::TYPE, "visualization_msgs/msg/Marker");
    assert_eq!(MarkerArray::TYPE, "visualization_msgs/msg/MarkerArray");
    assert_eq!(Duration::TYPE, "builtin_interfaces/msg/Duration");
    assert_eq!(ColorRgba::TYPE, "std_msgs/msg/ColorRGBA");
    assert_eq!(UvCoordinate::TYPE, "visualization_msgs/msg/UVCoordinate");
    assert_eq!(MeshFile::TYPE, "visualization_msgs/msg/MeshFile");
    assert_eq!(CompressedImage::TYPE, "sensor_msgs/msg/CompressedImage");
}

#[test]
fn marker_constants_are_the_msg_files() {
    // The values in rosbags' Humble store (Marker.ARROW, ...).
    let types = [
        Marker::ARROW,
        Marker::CUBE,
        Marker::SPHERE,
        Marker::CYLINDER,
        Marker::LINE_STRIP,
        Marker::LINE_LIST,
        Marker::CUBE_LIST,
        Marker::SPHERE_LIST,
        Marker::POINTS,
        Marker::TEXT_VIEW_FACING,
        Marker::MESH_RESOURCE,
        Marker::TRIANGLE_LIST,
    ];
    assert_eq!(types, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]);
    assert_eq!([Marker::ADD, Marker::MODIFY, Marker::DELETE, Marker::DELETEALL], [0, 0, 2, 3]);
    // A default pose is the origin with the identity rotation (`float64 w 1`), not a zero
    // quaternion.
    assert_eq!(Quaternion::default(), Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 });
    assert_eq!(Marker::default().pose.orientation.w, 1.0);
    assert_eq!((Marker::default().type_, Marker::default().action), (Marker::ARROW, Marker::ADD));
}
