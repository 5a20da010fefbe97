//! The metadata records a recording carries: what was run (`reachline.run`) and how it was
//! recorded (`reachline.recording`).

use std::collections::BTreeMap;

use crate::RecordError;

/// Everything needed to run the recorded pipeline again: the pipeline file and every config
/// file it loaded, verbatim, the random seed and the version that ran it. Stored as the MCAP
/// metadata record [`RunMetadata::NAME`], one key per item:
///
/// | key | value |
/// |---|---|
/// | `pipeline_path` | the pipeline file's path as given |
/// | `pipeline` | its text |
/// | `config:<path>` | each config file's text, keyed by its path |
/// | `seed` | the seed, decimal |
/// | `version` | the reachline version (`CARGO_PKG_VERSION`) |
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunMetadata {
    /// The pipeline file's path as given on the command line.
    pub pipeline_path: String,
    /// The pipeline file's text.
    pub pipeline: String,
    /// Every config file's text, by path.
    pub configs: BTreeMap<String, String>,
    /// The random seed of the run.
    pub seed: u64,
    /// The reachline version that ran it.
    pub version: String,
}

const CONFIG_PREFIX: &str = "config:";

impl RunMetadata {
    /// The MCAP metadata record's name.
    pub const NAME: &'static str = "reachline.run";

    /// A run of this build of reachline (`version` is this crate's, which is the workspace's).
    pub fn new(
        pipeline_path: impl Into<String>,
        pipeline: impl Into<String>,
        configs: BTreeMap<String, String>,
        seed: u64,
    ) -> RunMetadata {
        RunMetadata {
            pipeline_path: pipeline_path.into(),
            pipeline: pipeline.into(),
            configs,
            seed,
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The key/value map written to the file.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut map = BTreeMap::new();
        map.insert("pipeline_path".to_string(), self.pipeline_path.clone());
        map.insert("pipeline".to_string(), self.pipeline.clone());
        for (path, text) in &self.configs {
            map.insert(format!("{CONFIG_PREFIX}{path}"), text.clone());
        }
        map.insert("seed".to_string(), self.seed.to_string());
        map.insert("version".to_string(), self.version.clone());
        map
    }

    /// Parses the map read back from a file; fails naming the missing or malformed key.
    pub fn from_map(map: &BTreeMap<String, String>) -> Result<RunMetadata, RecordError> {
        let bad = |reason: String| RecordError::BadMetadata { name: Self::NAME, reason };
        let get = |key: &str| map.get(key).cloned().ok_or_else(|| bad(format!("no `{key}` key")));
        let seed = get("seed")?;
        let seed = seed.parse().map_err(|_| bad(format!("`seed` is `{seed}`, not an unsigned integer")))?;
        let mut configs = BTreeMap::new();
        for (key, text) in map {
            if let Some(path) = key.strip_prefix(CONFIG_PREFIX) {
                configs.insert(path.to_string(), text.clone());
            } else if !["pipeline_path", "pipeline", "seed", "version"].contains(&key.as_str()) {
                return Err(bad(format!("unknown key `{key}`")));
            }
        }
        Ok(RunMetadata {
            pipeline_path: get("pipeline_path")?,
            pipeline: get("pipeline")?,
            configs,
            seed,
            version: get("version")?,
        })
    }
}

/// The name of the metadata record that says how the recording differs from what the pipeline
/// saw (caller-defined keys, e.g. `frames.subsample = 3`, `depth.downscale = 2`), so an
/// analysis of the file does not mistake a thinned stream for dropped frames.
pub const RECORDING_METADATA: &str = "reachline.recording";

/// The name of the metadata record a recorder writes with the first frame it records: what a
/// replay needs to rebuild the frames that `foxglove.RawImage` does not carry
/// (`depth_units_per_metre`: the depth pixels' scale).
pub const FRAMES_METADATA: &str = "reachline.frames";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_metadata_round_trips_through_its_map() {
        let configs = BTreeMap::from([
            ("config/camera.toml".to_string(), "fx = 600\n".to_string()),
            ("config/config:odd.toml".to_string(), String::new()),
        ]);
        let run = RunMetadata::new("pipelines/default.toml", "[pipeline]\n", configs, 42);
        assert_eq!(run.version, env!("CARGO_PKG_VERSION"));
        assert_eq!(RunMetadata::from_map(&run.to_map()).unwrap(), run);
    }

    #[test]
    fn a_malformed_run_record_names_the_key() {
        let mut map = RunMetadata::new("p", "", BTreeMap::new(), 1).to_map();
        map.insert("seed".into(), "-3".into());
        let err = RunMetadata::from_map(&map).unwrap_err().to_string();
        assert!(err.contains("`seed` is `-3`"), "{err}");
        map.remove("seed");
        assert!(RunMetadata::from_map(&map).unwrap_err().to_string().contains("no `seed` key"));
        let mut map = RunMetadata::new("p", "", BTreeMap::new(), 1).to_map();
        map.insert("colour".into(), "red".into());
        assert!(RunMetadata::from_map(&map).unwrap_err().to_string().contains("unknown key `colour`"));
    }
}
