//! The GStreamer source of ingest: any `gst-launch-1.0` pipeline as the camera (a webcam through
//! `v4l2src`, a file through `decodebin`, an RTSP stream), its frames pulled from appsinks
//! (`--features gstreamer`, the system's GStreamer 1.14 or newer).
//!
//! The pipeline ends its colour branch in `appsink name=color` and, for a depth camera, its depth
//! branch in `appsink name=depth`. The source sets the appsinks' caps itself, from the camera
//! file: `video/x-raw,format=RGB,width=W,height=H` and `video/x-raw,format=GRAY16_LE,width=W,
//! height=H`, so GStreamer converts to what the loaned frames hold (`... ! videoconvert ! appsink
//! name=color`) and a source that cannot give the camera file's size is refused when the stage
//! starts, naming what the file asked for. A camera without depth looks at a plane at a known
//! distance (a table): `fixed_depth_m` is every pixel's depth.
//!
//! Time: the pipeline runs on a system clock of type monotonic, so a buffer's capture time on the
//! pipeline's `CLOCK_MONOTONIC` (every stage's clock) is `base_time + running time of its PTS`;
//! a live source stamps its buffers at capture (`v4l2src` from the driver's timestamp). The
//! source checks, when it starts, that the pipeline's clock reads what
//! [`reachline_wire::monotonic_ns`] does. A live pipeline's appsinks hand frames over as they come
//! (`sync = false`: no wait for the pipeline's latency); a file plays at its own pace.
//!
//! Each appsink holds at most two samples and drops the oldest (`drop = true`), so a slow
//! pipeline loses frames rather than queueing latency; the gaps in the buffers' offsets (or
//! timestamps, at the caps' frame rate) are counted as `dropped_frames`. A frame older than
//! `max_age_ms` when pulled is counted `late_frames` and not sent; frames captured before
//! `start_delay_ms` after the stage is ready are counted `frames_before_start`. Colour and
//! depth are paired by PTS within `max_difference_ms`; a frame without its pair is counted
//! (`unpaired_rgb`, `unpaired_depth`). A buffer is mapped readable and its bytes copied once
//! into the loaned shared memory (row by row when GStreamer pads rows to 4 bytes), timed as
//! `buffer_copy_us`; capture to the pull is `capture_to_delivery_us`.
//!
//! An error on the pipeline's bus ends the stage with the element's name and GStreamer's
//! message; the end of the stream (`num-buffers`, the end of a file) ends the stream, as the run's
//! `frames` limit does. The body is fixed in the world (`[body]`, `X_WB`, as a world file's
//! `kind = "fixed"` trajectory gives it); its pose goes on `state` with every frame.
//!
//! Config (`config/stages/ingest_gstreamer.toml`, with `start_delay_ms` of the keys every source
//! takes, in [`super`]; `camera_latency_ms` is refused, the capture time is each buffer's):
//!
//! ```toml
//! source = "gstreamer"
//! camera = "../cameras/realsense_d435i_ir_left.yaml"   # the frames' size and the caps asked for
//! pipeline = "v4l2src device=/dev/video0 ! videoconvert ! videoscale ! appsink name=color"
//! fixed_depth_m = 0.8          # without an `appsink name=depth`: every pixel's depth
//! # depth_units_per_m = 1000.0  # with an `appsink name=depth` (GRAY16_LE), instead
//! # max_difference_ms = 1.0     # colour-depth pairing window, by PTS
//! max_age_ms = 100.0           # a frame older than this when pulled is dropped as late
//! [body]                       # X_WB, fixed; both keys optional (the world origin)
//! translation_m = [0.0, 0.0, 0.0]
//! rpy_deg = [0.0, 0.0, 0.0]    # roll, pitch, yaw (REP 103: about fixed x, then y, then z)
//! ```
#![allow(non_snake_case)] // monogram names (X_WB) are the point

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Vector3};
use reachline_camera::Camera;
use reachline_config::ConfigError;
use serde::Deserialize;

use super::{Timing, non_negative_ms};
use crate::{StageError, StageSpec};

/// The kind `reachline validate` names when a build lacks the feature.
#[cfg(not(feature = "gstreamer"))]
const NOT_BUILT: StageError = StageError::NotBuilt { kind: "ingest (source = \"gstreamer\")", feature: "gstreamer" };

