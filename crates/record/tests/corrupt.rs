//! A damaged file is a typed error that names the file and says what is wrong; never a panic.

mod common;

use reachline_record::{RecordError, WriterOptions, read, read_from};

fn sample(name: &str) -> (std::path::PathBuf, Vec<u8>) {
    let options = WriterOptions { max_chunk_bytes: 2048, ..Default::default() };
    let (path, _) = common::sample_file(name, 6, 8, 6, options);
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

#[test]
fn a_bad_magic_is_a_clear_error_naming_the_file() {
    let (path, mut bytes) = sample("corrupt_magic.mcap");
    bytes[1] = b'X';
    std::fs::write(&path, &bytes).unwrap();
    let err = read(&path).unwrap_err();
    assert!(matches!(&err, RecordError::BadMagic { path: p } if *p == path), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("corrupt_magic.mcap") && message.contains("not an MCAP file"), "{message}");

    std::fs::write(&path, "[pipeline]\nframes = 300\n").unwrap();
    assert!(matches!(read(&path), Err(RecordError::BadMagic { .. })));
}

#[test]
fn a_missing_file_is_a_read_error_naming_it() {
    let path = common::scratch("does_not_exist.mcap");
    let err = read(&path).unwrap_err();
    assert!(matches!(err, RecordError::Read { .. }), "{err:?}");
    assert!(err.to_string().contains("does_not_exist.mcap"), "{err}");
}

/// The offset of the first chunk record (opcode 0x06), found by walking the records.
fn first_chunk(bytes: &[u8]) -> usize {
    let mut at = 8;
    loop {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            return at;
        }
        at += 9 + len;
    }
}

#[test]
fn a_flipped_bit_in_a_chunk_fails_its_crc() {
    let (path, mut bytes) = sample("corrupt_chunk.mcap");
    let chunk = first_chunk(&bytes);
    let len = u64::from_le_bytes(bytes[chunk + 1..chunk + 9].try_into().unwrap()) as usize;
    bytes[chunk + 9 + len / 2] ^= 0x01;
    std::fs::write(&path, &bytes).unwrap();
    let err = read(&path).unwrap_err();
    let RecordError::Corrupt { offset, .. } = &err else { panic!("{err:?}") };
    assert_eq!(*offset, chunk as u64);
    let message = err.to_string();
    assert!(message.contains("corrupt_chunk.mcap") && message.contains(&format!("byte {chunk}")), "{message}");
}

#[test]
fn a_damaged_length_in_a_finished_file_is_corrupt_not_truncated() {
    let (path, mut bytes) = sample("corrupt_length.mcap");
    let chunk = first_chunk(&bytes);
    bytes[chunk + 1..chunk + 9].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let err = read(&path).unwrap_err();
    assert!(err.to_string().contains("runs past the end of the file"), "{err}");
}

#[test]
fn bytes_after_the_end_magic_are_corrupt() {
    let (path, mut bytes) = sample("corrupt_trailing.mcap");
    bytes.extend_from_slice(b"junk");
    std::fs::write(&path, &bytes).unwrap();
    assert!(matches!(read(&path), Err(RecordError::Corrupt { .. })));
}

#[test]
fn any_single_damaged_byte_gives_a_result_never_a_panic() {
    let path = common::small_file("corrupt_every_byte.mcap", 40, 512);
    let bytes = std::fs::read(&path).unwrap();
    let full = read(&path).unwrap();
    let (mut errors, mut same) = (0, 0);
    for at in 0..bytes.len() {
        for flip in [0x01u8, 0xff] {
            let mut copy = bytes.clone();
            copy[at] ^= flip;
            match read_from(std::io::Cursor::new(copy), "damaged.mcap") {
                Err(_) => errors += 1,
                Ok(r) if r.messages == full.messages => same += 1,
                // A damaged string, time or unchecked CRC field can still parse; that is fine
                // as long as it is not a panic.
                Ok(_) => {}
            }
        }
    }
    assert!(errors > bytes.len(), "most damage is detected ({errors} errors, {same} unchanged)");
}
