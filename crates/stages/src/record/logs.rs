//! The stages' log lines into the recording: the recorder follows the run directory's
//! `logs/<stage>.log` files (each stage's stderr, which the launcher writes there) and records
//! each complete new line as a `foxglove.Log` from that stage, for Foxglove's Log panel.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use reachline_record::foxglove::LogLevel;

/// Longest line kept; a longer one is cut (a runaway line must not grow the buffer without end).
const MAX_LINE: usize = 16 * 1024;

/// One log file being followed.
struct Followed {
    stage: String,
    path: PathBuf,
    offset: u64,
    partial: Vec<u8>,
}

/// The log files of a run directory, followed from where they were when first seen.
pub(super) struct LogTail {
    dir: PathBuf,
    files: Vec<Followed>,
}

/// A line's severity, from the words the stages use.
pub(super) fn level(line: &str) -> LogLevel {
    let lower = line.to_ascii_lowercase();
    if lower.contains("error") || lower.contains("panicked") {
        LogLevel::Error
    } else if lower.contains("warn") || lower.contains("refused") {
        LogLevel::Warning
    } else {
        LogLevel::Info
    }
}

impl LogTail {
    /// Follows `dir/*.log` (files that appear later are picked up on the next poll).
    pub(super) fn new(dir: &Path) -> LogTail {
        LogTail { dir: dir.to_path_buf(), files: Vec::new() }
    }

    /// Every complete line written since the last poll, as `(stage, line)`.
    pub(super) fn poll(&mut self, lines: &mut Vec<(String, String)>) {
        if let Ok(entries) = std::fs::read_dir(&self.dir) {
            for e in entries.flatten() {
                let path = e.path();
                if path.extension().is_some_and(|x| x == "log") && !self.files.iter().any(|f| f.path == path) {
                    let stage = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                    self.files.push(Followed { stage, path, offset: 0, partial: Vec::new() });
                }
            }
        }
        for f in &mut self.files {
            let Ok(mut file) = std::fs::File::open(&f.path) else { continue };
            let len = file.metadata().map_or(0, |m| m.len());
            if len < f.offset {
                f.offset = 0; // truncated and rewritten (a new run into the same directory)
            }
            if len == f.offset || file.seek(SeekFrom::Start(f.offset)).is_err() {
                continue;
            }
            let mut new = Vec::new();
            if file.take(len - f.offset).read_to_end(&mut new).is_err() {
                continue;
            }
            f.offset += new.len() as u64;
            for &b in &new {
                if b == b'\n' {
                    lines.push((f.stage.clone(), String::from_utf8_lossy(&f.partial).into_owned()));
                    f.partial.clear();
                } else if f.partial.len() < MAX_LINE {
                    f.partial.push(b);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    #[test]
    fn new_complete_lines_are_read_once_per_stage() {
        let dir = std::env::temp_dir().join(format!("reachline-logtail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut detect = std::fs::File::create(dir.join("detect.log")).unwrap();
        write!(detect, "detect: frame 3: refused\npart").unwrap();
        let mut tail = LogTail::new(&dir);
        let mut lines = Vec::new();
        tail.poll(&mut lines);
        assert_eq!(lines, [("detect".to_string(), "detect: frame 3: refused".to_string())]);
        writeln!(detect, "ial line").unwrap();
        std::fs::write(dir.join("reach.log"), "error: boom\n").unwrap();
        lines.clear();
        tail.poll(&mut lines);
        lines.sort();
        assert_eq!(
            lines,
            [("detect".to_string(), "partial line".to_string()), ("reach".to_string(), "error: boom".to_string())]
        );
        lines.clear();
        tail.poll(&mut lines);
        assert!(lines.is_empty(), "nothing new");
        assert_eq!(level("error: boom"), LogLevel::Error);
        assert_eq!(level("refine: 15 pairs: ... refused"), LogLevel::Warning);
        assert_eq!(level("reachline run: started"), LogLevel::Info);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