/// Depth units of the frames a fixed depth fills: millimetres.
pub const FIXED_DEPTH_UNITS_PER_M: f64 = 1000.0;

/// A capture this far ahead of the clock is refused (`capture_in_future`).
pub const FUTURE_NS: i64 = 100_000_000;

/// The gstreamer source's config.
#[derive(Debug, Clone)]
pub struct Config {
    /// The camera file (its size is the frames' and the caps the appsinks ask for).
    pub camera_file: PathBuf,
    /// Its camera.
    pub camera: Camera,
    /// The gst-launch pipeline description.
    pub pipeline: String,
    /// Where the depth comes from.
    pub depth: Depth,
    /// Colour-depth pairing window, ns.
    pub max_difference_ns: i64,
    /// A frame older than this when pulled is dropped, ns.
    pub max_age_ns: i64,
    /// The body in the world, fixed.
    pub X_WB: Isometry3<f64>,
}

/// Where a frame's depth comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Depth {
    /// The pipeline's `appsink name=depth`, GRAY16_LE in these units per metre.
    Appsink {
        /// Raw units per metre.
        units_per_m: f64,
    },
    /// Every pixel at one distance, in millimetres.
    Fixed {
        /// The distance, mm (1 to 65535).
        mm: u16,
    },
}

impl Config {
    /// The frames' size, from the camera file.
    pub fn frame_size(&self) -> (u32, u32) {
        (self.camera.width(), self.camera.height())
    }

    /// The caps the colour appsink asks for.
    pub fn color_caps(&self) -> String {
        let (w, h) = self.frame_size();
        format!("video/x-raw,format=RGB,width={w},height={h}")
    }

