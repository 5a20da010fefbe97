//! `foxglove.SceneUpdate`: 3D markers (the workspace, the targets) for Foxglove's 3D panel.

use super::{finite, foxglove_schema, schema};
use crate::proto::Proto;
use crate::{Encode, RecordError, Schema};

/// A sphere or a cube: pose, size and colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// Centre in the entity's frame, m.
    pub position: [f64; 3],
    /// Orientation, unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Extent along x, y, z (a sphere's diameters; a cube's edge lengths), m.
    pub size: [f64; 3],
    /// RGBA, each 0 to 1.
    pub color: [f64; 4],
}

impl Primitive {
    /// An axis-aligned primitive at `position`.
    pub fn at(position: [f64; 3], size: [f64; 3], color: [f64; 4]) -> Primitive {
        Primitive { position, orientation: [0.0, 0.0, 0.0, 1.0], size, color }
    }

    fn validate(&self) -> Result<(), RecordError> {
        let name = SceneUpdate::SCHEMA_NAME;
        finite(name, "position", &self.position)?;
        finite(name, "orientation", &self.orientation)?;
        finite(name, "size", &self.size)?;
        finite(name, "color", &self.color)
    }

    fn encode(&self, m: &mut Proto<'_>) {
        m.message(1, |pose| {
            pose.vector3(1, self.position);
            pose.quaternion(2, self.orientation);
        });
        m.vector3(2, self.size);
        m.message(3, |c| {
            c.double(1, self.color[0]);
            c.double(2, self.color[1]);
            c.double(3, self.color[2]);
            c.double(4, self.color[3]);
        });
    }
}

/// One object in the scene; an entity with the same `id` replaces the previous one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneEntity<'a> {
    /// Time the entity is valid from, ns.
    pub timestamp_ns: u64,
    /// The frame its primitives are in (e.g. `base_link`, `world`).
    pub frame_id: &'a str,
    /// Unique within the topic; a later entity with this id replaces it.
    pub id: &'a str,
    /// How long it is shown, ns; 0 keeps it until replaced or deleted.
    pub lifetime_ns: u64,
    /// Whether it moves with its frame (true) or stays where it was in the fixed frame.
    pub frame_locked: bool,
    /// Key/value pairs Foxglove shows when the entity is selected (e.g. verdict, margin).
    pub metadata: &'a [(&'a str, &'a str)],
    /// Spheres (targets).
    pub spheres: &'a [Primitive],
    /// Cubes (workspace boxes, keep-out zones).
    pub cubes: &'a [Primitive],
}

/// Which entities a [`SceneEntityDeletion`] removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeletionKind {
    /// The entity whose id matches.
    MatchingId = 0,
    /// Every entity on the topic.
    All = 1,
}

/// Removes entities from the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneEntityDeletion<'a> {
    /// Entities older than this are removed, ns.
    pub timestamp_ns: u64,
    /// One id or all.
    pub kind: DeletionKind,
    /// The id, for [`DeletionKind::MatchingId`].
    pub id: &'a str,
}

/// `foxglove.SceneUpdate`: deletions first, then new or replaced entities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneUpdate<'a> {
    /// Entities to remove.
    pub deletions: &'a [SceneEntityDeletion<'a>],
    /// Entities to add or replace.
    pub entities: &'a [SceneEntity<'a>],
}

foxglove_schema!(SceneUpdate<'_>, "foxglove.SceneUpdate", "SceneUpdate.bin");

impl Encode for SceneUpdate<'_> {
    const SCHEMA_NAME: &'static str = SceneUpdate::SCHEMA_NAME;

    fn schema() -> Schema<'static> {
        schema(SceneUpdate::SCHEMA_NAME, SceneUpdate::DESCRIPTOR)
    }

    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), RecordError> {
        for e in self.entities {
            for p in e.spheres.iter().chain(e.cubes) {
                p.validate()?;
            }
        }
        let mut m = Proto::new(buf);
        for d in self.deletions {
            m.message(1, |m| {
                m.time(1, d.timestamp_ns);
                m.int(2, d.kind as i64);
                m.string(3, d.id);
            });
        }
        for e in self.entities {
            m.message(2, |m| {
                m.time(1, e.timestamp_ns);
                m.string(2, e.frame_id);
                m.string(3, e.id);
                m.time(4, e.lifetime_ns);
                m.bool(5, e.frame_locked);
                for (key, value) in e.metadata {
                    m.message(6, |kv| {
                        kv.string(1, key);
                        kv.string(2, value);
                    });
                }
                for c in e.cubes {
                    m.message(8, |m| c.encode(m));
                }
                for s in e.spheres {
                    m.message(9, |m| s.encode(m));
                }
            });
        }
        Ok(())
    }
}
