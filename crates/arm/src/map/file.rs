//! The map file: binary, little-endian, read whole and checked field by field, so a file made
//! for another arm, or damaged, is refused with what differs and never panics.
//!
//! | field | encoding |
//! |---|---|
//! | magic | the 8 bytes `RLCAPMAP` |
//! | version | u32, [`FORMAT_VERSION`] |
//! | URDF hash | u64, [`fnv1a`] of the URDF file's bytes |
//! | base link, tool link | string each: u32 byte length, UTF-8 |
//! | dof | u32 |
//! | moving joints | dof strings, base first |
//! | voxel_m | f64 |
//! | directions | u32 ([`fibonacci_directions`](super::fibonacci_directions) of it) |
//! | cone_rad | f64 |
//! | a_T | 3 f64, the tool axis in the tool frame |
//! | seed_axis | 3 f64, the approach the seeds are for, base frame |
//! | reach_m | f64, the reach ball's radius |
//! | p_BG | 3 f64, the grid's corner in the base frame |
//! | dims | 3 u32, voxels along x, y, z |
//! | masks | u64 per voxel, x fastest, then y, then z |
//! | seeds | dof f32 for each voxel whose mask is not 0, in voxel order |

use std::path::Path;

use nalgebra::{Unit, Vector3};

use super::{BuiltFor, CapabilityMap, Corruption, Grid, MAX_DIRECTIONS, MapError, MapField, MapSpec, NO_SEED};
use crate::chain::{Chain, MAX_CHAIN_JOINTS};

/// The file's first 8 bytes.
pub const MAGIC: [u8; 8] = *b"RLCAPMAP";

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// The most voxels a file may claim (a 1 cm grid over a 3.2 m cube), before its length is known
/// to hold them.
const MAX_VOXELS: u64 = 1 << 25;

/// The 64-bit FNV-1a hash of `bytes`: ties a map to the URDF file it was built from.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

impl CapabilityMap {
    /// Writes the map to `path` (through a `.partial` file renamed into place, so a reader never
    /// sees half a map), recording `urdf_hash` ([`fnv1a`] of the URDF file's bytes).
    pub fn save(&self, path: &Path, urdf_hash: u64) -> Result<(), MapError> {
        let io = |source| MapError::Io { path: path.to_owned(), source };
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        std::fs::write(&partial, self.to_bytes(urdf_hash)).map_err(io)?;
        std::fs::rename(&partial, path).map_err(io)
    }

    /// The file's bytes.
    pub fn to_bytes(&self, urdf_hash: u64) -> Vec<u8> {
        let b = &self.built_for;
        let g = &self.grid;
        let mut w = Vec::with_capacity(256 + 8 * self.masks.len() + 4 * self.seeds.len());
        w.extend_from_slice(&MAGIC);
        w.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        w.extend_from_slice(&urdf_hash.to_le_bytes());
        for name in [&b.base, &b.tool] {
            put_str(&mut w, name);
        }
        w.extend_from_slice(&(b.joints.len() as u32).to_le_bytes());
        for name in &b.joints {
            put_str(&mut w, name);
        }
        let floats = |w: &mut Vec<u8>, xs: &[f64]| xs.iter().for_each(|x| w.extend_from_slice(&x.to_le_bytes()));
        floats(&mut w, &[g.voxel_m]);
        w.extend_from_slice(&(self.directions.len() as u32).to_le_bytes());
        let (a, s) = (&b.a_T, &b.seed_axis);
        floats(&mut w, &[b.cone_rad, a.x, a.y, a.z, s.x, s.y, s.z, g.reach_m, g.p_BG.x, g.p_BG.y, g.p_BG.z]);
        for n in g.dims {
            w.extend_from_slice(&(n as u32).to_le_bytes());
        }
        for m in &self.masks {
            w.extend_from_slice(&m.to_le_bytes());
        }
        // Seeds are written in voxel order, which is how build and load lay them out.
        for s in &self.seeds {
            w.extend_from_slice(&s.to_le_bytes());
        }
        w
    }

