//! `visualization_msgs/msg/Marker` (with its `UVCoordinate` and `MeshFile`) and `MarkerArray`:
//! shapes and text for RViz, Foxglove and the like.
//!
//! The layout is ROS 2 Humble's, and Iron's and Jazzy's (the same 19 fields). Foxy's and
//! Galactic's Marker ends after `mesh_use_embedded_materials` without `texture_resource`,
//! `texture`, `uv_coordinates` and `mesh_file`: a different layout, not read here.

use crate::cdr::{CdrError, Reader, Writer};
use crate::msg::{ColorRgba, CompressedImage, Duration, Header, Point, Pose, Vector3};

/// `visualization_msgs/msg/UVCoordinate`: where on the texture a point of a
/// [`Marker::TRIANGLE_LIST`] samples, in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UvCoordinate {
    /// Across the texture.
    pub u: f32,
    /// Down the texture.
    pub v: f32,
}

impl UvCoordinate {
    /// The ROS name.
    pub const TYPE: &str = "visualization_msgs/msg/UVCoordinate";
    /// Bytes on the wire, padding before it aside: the bound on a lying element count.
    const CDR_BYTES: usize = 2 * 4;

    /// Reads the layout (`float32 u, v`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(UvCoordinate { u: r.f32()?, v: r.f32()? })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.f32(self.u);
        w.f32(self.v);
    }
}

/// `visualization_msgs/msg/MeshFile`: a mesh sent inside the message rather than named by
/// `mesh_resource`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MeshFile {
    /// The file's name; its extension tells the format (`.stl`, `.dae`).
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}

impl MeshFile {
    /// The ROS name.
    pub const TYPE: &str = "visualization_msgs/msg/MeshFile";
    /// Bytes of the smallest on the wire (both fields empty).
    const MIN_CDR_BYTES: usize = 4 + 4;

    /// Reads the layout (`string filename`, `uint8[] data`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(MeshFile { filename: r.string()?.to_owned(), data: r.byte_seq()?.to_vec() })
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.string(&self.filename);
        w.byte_seq(&self.data);
    }
}

/// `visualization_msgs/msg/Marker`: one shape (or text, or mesh) to draw, identified by `ns`
/// and `id` so a later marker with both replaces or deletes it.
///
/// `Default` is a [`Marker::ARROW`] to [`Marker::ADD`] at the origin with zero scale and
/// transparent colour: set `type_`, `scale` and `color.a`, or nothing shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marker {
    /// When, and the frame of `pose` and `points`.
    pub header: Header,
    /// Namespace: with `id`, what names the marker.
    pub ns: String,
    /// Its number within `ns`.
    pub id: i32,
    /// The shape, one of [`Marker::ARROW`] ... [`Marker::TRIANGLE_LIST`]; `type` in the `.msg`
    /// (a Rust keyword).
    pub type_: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// The shape's pose in `header.frame_id`.
    pub pose: Pose,
    /// Size along each axis, metres (`z` alone is the height of text).
    pub scale: Vector3,
    /// The colour, unless `colors` gives one per point.
    pub color: ColorRgba,
    /// How long it stays drawn without an update; 0 for until deleted.
    pub lifetime: Duration,
    /// Whether it moves with `header.frame_id` as the frame moves, rather than staying where
    /// the frame was at `header.stamp`.
    pub frame_locked: bool,
    /// The points of the list and strip types, in the marker's frame (after `pose`).
    pub points: Vec<Point>,
    /// One colour per point of `points`, or none (`color` for all).
    pub colors: Vec<ColorRgba>,
    /// A URI of the texture of a [`Marker::TRIANGLE_LIST`], or `embedded://...` for `texture`.
    pub texture_resource: String,
    /// The texture itself, when `texture_resource` is `embedded://...`.
    pub texture: CompressedImage,
    /// Where each point of `points` samples the texture.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// The text of a [`Marker::TEXT_VIEW_FACING`].
    pub text: String,
    /// A URI of the mesh of a [`Marker::MESH_RESOURCE`] (`package://...`, `file://...`), or
    /// `embedded://...` for `mesh_file`.
    pub mesh_resource: String,
    /// The mesh itself, when `mesh_resource` is `embedded://...`.
    pub mesh_file: MeshFile,
    /// Whether a mesh is drawn in its own materials rather than in `color`.
    pub mesh_use_embedded_materials: bool,
}

/// Bytes of the smallest Marker on the wire (every string and sequence empty, no padding): the
/// bound on a lying element count.
const MIN_MARKER_BYTES: usize = Header::MIN_CDR_BYTES
    + 4 // ns
    + 3 * 4 // id, type, action
    + Pose::CDR_BYTES
    + 3 * 8 // scale
    + ColorRgba::CDR_BYTES
    + 8 // lifetime
    + 1 // frame_locked
    + 4 * 3 // points, colors, texture_resource
    + CompressedImage::MIN_CDR_BYTES
    + 4 * 3 // uv_coordinates, text, mesh_resource
    + MeshFile::MIN_CDR_BYTES
    + 1; // mesh_use_embedded_materials

impl Marker {
    /// The ROS name.
    pub const TYPE: &str = "visualization_msgs/msg/Marker";

