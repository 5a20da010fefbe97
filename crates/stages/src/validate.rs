//! `reachline validate`: a pipeline file and every stage config it names, checked before any
//! process starts.
//!
//! [`validate`] loads the pipeline ([`Pipeline::load`]), checks each stage's config the way the
//! stage would load it ([`check_stage`]), and, across stages, that every camera file describes
//! the frames the source delivers. The launcher (`reachline-launch`) runs only a pipeline that
//! passed; it does not link the stages.

use std::path::{Path, PathBuf};

use reachline_config::ConfigError;
use thiserror::Error;

use crate::{Checks, Pipeline, StageError, StageSpec, WithKind, dispatch};

/// Why a pipeline file, or a stage config it names, is invalid.
#[derive(Debug, Error)]
pub enum ValidateError {
    /// The pipeline file is invalid.
    #[error(transparent)]
    Pipeline(Box<ConfigError>),
    /// A stage config is invalid; names the stage.
    #[error("stage {stage:?} ({kind}): {source}")]
    StageConfig {
        /// The stage's name.
        stage: String,
        /// Its kind.
        kind: &'static str,
        /// What is wrong.
        source: Box<StageError>,
    },
    /// A stage's camera file does not describe the frames the source delivers.
    #[error(
        "stage {stage:?}: camera file {} is {}x{} but the frames are {}x{} ({frames_from}): name a camera file of the frames' size",
        camera.display(), camera_size.0, camera_size.1, frames.0, frames.1
    )]
    CameraMismatch {
        /// The stage reading the frames through the camera file.
        stage: String,
        /// The camera file.
        camera: PathBuf,
        /// Its width and height.
        camera_size: (u32, u32),
        /// The frames' width and height.
        frames: (u32, u32),
        /// Where the frames' size comes from.
        frames_from: String,
    },
    /// Publish re-checks targets against another workspace than the one reach placed them in.
    #[error(
        "stage {stage:?} re-checks targets against workspace {}, but stage {reach:?} places them in {}: name the reach stage's config in publish's `reach`",
        checks.display(), places.display()
    )]
    WorkspaceMismatch {
        /// The publish stage.
        stage: String,
        /// The workspace file it checks against.
        checks: PathBuf,
        /// The reach stage.
        reach: String,
        /// The workspace file reach uses.
        places: PathBuf,
    },
}

impl From<ConfigError> for ValidateError {
    fn from(e: ConfigError) -> Self {
        ValidateError::Pipeline(Box::new(e))
    }
}

/// Checks a pipeline file and every stage's config file, as `reachline validate` does, and
/// returns the pipeline.
pub fn validate(path: &Path) -> Result<Pipeline, ValidateError> {
    let pipeline = Pipeline::load(path)?;
    let mut checked = Vec::new();
    for stage in &pipeline.stages {
        let c = check_stage(stage).map_err(|source| ValidateError::StageConfig {
            stage: stage.name.clone(),
            kind: stage.kind.as_str(),
            source: Box::new(source),
        })?;
        checked.push((stage, c));
    }
    // Across stages: every camera file must describe the frames the source delivers (a
    // different size would reject every frame at run time, or mis-scale every pixel).
    let source = checked.iter().find_map(|(_, c)| c.frames.clone());
    if let Some((frames, frames_from)) = source {
        for (stage, c) in &checked {
            if let Some((camera_size, camera)) = &c.camera
                && *camera_size != frames
            {
                return Err(ValidateError::CameraMismatch {
                    stage: stage.name.clone(),
                    camera: camera.clone(),
                    camera_size: *camera_size,
                    frames,
                    frames_from: frames_from.clone(),
                });
            }
        }
    }
    // Publish's re-check of every target must use the envelope reach placed them in, or it
    // would refuse good targets (or pass bad ones) as `outside_workspace`.
    for (stage, c) in &checked {
        let Some(checks) = &c.gate_workspace else { continue };
        for (reach, r) in &checked {
            if let Some(places) = &r.workspace
                && !same_file(checks, places)
            {
                return Err(ValidateError::WorkspaceMismatch {
                    stage: stage.name.clone(),
                    checks: checks.clone(),
                    reach: reach.name.clone(),
                    places: places.clone(),
                });
            }
        }
    }
    Ok(pipeline)
}

/// Two paths name one file (compared canonically; as written when one does not exist).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// What a checked stage config says about image sizes, for the checks across stages.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Checked {
    /// A source: the size of every frame it delivers, and where that size comes from.
    pub frames: Option<((u32, u32), String)>,
    /// A stage that reads frames through a camera file: the file's image size, and the file.
    pub camera: Option<((u32, u32), PathBuf)>,
    /// A reach stage: the workspace file it places targets in.
    pub workspace: Option<PathBuf>,
    /// A publish stage that re-checks targets: the workspace file it checks them against.
    pub gate_workspace: Option<PathBuf>,
}

/// Checks a stage's config file the way the stage would load it
/// ([`Stage::load`](reachline_runtime::Stage::load)), and that its source can serve the ports
/// the pipeline gives it ([`Checks::check`]), without starting anything.
pub fn check_stage(spec: &StageSpec) -> Result<Checked, StageError> {
    struct Check<'a>(&'a StageSpec);
    impl WithKind for Check<'_> {
        type Out = Result<Checked, StageError>;
        fn with<S: Checks>(self) -> Self::Out {
            S::check(&S::load(&self.0.config)?, self.0)
        }
    }
    dispatch(spec.kind, Check(spec))
}
