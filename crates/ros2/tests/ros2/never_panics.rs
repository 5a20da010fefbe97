//! Whatever the bytes, decoding returns; so do the checks and copies of what decodes.

use proptest::prelude::*;
use reachline_ros2::cdr::HEADER_LE;
use reachline_ros2::check;
use reachline_ros2::msg::{
    CameraInfo, ColorRgba, CompressedImage, Duration, Header, Image, Marker, MarkerArray, MeshFile, Odometry, Point,
    PointStamped, Pose, PoseArray, PoseStamped, Quaternion, TfMessage, Time, TransformStamped, UvCoordinate, Vector3,
};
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
    let _ = PoseStamped::decode(bytes);
    let _ = PointStamped::decode(bytes);
    let _ = PoseArray::decode(bytes);
    let _ = Marker::decode(bytes);
    let _ = MarkerArray::decode(bytes);
}

fn header() -> impl Strategy<Value = Header> {
    (any::<i32>(), any::<u32>(), "\\PC{0,12}")
        .prop_map(|(sec, nanosec, frame_id)| Header { stamp: Time { sec, nanosec }, frame_id })
}

fn pose() -> impl Strategy<Value = Pose> {
    any::<[f64; 7]>().prop_map(|[x, y, z, qx, qy, qz, qw]| Pose {
        position: Point { x, y, z },
        orientation: Quaternion { x: qx, y: qy, z: qz, w: qw },
    })
}

/// Any Marker: every number any value (NaN included), strings of any length and characters.
fn marker() -> impl Strategy<Value = Marker> {
    use proptest::collection::vec as v;
    let head = (header(), "\\PC{0,12}", any::<[i32; 3]>(), pose(), any::<[f64; 3]>(), any::<[f32; 4]>());
    let middle = (any::<(i32, u32)>(), any::<bool>(), v(any::<[f64; 3]>(), 0..4), v(any::<[f32; 4]>(), 0..4));
    let texture = ("\\PC{0,12}", header(), "\\PC{0,5}", v(any::<u8>(), 0..9), v(any::<[f32; 2]>(), 0..4));
    let tail = ("\\PC{0,20}", "\\PC{0,12}", "\\PC{0,8}", v(any::<u8>(), 0..9), any::<bool>());
    (head, middle, texture, tail).prop_map(|(head, middle, texture, tail)| {
        let (header, ns, [id, type_, action], pose, [sx, sy, sz], [r, g, b, a]) = head;
        let ((sec, nanosec), frame_locked, points, colors) = middle;
        let (texture_resource, texture_header, format, texture_data, uvs) = texture;
        let (text, mesh_resource, filename, mesh_data, mesh_use_embedded_materials) = tail;
        Marker {
            header,
            ns,
            id,
            type_,
            action,
            pose,
            scale: Vector3 { x: sx, y: sy, z: sz },
            color: ColorRgba { r, g, b, a },
            lifetime: Duration { sec, nanosec },
            frame_locked,
            points: points.into_iter().map(|[x, y, z]| Point { x, y, z }).collect(),
            colors: colors.into_iter().map(|[r, g, b, a]| ColorRgba { r, g, b, a }).collect(),
            texture_resource,
            texture: CompressedImage { header: texture_header, format, data: texture_data },
            uv_coordinates: uvs.into_iter().map(|[u, v]| UvCoordinate { u, v }).collect(),
            text,
            mesh_resource,
            mesh_file: MeshFile { filename, data: mesh_data },
            mesh_use_embedded_materials,
        }
    })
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

    // Compared as bytes, bit for bit: NaN != NaN would fail a comparison of the messages.
    #[test]
    fn encoded_markers_decode_to_themselves(markers in proptest::collection::vec(marker(), 0..3)) {
        let array = MarkerArray { markers };
        let bytes = array.encode();
        prop_assert_eq!(MarkerArray::decode(&bytes).unwrap().encode(), bytes);
        for m in &array.markers {
            let bytes = m.encode();
            prop_assert_eq!(Marker::decode(&bytes).unwrap().encode(), bytes);
        }
    }

    #[test]
    fn encoded_poses_decode_to_themselves(header in header(), poses in proptest::collection::vec(pose(), 0..4)) {
        let array = PoseArray { header: header.clone(), poses };
        let bytes = array.encode();
        prop_assert_eq!(PoseArray::decode(&bytes).unwrap().encode(), bytes);
        if let Some(&pose) = array.poses.first() {
            let bytes = PoseStamped { header: header.clone(), pose }.encode();
            prop_assert_eq!(PoseStamped::decode(&bytes).unwrap().encode(), bytes);
            let bytes = PointStamped { header, point: pose.position }.encode();
            prop_assert_eq!(PointStamped::decode(&bytes).unwrap().encode(), bytes);
        }
    }
}