    /// The caps the depth appsink asks for.
    pub fn depth_caps(&self) -> String {
        let (w, h) = self.frame_size();
        format!("video/x-raw,format=GRAY16_LE,width={w},height={h}")
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    #[serde(rename = "source")]
    _source: String, // "gstreamer", checked by `ingest::Config::load`
    camera: PathBuf,
    pipeline: String,
    depth_units_per_m: Option<f64>,
    fixed_depth_m: Option<f64>,
    max_difference_ms: Option<f64>,
    max_age_ms: Option<f64>,
    start_delay_ms: Option<f64>,
    // Refused with the reason, rather than as an unknown key.
    camera_latency_ms: Option<f64>,
    body: Option<BodyDoc>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyDoc {
    translation_m: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
}

/// The depth keys, each checked on its own; which one applies depends on the pipeline.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DepthKeys {
    units_per_m: Option<f64>,
    fixed_mm: Option<u16>,
    max_difference_given: bool,
}

/// A key and what is wrong with its value.
type Bad = (&'static str, String);

impl DepthKeys {
    fn check(doc: &Doc) -> Result<DepthKeys, Bad> {
        let units_per_m = match doc.depth_units_per_m {
            Some(u) if !(u.is_finite() && u > 0.0 && u <= 1e6) => {
                return Err(("depth_units_per_m", format!("{u}: expected raw units per metre, > 0 and at most 1e6")));
            }
            u => u,
        };
        let fixed_mm = match doc.fixed_depth_m {
            None => None,
            Some(m) => {
                let mm = (m * FIXED_DEPTH_UNITS_PER_M).round();
                if !(m.is_finite() && (1.0..=f64::from(u16::MAX)).contains(&mm)) {
                    return Err((
                        "fixed_depth_m",
                        format!("{m}: expected metres, 0.001 to 65.535 (filled in at the millimetre)"),
                    ));
                }
                Some(mm as u16)
            }
        };
        Ok(DepthKeys { units_per_m, fixed_mm, max_difference_given: doc.max_difference_ms.is_some() })
    }

    /// The depth source, once it is known whether the pipeline has an `appsink name=depth`.
    fn resolve(self, has_depth_sink: bool) -> Result<Depth, Bad> {
        match (has_depth_sink, self.fixed_mm) {
            (true, Some(_)) => Err((
                "fixed_depth_m",
                "the pipeline has an `appsink name=depth`: give the depth one way, remove fixed_depth_m or the appsink"
                    .into(),
            )),
            (true, None) => Ok(Depth::Appsink { units_per_m: self.units_per_m.unwrap_or(1000.0) }),
            (false, Some(mm)) => {
                for (key, given) in [
                    ("depth_units_per_m", self.units_per_m.is_some()),
                    ("max_difference_ms", self.max_difference_given),
                ] {
                    if given {
                        return Err((
                            key,
                            "applies to the pipeline's `appsink name=depth`, which it has none of (fixed_depth_m \
                             gives every pixel's depth): remove it"
                                .into(),
                        ));
                    }
                }
                Ok(Depth::Fixed { mm })
            }
            (false, None) => Err((
                "fixed_depth_m",
                "no depth: end the pipeline's depth branch in `appsink name=depth` (GRAY16_LE), or give \
                 fixed_depth_m (metres, every pixel: a camera over a plane at a known distance)"
                    .into(),
            )),
        }
    }
}

/// `X_WB` from the `[body]` table: a translation and roll, pitch, yaw in degrees, each optional.
fn body_pose(body: Option<&BodyDoc>) -> Result<Isometry3<f64>, Bad> {
    let Some(body) = body else { return Ok(Isometry3::identity()) };
    let t = body.translation_m.unwrap_or([0.0; 3]);
    if t.iter().any(|v| !v.is_finite()) {
        return Err(("translation_m", format!("{t:?}: values must be finite")));
    }
    let [r, p, y] = body.rpy_deg.unwrap_or([0.0; 3]).map(f64::to_radians);
    let rotation = reachline_frames::rotation::from_rpy(r, p, y)
        .map_err(|e| ("rpy_deg", format!("{:?}: {e}", body.rpy_deg.unwrap_or_default())))?;
    Ok(Isometry3::from_parts(Translation3::from(Vector3::from(t)), rotation))
}

impl Config {
    /// Reads and checks the config (`text`, read from `path`): the camera file is loaded and the
    /// pipeline parsed, with its appsinks found, so its errors show before a process starts. A
    /// build without the `gstreamer` feature checks the other keys and refuses it, saying how to
    /// build one with it.
    pub(crate) fn load(path: &Path, text: &str) -> Result<(Config, Timing), StageError> {
        let doc: Doc = reachline_config::from_toml(text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |(key, m): Bad| StageError::from(ConfigError::value(path, "ingest", key, m));
        let body = |(key, m): Bad| StageError::from(ConfigError::value(path, "body", key, m));
        let ms = |key, v: Option<f64>, default| non_negative_ms(path, "ingest", key, v.unwrap_or(default));
        if doc.camera_latency_ms.is_some() {
            return Err(bad((
                "camera_latency_ms",
                "the capture time is each buffer's own timestamp on the pipeline clock: remove it".into(),
            )));
        }
        let camera_file = dir.join(&doc.camera);
        let camera = reachline_camera::file::load(&camera_file, None)?.camera;
        if doc.pipeline.trim().is_empty() {
            return Err(bad((
                "pipeline",
                "empty: expected a gst-launch-1.0 description ending in `appsink name=color`".into(),
            )));
        }
        let depth_keys = DepthKeys::check(&doc).map_err(bad)?;
        let max_age_ns = ms("max_age_ms", doc.max_age_ms, 100.0)?;
        if max_age_ns == 0 {
            return Err(bad(("max_age_ms", "0: every frame would be too old".into())));
        }
        let max_difference_ns = ms("max_difference_ms", doc.max_difference_ms, 1.0)?;
        let X_WB = body_pose(doc.body.as_ref()).map_err(body)?;
        let timing = Timing { camera_latency_ms: None, start_delay_ms: doc.start_delay_ms };
        let depth = depth_keys.resolve(has_depth_sink(path, &doc.pipeline)?).map_err(bad)?;
        let config = Config { camera_file, camera, pipeline: doc.pipeline, depth, max_difference_ns, max_age_ns, X_WB };
        Ok((config, timing))
    }
}

/// Whether the pipeline has an `appsink name=depth` (it is parsed, and its `appsink name=color`
/// found; what is wrong is an error of the key `pipeline`).
#[cfg(feature = "gstreamer")]
fn has_depth_sink(path: &Path, pipeline: &str) -> Result<bool, StageError> {
    live::check_pipeline(pipeline).map_err(|m| ConfigError::value(path, "ingest", "pipeline", m).into())
}

/// A build without GStreamer cannot parse the pipeline: it refuses the source here, once every
/// other key is checked.
#[cfg(not(feature = "gstreamer"))]
fn has_depth_sink(_: &Path, _: &str) -> Result<bool, StageError> {
    Err(NOT_BUILT)
}

/// Refuses ports this source cannot serve (a camera has no ground truth).
pub(crate) fn check_ports(spec: &StageSpec) -> Result<(), StageError> {
    super::refuse_truth_ports(spec, "the gstreamer source")
}

/// What stops the gstreamer source once it runs.
#[derive(Debug, thiserror::Error)]
pub enum GstError {
    /// GStreamer or the pipeline could not be set up (it parsed when the config was loaded).
    #[error("the GStreamer pipeline: {0}")]
    Setup(String),
    /// The pipeline cannot give the appsinks the camera file's size and format.
    #[error(
        "the pipeline cannot produce {caps} (from the camera file {}): {element}: {message} ({debug}); \
         the source's size must be the camera file's: set the source's caps, add `videoscale !` before \
         the appsink, or use the camera file of the source's size",
        camera_file.display()
    )]
    Caps {
        /// What the appsinks ask for.
        caps: String,
        /// The camera file.
        camera_file: PathBuf,
        /// The element that posted the error.
        element: String,
        /// GStreamer's message.
        message: String,
        /// GStreamer's debug detail.
        debug: String,
    },
    /// An element posted an error on the pipeline's bus.
    #[error("GStreamer element {element}: {message} ({debug})")]
    Element {
        /// The element's path in the pipeline, e.g. `/GstPipeline:pipeline0/GstV4l2Src:v4l2src0`.
        element: String,
        /// GStreamer's message.
        message: String,
        /// GStreamer's debug detail.
        debug: String,
    },
    /// The pipeline played but no frame came.
    #[error(
        "no frame on `appsink name={sink}` within {waited_ms} ms of playing the pipeline (is the source producing?)"
    )]
    NoFirstFrame {
        /// `color` or `depth`.
        sink: &'static str,
        /// How long the source waited.
        waited_ms: u64,
    },
    /// The stream ended before its first frame.
    #[error("the pipeline's stream ended before its first frame on `appsink name={sink}`")]
    EndedBeforeFirstFrame {
        /// `color` or `depth`.
        sink: &'static str,
    },
    /// The pipeline's clock is not the stages' `CLOCK_MONOTONIC`.
    #[error("the pipeline's clock reads {offset_ns} ns from CLOCK_MONOTONIC: its capture times would be wrong")]
    Clock {
        /// The pipeline clock less `CLOCK_MONOTONIC`, ns.
        offset_ns: i64,
    },
    /// A sample from an appsink is not what its caps promised.
    #[error("a sample on `appsink name={sink}`: {why}")]
    Sample {
        /// `color` or `depth`.
        sink: &'static str,
        /// What is wrong with it.
        why: String,
    },
}

