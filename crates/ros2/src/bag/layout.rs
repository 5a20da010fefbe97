//! Which MCAP files make up a bag: `metadata.yaml`'s list, else the directory's `*.mcap`.

use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

use crate::bag::BagError;

/// The MCAP files of the bag at `path`, in order.
pub(crate) fn files(path: &Path) -> Result<Vec<PathBuf>, BagError> {
    let meta = std::fs::metadata(path).map_err(|source| BagError::Io { path: path.to_owned(), source })?;
    if meta.is_file() {
        return match path.file_name().and_then(|n| n.to_str()) {
            Some("metadata.yaml") => directory(path.parent().unwrap_or(Path::new("."))),
            _ if has_extension(path, "db3") => Err(sqlite3(path)),
            _ => Ok(vec![path.to_owned()]),
        };
    }
    directory(path)
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn sqlite3(path: &Path) -> BagError {
    BagError::Storage { path: path.to_owned(), storage: "sqlite3".into() }
}

fn directory(dir: &Path) -> Result<Vec<PathBuf>, BagError> {
    let metadata = dir.join("metadata.yaml");
    if metadata.is_file() {
        let text =
            std::fs::read_to_string(&metadata).map_err(|source| BagError::Io { path: metadata.clone(), source })?;
        if let Some(names) = from_metadata(&metadata, &text)? {
            return Ok(names.into_iter().map(|n| dir.join(n)).collect());
        }
    }
    let io = |source| BagError::Io { path: dir.to_owned(), source };
    let mut mcap = Vec::new();
    let mut db3 = false;
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let p = entry.map_err(io)?.path();
        db3 |= has_extension(&p, "db3");
        if has_extension(&p, "mcap") && p.is_file() {
            mcap.push(p);
        }
    }
    if mcap.is_empty() {
        return Err(if db3 {
            sqlite3(dir)
        } else {
            BagError::NotABag { path: dir.to_owned(), why: "no metadata.yaml and no .mcap file in it".into() }
        });
    }
    mcap.sort();
    Ok(mcap)
}

/// The files `metadata.yaml` lists, `None` if it lists none (then the directory is scanned).
fn from_metadata(path: &Path, text: &str) -> Result<Option<Vec<String>>, BagError> {
    let bad = |why: String| BagError::Metadata { path: path.to_owned(), why };
    let docs = YamlLoader::load_from_str(text).map_err(|e| bad(format!("not YAML: {e}")))?;
    let info = &docs.first().unwrap_or(&Yaml::BadValue)["rosbag2_bagfile_information"];
    if info.is_badvalue() {
        return Err(bad("no `rosbag2_bagfile_information` mapping: not a rosbag2 metadata file".into()));
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
    match info["storage_identifier"].as_str() {
        Some("mcap") | None => {}
        Some(other) => return Err(BagError::Storage { path: dir, storage: other.to_owned() }),
    }
    let mode = info["compression_mode"].as_str().unwrap_or("");
    if !mode.is_empty() && !mode.eq_ignore_ascii_case("none") {
        let format = info["compression_format"].as_str().unwrap_or("").to_owned();
        return Err(BagError::Compressed { path: dir, mode: mode.to_ascii_lowercase(), format });
    }
    let Some(list) = info["relative_file_paths"].as_vec() else { return Ok(None) };
    let names = list
        .iter()
        .map(|n| n.as_str().map(str::to_owned).ok_or_else(|| bad(format!("relative_file_paths holds {n:?}"))))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(if names.is_empty() { None } else { Some(names) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Option<Vec<String>>, BagError> {
        from_metadata(Path::new("/bags/b/metadata.yaml"), text)
    }

    #[test]
    fn metadata_lists_files_and_names_what_is_refused() {
        let ok = "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n    - b_0.mcap\n    - b_1.mcap\n";
        assert_eq!(parse(ok).unwrap(), Some(vec!["b_0.mcap".to_owned(), "b_1.mcap".to_owned()]));
        let sqlite = "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n";
        let e = parse(sqlite).unwrap_err();
        assert!(matches!(&e, BagError::Storage { storage, .. } if storage == "sqlite3"), "{e}");
        assert!(e.to_string().contains("storage sqlite3 is not supported"), "{e}");
        assert!(e.to_string().contains("rosbags-convert"), "{e}");
        let file = "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  compression_mode: FILE\n  compression_format: zstd\n";
        assert!(
            matches!(parse(file).unwrap_err(), BagError::Compressed { mode, format, .. } if mode == "file" && format == "zstd")
        );
        assert!(matches!(parse("foo: 1\n").unwrap_err(), BagError::Metadata { .. }));
        assert!(matches!(parse("[unclosed").unwrap_err(), BagError::Metadata { .. }));
        assert_eq!(parse("rosbag2_bagfile_information:\n  storage_identifier: mcap\n").unwrap(), None);
    }
}