    /// Reads the map at `path`, refusing it unless it was built for `chain` (base, tool and
    /// joints), from the URDF whose bytes hash to `urdf_hash`, with `spec`'s voxel size,
    /// directions, cone, tool axis and seed axis, and is whole and consistent. The solver options of
    /// `spec` are not recorded: they change how good the estimate is, not what it means.
    pub fn load(path: &Path, chain: &Chain, spec: &MapSpec, urdf_hash: u64) -> Result<CapabilityMap, MapError> {
        let bytes = std::fs::read(path).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
        CapabilityMap::from_bytes(&bytes, path, chain, spec, urdf_hash)
    }

    /// [`load`](Self::load) from bytes already read; `path` only names them in errors.
    pub fn from_bytes(
        bytes: &[u8],
        path: &Path,
        chain: &Chain,
        spec: &MapSpec,
        urdf_hash: u64,
    ) -> Result<CapabilityMap, MapError> {
        let mut r = Reader { bytes, at: 0, path };
        let mismatch =
            |field, built: String, want: String| MapError::Mismatch { path: path.to_owned(), field, built, want };
        let corrupt = |problem| MapError::Corrupt { path: path.to_owned(), problem };
        if r.take(MAGIC.len(), "the magic").ok() != Some(&MAGIC[..]) {
            return Err(MapError::NotAMap { path: path.to_owned() });
        }
        let version = r.u32("the version")?;
        if version != FORMAT_VERSION {
            return Err(MapError::Version { path: path.to_owned(), found: version, supported: FORMAT_VERSION });
        }
        let hash = r.u64("the URDF hash")?;
        let base = r.str("the base link name")?;
        let want_base = &chain.robot.links[chain.base].name;
        if base != *want_base {
            return Err(mismatch(MapField::BaseLink, format!("{base:?}"), format!("{want_base:?}")));
        }
        let tool = r.str("the tool link name")?;
        let want_tool = &chain.robot.links[chain.tool].name;
        if tool != *want_tool {
            return Err(mismatch(MapField::ToolLink, format!("{tool:?}"), format!("{want_tool:?}")));
        }
        let dof = r.u32("the joint count")? as usize;
        if dof != chain.dof() {
            return Err(mismatch(MapField::Dof, dof.to_string(), chain.dof().to_string()));
        }
        let mut joints = Vec::with_capacity(dof.min(MAX_CHAIN_JOINTS));
        for _ in 0..dof {
            joints.push(r.str("the joint names")?);
        }
        let want_joints: Vec<String> = chain.joints().map(|j| j.name.clone()).collect();
        if joints != want_joints {
            return Err(mismatch(MapField::Joints, format!("{joints:?}"), format!("{want_joints:?}")));
        }
        if hash != urdf_hash {
            return Err(mismatch(MapField::Urdf, format!("{hash:#018x}"), format!("{urdf_hash:#018x}")));
        }
        let voxel_m = r.finite("voxel_m")?;
        if voxel_m != spec.voxel_m {
            return Err(mismatch(MapField::VoxelSize, format!("{voxel_m} m"), format!("{} m", spec.voxel_m)));
        }
        let directions = r.u32("the direction count")? as usize;
        if directions != spec.directions {
            return Err(mismatch(MapField::Directions, directions.to_string(), spec.directions.to_string()));
        }
        if !(1..=MAX_DIRECTIONS).contains(&directions) {
            return Err(corrupt(Corruption::OutOfRange { what: "directions", value: directions.to_string() }));
        }
        let cone_rad = r.finite("cone_rad")?;
        if cone_rad != spec.cone_rad {
            return Err(mismatch(MapField::Cone, format!("{cone_rad} rad"), format!("{} rad", spec.cone_rad)));
        }
        let show = |v: &Vector3<f64>| format!("[{}, {}, {}]", v.x, v.y, v.z);
        let a = Vector3::new(r.finite("a_T")?, r.finite("a_T")?, r.finite("a_T")?);
        if a != spec.a_T.into_inner() {
            return Err(mismatch(MapField::ToolAxis, show(&a), show(&spec.a_T)));
        }
        let s = Vector3::new(r.finite("seed_axis")?, r.finite("seed_axis")?, r.finite("seed_axis")?);
        if s != spec.seed_axis.into_inner() {
            return Err(mismatch(MapField::SeedAxis, show(&s), show(&spec.seed_axis)));
        }
        let reach_m = r.finite("reach_m")?;
        if reach_m <= 0.0 {
            return Err(corrupt(Corruption::OutOfRange { what: "reach_m", value: reach_m.to_string() }));
        }
        let p_BG = Vector3::new(r.finite("p_BG")?, r.finite("p_BG")?, r.finite("p_BG")?);
        let dims = [r.u32("the grid dims")?, r.u32("the grid dims")?, r.u32("the grid dims")?].map(u64::from);
        let voxels = dims.iter().try_fold(1_u64, |n, &d| n.checked_mul(d)).unwrap_or(u64::MAX);
        if voxels == 0 || voxels > MAX_VOXELS {
            return Err(corrupt(Corruption::OutOfRange { what: "voxel count", value: voxels.to_string() }));
        }
        let rest = (bytes.len() - r.at) as u64;
        let length = |seeds, expected| corrupt(Corruption::Length { dims, seeds, expected, found: rest });
        if rest < 8 * voxels {
            return Err(length(0, 8 * voxels));
        }
        let grid = Grid { p_BG, voxel_m, dims: dims.map(|n| n as usize), reach_m };
        let masks = (0..voxels).map(|_| r.u64("the masks")).collect::<Result<Vec<u64>, _>>()?;
        // The length first: a wrong dims shifts every mask, and says so better than a mask would.
        let count = masks.iter().filter(|&&m| m != 0).count() as u64;
        let expected = 8 * voxels + 4 * dof as u64 * count;
        if rest != expected {
            return Err(length(count, expected));
        }
        for (v, &m) in masks.iter().enumerate() {
            if directions < 64 && m >> directions != 0 {
                return Err(corrupt(Corruption::MaskBits { voxel: v, directions }));
            }
            if m != 0 && !grid.in_ball(&grid.centre(grid.cell(v))) {
                return Err(corrupt(Corruption::OutsideBall { voxel: v }));
            }
        }
        let limits: Vec<(String, f64, f64)> = chain
            .joints()
            .map(|j| {
                let (lo, hi) = j.limits.map_or((f64::NEG_INFINITY, f64::INFINITY), |l| (l.lower, l.upper));
                (j.name.clone(), lo, hi)
            })
            .collect();
        let mut slots = vec![NO_SEED; masks.len()];
        let mut seeds = Vec::with_capacity((count as usize) * dof);
        for (v, &m) in masks.iter().enumerate() {
            if m == 0 {
                continue;
            }
            slots[v] = (seeds.len() / dof) as u32;
            for (name, lower, upper) in &limits {
                let value = f32::from_le_bytes(r.array("the seeds")?);
                // NaN fails this test too.
                if !(value.is_finite() && (value as f64) >= *lower && (value as f64) <= *upper) {
                    let joint = name.clone();
                    return Err(corrupt(Corruption::SeedOutsideLimits {
                        voxel: v,
                        joint,
                        value,
                        lower: *lower,
                        upper: *upper,
                    }));
                }
                seeds.push(value);
            }
        }
        let built_for =
            BuiltFor { base, tool, joints, cone_rad, a_T: Unit::new_unchecked(a), seed_axis: Unit::new_unchecked(s) };
        let directions = super::fibonacci_directions(directions);
        Ok(CapabilityMap { built_for, grid, directions, masks, slots, seeds })
    }
}

