//! Each rosbags-written message decodes to the values make_fixtures.py gave it, and encodes
//! back to rosbags' bytes.

use reachline_ros2::msg::{CameraInfo, Header, Image, Odometry, RegionOfInterest, TfMessage, Time, TransformStamped};

use crate::fixtures::*;

fn header(sec: i32, nanosec: u32, frame_id: &str) -> Header {
    Header { stamp: Time { sec, nanosec }, frame_id: frame_id.into() }
}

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
    assert_eq!(odom.pose.position, [1.0, 2.0, 3.0]);
    assert_eq!(odom.pose.orientation_xyzw, [0.0, 0.0, 0.6, 0.8]);
    assert_eq!(odom.twist.linear, [0.5, 0.0, -0.125]);
    assert_eq!(odom.twist.angular, [0.0, 0.0, 0.1]);
    for i in 0..36 {
        // The same products Python computed (i * 0.01, i * -0.5), bit for bit.
        assert_eq!(odom.pose.covariance[i], i as f64 * 0.01, "pose covariance {i}");
        assert_eq!(odom.twist.covariance[i], i as f64 * -0.5, "twist covariance {i}");
    }
    assert_eq!(odom.encode(), ODOMETRY);
}

#[test]
fn type_names_are_the_schema_names_rosbags_writes() {
    assert_eq!(Image::TYPE, "sensor_msgs/msg/Image");
    assert_eq!(CameraInfo::TYPE, "sensor_msgs/msg/CameraInfo");
    assert_eq!(TfMessage::TYPE, "tf2_msgs/msg/TFMessage");
    assert_eq!(TransformStamped::TYPE, "geometry_msgs/msg/TransformStamped");
    assert_eq!(Odometry::TYPE, "nav_msgs/msg/Odometry");
}
