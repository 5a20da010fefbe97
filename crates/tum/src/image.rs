//! The frames: 8-bit RGB and 16-bit depth PNGs, decoded row by row straight into the caller's
//! buffer (a loaned shared-memory frame), checked against the size the camera says.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;

use png::{BitDepth, ColorType, Decoder, Limits};

use crate::TumError;

/// TUM's depth scale: 5000 units per metre (0.2 mm steps); 0 means no depth.
pub const DEPTH_UNITS_PER_M: f64 = 5000.0;

fn open(path: &Path, width: u32, height: u32) -> Result<png::Reader<BufReader<File>>, TumError> {
    let file = File::open(path).map_err(|e| TumError::io(path, e))?;
    // Room for one frame of the expected size and its row buffers, so a forged header that
    // claims a gigapixel image is refused instead of allocated.
    let limits = Limits { bytes: (width as usize * height as usize * 8).max(1 << 20) };
    let reader = Decoder::new_with_limits(BufReader::new(file), limits)
        .read_info()
        .map_err(|e| TumError::image(path, format!("not a readable PNG: {e}")))?;
    let info = reader.info();
    if (info.width, info.height) != (width, height) {
        return Err(TumError::image(
            path,
            format!("{}x{} pixels, but the camera is {width}x{height}", info.width, info.height),
        ));
    }
    if info.interlaced {
        return Err(TumError::image(path, "interlaced PNG: expected a non-interlaced frame"));
    }
    Ok(reader)
}

fn rows(
    path: &Path,
    mut reader: png::Reader<BufReader<File>>,
    mut each: impl FnMut(usize, &[u8]),
) -> Result<(), TumError> {
    let mut y = 0;
    while let Some(row) = reader.next_row().map_err(|e| TumError::image(path, format!("row {y}: {e}")))? {
        each(y, row.data());
        y += 1;
    }
    Ok(())
}

/// Decodes an 8-bit RGB (or RGBA, alpha dropped) colour frame into `rgb` (`width * height * 3`).
pub fn read_rgb(path: &Path, width: u32, height: u32, rgb: &mut [u8]) -> Result<(), TumError> {
    let reader = open(path, width, height)?;
    let (color, depth) = reader.output_color_type();
    let channels = match (color, depth) {
        (ColorType::Rgb, BitDepth::Eight) => 3,
        (ColorType::Rgba, BitDepth::Eight) => 4,
        other => {
            return Err(TumError::image(path, format!("{other:?}: expected an 8-bit RGB colour frame")));
        }
    };
    let row_len = width as usize * 3;
    assert_eq!(rgb.len(), row_len * height as usize, "the caller's RGB buffer is not width * height * 3");
    rows(path, reader, |y, data| {
        let out = &mut rgb[y * row_len..(y + 1) * row_len];
        if channels == 3 {
            out.copy_from_slice(data);
        } else {
            for (o, i) in out.chunks_exact_mut(3).zip(data.chunks_exact(4)) {
                o.copy_from_slice(&i[..3]);
            }
        }
    })
}

/// Decodes a 16-bit grey depth frame into `depth` (`width * height`, the file's units).
pub fn read_depth(path: &Path, width: u32, height: u32, depth: &mut [u16]) -> Result<(), TumError> {
    let reader = open(path, width, height)?;
    match reader.output_color_type() {
        (ColorType::Grayscale, BitDepth::Sixteen) => {}
        other => return Err(TumError::image(path, format!("{other:?}: expected a 16-bit grey depth frame"))),
    }
    let w = width as usize;
    assert_eq!(depth.len(), w * height as usize, "the caller's depth buffer is not width * height");
    rows(path, reader, |y, data| {
        for (o, b) in depth[y * w..(y + 1) * w].iter_mut().zip(data.chunks_exact(2)) {
            *o = u16::from_be_bytes([b[0], b[1]]); // PNG samples are big-endian
        }
    })
}

fn write(path: &Path, width: u32, height: u32, color: ColorType, depth: BitDepth, data: &[u8]) -> Result<(), TumError> {
    let file = File::create(path).map_err(|e| TumError::io(path, e))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(color);
    encoder.set_depth(depth);
    encoder.set_compression(png::Compression::Fast);
    let err = |e: png::EncodingError| TumError::image(path, format!("could not write the PNG: {e}"));
    let mut writer = encoder.write_header().map_err(err)?;
    writer.write_image_data(data).map_err(err)?;
    writer.finish().map_err(err)
}

/// Writes an 8-bit RGB frame.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), TumError> {
    write(path, width, height, ColorType::Rgb, BitDepth::Eight, rgb)
}

/// Writes a 16-bit grey depth frame (in [`DEPTH_UNITS_PER_M`] for a TUM folder).
pub fn write_depth(path: &Path, width: u32, height: u32, depth: &[u16]) -> Result<(), TumError> {
    let bytes: Vec<u8> = depth.iter().flat_map(|d| d.to_be_bytes()).collect();
    write(path, width, height, ColorType::Grayscale, BitDepth::Sixteen, &bytes)
}