fn put_str(w: &mut Vec<u8>, s: &str) {
    w.extend_from_slice(&(s.len() as u32).to_le_bytes());
    w.extend_from_slice(s.as_bytes());
}

/// Reads fields off the front of the file, each failure naming the field it ends in.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], MapError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else { return Err(MapError::Truncated { path: self.path.to_owned(), what }) };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], MapError> {
        let s = self.take(N, what)?;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, MapError> {
        self.array(what).map(u32::from_le_bytes)
    }

    fn u64(&mut self, what: &'static str) -> Result<u64, MapError> {
        self.array(what).map(u64::from_le_bytes)
    }

    fn finite(&mut self, what: &'static str) -> Result<f64, MapError> {
        let x = f64::from_le_bytes(self.array(what)?);
        if !x.is_finite() {
            return Err(MapError::Corrupt { path: self.path.to_owned(), problem: Corruption::NonFinite(what) });
        }
        Ok(x)
    }

    fn str(&mut self, what: &'static str) -> Result<String, MapError> {
        let n = self.u32(what)? as usize;
        let s = self.take(n, what)?;
        String::from_utf8(s.to_vec())
            .map_err(|_| MapError::Corrupt { path: self.path.to_owned(), problem: Corruption::NotUtf8(what) })
    }
}
