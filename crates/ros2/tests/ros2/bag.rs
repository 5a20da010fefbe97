//! Bags written by rosbags, and the bags and files that are refused.

use std::path::Path;

use reachline_record::{RecordWriter, Schema, SchemaEncoding, WriterOptions};
use reachline_ros2::bag::{Bag, BagError, TopicInfo};
use reachline_ros2::msg::{CameraInfo, Image, TfMessage};

use crate::fixtures::*;

const T0: u64 = 1_700_000_000_000_000_000;

fn topic(name: &str, msgtype: &str, count: u64) -> TopicInfo {
    TopicInfo { name: name.into(), msgtype: msgtype.into(), encoding: "cdr".into(), count }
}

#[test]
fn tiny_bag_lists_its_topics_and_streams_its_messages_in_file_order() {
    let dir = data_dir().join("tiny_bag");
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.files(), [dir.join("tiny_bag.mcap")]);
    assert_eq!(
        bag.topics(),
        [
            topic("/camera/color/image_raw", Image::TYPE, 2),
            topic("/camera/color/camera_info", CameraInfo::TYPE, 1),
            topic("/tf", TfMessage::TYPE, 1),
        ]
    );
    assert_eq!(bag.topic("/tf").map(|t| t.count), Some(1));
    assert_eq!(bag.topic("/nope"), None);
    assert_eq!(bag.message_count(), 4);
    assert_eq!(bag.time_range_ns(), Some((T0, T0 + 33_333_333)));
    assert!(bag.truncated().is_empty());

    let messages: Vec<_> = bag.messages().unwrap().collect::<Result<_, _>>().unwrap();
    let order: Vec<_> = messages.iter().map(|m| (m.ordinal, &*m.topic, &*m.msgtype, m.log_time_ns)).collect();
    assert_eq!(
        order,
        [
            (0, "/camera/color/camera_info", CameraInfo::TYPE, T0),
            (1, "/camera/color/image_raw", Image::TYPE, T0 + 1),
            (2, "/tf", TfMessage::TYPE, T0 + 5_000_000),
            (3, "/camera/color/image_raw", Image::TYPE, T0 + 33_333_333),
        ]
    );
    assert_eq!(CameraInfo::decode(&messages[0].data).unwrap(), CameraInfo::decode(CAMERA_INFO).unwrap());
    assert_eq!(messages[2].data, TF_MESSAGE);
    for (m, seed, nanosec) in [(&messages[1], 0u8, 1), (&messages[3], 100, 33_333_333)] {
        let image = Image::decode(&m.data).unwrap();
        assert_eq!((image.header.stamp.sec, image.header.stamp.nanosec), (1_700_000_000, nanosec));
        assert_eq!((image.width, image.height, image.encoding, image.step), (4, 3, "rgb8", 12));
        assert_eq!(image.data, (0..36).map(|i| seed + i).collect::<Vec<u8>>());
    }
}

#[test]
fn a_bag_opens_from_its_directory_its_metadata_or_its_mcap_file() {
    let dir = data_dir().join("tiny_bag");
    for path in [dir.join("metadata.yaml"), dir.join("tiny_bag.mcap")] {
        let bag = Bag::open(&path).unwrap();
        assert_eq!(bag.message_count(), 4, "{}", path.display());
        assert_eq!(bag.topics().len(), 3);
    }
    // Without metadata.yaml, the directory's .mcap files are taken.
    let scratch = scratch("no_metadata");
    std::fs::copy(dir.join("tiny_bag.mcap"), scratch.join("b.mcap")).unwrap();
    assert_eq!(Bag::open(&scratch).unwrap().message_count(), 4);
}

#[cfg(feature = "zstd")]
#[test]
fn zstd_chunks_are_read_with_the_zstd_feature() {
    let bag = Bag::open(&data_dir().join("tiny_bag_zstd")).unwrap();
    let plain = Bag::open(&data_dir().join("tiny_bag")).unwrap();
    assert_eq!(bag.topics(), plain.topics());
    let data = |b: &Bag| b.messages().unwrap().map(|m| m.unwrap().data).collect::<Vec<_>>();
    assert_eq!(data(&bag), data(&plain), "the same messages, compressed differently");
}

