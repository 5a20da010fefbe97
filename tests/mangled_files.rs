//! Mangled input files: the shipped pipeline, world, workspace, frame tree, camera and pose-pair
//! files, and a recording, each with random bytes replaced, deleted or inserted, or cut short.
//! Every reader must answer with its value or an error, never a panic (proptest counts a panic
//! as a failure and shrinks it to the smallest mangling that causes it). The same readers are
//! fuzzed with cargo-fuzz (`tools/fuzz`, nightly); this runs on stable, in every `cargo test`.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use reachline_record::reachline::LatencyRecord;
use reachline_record::{RecordWriter, WriterOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of `config/` and `pipelines/`, where mangled files are written beside the real ones
/// (so their relative references still resolve).
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("mangled-{}", std::process::id()));
        for sub in ["config", "pipelines"] {
            copy(&root().join(sub), &dir.join(sub));
        }
        dir
    })
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() { copy(&src, &dst) } else { std::fs::copy(&src, &dst).map(|_| ()).unwrap() }
    }
}

/// Up to eight edits (replace, delete or insert a byte) and maybe a cut.
fn edits() -> impl Strategy<Value = (Vec<(usize, u8, u8)>, Option<usize>)> {
    (prop::collection::vec((any::<usize>(), 0u8..3, any::<u8>()), 0..8), prop::option::of(any::<usize>()))
}

fn mangle(bytes: &[u8], (list, cut): &(Vec<(usize, u8, u8)>, Option<usize>)) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for &(at, op, byte) in list {
        let at = if out.is_empty() { 0 } else { at % out.len() };
        match op {
            0 if !out.is_empty() => out[at] = byte,
            1 if !out.is_empty() => {
                out.remove(at);
            }
            _ => out.insert(at, byte),
        }
    }
    if let Some(c) = cut {
        out.truncate(c % (out.len() + 1));
    }
    out
}

/// Writes the mangled `original` (a path under the scratch copy) beside it, returns the path.
fn mangled_copy(original: &str, e: &(Vec<(usize, u8, u8)>, Option<usize>)) -> PathBuf {
    let src = scratch().join(original);
    let bytes = std::fs::read(&src).unwrap();
    let name = format!("mangled-{}", src.file_name().unwrap().to_string_lossy());
    let path = src.with_file_name(name);
    std::fs::write(&path, mangle(&bytes, e)).unwrap();
    path
}

fn recording() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let options = WriterOptions { max_chunk_bytes: 256, ..WriterOptions::default() };
        let mut w = RecordWriter::new(Cursor::new(Vec::new()), options).unwrap();
        let ch = w.add_typed_channel::<LatencyRecord>("reachline/x/targets/latency").unwrap();
        for seq in 0..20 {
            let r = LatencyRecord {
                boundary: reachline_wire::service::TARGETS.name().into(),
                seq,
                capture_ns: seq as i64 * 1000,
                detection_index: 0,
                verdict: "reachable".into(),
                hops: vec![],
            };
            w.write_message(ch, seq * 1000, &r).unwrap();
        }
        w.finish().unwrap().into_inner()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn a_mangled_pipeline_file_is_an_error_not_a_panic(e in edits()) {
        let _ = reachline_stages::Pipeline::load(&mangled_copy("pipelines/default.toml", &e));
    }

    #[test]
    fn a_mangled_world_file_is_an_error_not_a_panic(e in edits()) {
        let _ = reachline_world::file::load(&mangled_copy("config/worlds/default.toml", &e));
    }

    #[test]
    fn a_mangled_workspace_file_is_an_error_not_a_panic(e in edits()) {
        let _ = reachline_workspace::file::load_base(&mangled_copy("config/workspaces/mobile_long_reach.toml", &e));
    }

    #[test]
    fn a_mangled_frame_tree_is_an_error_not_a_panic(e in edits()) {
        let _ = reachline_frames::tree::file::load(&mangled_copy("config/workspaces/mobile_manipulator_frames.toml", &e));
    }

    #[test]
    fn a_mangled_camera_file_is_an_error_not_a_panic(e in edits()) {
        let text = std::fs::read(root().join("config/cameras/realsense_d435i_ir_left.yaml")).unwrap();
        let text = String::from_utf8_lossy(&mangle(&text, &e)).into_owned();
        let _ = reachline_camera::file::parse(&text, Path::new("mangled.yaml"), None);
    }

    #[test]
    fn mangled_pose_pairs_are_an_error_not_a_panic(e in edits()) {
        let text = std::fs::read(root().join("tests/data/handeye/camodocal_example/pairs.csv")).unwrap();
        let text = String::from_utf8_lossy(&mangle(&text, &e)).into_owned();
        let _ = reachline_handeye::io::parse_csv(&text, Path::new("mangled.csv"));
        let _ = reachline_handeye::io::parse_camodocal(&text, Path::new("mangled.csv"));
    }

    #[test]
    fn a_mangled_recording_is_an_error_or_its_readable_part(e in edits()) {
        let bytes = mangle(recording(), &e);
        if let Ok(rec) = reachline_record::read_from(Cursor::new(bytes), "mangled.mcap") {
            prop_assert!(rec.messages.len() <= 20, "{} messages from the 20 written", rec.messages.len());
        }
    }
}
