//! Writing a recording and reading it back gives the same channels, bytes and metadata.

mod common;

use reachline_record::foxglove::{ImageEncoding, Log, LogLevel, RawImage};
use reachline_record::reachline::VerdictRecord;
use reachline_record::{Compression, Encode, RECORDING_METADATA, RecordError, RecordWriter, WriterOptions, read};

fn check_round_trip(name: &str, options: WriterOptions) {
    let (path, written) = common::sample_file(name, 60, 64, 48, options);
    let recording = read(&path).unwrap();
    assert!(!recording.truncated, "a finished file is complete");
    assert_eq!(recording.unreadable_bytes, 0);
    assert_eq!(recording.messages.len(), written.messages.len());
    for (got, (topic, log_time, bytes)) in recording.messages.iter().zip(&written.messages) {
        assert_eq!(got.topic(), topic);
        assert_eq!(got.log_time_ns, *log_time);
        assert_eq!(got.publish_time_ns, *log_time);
        assert!(got.data == *bytes, "bytes differ on {topic} at {log_time}");
    }
    for (topic, schema) in &written.schemas {
        assert_eq!(recording.message_counts[topic], written.count(topic) as u64, "{topic}");
        let channel = recording.channels.values().find(|c| c.topic == *topic).unwrap();
        assert_eq!(&channel.schema_name, schema);
        let (schema_encoding, message_encoding) =
            if schema.starts_with("foxglove.") { ("protobuf", "protobuf") } else { ("jsonschema", "json") };
        assert_eq!(channel.schema_encoding, schema_encoding);
        assert_eq!(channel.message_encoding, message_encoding);
        assert!(!channel.schema_data.is_empty());
    }
    assert_eq!(recording.channels.len(), written.schemas.len());
    // Sequence numbers count per channel from 1.
    let frames: Vec<u32> = recording.messages_on("reachline/test/frames").map(|m| m.sequence).collect();
    assert_eq!(frames, (1..=60).collect::<Vec<_>>());
    assert_eq!(recording.run().unwrap(), Some(common::run_metadata()));
    assert_eq!(recording.metadata_named(RECORDING_METADATA), Some(&common::recording_metadata()));
    assert!(recording.chunks >= 2, "{} chunks", recording.chunks);
}

#[test]
fn every_channel_round_trips_lz4() {
    check_round_trip("round_trip.mcap", WriterOptions::default());
}

#[test]
fn every_channel_round_trips_uncompressed() {
    check_round_trip(
        "round_trip_uncompressed.mcap",
        WriterOptions { compression: Compression::None, ..Default::default() },
    );
}

#[test]
fn lz4_shrinks_the_sample() {
    let (lz4, _) = common::sample_file("size_lz4.mcap", 30, 64, 48, WriterOptions::default());
    let (raw, _) = common::sample_file(
        "size_raw.mcap",
        30,
        64,
        48,
        WriterOptions { compression: Compression::None, ..Default::default() },
    );
    let (lz4, raw) = (std::fs::metadata(lz4).unwrap().len(), std::fs::metadata(raw).unwrap().len());
    assert!(lz4 < raw, "lz4 {lz4} B, uncompressed {raw} B");
}

#[test]
fn typed_writes_check_the_channel_schema() {
    let path = common::scratch("typed.mcap");
    let mut writer = RecordWriter::create(&path, WriterOptions::default()).unwrap();
    let images = writer.add_typed_channel::<RawImage>("reachline/test/frames").unwrap();
    let logs = writer.add_typed_channel::<Log>("reachline/test/log").unwrap();
    let log = Log { timestamp_ns: 5, level: LogLevel::Error, message: "m", name: "n", file: "", line: 0 };
    writer.write_message(logs, 5, &log).unwrap();
    let err = writer.write_message(images, 5, &log).unwrap_err();
    assert!(matches!(err, RecordError::SchemaMismatch { message: "foxglove.Log", .. }), "{err}");
    assert!(err.to_string().contains("reachline/test/frames"), "{err}");

    let short = [0u8; 10];
    let image = RawImage {
        timestamp_ns: 1,
        frame_id: "camera_optical",
        width: 4,
        height: 4,
        encoding: ImageEncoding::Depth16,
        step: 8,
        data: &short,
    };
    let err = writer.write_message(images, 6, &image).unwrap_err();
    assert!(err.to_string().contains("data is 10 B, step * height needs 32 B"), "{err}");
    let err = writer.write_message(images, 6, &RawImage { step: 6, data: &[0; 64], ..image }).unwrap_err();
    assert!(err.to_string().contains("step 6 B is shorter than a row"), "{err}");

    let mut verdict_schema = VerdictRecord::schema();
    verdict_schema.name = "reachline.Verdict";
    let err = writer.add_channel("reachline/test/frames", &verdict_schema).unwrap_err();
    assert!(matches!(err, RecordError::DuplicateTopic { .. }), "{err}");
    assert!(matches!(writer.add_channel("", &verdict_schema), Err(RecordError::EmptyTopic)));
    let err = writer.write(reachline_record::ChannelId(99), 7, 7, b"x").unwrap_err();
    assert!(matches!(err, RecordError::UnknownChannel { channel: 99 }), "{err}");
    writer.finish().unwrap();

    let recording = read(&path).unwrap();
    assert_eq!(recording.message_counts["reachline/test/log"], 1);
    assert_eq!(recording.message_counts["reachline/test/frames"], 0, "refused messages are not written");
}