    /// `type_`: an arrow along the pose's x (or from `points[0]` to `points[1]`).
    pub const ARROW: i32 = 0;
    /// `type_`: a box.
    pub const CUBE: i32 = 1;
    /// `type_`: a sphere (an ellipsoid, `scale` its diameters).
    pub const SPHERE: i32 = 2;
    /// `type_`: a cylinder along the pose's z.
    pub const CYLINDER: i32 = 3;
    /// `type_`: a line through `points`, `scale.x` wide.
    pub const LINE_STRIP: i32 = 4;
    /// `type_`: a line from each even point of `points` to the next.
    pub const LINE_LIST: i32 = 5;
    /// `type_`: a box at each of `points`.
    pub const CUBE_LIST: i32 = 6;
    /// `type_`: a sphere at each of `points`.
    pub const SPHERE_LIST: i32 = 7;
    /// `type_`: a dot at each of `points`, `scale.x` by `scale.y`.
    pub const POINTS: i32 = 8;
    /// `type_`: `text`, facing the viewer, `scale.z` high.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// `type_`: the mesh of `mesh_resource`.
    pub const MESH_RESOURCE: i32 = 10;
    /// `type_`: a triangle from each three of `points`.
    pub const TRIANGLE_LIST: i32 = 11;

    /// `action`: draw, or replace the marker of the same `ns` and `id`.
    pub const ADD: i32 = 0;
    /// `action`: the same as [`Marker::ADD`] (the `.msg` keeps it, deprecated).
    pub const MODIFY: i32 = 0;
    /// `action`: remove the marker of the same `ns` and `id`.
    pub const DELETE: i32 = 2;
    /// `action`: remove every marker drawn so far.
    pub const DELETEALL: i32 = 3;

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let marker = Self::read(&mut r)?;
        r.finish()?;
        Ok(marker)
    }

    /// Reads the layout, its 19 fields in the `.msg` file's order.
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Marker {
            header: Header::read(r)?,
            ns: r.string()?.to_owned(),
            id: r.i32()?,
            type_: r.i32()?,
            action: r.i32()?,
            pose: Pose::read(r)?,
            scale: Vector3::read(r)?,
            color: ColorRgba::read(r)?,
            lifetime: Duration::read(r)?,
            frame_locked: r.bool()?,
            points: r.seq(Point::CDR_BYTES, Point::read)?,
            colors: r.seq(ColorRgba::CDR_BYTES, ColorRgba::read)?,
            texture_resource: r.string()?.to_owned(),
            texture: CompressedImage::read(r)?,
            uv_coordinates: r.seq(UvCoordinate::CDR_BYTES, UvCoordinate::read)?,
            text: r.string()?.to_owned(),
            mesh_resource: r.string()?.to_owned(),
            mesh_file: MeshFile::read(r)?,
            mesh_use_embedded_materials: r.bool()?,
        })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(self.cdr_size_hint());
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.ns);
        w.i32(self.id);
        w.i32(self.type_);
        w.i32(self.action);
        self.pose.write(w);
        self.scale.write(w);
        self.color.write(w);
        self.lifetime.write(w);
        w.bool(self.frame_locked);
        w.seq(&self.points, Point::write);
        w.seq(&self.colors, ColorRgba::write);
        w.string(&self.texture_resource);
        self.texture.write(w);
        w.seq(&self.uv_coordinates, UvCoordinate::write);
        w.string(&self.text);
        w.string(&self.mesh_resource);
        self.mesh_file.write(w);
        w.bool(self.mesh_use_embedded_materials);
    }

    /// About the bytes [`Marker::write`] writes (padding aside), to reserve them at once.
    fn cdr_size_hint(&self) -> usize {
        let strings = [&self.header.frame_id, &self.ns, &self.texture_resource, &self.text, &self.mesh_resource];
        MIN_MARKER_BYTES
            + strings.iter().map(|s| s.len() + 1).sum::<usize>()
            + Point::CDR_BYTES * self.points.len()
            + ColorRgba::CDR_BYTES * self.colors.len()
            + self.texture.header.frame_id.len()
            + self.texture.format.len()
            + self.texture.data.len()
            + UvCoordinate::CDR_BYTES * self.uv_coordinates.len()
            + self.mesh_file.filename.len()
            + self.mesh_file.data.len()
            + 32
    }
}

/// `visualization_msgs/msg/MarkerArray`: markers published together (reachline's targets and
/// their verdicts, one message a frame).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MarkerArray {
    /// The markers, applied in order: a [`Marker::DELETEALL`] first clears what earlier
    /// messages drew and leaves the rest of this one.
    pub markers: Vec<Marker>,
}

impl MarkerArray {
    /// The ROS name.
    pub const TYPE: &str = "visualization_msgs/msg/MarkerArray";

    /// Decodes a whole CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let markers = Self::read(&mut r)?;
        r.finish()?;
        Ok(markers)
    }

    /// Reads the layout (`sequence<Marker> markers`).
    pub fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(MarkerArray { markers: r.seq(MIN_MARKER_BYTES, Marker::read)? })
    }

    /// Encodes as a whole CDR message.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(4 + self.markers.iter().map(Marker::cdr_size_hint).sum::<usize>());
        self.write(&mut w);
        w.into_bytes()
    }

    /// Writes the layout.
    pub fn write(&self, w: &mut Writer) {
        w.seq(&self.markers, Marker::write);
    }
}
