//! A TUM folder opened for reading: its associated frame pairs and its trajectory.

use std::path::{Path, PathBuf};

use crate::{Pair, Trajectory, TumError, associate, read_list};

/// An RGB-D sequence, checked: every pair's files exist, times increase.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// The folder.
    pub root: PathBuf,
    /// The colour frames with their depth frames, in time order.
    pub pairs: Vec<Pair>,
    /// Colour frames no depth frame was close enough to (not in `pairs`).
    pub unpaired_rgb: usize,
    /// The camera's trajectory, when the folder has `groundtruth.txt`.
    pub trajectory: Option<Trajectory>,
}

impl Sequence {
    /// Opens `root`, pairing colour and depth frames within `max_difference_ns` (TUM's tools use
    /// 20 ms).
    pub fn open(root: &Path, max_difference_ns: i64) -> Result<Sequence, TumError> {
        let folder = |message: String| TumError::Folder { path: root.to_owned(), message };
        if !root.is_dir() {
            return Err(folder(
                "not a folder: expected a TUM RGB-D sequence (rgb.txt, depth.txt, rgb/, depth/)".into(),
            ));
        }
        let rgb = read_list(&root.join("rgb.txt"))?;
        let depth = read_list(&root.join("depth.txt"))?;
        let pairs = associate(&rgb, &depth, max_difference_ns);
        if pairs.is_empty() {
            return Err(folder(format!(
                "no colour frame has a depth frame within {} ms ({} colour, {} depth frames)",
                max_difference_ns as f64 * 1e-6,
                rgb.len(),
                depth.len()
            )));
        }
        for (list, entry) in pairs.iter().flat_map(|p| [("rgb.txt", &p.rgb), ("depth.txt", &p.depth)]) {
            if !root.join(&entry.file).is_file() {
                return Err(TumError::line(
                    root.join(list),
                    entry.line,
                    format!("{}: no such file in the folder", entry.file.display()),
                ));
            }
        }
        let gt = root.join("groundtruth.txt");
        let trajectory = if gt.exists() { Some(Trajectory::read(&gt)?) } else { None };
        Ok(Sequence { root: root.to_owned(), unpaired_rgb: rgb.len() - pairs.len(), pairs, trajectory })
    }

    /// The colour image of pair `k`.
    pub fn rgb_path(&self, k: usize) -> PathBuf {
        self.root.join(&self.pairs[k].rgb.file)
    }

    /// The depth image of pair `k`.
    pub fn depth_path(&self, k: usize) -> PathBuf {
        self.root.join(&self.pairs[k].depth.file)
    }
}
