//! A file cut off anywhere (a crashed or killed recorder) reads up to its last complete chunk,
//! says it was truncated and how many bytes it could not read, and never panics.

mod common;

use std::io::Cursor;

use reachline_record::foxglove::{Log, LogLevel};
use reachline_record::{RecordWriter, Recording, WriterOptions, read, read_from};

/// Small chunks, so that a short file has many chunk boundaries to cut near.
fn small_chunks() -> WriterOptions {
    WriterOptions { max_chunk_bytes: 2048, ..Default::default() }
}

/// Where each chunk ends in the file and how many messages it holds, from the summary.
fn chunk_ends(bytes: &[u8]) -> Vec<(u64, usize)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|index| {
            let messages = summary.stream_chunk(bytes, index).unwrap().count();
            (index.chunk_start_offset + index.chunk_length, messages)
        })
        .collect()
}

/// Reads the first `cut` bytes (in memory: the reader is the same one that reads files).
fn read_cut(full: &[u8], cut: usize) -> Recording {
    read_from(Cursor::new(&full[..cut]), "cut.mcap").unwrap_or_else(|e| panic!("cut at {cut} of {}: {e}", full.len()))
}

#[test]
fn every_cut_returns_the_complete_chunks_before_it() {
    let path = common::small_file("truncation_full.mcap", 80, 512);
    let full_bytes = std::fs::read(&path).unwrap();
    let full = read(&path).unwrap();
    let ends = chunk_ends(&full_bytes);
    assert!(ends.len() >= 8, "{} chunks", ends.len());
    let last_chunk_end = ends.last().unwrap().0 as usize;
    let mut previous = 0;
    // Every offset from the empty file to the whole file.
    for cut in 0..=full_bytes.len() {
        let recording = read_cut(&full_bytes, cut);
        let complete: usize = ends.iter().filter(|(end, _)| *end as usize <= cut).map(|(_, n)| n).sum();
        assert_eq!(recording.messages.len(), complete, "cut at {cut}: only whole chunks, all of them");
        assert_eq!(recording.messages[..], full.messages[..complete], "cut at {cut}: the same messages");
        assert!(recording.messages.len() >= previous, "cut at {cut}: a longer prefix never reads less");
        previous = recording.messages.len();
        assert_eq!(recording.truncated, cut < full_bytes.len(), "cut at {cut}");
        assert!(recording.unreadable_bytes as usize <= cut);
        if cut >= last_chunk_end {
            assert_eq!(recording.messages.len(), full.messages.len(), "cut at {cut}");
        }
    }
    assert_eq!(previous, full.messages.len());
}

#[test]
fn unreadable_bytes_are_exactly_the_partial_record() {
    let (path, _) = common::sample_file("truncation_tail.mcap", 12, 8, 6, small_chunks());
    let full = std::fs::read(&path).unwrap();
    for cut in (9..full.len()).step_by(97) {
        let recording = read_cut(&full, cut);
        // Cutting off the unreadable bytes leaves a file that ends on a record boundary.
        let boundary = cut - recording.unreadable_bytes as usize;
        let again = read_cut(&full, boundary);
        assert!(again.truncated);
        assert_eq!(again.unreadable_bytes, 0, "cut at {cut}: {boundary} is a record boundary");
        assert_eq!(again.messages, recording.messages, "cut at {cut}");
    }
}

#[test]
fn a_crash_loses_only_the_open_chunk() {
    let path = common::scratch("crash.mcap");
    let mut writer = RecordWriter::create(&path, WriterOptions::default()).unwrap();
    let channel = writer.add_typed_channel::<Log>("reachline/test/log").unwrap();
    let log = |t| Log { timestamp_ns: t, level: LogLevel::Info, message: "tick", name: "test", file: "", line: 0 };
    for t in 0..10 {
        writer.write_message(channel, t, &log(t)).unwrap();
    }
    writer.flush().unwrap();
    for t in 10..15 {
        writer.write_message(channel, t, &log(t)).unwrap();
    }
    // What is on disk now is what a crash (SIGKILL) would leave behind.
    let crashed = common::scratch("crash_copy.mcap");
    std::fs::copy(&path, &crashed).unwrap();
    let recording = read(&crashed).unwrap();
    assert!(recording.truncated);
    assert_eq!(recording.unreadable_bytes, 0, "a flushed chunk reaches the file whole");
    assert_eq!(recording.message_counts["reachline/test/log"], 10, "the flushed chunk survives, the open one is lost");
    writer.finish().unwrap();
    assert_eq!(read(&path).unwrap().message_counts["reachline/test/log"], 15);
}

#[test]
fn a_file_cut_inside_the_magic_is_an_empty_truncated_recording() {
    let (path, _) = common::sample_file("truncation_magic.mcap", 1, 4, 4, WriterOptions::default());
    let full = std::fs::read(&path).unwrap();
    for cut in 0..=8 {
        let recording = read_cut(&full, cut);
        assert!(recording.truncated && recording.messages.is_empty() && recording.channels.is_empty());
        let partial_magic = if cut < 8 { cut } else { 0 };
        assert_eq!(recording.unreadable_bytes, partial_magic as u64, "cut at {cut}");
    }
}
