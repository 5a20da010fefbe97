//! Why a map file was refused: always the file, and what differs or what is wrong.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// What a map records about the arm and the sampling, to be matched on load.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapField {
    /// The chain's base link.
    BaseLink,
    /// The chain's tool link.
    ToolLink,
    /// The chain's number of moving joints.
    Dof,
    /// The chain's moving joints' names.
    Joints,
    /// The URDF file's contents ([`fnv1a`](super::fnv1a) of its bytes).
    Urdf,
    /// The voxel edge.
    VoxelSize,
    /// The number of approach directions.
    Directions,
    /// The cone each direction allows.
    Cone,
    /// The tool axis in the tool frame.
    ToolAxis,
    /// The approach the kept seeds are for.
    SeedAxis,
}

impl MapField {
    /// The arm's own fields, as opposed to the sampling's.
    fn of_arm(self) -> bool {
        matches!(self, MapField::BaseLink | MapField::ToolLink | MapField::Dof | MapField::Joints | MapField::Urdf)
    }
}

impl fmt::Display for MapField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MapField::BaseLink => "base link",
            MapField::ToolLink => "tool link",
            MapField::Dof => "moving joints:",
            MapField::Joints => "joints",
            MapField::Urdf => "a URDF with FNV-1a hash",
            MapField::VoxelSize => "voxel size",
            MapField::Directions => "approach directions:",
            MapField::Cone => "cone",
            MapField::ToolAxis => "tool axis",
            MapField::SeedAxis => "seeds along",
        })
    }
}

/// What is wrong inside a map file that is otherwise a map of this format.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Corruption {
    /// A number that must be finite is not.
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    /// A number is outside what it may be.
    #[error("{what} {value} is out of range")]
    OutOfRange {
        /// The field.
        what: &'static str,
        /// Its value.
        value: String,
    },
    /// A name is not UTF-8.
    #[error("{0} is not valid UTF-8")]
    NotUtf8(&'static str),
    /// The grid's size does not match the bytes that follow the header.
    #[error(
        "a grid of {dims:?} voxels with {seeds} seeds needs {expected} bytes after the header, the file has {found}"
    )]
    Length {
        /// Voxels along x, y, z.
        dims: [u64; 3],
        /// Seeds the masks call for (0 when the masks themselves do not fit).
        seeds: u64,
        /// Bytes needed.
        expected: u64,
        /// Bytes there.
        found: u64,
    },
    /// A voxel's mask has bits for directions the map does not have.
    #[error("voxel {voxel} has mask bits beyond its {directions} directions")]
    MaskBits {
        /// The voxel's index.
        voxel: usize,
        /// The map's directions.
        directions: usize,
    },
    /// A voxel outside the reach ball claims solutions.
    #[error("voxel {voxel} lies outside the reach ball but has solutions")]
    OutsideBall {
        /// The voxel's index.
        voxel: usize,
    },
    /// A seed's joint value is outside the joint's limits (or not finite).
    #[error("voxel {voxel}: joint \"{joint}\" seed {value} is outside its limits [{lower}, {upper}]")]
    SeedOutsideLimits {
        /// The voxel's index.
        voxel: usize,
        /// The joint.
        joint: String,
        /// The seed's value.
        value: f32,
        /// The joint's lower limit (-inf for a continuous joint).
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
}

/// Why a map could not be saved or loaded.
#[derive(Debug, Error)]
pub enum MapError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file does not start with [`MAGIC`](super::MAGIC).
    #[error("{}: not a reachline capability map (no RLCAPMAP header)", path.display())]
    NotAMap {
        /// The file.
        path: PathBuf,
    },
    /// A map of another format version.
    #[error("{}: map format version {found}, this build reads version {supported}: rebuild the map", path.display())]
    Version {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: u32,
        /// The one this build reads.
        supported: u32,
    },
    /// The file ends inside its header.
    #[error("{}: truncated: the file ends inside {what}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// The field it ends in.
        what: &'static str,
    },
    /// The file is damaged.
    #[error("{}: {problem}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: Corruption,
    },
    /// A map built for another arm, URDF or sampling.
    #[error(
        "{}: built for {field} {built}, {} {want}: rebuild the map",
        path.display(),
        if field.of_arm() { "the workspace's arm has" } else { "the workspace asks for" }
    )]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        field: MapField,
        /// The map's value.
        built: String,
        /// The caller's.
        want: String,
    },
}
