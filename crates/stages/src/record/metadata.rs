//! What a recording says about its run: the pipeline file and every config file it loaded
//! (and the text meshes they name), verbatim, so the run can be reproduced from the recording
//! alone.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use reachline_record::RunMetadata;

use crate::{Pipeline, StageError};

/// Files a config names (worlds, cameras, workspaces, frame trees) are followed this deep.
const MAX_DEPTH: usize = 4;

/// The pipeline file at `path`, every stage's config and every TOML, YAML or text mesh file they name
/// (found as string values that resolve to a file), and the first `seed` among them.
pub fn run_metadata(path: &Path) -> Result<RunMetadata, StageError> {
    let pipeline = Pipeline::load(path)?;
    let text = reachline_config::read(path)?;
    let mut configs = BTreeMap::new();
    let mut seed = None;
    for stage in &pipeline.stages {
        collect(&stage.config, 0, &mut configs, &mut seed);
    }
    Ok(RunMetadata::new(path.display().to_string(), text, configs, seed.unwrap_or(0)))
}

/// `a/b/../c` as `a/c`, so a file named from two places is stored once, under a readable key.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

fn collect(path: &Path, depth: usize, configs: &mut BTreeMap<String, String>, seed: &mut Option<u64>) {
    let path = &normalize(path);
    let key = path.display().to_string();
    if depth > MAX_DEPTH || configs.contains_key(&key) {
        return;
    }
    let Ok(text) = std::fs::read_to_string(path) else { return };
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut named: Vec<PathBuf> = Vec::new();
    if path.extension().is_some_and(|e| e == "toml")
        && let Ok(table) = text.parse::<toml::Table>()
    {
        walk(&toml::Value::Table(table), &dir, &mut named, seed);
    }
    configs.insert(key, text);
    for p in named {
        collect(&p, depth + 1, configs, seed);
    }
}

fn walk(v: &toml::Value, dir: &Path, named: &mut Vec<PathBuf>, seed: &mut Option<u64>) {
    match v {
        toml::Value::String(s) => {
            let p = dir.join(s);
            // Config files, and the text meshes a workspace names (OBJ, ASCII STL): a binary STL
            // is not text and is left out (a replay then names it as missing).
            let kept = ["toml", "yaml", "yml", "obj", "stl"];
            if p.is_file() && p.extension().is_some_and(|e| kept.iter().any(|k| e.eq_ignore_ascii_case(k))) {
                named.push(p);
            }
        }
        toml::Value::Array(items) => items.iter().for_each(|i| walk(i, dir, named, seed)),
        toml::Value::Table(t) => {
            if seed.is_none()
                && let Some(toml::Value::Integer(s)) = t.get("seed")
            {
                *seed = u64::try_from(*s).ok();
            }
            t.values().for_each(|i| walk(i, dir, named, seed));
        }
        _ => {}
    }
}
