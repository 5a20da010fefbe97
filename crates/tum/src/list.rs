//! `rgb.txt` and `depth.txt`: one `timestamp filename` line per frame.

use std::path::{Component, Path, PathBuf};

use crate::{TumError, parse_time};

/// One frame of a list file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Capture time, ns since the Unix epoch.
    pub time_ns: i64,
    /// The image, relative to the folder (`rgb/1305031102.175304.png`).
    pub file: PathBuf,
    /// The line it was read from, for errors.
    pub line: usize,
}

/// Reads a list file; times must increase and files must stay inside the folder.
pub fn read_list(path: &Path) -> Result<Vec<Entry>, TumError> {
    let text = std::fs::read_to_string(path).map_err(|e| TumError::io(path, e))?;
    let mut entries: Vec<Entry> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = content.split_whitespace().collect();
        let [time, file] = fields[..] else {
            return Err(TumError::line(path, line, format!("{content:?}: expected `timestamp filename`")));
        };
        let time_ns = parse_time(time).ok_or_else(|| {
            TumError::line(path, line, format!("{time:?}: expected a timestamp in seconds, e.g. 1305031102.175304"))
        })?;
        if let Some(prev) = entries.last()
            && time_ns <= prev.time_ns
        {
            return Err(TumError::line(
                path,
                line,
                format!("timestamp {time} does not come after line {}'s: times must increase", prev.line),
            ));
        }
        let file = PathBuf::from(file);
        if !file.components().all(|c| matches!(c, Component::Normal(_))) {
            return Err(TumError::line(
                path,
                line,
                format!("{}: expected a path inside the folder (no `..`, no leading `/`)", file.display()),
            ));
        }
        entries.push(Entry { time_ns, file, line });
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list(text: &str) -> Result<Vec<Entry>, TumError> {
        let dir = std::env::temp_dir().join(format!("reachline-tum-list-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{:x}.txt", text.len() * 31 + text.bytes().map(usize::from).sum::<usize>()));
        std::fs::write(&path, text).unwrap();
        let r = read_list(&path);
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn reads_the_tum_header_and_lines() {
        let e = list("# color images\n# file: 'x.bag'\n# timestamp filename\n1.5 rgb/1.5.png\n\n2.0 rgb/2.0.png\n")
            .unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!((e[0].time_ns, e[0].line), (1_500_000_000, 4));
        assert_eq!(e[1].file, PathBuf::from("rgb/2.0.png"));
    }

    #[test]
    fn names_the_line_of_what_is_wrong() {
        for (text, line, needle) in [
            ("1.0 a.png extra\n", 1, "expected `timestamp filename`"),
            ("# c\nabc a.png\n", 2, "expected a timestamp"),
            ("2.0 a.png\n1.0 b.png\n", 2, "must increase"),
            ("1.0 ../a.png\n", 1, "inside the folder"),
            ("1.0 /etc/passwd\n", 1, "inside the folder"),
        ] {
            match list(text) {
                Err(TumError::Line { line: l, message, .. }) => {
                    assert_eq!(l, line, "{text:?}");
                    assert!(message.contains(needle), "{text:?}: {message}");
                }
                other => panic!("{text:?}: {other:?}"),
            }
        }
    }
}
