//! Triangle meshes from OBJ and STL files, and the checks that make their
//! inside test trustworthy: closed, consistently oriented, outward facing.
//!
//! parry answers "is this point inside the mesh" with the pseudo-normal of
//! the nearest feature ([`TriMeshFlags::ORIENTED`](parry3d_f64::shape::TriMeshFlags)).
//! That answer is only right for a closed, consistently oriented mesh with
//! outward normals, and parry does not check this itself (`TriMesh::with_flags`
//! drops topology errors), so every mesh is checked here before it is used:
//!
//! - vertices with identical coordinates are welded (STL stores every
//!   triangle's corners separately);
//! - no triangle may repeat a vertex or have zero area;
//! - every edge must be shared by exactly two triangles that traverse it in
//!   opposite directions (closed, manifold, consistently oriented);
//! - the signed volume must be positive (counter-clockwise seen from outside,
//!   the OBJ / STL convention).
//!
//! Self-intersections are not detected.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use thiserror::Error;

/// A triangle mesh in metres: vertices and counter-clockwise (outward) triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// The length unit a mesh file's coordinates are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshUnits {
    /// Metres.
    Metre,
    /// Millimetres (most CAD exports), scaled by 1e-3 on load.
    Millimetre,
}

impl MeshUnits {
    fn scale(self) -> f64 {
        match self {
            MeshUnits::Metre => 1.0,
            MeshUnits::Millimetre => 1e-3,
        }
    }
}

/// Why a mesh file could not be used.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The mesh file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The extension is neither `.obj` nor `.stl`.
    #[error("{path}: unknown mesh format (expected a .obj or .stl file)")]
    Format {
        /// The mesh file.
        path: PathBuf,
    },
    /// A line or record could not be read.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The mesh file.
        path: PathBuf,
        /// 1-based line (OBJ, ASCII STL) or triangle record (binary STL).
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// The mesh is not usable for an inside test.
    #[error("{path}: {problem}")]
    Invalid {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong with it.
        problem: MeshProblem,
    },
}

/// What makes a mesh unusable as a solid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshProblem {
    /// No triangles.
    #[error("the mesh has no triangles")]
    Empty,
    /// A triangle repeats a vertex or has zero area.
    #[error("triangle {triangle} is degenerate (zero area): {corners}")]
    Degenerate {
        /// 0-based triangle index in file order.
        triangle: usize,
        /// Its corners.
        corners: String,
    },
    /// An edge belongs to only one triangle: the mesh has a hole.
    #[error("the mesh is open: edge {a} - {b} belongs to one triangle only ({count} such edges)")]
    Open {
        /// One end of the first such edge.
        a: String,
        /// The other end.
        b: String,
        /// How many edges are open.
        count: usize,
    },
    /// Two triangles traverse an edge the same way, or more than two share it.
    #[error(
        "the mesh is not consistently oriented or not manifold: edge {a} -> {b} is traversed the same way by {uses} triangles"
    )]
    Inconsistent {
        /// Start of the edge.
        a: String,
        /// End of the edge.
        b: String,
        /// How many triangles traverse it in that direction.
        uses: u32,
    },
    /// The mesh is closed but its triangles face inwards.
    #[error(
        "the mesh is inside out: its signed volume is {volume:.6e} m^3 (triangles must be counter-clockwise seen from outside; reverse their order)"
    )]
    InsideOut {
        /// The signed volume.
        volume: f64,
    },
}

fn fmt_point(p: &Point3<f64>) -> String {
    format!("({}, {}, {})", p.x, p.y, p.z)
}

impl Mesh {
    /// Reads an OBJ or STL file (by extension), scales it to metres and checks it.
    pub fn load(path: &Path, units: MeshUnits) -> Result<Mesh, MeshError> {
        let mesh = Self::read(path, units)?;
        mesh.check().map_err(|problem| MeshError::Invalid { path: path.to_owned(), problem })?;
        Ok(mesh)
    }

    /// Reads, scales and welds, with no check beyond having triangles: for a mesh the caller has
    /// decided to use through its convex hull although it is open.
    pub fn load_unchecked(path: &Path, units: MeshUnits) -> Result<Mesh, MeshError> {
        let mesh = Self::read(path, units)?;
        if mesh.triangles.is_empty() {
            return Err(MeshError::Invalid { path: path.to_owned(), problem: MeshProblem::Empty });
        }
        Ok(mesh)
    }

