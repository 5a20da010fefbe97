//! Writing a TUM folder, frame by frame.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;

use crate::{TumError, format_time, write_depth, write_rgb};

/// Writes `rgb.txt`, `depth.txt`, `groundtruth.txt` and the images as frames arrive.
pub struct Writer {
    root: PathBuf,
    rgb: BufWriter<File>,
    depth: BufWriter<File>,
    groundtruth: BufWriter<File>,
}

fn list(path: &Path, header: &str) -> Result<BufWriter<File>, TumError> {
    let mut w = BufWriter::new(File::create(path).map_err(|e| TumError::io(path, e))?);
    w.write_all(header.as_bytes()).map_err(|e| TumError::io(path, e))?;
    Ok(w)
}

impl Writer {
    /// Creates the folder (it must not hold a sequence already); `source` goes in each header.
    pub fn create(root: &Path, source: &str) -> Result<Writer, TumError> {
        if root.join("rgb.txt").exists() {
            return Err(TumError::Folder {
                path: root.to_owned(),
                message: "already holds a sequence (rgb.txt)".into(),
            });
        }
        for sub in ["rgb", "depth"] {
            std::fs::create_dir_all(root.join(sub)).map_err(|e| TumError::io(root.join(sub), e))?;
        }
        let source = source.replace('\n', " ");
        Ok(Writer {
            rgb: list(&root.join("rgb.txt"), &format!("# color images\n# source: {source}\n# timestamp filename\n"))?,
            depth: list(&root.join("depth.txt"), &format!("# depth maps\n# source: {source}\n# timestamp filename\n"))?,
            groundtruth: list(
                &root.join("groundtruth.txt"),
                &format!("# ground truth trajectory\n# source: {source}\n# timestamp tx ty tz qx qy qz qw\n"),
            )?,
            root: root.to_owned(),
        })
    }

    /// Writes one colour and depth frame captured at `time_ns` (depth in TUM's 5000 per metre).
    pub fn frame(&mut self, time_ns: i64, width: u32, height: u32, rgb: &[u8], depth: &[u16]) -> Result<(), TumError> {
        let t = format_time(time_ns);
        let (rgb_file, depth_file) = (format!("rgb/{t}.png"), format!("depth/{t}.png"));
        write_rgb(&self.root.join(&rgb_file), width, height, rgb)?;
        write_depth(&self.root.join(&depth_file), width, height, depth)?;
        writeln!(self.rgb, "{t} {rgb_file}").map_err(|e| TumError::io(self.root.join("rgb.txt"), e))?;
        writeln!(self.depth, "{t} {depth_file}").map_err(|e| TumError::io(self.root.join("depth.txt"), e))
    }

    /// Writes the camera's pose `X_WC` at `time_ns`.
    pub fn pose(&mut self, time_ns: i64, X_WC: &Isometry3<f64>) -> Result<(), TumError> {
        let (p, q) = (X_WC.translation.vector, X_WC.rotation.coords); // coords: [x, y, z, w]
        writeln!(
            self.groundtruth,
            "{} {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {:.9}",
            format_time(time_ns),
            p.x,
            p.y,
            p.z,
            q.x,
            q.y,
            q.z,
            q.w
        )
        .map_err(|e| TumError::io(self.root.join("groundtruth.txt"), e))
    }

    /// Flushes the lists.
    pub fn finish(mut self) -> Result<(), TumError> {
        for (name, w) in
            [("rgb.txt", &mut self.rgb), ("depth.txt", &mut self.depth), ("groundtruth.txt", &mut self.groundtruth)]
        {
            w.flush().map_err(|e| TumError::io(self.root.join(name), e))?;
        }
        Ok(())
    }
}
