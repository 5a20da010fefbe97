//! `Extrinsic`: the camera mounting backproject uses, served by refine, with its quality.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::finite;
use crate::{FrameName, Header, Pose, WireError};

/// Where an [`Extrinsic`] came from ([`Extrinsic::source`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ExtrinsicSource {
    /// The configured mounting (a drawing or an earlier calibration), unrefined.
    Config = 1,
    /// Solved by refine from this run's hand-eye observation pairs.
    Refined = 2,
}

impl ExtrinsicSource {
    /// The source for a code; `None` for an unknown one.
    pub fn from_code(code: u32) -> Option<ExtrinsicSource> {
        [ExtrinsicSource::Config, ExtrinsicSource::Refined].into_iter().find(|s| *s as u32 == code)
    }

    /// `config` or `refined`.
    pub fn as_str(self) -> &'static str {
        match self {
            ExtrinsicSource::Config => "config",
            ExtrinsicSource::Refined => "refined",
        }
    }
}

/// `X_BC`: the camera's optical frame (`child`) in the body frame (the header's frame), version
/// `version` (1 for the configured one, +1 per refinement). Backproject stamps the version it
/// used on every point, so each target says which extrinsic placed it.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.Extrinsic.v3")]
#[repr(C)]
pub struct Extrinsic {
    /// `seq`: the version; `capture_ns`: when it was made; `frame`: the body frame (`base_link`).
    pub header: Header,
    /// The camera's optical frame (`camera_optical`).
    pub child: FrameName,
    /// The mounting.
    pub X_BC: Pose,
    /// 1 for the configured extrinsic, then +1 per refinement; never 0.
    pub version: u32,
    /// An [`ExtrinsicSource`] code.
    pub source: u32,
    /// How many observation pairs the solve used (0 for the configured one).
    pub pairs: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
    /// The solve's 1-sigma rotation uncertainty (largest axis), degrees; 0 when unknown.
    pub std_rotation_deg: f64,
    /// The solve's 1-sigma translation uncertainty (largest axis), m; 0 when unknown.
    pub std_translation_m: f64,
    /// RMS rotation residual over the inlier pairs, degrees.
    pub rms_rotation_deg: f64,
    /// RMS translation residual over the inlier pairs, m.
    pub rms_translation_m: f64,
}

impl Extrinsic {
    /// The source, or the error for an unknown code.
    pub fn source(&self) -> Result<ExtrinsicSource, WireError> {
        ExtrinsicSource::from_code(self.source)
            .ok_or(WireError::UnknownCode { field: "extrinsic.source", code: self.source })
    }

    /// Checks the header, names, pose, version, source and that the quality figures are finite
    /// and non-negative.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.child.validate()?;
        self.X_BC.validate("extrinsic.X_BC")?;
        if self.version == 0 {
            return Err(WireError::OutOfRange { field: "extrinsic.version", value: 0.0, allowed: ">= 1" });
        }
        self.source()?;
        for (field, value) in [
            ("extrinsic.std_rotation_deg", self.std_rotation_deg),
            ("extrinsic.std_translation_m", self.std_translation_m),
            ("extrinsic.rms_rotation_deg", self.rms_rotation_deg),
            ("extrinsic.rms_translation_m", self.rms_translation_m),
        ] {
            if finite(field, value)? < 0.0 {
                return Err(WireError::OutOfRange { field, value, allowed: ">= 0" });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validates_version_source_and_pose() {
        let good = Extrinsic {
            header: Header::new(1, 5, FrameName::new("base_link").unwrap()),
            child: FrameName::new("camera_optical").unwrap(),
            X_BC: Pose::IDENTITY,
            version: 1,
            source: ExtrinsicSource::Config as u32,
            ..Extrinsic::default()
        };
        good.validate().unwrap();
        assert!(Extrinsic { version: 0, ..good }.validate().is_err());
        assert!(Extrinsic { source: 9, ..good }.validate().is_err());
        let rotated = Extrinsic { X_BC: Pose { q: [1.0, 1.0, 0.0, 0.0], ..Pose::IDENTITY }, ..good };
        assert!(matches!(rotated.validate(), Err(WireError::OutOfRange { field: "extrinsic.X_BC", .. })));
        assert!(Extrinsic { rms_translation_m: -1.0, ..good }.validate().is_err());
    }
}