    /// Reads, scales and welds, without checks.
    fn read(path: &Path, units: MeshUnits) -> Result<Mesh, MeshError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let bytes = std::fs::read(path).map_err(|source| MeshError::Io { path: path.to_owned(), source })?;
        let mut mesh = match ext.as_deref() {
            Some("obj") => parse_obj(&String::from_utf8_lossy(&bytes), path)?,
            Some("stl") => parse_stl(&bytes, path)?,
            _ => return Err(MeshError::Format { path: path.to_owned() }),
        };
        let s = units.scale();
        if s != 1.0 {
            mesh.vertices.iter_mut().for_each(|v| *v *= s);
        }
        mesh.weld();
        Ok(mesh)
    }

    /// Merges vertices with bit-identical coordinates and re-indexes the triangles.
    pub fn weld(&mut self) {
        let key = |p: &Point3<f64>| [p.x, p.y, p.z].map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
        let mut index: HashMap<[u64; 3], u32> = HashMap::with_capacity(self.vertices.len());
        let mut vertices = Vec::with_capacity(self.vertices.len());
        let remap: Vec<u32> = self
            .vertices
            .iter()
            .map(|p| {
                *index.entry(key(p)).or_insert_with(|| {
                    vertices.push(*p);
                    (vertices.len() - 1) as u32
                })
            })
            .collect();
        for t in &mut self.triangles {
            *t = t.map(|i| remap[i as usize]);
        }
        self.vertices = vertices;
    }

    /// The volume enclosed, positive when the triangles face outwards.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Checks only that the mesh is closed: no edge belongs to a single triangle. This is all a
    /// mesh used through its convex hull needs (an arm link's collision mesh: the hull ignores
    /// orientation, and real robots' meshes are often not consistently oriented).
    pub fn check_closed(&self) -> Result<(), MeshProblem> {
        if self.triangles.is_empty() {
            return Err(MeshProblem::Empty);
        }
        let mut uses: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *uses.entry((u.min(v), u.max(v))).or_default() += 1;
            }
        }
        let mut open: Vec<_> = uses.iter().filter(|(_, n)| **n == 1).map(|(e, _)| *e).collect();
        open.sort();
        let p = |i: u32| fmt_point(&self.vertices[i as usize]);
        match open.first() {
            Some(&(a, b)) => Err(MeshProblem::Open { a: p(a), b: p(b), count: open.len() }),
            None => Ok(()),
        }
    }

    /// Reads an OBJ or STL file (by extension), scales it to metres and checks only that it is
    /// closed ([`check_closed`](Self::check_closed)): for a mesh used through its convex hull.
    pub fn load_closed(path: &Path, units: MeshUnits) -> Result<Mesh, MeshError> {
        let mesh = Self::read(path, units)?;
        mesh.check_closed().map_err(|problem| MeshError::Invalid { path: path.to_owned(), problem })?;
        Ok(mesh)
    }

    /// Checks that the mesh is a closed, consistently and outward oriented,
    /// non-degenerate surface (after [`weld`](Self::weld)).
    pub fn check(&self) -> Result<(), MeshProblem> {
        if self.triangles.is_empty() {
            return Err(MeshProblem::Empty);
        }
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for (i, t) in self.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let area2: Vector3<f64> = (b - a).cross(&(c - a));
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || area2.norm() == 0.0 {
                let corners = [a, b, c].iter().map(fmt_point).collect::<Vec<_>>().join(", ");
                return Err(MeshProblem::Degenerate { triangle: i, corners });
            }
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *directed.entry((u, v)).or_default() += 1;
            }
        }
        let p = |i: u32| fmt_point(&self.vertices[i as usize]);
        // Report in a stable order: the smallest offending edge.
        let mut doubled: Vec<_> = directed.iter().filter(|(_, n)| **n > 1).collect();
        doubled.sort();
        if let Some(&(&(a, b), &uses)) = doubled.first() {
            return Err(MeshProblem::Inconsistent { a: p(a), b: p(b), uses });
        }
        let mut open: Vec<_> = directed.keys().filter(|(a, b)| !directed.contains_key(&(*b, *a))).collect();
        open.sort();
        if let Some(&&(a, b)) = open.first() {
            return Err(MeshProblem::Open { a: p(a), b: p(b), count: open.len() });
        }
        let volume = self.signed_volume();
        if volume <= 0.0 {
            return Err(MeshProblem::InsideOut { volume });
        }
        Ok(())
    }
}