#[cfg(feature = "gstreamer")]
pub use live::Live;

/// A build without GStreamer: a `gstreamer` config is refused when loaded, so none is ever
/// running.
#[cfg(not(feature = "gstreamer"))]
#[derive(Debug)]
pub enum Live {}

#[cfg(not(feature = "gstreamer"))]
impl Live {
    pub(crate) fn open(
        _: Config,
        _: i64,
        _: &crate::Ports,
        _: &crate::stage::Context<'_>,
        _: &mut crate::Stats,
    ) -> Result<(Live, super::Io), StageError> {
        Err(NOT_BUILT)
    }

    pub(crate) fn frame(
        &mut self,
        _: &super::Io,
        _: &crate::stage::Context<'_>,
        _: &mut crate::Stats,
    ) -> Result<crate::stage::Progress, StageError> {
        match *self {}
    }

    pub(crate) fn finish(self, _: &mut crate::Stats) {
        match self {}
    }
}

#[cfg(feature = "gstreamer")]
mod live;

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(extra: &str) -> Doc {
        let text = format!("source = \"gstreamer\"\ncamera = \"c.yaml\"\npipeline = \"x\"\n{extra}");
        toml::from_str(&text).unwrap()
    }

    fn depth(extra: &str, has_depth_sink: bool) -> Result<Depth, Bad> {
        DepthKeys::check(&doc(extra))?.resolve(has_depth_sink)
    }

    #[test]
    fn depth_comes_from_the_depth_appsink_or_a_fixed_distance_and_never_both() {
        assert_eq!(depth("fixed_depth_m = 0.8\n", false), Ok(Depth::Fixed { mm: 800 }));
        assert_eq!(depth("", true), Ok(Depth::Appsink { units_per_m: 1000.0 }));
        assert_eq!(
            depth("depth_units_per_m = 5000.0\nmax_difference_ms = 5.0\n", true),
            Ok(Depth::Appsink { units_per_m: 5000.0 })
        );
        // Neither: the error names both ways.
        let (key, m) = depth("", false).unwrap_err();
        assert_eq!(key, "fixed_depth_m");
        assert!(m.contains("appsink name=depth") && m.contains("fixed_depth_m"), "{m}");
        // Both.
        let (key, m) = depth("fixed_depth_m = 0.8\n", true).unwrap_err();
        assert!(key == "fixed_depth_m" && m.contains("one way"), "{m}");
        // A depth appsink's keys without one.
        for k in ["depth_units_per_m = 1000.0", "max_difference_ms = 2.0"] {
            let (key, m) = depth(&format!("fixed_depth_m = 0.8\n{k}\n"), false).unwrap_err();
            assert!(k.starts_with(key) && m.contains("remove it"), "{k}: {key} {m}");
        }
    }

    #[test]
    fn depth_values_out_of_range_are_refused_by_key() {
        for (extra, key) in [
            ("fixed_depth_m = 0.0", "fixed_depth_m"),
            ("fixed_depth_m = -1.0", "fixed_depth_m"),
            ("fixed_depth_m = 70.0", "fixed_depth_m"),
            ("fixed_depth_m = nan", "fixed_depth_m"),
            ("depth_units_per_m = 0.0", "depth_units_per_m"),
            ("depth_units_per_m = inf", "depth_units_per_m"),
        ] {
            let (k, m) = DepthKeys::check(&doc(&format!("{extra}\n"))).unwrap_err();
            assert_eq!(k, key, "{extra}: {m}");
        }
        assert_eq!(depth("fixed_depth_m = 65.535\n", false), Ok(Depth::Fixed { mm: 65535 }));
        assert_eq!(depth("fixed_depth_m = 0.0004\n", false).unwrap_err().0, "fixed_depth_m", "rounds to 0 mm");
    }

    #[test]
    fn the_body_pose_is_a_translation_and_rpy_in_degrees_defaulting_to_the_origin() {
        assert_eq!(body_pose(None).unwrap(), Isometry3::identity());
        let body = BodyDoc { translation_m: Some([1.0, 2.0, 0.5]), rpy_deg: Some([0.0, 0.0, 90.0]) };
        let X_WB = body_pose(Some(&body)).unwrap();
        let p = X_WB * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p - nalgebra::Point3::new(1.0, 3.0, 0.5)).norm() < 1e-12, "{p}");
        let body = BodyDoc { translation_m: Some([f64::NAN, 0.0, 0.0]), rpy_deg: None };
        assert_eq!(body_pose(Some(&body)).unwrap_err().0, "translation_m");
        let body = BodyDoc { translation_m: None, rpy_deg: Some([0.0, f64::INFINITY, 0.0]) };
        assert_eq!(body_pose(Some(&body)).unwrap_err().0, "rpy_deg");
    }

    fn load(name: &str, text: &str) -> Result<Config, String> {
        let dir = std::env::temp_dir().join(format!("reachline-gst-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{name}.toml"));
        let camera = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/cameras/realsense_d435i_ir_left.yaml");
        std::fs::write(&path, text.replace("CAMERA", camera)).unwrap();
        let loaded = super::super::Config::load(&path).map_err(|e| e.to_string());
        let _ = std::fs::remove_file(&path);
        loaded.map(|c| match c.source {
            super::super::Source::Gstreamer(g) => *g,
            other => panic!("{other:?}"),
        })
    }

    const BALL: &str = "videotestsrc is-live=true pattern=ball num-buffers=3 ! videoconvert ! appsink name=color";

    #[test]
    fn keys_are_checked_by_name_in_every_build() {
        let base = format!("source = \"gstreamer\"\ncamera = \"CAMERA\"\npipeline = \"{BALL}\"\nfixed_depth_m = 0.8\n");
        for (name, extra, expect) in [
            ("latency", "camera_latency_ms = 8.0\n", "key `camera_latency_ms`: the capture time is each buffer's"),
            ("max_age", "max_age_ms = 0.0\n", "key `max_age_ms`: 0"),
            ("max_age_negative", "max_age_ms = -1.0\n", "key `max_age_ms`"),
            ("unknown", "fps = 30\n", "unknown field `fps`"),
            ("body_nan", "[body]\ntranslation_m = [nan, 0.0, 0.0]\n", "body key `translation_m`"),
            ("body_unknown", "[body]\nquaternion_xyzw = [0.0, 0.0, 0.0, 1.0]\n", "unknown field `quaternion_xyzw`"),
            ("fixed_depth", "fixed_depth_m = 0.8\n", "duplicate key"),
        ] {
            let e = load(name, &format!("{base}{extra}")).unwrap_err();
            assert!(e.contains(expect), "{name}: {e}");
        }
        let e = load("empty", "source = \"gstreamer\"\ncamera = \"CAMERA\"\npipeline = \" \"\n").unwrap_err();
        assert!(e.contains("key `pipeline`: empty"), "{e}");
        let e = load("no_camera", &base.replace("CAMERA", "no_such_camera.yaml")).unwrap_err();
        assert!(e.contains("no_such_camera.yaml"), "{e}");
    }

    #[cfg(not(feature = "gstreamer"))]
    #[test]
    fn a_build_without_gstreamer_refuses_the_source_saying_how_to_build_it() {
        let text = format!("source = \"gstreamer\"\ncamera = \"CAMERA\"\npipeline = \"{BALL}\"\nfixed_depth_m = 0.8\n");
        let e = load("not_built", &text).unwrap_err();
        assert!(e.contains("ingest (source = \"gstreamer\")") && e.contains("--features gstreamer"), "{e}");
    }

    #[cfg(feature = "gstreamer")]
    #[test]
    fn the_pipeline_is_parsed_and_its_appsinks_found_when_the_config_is_loaded() {
        let config = |pipeline: &str, extra: &str| {
            format!("source = \"gstreamer\"\ncamera = \"CAMERA\"\npipeline = \"{pipeline}\"\n{extra}")
        };
        let c = load("ok", &config(BALL, "fixed_depth_m = 0.8\n[body]\ntranslation_m = [1.0, 0.0, 0.0]\n")).unwrap();
        assert_eq!((c.frame_size(), c.depth), ((640, 480), Depth::Fixed { mm: 800 }));
        assert_eq!(c.X_WB.translation.vector.x, 1.0);
        assert_eq!(c.color_caps(), "video/x-raw,format=RGB,width=640,height=480");
        let tee = "videotestsrc ! tee name=t ! queue ! videoconvert ! appsink name=color \
                   t. ! queue ! videoconvert ! appsink name=depth";
        assert_eq!(load("tee", &config(tee, "")).unwrap().depth, Depth::Appsink { units_per_m: 1000.0 });
        for (name, pipeline, extra, expect) in [
            ("parse", "videotestsrc ! nosuchelement ! appsink name=color", "fixed_depth_m = 0.8", "no element"),
            ("syntax", "videotestsrc ! ! appsink name=color", "fixed_depth_m = 0.8", "GStreamer cannot parse it"),
            ("no_color", "videotestsrc ! appsink name=rgb", "fixed_depth_m = 0.8", "no `appsink name=color`"),
            ("color_not_appsink", "videotestsrc name=color ! fakesink", "fixed_depth_m = 0.8", "a videotestsrc, not"),
            ("depth_not_appsink", &format!("{BALL} videotestsrc ! fakesink name=depth"), "", "a fakesink, not"),
            ("no_depth", BALL, "", "no depth"),
            ("both_depths", tee, "fixed_depth_m = 0.8", "one way"),
        ] {
            let e = load(name, &config(pipeline, &format!("{extra}\n"))).unwrap_err();
            let key =
                if name == "no_depth" || name == "both_depths" { "key `fixed_depth_m`" } else { "key `pipeline`" };
            assert!(e.contains(key) && e.contains(expect), "{name}: {e}");
        }
    }
}