#[cfg(not(feature = "zstd"))]
#[test]
fn zstd_chunks_are_refused_saying_how_to_convert() {
    let e = Bag::open(&data_dir().join("tiny_bag_zstd")).unwrap_err();
    assert!(matches!(e, BagError::ChunkCompression { .. }), "{e:?}");
    let text = e.to_string();
    for w in ["tiny_bag_zstd.mcap", "zstd", "rosbags-convert", "Lz4"] {
        assert!(text.contains(w), "{text:?} should mention {w:?}");
    }
}

#[test]
fn sqlite3_bags_are_refused_by_name() {
    let dir = scratch("sqlite3");
    std::fs::write(dir.join("b_0.db3"), b"SQLite format 3\0").unwrap();
    for path in [dir.clone(), dir.join("b_0.db3")] {
        let e = Bag::open(&path).unwrap_err();
        assert!(matches!(&e, BagError::Storage { storage, .. } if storage == "sqlite3"), "{e:?}");
        assert!(e.to_string().contains("storage sqlite3 is not supported"), "{e}");
    }
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - b_0.db3\n",
    )
    .unwrap();
    assert!(matches!(Bag::open(&dir), Err(BagError::Storage { .. })));
}

#[test]
fn what_is_not_a_bag_is_named() {
    let missing = data_dir().join("no_such_bag");
    let e = Bag::open(&missing).unwrap_err();
    assert!(matches!(&e, BagError::Io { path, .. } if path == &missing), "{e:?}");
    let empty = scratch("empty");
    let e = Bag::open(&empty).unwrap_err();
    assert!(matches!(e, BagError::NotABag { .. }), "{e:?}");
    assert!(e.to_string().contains("no metadata.yaml and no .mcap"), "{e}");
    let e = Bag::open(&data_dir().join("make_fixtures.py")).unwrap_err();
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
    // A listed file that is missing.
    let dir = scratch("missing_file");
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n  - gone.mcap\n",
    )
    .unwrap();
    let e = Bag::open(&dir).unwrap_err();
    assert!(e.to_string().contains("gone.mcap"), "{e}");
}

#[test]
fn a_channel_that_is_not_cdr_is_refused() {
    let path = scratch("json").join("run.mcap");
    let mut w = RecordWriter::create(&path, WriterOptions::default()).unwrap();
    let schema = Schema { name: "reachline.Thing", encoding: SchemaEncoding::JsonSchema, data: b"{}" };
    let channel = w.add_channel("reachline/default/things", &schema).unwrap();
    w.write(channel, 1, 1, b"{}").unwrap();
    w.finish().unwrap();
    let e = Bag::open(&path).unwrap_err();
    assert!(
        matches!(&e, BagError::NotCdr { topic, encoding, .. } if topic == "reachline/default/things" && encoding == "json"),
        "{e:?}"
    );
}

fn cut(from: &Path, to: &Path, len: usize) {
    let bytes = std::fs::read(from).unwrap();
    std::fs::write(to, &bytes[..len]).unwrap();
}

#[test]
fn a_cut_off_bag_reads_what_is_complete_and_says_so() {
    let full = data_dir().join("tiny_bag/tiny_bag.mcap");
    let len = std::fs::metadata(&full).unwrap().len() as usize;
    let dir = scratch("cut");
    let mut seen_truncated = false;
    for at in (0..len).step_by(97) {
        let path = dir.join("cut.mcap");
        cut(&full, &path, at);
        match Bag::open(&path) {
            Ok(bag) => {
                assert!(bag.message_count() <= 4);
                let streamed = bag.messages().unwrap().filter(Result::is_ok).count() as u64;
                assert_eq!(streamed, bag.message_count(), "cut at {at}");
                seen_truncated |= !bag.truncated().is_empty();
            }
            Err(e) => assert!(matches!(e, BagError::Mcap(_)), "cut at {at}: {e:?}"),
        }
    }
    assert!(seen_truncated);
}
