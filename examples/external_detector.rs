//! A detector outside the pipeline, in Rust, over the runtime's public API: the contract of
//! `docs/detectors.md`, with the colour-blob baseline standing in for your model.
//!
//! It joins pipeline `--instance` as node `<instance>/<name>`, subscribes to `frames`, answers
//! each frame with one `Detections` message on `detections` (the frame's header, its hop on the
//! trail as stage [`StageId::EXTERNAL`]), and ends its stream after the frames end. The pipeline
//! must open `detections` to outside producers (`pipelines/external_detector.toml`):
//!
//! ```sh
//! cargo run --release -- run pipelines/external_detector.toml &
//! cargo run --release --example external_detector -- --instance external
//! ```
//!
//! `tests/external_detector.rs` runs [`detect_until_end`] against a real pipeline.

use std::path::{Path, PathBuf};
use std::time::Duration;

use reachline_detect::{Blob, ColourBlobs};
use reachline_runtime::metric::Group;
use reachline_runtime::ports::{Stop, run_until_end};
use reachline_runtime::{Clock, MonotonicClock, Ports, Stats};
use reachline_wire::service::{DETECTIONS, FRAMES};
use reachline_wire::{Detection, Detections, Encoding, StageId};

/// What a detector did by the end of the stream.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Answered {
    /// Frames answered with a detections message.
    pub frames: u64,
    /// Frames refused: a header that does not describe its payload, or not RGB8.
    pub refused: u64,
    /// Frames released unread for a newer one (the detector fell behind the camera).
    pub superseded: u64,
}

/// Joins pipeline `instance` as `name` and answers its frames with the colour-blob detector of
/// `config` until the frames end or SIGINT/SIGTERM; then ends its own stream.
pub fn detect_until_end(instance: &str, name: &str, config: &Path) -> anyhow::Result<Answered> {
    let mut detector = ColourBlobs::load(config)?;
    // No node before the pipeline's services exist: the launcher creates them, with the four
    // publishers `external_inputs` allows on `detections`.
    let ports = Ports::join(instance, name, &[FRAMES.id(), DETECTIONS.id()], Duration::from_secs(30))?;
    let frames = ports.input(&FRAMES)?;
    // Refused unless the pipeline file lists `detections` in `external_inputs`.
    let detections = ports.output(&DETECTIONS)?;
    let clock = MonotonicClock;
    let mut blobs: Vec<Blob> = Vec::with_capacity(Detections::CAPACITY);
    let mut answered = Answered::default();
    // Both ways out (the frames' end, or a signal: the pipeline is going away) mean nothing more
    // will come, so the stream ends either way.
    let _stop: Stop = run_until_end(&clock, &ports, &[&frames], &mut Stats::default(), |woke, _| {
        // Newest first, as the built-in detector: behind the camera, the freshest frame is the
        // one a controller can still act on.
        while let Some(sample) = frames.receive_newest()? {
            let recv = clock.now_ns();
            let image = sample.user_header();
            // Shared memory another process wrote: checked before a byte is read.
            if image.validate(sample.payload().len()).is_err() || image.encoding() != Ok(Encoding::Rgb8) {
                answered.refused += 1;
                continue;
            }
            let mut out = Detections::new(image.header);
            if detector.detect(sample.payload(), image.width, image.height, image.stride_bytes, &mut blobs).is_ok() {
                for b in blobs.iter().take(Detections::CAPACITY) {
                    out.push(Detection {
                        u: b.u,
                        v: b.v,
                        box_min_u: b.box_min_u,
                        box_min_v: b.box_min_v,
                        box_max_u: b.box_max_u,
                        box_max_v: b.box_max_v,
                        score: b.score.clamp(0.0, 1.0),
                        class: b.class,
                        reserved: 0,
                    })?;
                }
            }
            out.header.trail.push_woken_hop(StageId::EXTERNAL, woke, recv, clock.now_ns())?;
            detections.send(out)?;
            answered.frames += 1;
        }
        Ok::<(), anyhow::Error>(())
    })?;
    detections.end()?;
    let mut traffic = Stats::default();
    ports.count_traffic(&mut traffic);
    answered.superseded =
        traffic.labelled.get(&Group::Superseded).and_then(|m| m.get(FRAMES.name())).copied().unwrap_or(0);
    Ok(answered)
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut instance, mut name) = ("external".to_string(), "rust_detector".to_string());
    let mut config = PathBuf::from("config/detectors/colour_blobs.toml");
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| anyhow::anyhow!("{flag}: expected a value"));
        match flag.as_str() {
            "--instance" => instance = value()?,
            "--name" => name = value()?,
            "--config" => config = value()?.into(),
            "-h" | "--help" => {
                println!("external_detector [--instance external] [--name rust_detector] [--config FILE]");
                return Ok(());
            }
            other => anyhow::bail!("unknown argument {other:?} (try --help)"),
        }
    }
    let answered = detect_until_end(&instance, &name, &config)?;
    eprintln!(
        "{name}: {} frames answered, {} refused, {} superseded; end of stream",
        answered.frames, answered.refused, answered.superseded
    );
    Ok(())
}
