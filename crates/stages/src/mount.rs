//! The camera's mount `X_BC` as a config file gives it: from a world file's configured mounting,
//! or as a translation and a quaternion. Refine serves it; the TUM source derives the body's
//! trajectory through it, so both read it the same way.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Vector3};
use reachline_config::ConfigError;
use reachline_world::World;

use crate::StageError;

/// The three keys a mount is given by, e.g. `initial_world`, `initial_translation_m`,
/// `initial_quaternion_xyzw`.
pub struct MountKeys {
    /// A world file whose configured mounting is used.
    pub world: &'static str,
    /// The translation of `X_BC`, m.
    pub translation: &'static str,
    /// The rotation of `X_BC`, `[x, y, z, w]`.
    pub quaternion: &'static str,
}

/// Reads a mount from whichever of the keys are set (exactly one form must be).
pub fn read_mount(
    path: &Path,
    entry: &str,
    keys: &MountKeys,
    world: Option<&PathBuf>,
    translation_m: Option<[f64; 3]>,
    quaternion_xyzw: Option<[f64; 4]>,
) -> Result<Isometry3<f64>, StageError> {
    let bad = |key: &'static str, m: String| ConfigError::value(path, entry, key, m);
    match (world, translation_m, quaternion_xyzw) {
        (Some(world), None, None) => {
            let world = World::load(&path.parent().unwrap_or(Path::new(".")).join(world))?;
            Ok(*world.X_BC_configured().isometry())
        }
        (None, Some(t), Some(q)) => {
            let r = reachline_frames::rotation::from_quaternion_xyzw(q, reachline_frames::rotation::DEFAULT_TOLERANCE)
                .map_err(|e| bad(keys.quaternion, format!("{q:?}: {e}")))?;
            if t.iter().any(|v| !v.is_finite()) {
                return Err(bad(keys.translation, format!("{t:?}: values must be finite")).into());
            }
            Ok(Isometry3::from_parts(Translation3::from(Vector3::from(t)), r))
        }
        _ => Err(bad(
            keys.world,
            format!("give either {}, or both {} and {}", keys.world, keys.translation, keys.quaternion),
        )
        .into()),
    }
}