fn parse_err(path: &Path, line: usize, message: impl Into<String>) -> MeshError {
    MeshError::Parse { path: path.to_owned(), line, message: message.into() }
}

fn finite3(words: &[&str], path: &Path, line: usize) -> Result<Point3<f64>, MeshError> {
    if words.len() < 3 {
        return Err(parse_err(path, line, format!("expected 3 coordinates, found {}", words.len())));
    }
    let mut c = [0.0; 3];
    for (k, w) in words[..3].iter().enumerate() {
        c[k] = match w.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            Ok(v) => return Err(parse_err(path, line, format!("coordinate {v} is not finite"))),
            Err(_) => return Err(parse_err(path, line, format!("'{w}' is not a number"))),
        };
    }
    Ok(Point3::from(c))
}

/// Parses Wavefront OBJ text: `v` and `f` statements; faces of more than
/// three vertices are split into a fan (right for convex planar polygons).
/// Texture coordinates, normals, groups and materials are ignored.
pub fn parse_obj(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("");
        let words: Vec<&str> = content.split_whitespace().collect();
        match words.first() {
            Some(&"v") => vertices.push(finite3(&words[1..], path, line)?),
            Some(&"f") => {
                let mut face = Vec::with_capacity(words.len() - 1);
                for w in &words[1..] {
                    let first = w.split('/').next().unwrap_or("");
                    let k: i64 = first
                        .parse()
                        .map_err(|_| parse_err(path, line, format!("face index '{w}' is not a number")))?;
                    // OBJ indices are 1-based; negative ones count back from the last vertex.
                    let idx = if k > 0 { k - 1 } else { vertices.len() as i64 + k };
                    if k == 0 || idx < 0 || idx >= vertices.len() as i64 {
                        return Err(parse_err(
                            path,
                            line,
                            format!("face index {k} does not name one of the {} vertices so far", vertices.len()),
                        ));
                    }
                    face.push(idx as u32);
                }
                if face.len() < 3 {
                    return Err(parse_err(
                        path,
                        line,
                        format!("a face needs at least 3 vertices, found {}", face.len()),
                    ));
                }
                for k in 1..face.len() - 1 {
                    triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(Mesh { vertices, triangles })
}

/// Parses binary or ASCII STL. A file is binary when its size matches the
/// triangle count in its header (some binary files also start with `solid`).
/// The stored facet normals are ignored: the winding decides the orientation.
pub fn parse_stl(bytes: &[u8], path: &Path) -> Result<Mesh, MeshError> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            return parse_binary_stl(&bytes[84..], n, path);
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| parse_err(path, 1, "neither binary STL (size does not match the header) nor ASCII text"))?;
    if !text.trim_start().starts_with("solid") {
        return Err(parse_err(
            path,
            1,
            "neither binary STL (size does not match the header) nor ASCII STL (`solid ...`)",
        ));
    }
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut in_loop = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let words: Vec<&str> = raw.split_whitespace().collect();
        match words.first() {
            Some(&"vertex") => {
                vertices.push(finite3(&words[1..], path, line)?);
                in_loop += 1;
            }
            Some(&"endloop") => {
                if in_loop != 3 {
                    return Err(parse_err(path, line, format!("a facet needs 3 vertices, found {in_loop}")));
                }
                let n = vertices.len() as u32;
                triangles.push([n - 3, n - 2, n - 1]);
                in_loop = 0;
            }
            _ => {}
        }
    }
    Ok(Mesh { vertices, triangles })
}

fn parse_binary_stl(data: &[u8], n: usize, path: &Path) -> Result<Mesh, MeshError> {
    let mut vertices = Vec::with_capacity(3 * n);
    let mut triangles = Vec::with_capacity(n);
    for (k, rec) in data.chunks_exact(50).enumerate() {
        // 12 bytes normal, 3 x 12 bytes vertices, 2 bytes attributes.
        for v in 0..3 {
            let off = 12 + 12 * v;
            let c: [f64; 3] = std::array::from_fn(|j| {
                let o = off + 4 * j;
                f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]) as f64
            });
            if !c.iter().all(|x| x.is_finite()) {
                return Err(parse_err(path, k + 1, format!("triangle {} has a non-finite vertex", k + 1)));
            }
            vertices.push(Point3::from(c));
        }
        let b = 3 * k as u32;
        triangles.push([b, b + 1, b + 2]);
    }
    Ok(Mesh { vertices, triangles })
}

