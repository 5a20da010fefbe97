//! Whatever the bytes, decoding returns; so do the checks and copies of what decodes.

use proptest::prelude::*;
use reachline_ros2::cdr::HEADER_LE;
use reachline_ros2::check;
use reachline_ros2::msg::{CameraInfo, Image, Odometry, TfMessage, TransformStamped};
use reachline_ros2::pixels::{copy_color, copy_depth};

use crate::fixtures::ALL;

fn everything(bytes: &[u8]) {
    if let Ok(image) = Image::decode(bytes) {
        let n = image.width as usize * image.height as usize;
        if n <= 1 << 16 {
            if let Ok(enc) = check::color(&image, image.width, image.height) {
                copy_color(&image, enc, &mut vec![0; n * 3]).unwrap();
            }
            if let Ok(enc) = check::depth(&image, image.width, image.height) {
                copy_depth(&image, enc, 5000, &mut vec![0; n]).unwrap();
            }
        }
    }
    if let Ok(info) = CameraInfo::decode(bytes) {
        let _ = check::camera_info(&info);
    }
    if let Ok(tf) = TfMessage::decode(bytes) {
        for t in &tf.transforms {
            let _ = check::transform(t);
        }
    }
    let _ = TransformStamped::decode(bytes);
    let _ = Odometry::decode(bytes);
}

proptest! {
    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        everything(&bytes);
    }

    #[test]
    fn random_bytes_after_a_valid_header(tail in proptest::collection::vec(any::<u8>(), 0..512)) {
        everything(&[HEADER_LE.as_slice(), &tail].concat());
    }

    #[test]
    fn golden_messages_with_bytes_changed(
        which in 0..ALL.len(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
    ) {
        let mut bytes = ALL[which].1.to_vec();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        everything(&bytes);
    }

    #[test]
    fn encoded_images_decode_to_themselves(
        sec in any::<i32>(), nanosec in any::<u32>(), frame_id in "[a-z_]{0,40}", encoding in "[a-z0-9]{0,12}",
        width in any::<u32>(), height in any::<u32>(), step in any::<u32>(), big in any::<bool>(),
        data in proptest::collection::vec(any::<u8>(), 0..64),
    ) {
        let header = reachline_ros2::msg::Header { stamp: reachline_ros2::msg::Time { sec, nanosec }, frame_id };
        let image = Image { header, height, width, encoding: &encoding, is_bigendian: big, step, data: &data };
        let bytes = image.encode();
        prop_assert_eq!(Image::decode(&bytes).unwrap(), image);
    }
}
