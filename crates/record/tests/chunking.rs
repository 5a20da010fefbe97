//! Chunks are bounded by log-time age, by size and by explicit flushes: a chunk is what a crash
//! can lose.

mod common;

use std::time::Duration;

use reachline_record::foxglove::{Log, LogLevel};
use reachline_record::{Compression, Encode, RecordWriter, WriterOptions, read};

fn log_line(t: u64) -> Log<'static> {
    Log { timestamp_ns: t, level: LogLevel::Info, message: "tick", name: "test", file: "", line: 0 }
}

/// The (start, end) log times of each chunk, from the file's own chunk index.
fn chunk_spans(path: &std::path::Path) -> Vec<(u64, u64)> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a finished file has a summary");
    summary.chunk_indexes.iter().map(|c| (c.message_start_time, c.message_end_time)).collect()
}

#[test]
fn messages_spanning_3_s_of_log_time_make_at_least_3_chunks() {
    let path = common::scratch("chunks_by_time.mcap");
    let options = WriterOptions { max_chunk_bytes: u64::MAX, ..Default::default() };
    let mut writer = RecordWriter::create(&path, options).unwrap();
    let channel = writer.add_typed_channel::<Log>("reachline/test/log").unwrap();
    // 31 messages 100 ms apart: 0.0 s to 3.0 s, written as fast as possible.
    for i in 0..=30u64 {
        let t = 10_000_000_000 + i * 100_000_000;
        writer.write_message(channel, t, &log_line(t)).unwrap();
    }
    writer.finish().unwrap();
    let spans = chunk_spans(&path);
    assert!(spans.len() >= 3, "{spans:?}");
    for (start, end) in &spans {
        assert!(end - start < 1_000_000_000, "a chunk spans {} ns of log time", end - start);
    }
    let recording = read(&path).unwrap();
    assert_eq!(recording.chunks, spans.len() as u64);
    assert_eq!(recording.message_counts["reachline/test/log"], 31);
}

#[test]
fn a_chunk_closes_once_it_reaches_max_chunk_bytes() {
    let path = common::scratch("chunks_by_size.mcap");
    let options = WriterOptions { max_chunk_bytes: 1000, compression: Compression::None, ..Default::default() };
    let mut writer = RecordWriter::create(&path, options).unwrap();
    let channel = writer.add_channel("reachline/test/raw", &Log::schema()).unwrap();
    for i in 0..100u64 {
        writer.write(channel, i, i, &[0u8; 100]).unwrap();
    }
    // 131 B per message counted: a chunk closes at the 8th message.
    assert_eq!(writer.chunks_written(), 12);
    writer.finish().unwrap();
    assert_eq!(chunk_spans(&path).len(), 13);
}

#[test]
fn flush_closes_the_open_chunk_and_flush_if_due_waits_for_the_wall_clock() {
    let path = common::scratch("chunks_by_flush.mcap");
    let options = WriterOptions { max_chunk_duration: Duration::from_millis(50), ..Default::default() };
    let mut writer = RecordWriter::create(&path, options).unwrap();
    let channel = writer.add_typed_channel::<Log>("reachline/test/log").unwrap();
    writer.write_message(channel, 1, &log_line(1)).unwrap();
    writer.flush().unwrap();
    assert_eq!(writer.chunks_written(), 1);
    assert!(!writer.flush_if_due().unwrap(), "no chunk is open");
    writer.write_message(channel, 2, &log_line(2)).unwrap();
    std::thread::sleep(Duration::from_millis(60));
    assert!(writer.flush_if_due().unwrap(), "the chunk is older than 50 ms");
    assert_eq!(writer.chunks_written(), 2);
    // Same log time, but written after the wall-clock bound: a new chunk.
    writer.write_message(channel, 2, &log_line(2)).unwrap();
    std::thread::sleep(Duration::from_millis(60));
    writer.write_message(channel, 2, &log_line(2)).unwrap();
    assert_eq!(writer.chunks_written(), 3);
    writer.finish().unwrap();
    assert_eq!(read(&path).unwrap().chunks, 4);
}