/// A closed axis-aligned box of the given half extents centred on the origin, 12 triangles.
pub fn cuboid(half: Vector3<f64>) -> Mesh {
    let vertices = (0..8)
        .map(|i| {
            let s = |bit: u32| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
            Point3::new(s(0) * half.x, s(1) * half.y, s(2) * half.z)
        })
        .collect();
    // Corner i has x from bit 0, y from bit 1, z from bit 2; faces counter-clockwise from outside.
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    Mesh { vertices, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

    fn obj(text: &str) -> Mesh {
        let mut m = parse_obj(text, Path::new("t.obj")).unwrap();
        m.weld();
        m
    }

    #[test]
    fn closed_cube_passes_and_has_unit_volume() {
        let m = obj(CUBE_OBJ);
        assert_eq!(m.triangles.len(), 12);
        m.check().unwrap();
        assert!((m.signed_volume() - 1.0).abs() < 1e-15);
        let c = cuboid(Vector3::new(0.5, 1.0, 1.5));
        c.check().unwrap();
        assert!((c.signed_volume() - 6.0).abs() < 1e-12);
    }

    #[test]
    fn open_inverted_and_inconsistent_meshes_are_refused() {
        let open = CUBE_OBJ.replace("f 4 1 5 8\n", "");
        assert!(matches!(obj(&open).check(), Err(MeshProblem::Open { count: 4, .. })), "{:?}", obj(&open).check());
        let mut inverted = obj(CUBE_OBJ);
        inverted.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!(matches!(inverted.check(), Err(MeshProblem::InsideOut { volume }) if (volume + 1.0).abs() < 1e-12));
        let flipped_face = CUBE_OBJ.replace("f 5 6 7 8", "f 8 7 6 5");
        assert!(matches!(obj(&flipped_face).check(), Err(MeshProblem::Inconsistent { .. })));
        let degenerate = format!("{CUBE_OBJ}f 1 1 2\n");
        assert!(matches!(obj(&degenerate).check(), Err(MeshProblem::Degenerate { triangle: 12, .. })));
    }

    #[test]
    fn obj_errors_name_the_line() {
        let err = parse_obj("v 0 0 0\nv 1 x 0\n", Path::new("m.obj")).unwrap_err().to_string();
        assert_eq!(err, "m.obj:2: 'x' is not a number");
        let err = parse_obj("v 0 0 0\nf 1 2 3\n", Path::new("m.obj")).unwrap_err().to_string();
        assert!(err.starts_with("m.obj:2: face index 2"), "{err}");
        let err = parse_obj("v 0 0 nan\n", Path::new("m.obj")).unwrap_err().to_string();
        assert!(err.contains("not finite"), "{err}");
    }

    #[test]
    fn stl_ascii_and_binary_agree_after_welding() {
        let m = obj(CUBE_OBJ);
        let mut ascii = String::from("solid cube\n");
        let mut binary = vec![0u8; 80];
        binary.extend_from_slice(&(m.triangles.len() as u32).to_le_bytes());
        for t in &m.triangles {
            ascii.push_str(" facet normal 0 0 0\n  outer loop\n");
            binary.extend_from_slice(&[0u8; 12]);
            for &i in t {
                let p = m.vertices[i as usize];
                ascii.push_str(&format!("   vertex {} {} {}\n", p.x, p.y, p.z));
                for c in [p.x, p.y, p.z] {
                    binary.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            ascii.push_str("  endloop\n endfacet\n");
            binary.extend_from_slice(&[0u8; 2]);
        }
        ascii.push_str("endsolid cube\n");
        for bytes in [ascii.as_bytes(), &binary[..]] {
            let mut s = parse_stl(bytes, Path::new("c.stl")).unwrap();
            assert_eq!(s.vertices.len(), 36);
            s.weld();
            assert_eq!(s.vertices.len(), 8);
            s.check().unwrap();
            assert!((s.signed_volume() - 1.0).abs() < 1e-12);
        }
    }
}
