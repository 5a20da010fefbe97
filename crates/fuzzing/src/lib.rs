//! The bodies of reachline's fuzz targets (`fuzz/fuzz_targets/`, run by `tools/fuzz`).
//!
//! Each function takes the fuzzer's bytes to one reader of outside input: the pipeline, world,
//! workspace and frame-tree files, camera files, pose-pair files, MCAP recordings and the
//! messages a stage reads from shared memory that another process wrote. Each must answer with
//! a value or an error, never a panic; libFuzzer (under AddressSanitizer) counts a panic, an
//! out-of-bounds access or a leak as a crash.
//!
//! They live here, not in `fuzz/`, so that `cargo test` on stable replays every input of
//! `fuzz/corpus/<target>/` and `fuzz/regressions/<target>/` through them (`tests/corpus.rs`):
//! a crash the fuzzer found stays fixed.

mod messages;

use std::io::Cursor;
use std::path::{Path, PathBuf};

pub use messages::messages;

/// A fuzz target's body.
pub type Target = fn(&[u8]);

/// The fuzz targets, by name: `fuzz/fuzz_targets/<name>.rs` calls the function.
pub const TARGETS: [(&str, Target); 8] = [
    ("pipeline", pipeline),
    ("world", world),
    ("workspace", workspace),
    ("frame_tree", frame_tree),
    ("camera", camera),
    ("pairs", pairs),
    ("mcap", mcap),
    ("messages", messages),
];

/// The repository's `pipelines/` folder, where a fuzzed pipeline's relative config paths
/// resolve to the shipped stage configs.
fn pipelines_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines")
}

/// A pipeline file's text.
pub fn pipeline(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = reachline_stages::Pipeline::parse(&text, &pipelines_dir().join("fuzzed.toml"));
}

/// A synthetic world file's text.
pub fn world(data: &[u8]) {
    let _ = reachline_world::file::parse(&String::from_utf8_lossy(data), Path::new("fuzzed_world.toml"));
}

/// A workspace file's text (its meshes are looked up beside the shipped workspaces).
pub fn workspace(data: &[u8]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/workspaces/fuzzed.toml");
    let _ = reachline_workspace::file::parse::<reachline_frames::Base>(&String::from_utf8_lossy(data), &path);
}

/// A frame-tree file's text.
pub fn frame_tree(data: &[u8]) {
    let _ = reachline_frames::tree::file::parse(&String::from_utf8_lossy(data), Path::new("fuzzed_frames.toml"));
}

/// A camera file (ROS camera_info YAML or OpenCV FileStorage).
pub fn camera(data: &[u8]) {
    let _ = reachline_camera::file::parse(&String::from_utf8_lossy(data), Path::new("fuzzed.yaml"), None);
}

/// A pose-pair file, as reachline's CSV and as camodocal's YAML.
pub fn pairs(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = reachline_handeye::io::parse_csv(&text, Path::new("fuzzed.csv"));
    let _ = reachline_handeye::io::parse_camodocal(&text, Path::new("fuzzed.yml"));
}

/// An MCAP recording: read whole, or up to its last whole chunk, or refused; then what a
/// replay decodes from it (the run metadata, images, transforms).
pub fn mcap(data: &[u8]) {
    let Ok(rec) = reachline_record::read_from(Cursor::new(data), "fuzzed.mcap") else { return };
    for channel in rec.channels.values() {
        let _ = rec.messages_on(&channel.topic).count();
    }
    for m in &rec.metadata {
        let _ = reachline_record::RunMetadata::from_map(&m.entries);
    }
    for m in &rec.messages {
        let _ = reachline_record::foxglove::RawImage::decode(&m.data);
        let _ = reachline_record::foxglove::decode_frame_transforms(&m.data);
    }
}
