//! The detect stage: the baseline colour-blob detector, run in place on each RGB frame in shared
//! memory. The detections boundary is open: an external detector (a Python model) may publish
//! the same [`Detections`] message instead, with its own stage id on the trail.
//!
//! Behind a camera faster than it, detect takes the newest frame queued and releases the older
//! ones unread (counted as superseded on the frames boundary): the freshest frame is the one a
//! controller can still act on.
//!
//! Config: a `reachline-detect` colour-blob file (`config/detectors/colour_blobs.toml`).

use std::path::Path;

use reachline_detect::{Blob, ColourBlobs};
use reachline_wire::service::{DETECTIONS, FRAMES};
use reachline_wire::{Detection, Detections, Encoding, StageId};

use crate::Checks;
use crate::metric::{Counter, Group};
use crate::ports::{ImageInput, Output, Wake};
use crate::stage::{Context, Ending, Progress, Stage};
use crate::{Kind, Ports, StageError, Stats};

/// The detect stage's config: the detector.
pub struct Config {
    /// The detector, ready to run.
    pub detector: ColourBlobs,
}

impl Config {
    /// Reads and checks the detector file.
    pub fn load(path: &Path) -> Result<Config, StageError> {
        Ok(Config { detector: ColourBlobs::load(path)? })
    }
}

/// The detect stage.
pub struct Detect {
    detector: ColourBlobs,
    blobs: Vec<Blob>,
}

/// Detect's ports.
pub struct Io {
    frames_in: ImageInput,
    detections_out: Output<Detections>,
}

impl Checks for Detect {}

impl Stage for Detect {
    const KIND: Kind = Kind::Detect;
    type Config = Config;
    type Io = Io;
    type Error = StageError;

    fn load(path: &Path) -> Result<Config, StageError> {
        Config::load(path)
    }

    fn open(config: Config, ports: &Ports, _: &Context<'_>, _: &mut Stats) -> Result<(Self, Io), StageError> {
        let io = Io { frames_in: ports.input(&FRAMES)?, detections_out: ports.output(&DETECTIONS)? };
        Ok((Detect { detector: config.detector, blobs: Vec::with_capacity(Detections::CAPACITY) }, io))
    }

    fn inputs(io: &Io) -> Vec<&dyn Wake> {
        vec![&io.frames_in]
    }

    fn outputs(io: &Io) -> Vec<&dyn Ending> {
        vec![&io.detections_out]
    }

    fn process(&mut self, io: &Io, cx: &Context<'_>, woke: i64, stats: &mut Stats) -> Result<Progress, StageError> {
        let Detect { detector, blobs } = self;
        let (Io { frames_in, detections_out }, clock) = (io, cx.clock);
        // Newest first: behind a faster camera, older frames are released unread.
        while let Some(sample) = frames_in.receive_newest()? {
            let _span = tracing::info_span!("detect", seq = sample.user_header().header.seq).entered();
            let recv = clock.now_ns();
            let image = sample.user_header();
            if let Err(e) = image.validate(sample.payload().len()) {
                stats.label(Group::RejectedFrames, e.label());
                continue;
            }
            if image.encoding() != Ok(Encoding::Rgb8) {
                stats.label(Group::RejectedFrames, "not_rgb8");
                continue;
            }
            let mut out = Detections::new(image.header);
            match detector.detect(sample.payload(), image.width, image.height, image.stride_bytes, blobs) {
                Ok(()) => {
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
                Err(e) => {
                    eprintln!("detect: frame {}: {e}", image.header.seq);
                    stats.label(Group::RejectedFrames, "detector_refused");
                }
            }
            stats.count(Counter::Frames, 1);
            stats.count(Counter::Detections, u64::from(out.count));
            out.header.trail.push_woken_hop(StageId::DETECT, woke, recv, clock.now_ns())?;
            detections_out.send(out)?;
        }
        Ok(Progress::Continue)
    }
}
