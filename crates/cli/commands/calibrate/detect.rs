//! `reachline calibrate --images DIR`: a calibration target's points found in a folder of
//! images, one per robot pose (the file's stem is the pose id of the poses file).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use reachline_handeye::io::BadRow;
use reachline_handeye::{Board, Corner, Progress};

/// The image files of `dir` that `--images` reads (`.png`, `.pgm`), sorted by name.
pub fn image_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("--images {}: cannot read the folder", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("pgm")))
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("--images {}: no .png or .pgm images in the folder", dir.display());
    }
    Ok(files)
}

/// Each image's corners by pose id, and the images or tags left out.
pub type Found = (BTreeMap<String, Vec<Corner>>, Vec<BadRow>);

/// An 8-bit grey image: width, height, pixels row by row.
pub struct GreyImage {
    /// Pixels a row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height` grey levels.
    pub pixels: Vec<u8>,
}

/// Reads a PNG (grey, grey+alpha, RGB or RGBA, 8 or 16 bits; colour as Rec. 601 luma) or a
/// binary 8-bit PGM.
pub fn read_grey(path: &Path) -> Result<GreyImage> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    if bytes.starts_with(b"P5") {
        return pgm(&bytes).with_context(|| format!("{}: not a binary 8-bit PGM", path.display()));
    }
    let mut decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().with_context(|| format!("{}: not a PNG", path.display()))?;
    let mut buf = vec![0; reader.output_buffer_size().context("the PNG is too large")?];
    let info = reader.next_frame(&mut buf).with_context(|| format!("{}: cannot decode the PNG", path.display()))?;
    let luma = reachline_apriltag::luma;
    let data = &buf[..info.buffer_size()];
    let pixels: Vec<u8> = match info.color_type {
        png::ColorType::Grayscale => data.to_vec(),
        png::ColorType::GrayscaleAlpha => data.chunks_exact(2).map(|p| p[0]).collect(),
        png::ColorType::Rgb => data.chunks_exact(3).map(luma).collect(),
        png::ColorType::Rgba => data.chunks_exact(4).map(luma).collect(),
        other => bail!("{}: PNG colour type {other:?} is not supported", path.display()),
    };
    Ok(GreyImage { width: info.width, height: info.height, pixels })
}

fn pgm(bytes: &[u8]) -> Result<GreyImage> {
    let mut fields = Vec::with_capacity(4);
    let mut pos = 0;
    while fields.len() < 4 {
        while bytes.get(pos).is_some_and(u8::is_ascii_whitespace) {
            pos += 1;
        }
        if bytes.get(pos) == Some(&b'#') {
            pos += bytes[pos..].iter().position(|&b| b == b'\n').context("a comment runs to the end")? + 1;
            continue;
        }
        let end = pos + bytes[pos..].iter().position(u8::is_ascii_whitespace).context("the header is cut short")?;
        fields.push(std::str::from_utf8(&bytes[pos..end])?.to_owned());
        pos = end;
    }
    pos += 1;
    let number = |i: usize, name: &str| -> Result<u32> {
        fields[i].parse().with_context(|| format!("{name} '{}' is not a number", fields[i]))
    };
    let (width, height, maxval) = (number(1, "width")?, number(2, "height")?, number(3, "maxval")?);
    if maxval != 255 {
        bail!("maxval {maxval}: only 8-bit (255) PGMs are read");
    }
    let n = width as usize * height as usize;
    let pixels = bytes.get(pos..pos + n).context(format!("{n} pixels expected, {} bytes there", bytes.len() - pos))?;
    Ok(GreyImage { width, height, pixels: pixels.to_vec() })
}

/// Each image's target points, keyed by the image's stem, with the images or tags left out.
#[cfg(feature = "apriltag")]
pub fn corners_from_images(files: &[PathBuf], board: &Board, progress: &mut dyn Progress) -> Result<Found> {
    use reachline_apriltag::detector::{Detector, DetectorOptions};
    use reachline_apriltag::{Family, Gray};
    if !matches!(board.layout(), reachline_handeye::Layout::AprilGrid { .. }) {
        bail!(
            "--images finds AprilGrids (tag36h11); {} has no tags: detect its corners yourself and pass --corners",
            board.describe()
        );
    }
    let mut detector = Detector::new(Family::Tag36h11, DetectorOptions::default())?;
    let (mut seen, mut skipped) = (BTreeMap::new(), Vec::new());
    progress.start("finding the target's tags", files.len() as u64);
    for path in files {
        let at = format!("image {}", path.display());
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let image = match read_grey(path) {
            Ok(i) => i,
            Err(e) => {
                skipped.push(BadRow { at, message: format!("{e:#}") });
                progress.advance(1);
                continue;
            }
        };
        let gray = Gray::new(image.width, image.height, image.width, &image.pixels)?;
        let found = detector.detect(&gray);
        let tags: Vec<(u32, [[f64; 2]; 4])> = found.iter().map(|d| (d.id, d.corners)).collect();
        let (corners, unknown) = board.corners_of_tags(&tags);
        if !unknown.is_empty() {
            skipped.push(BadRow {
                at: at.clone(),
                message: format!(
                    "tag(s) {unknown:?} are not on the target ({}): another board in view, or the wrong target file; left out",
                    board.describe()
                ),
            });
        }
        if corners.is_empty() {
            skipped.push(BadRow { at, message: "no tag of the target found (tag36h11)".into() });
        } else {
            seen.insert(stem, corners);
        }
        progress.advance(1);
    }
    progress.finish();
    Ok((seen, skipped))
}

/// A build without AprilTag detection.
#[cfg(not(feature = "apriltag"))]
pub fn corners_from_images(_: &[PathBuf], _: &Board, _: &mut dyn Progress) -> Result<Found> {
    bail!(
        "--images needs reachline built with the `apriltag` feature and the AprilTag C library: \
         apt install libapriltag-dev; cargo build --release --features apriltag (or detect the corners yourself and pass --corners)"
    )
}
