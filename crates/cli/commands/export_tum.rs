//! `reachline export-tum`: the synthetic world rendered to a TUM RGB-D folder.
//!
//! The folder is what the `tum` source of ingest replays, so a recorded-data pipeline can be
//! run and scored on frames whose truth is known; it also hands the world to any tool that reads
//! the TUM layout. Timestamps are the world's times after [`EPOCH_NS`] (TUM's are Unix times);
//! `groundtruth.txt` holds the camera's true optical frame in the world at the robot state
//! rate, and depth is rewritten from the world's units to TUM's 5000 per metre.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget};
use reachline_tum::{DEPTH_UNITS_PER_M, Writer};
use reachline_world::World;

/// The exported sequence's time zero: 2023-11-14T22:13:20Z, a Unix time like TUM's own.
pub const EPOCH_NS: i64 = 1_700_000_000_000_000_000;

/// Renders `frames` frames of `world` into `out`; prints what was written to `report`.
pub fn run(world_file: &Path, frames: u64, out: &Path, report: &mut impl Write) -> Result<()> {
    let world = World::load(world_file)?;
    let (w, h) = (world.camera().width(), world.camera().height());
    let mut writer = Writer::create(out, &format!("reachline export-tum {}", world_file.display()))?;
    let (mut rgb, mut depth) = (vec![0u8; world.rgb_len()], vec![0u16; world.depth_len()]);
    let to_tum = DEPTH_UNITS_PER_M / world.spec().depth_scale.units_per_metre();
    let bar = ProgressBar::with_draw_target(Some(frames), ProgressDrawTarget::stderr());
    for n in 0..frames {
        let t = world.frame_time(n);
        world.render(t, &mut rgb, &mut depth).with_context(|| format!("rendering frame {n}"))?;
        for d in &mut depth {
            // Beyond TUM's 13.1 m range a depth cannot be written: it becomes "no depth".
            let v = (f64::from(*d) * to_tum).round();
            *d = if v <= f64::from(u16::MAX) { v as u16 } else { 0 };
        }
        writer.frame(EPOCH_NS + t.nanos(), w, h, &rgb, &depth)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    // Poses a little past the last frame, so its capture time has one on either side.
    let end = world.frame_time(frames.saturating_sub(1)).nanos() + 100_000_000;
    let mut k = 0;
    while world.state_time(k).nanos() <= end {
        let t = world.state_time(k);
        writer.pose(EPOCH_NS + t.nanos(), world.X_WC(t).isometry())?;
        k += 1;
    }
    writer.finish()?;
    writeln!(report, "{}: {frames} frames ({w}x{h}) and {k} poses from {}", out.display(), world_file.display())?;
    Ok(())
}
