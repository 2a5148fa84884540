//! Triangle meshes: loading Wavefront OBJ files with the conventions of the
//! tools that made them, and the meshes rainbough makes itself.
//!
//! Loading triangulates quads and n-gons, converts the file's up axis and
//! unit to rainbough's world (z up, metres), and splits bark from foliage by
//! the names of objects, groups and materials. Skeleton extraction lives in
//! [`crate::skeleton`]; deforming meshes with the rods in
//! [`crate::skeleton::skin`].

mod obj;
pub mod pieces;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use obj::{LoadedMesh, MeshPart, load_obj};

/// Errors of mesh loading.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read mesh {path}: {reason}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        reason: std::io::Error,
    },
    /// The OBJ parser refused the file.
    #[error("cannot parse mesh {path}: {message}")]
    Parse {
        /// File.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("mesh {path}, line {line}: vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// File.
        path: String,
        /// 1-based line of the vertex.
        line: usize,
        /// 1-based vertex number as the file counts them.
        vertex: usize,
    },
    /// A face names a vertex that does not exist.
    #[error(
        "mesh {path}, line {line}: face refers to vertex {index} but the file has {count} vertices"
    )]
    IndexOutOfRange {
        /// File.
        path: String,
        /// 1-based line of the face.
        line: usize,
        /// Index as written.
        index: i64,
        /// Vertices in the file.
        count: usize,
    },
    /// The bark is in pieces that do not touch.
    #[error(
        "mesh {path}: {count} bark piece(s) touch neither the largest piece nor a piece attached to it, \
         and would fall as debris: {pieces}; remove them from the file, or set \
         branch.source.mesh.import.pieces = \"largest\" to drop them"
    )]
    Pieces {
        /// File.
        path: String,
        /// How many.
        count: usize,
        /// Their sizes and places.
        pieces: String,
    },
    /// Nothing to build a branch from.
    #[error("mesh {path} has no {what}faces{hint}")]
    NoFaces {
        /// File.
        path: String,
        /// "bark" or "" (any).
        what: &'static str,
        /// Extra advice.
        hint: String,
    },
}

/// Which axis of a mesh file points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    /// +Y up (Blender's OBJ export default, most game assets).
    #[default]
    Y,
    /// +Z up (rainbough's world, CAD tools).
    Z,
}

/// Length unit of a mesh file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// Metres.
    #[default]
    M,
    /// Centimetres.
    Cm,
    /// Millimetres.
    Mm,
}

impl Unit {
    /// Its name in scene files and on the command line: `m`, `cm`, `mm`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::M => "m",
            Self::Cm => "cm",
            Self::Mm => "mm",
        }
    }

    /// Metres per file unit.
    #[must_use]
    pub fn metres(self) -> f64 {
        match self {
            Self::M => 1.0,
            Self::Cm => 0.01,
            Self::Mm => 0.001,
        }
    }
}

/// How to read a mesh file into rainbough's world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshImport {
    /// The file's up axis (default: y).
    pub up: UpAxis,
    /// The file's length unit (default: m).
    pub unit: Unit,
    /// Extra scale applied after the unit, dimensionless (default: 1).
    pub scale: f64,
    /// Objects, groups or materials whose faces are foliage rather than
    /// bark, matched case-insensitively as substrings (default: "leaf",
    /// "leaves", "foliage", "canopy", "treetop").
    pub foliage_names: Vec<String>,
    /// What to do with bark pieces that touch no other piece (default:
    /// refuse the mesh, listing them; `largest`: keep the largest piece and
    /// what touches it, drop the rest with a warning).
    pub pieces: pieces::PiecePolicy,
}

impl Default for MeshImport {
    fn default() -> Self {
        Self {
            up: UpAxis::Y,
            unit: Unit::M,
            scale: 1.0,
            foliage_names: ["leaf", "leaves", "foliage", "canopy", "treetop"]
                .map(String::from)
                .to_vec(),
            pieces: pieces::PiecePolicy::Attached,
        }
    }
}

impl MeshImport {
    /// Maps a point of the file to the world (z up, metres).
    #[must_use]
    pub fn to_world(&self, p: DVec3) -> DVec3 {
        let s = self.unit.metres() * self.scale;
        let q = match self.up {
            UpAxis::Y => DVec3::new(p.x, -p.z, p.y),
            UpAxis::Z => p,
        };
        q * s
    }

    /// Whether a part name marks foliage.
    #[must_use]
    pub fn is_foliage(&self, name: &str) -> bool {
        let lower = name.to_lowercase();
        self.foliage_names
            .iter()
            .any(|f| lower.contains(&f.to_lowercase()))
    }
}

/// An indexed triangle mesh in world coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, m.
    pub positions: Vec<DVec3>,
    /// Texture coordinates per vertex (empty if the mesh has none).
    pub uvs: Vec<[f64; 2]>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Appends another mesh.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        let uv = !self.uvs.is_empty() || self.positions.is_empty();
        self.positions.extend_from_slice(&other.positions);
        if uv && other.uvs.len() == other.positions.len() {
            self.uvs.extend_from_slice(&other.uvs);
        } else {
            self.uvs.clear();
        }
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// Axis-aligned bounds (min, max); zero for an empty mesh.
    #[must_use]
    pub fn bounds(&self) -> (DVec3, DVec3) {
        if self.positions.is_empty() {
            return (DVec3::ZERO, DVec3::ZERO);
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo, hi)
    }

    /// The distinct positions of the mesh: vertices closer than
    /// `tolerance` are merged (files often repeat a vertex per UV seam or
    /// per face). Returns the welded positions and, per original vertex,
    /// its welded index.
    #[must_use]
    pub fn welded(&self, tolerance: f64) -> (Vec<DVec3>, Vec<u32>) {
        use std::collections::BTreeMap;
        let cell = tolerance.max(f64::MIN_POSITIVE);
        let key = |p: DVec3| {
            let q = (p / cell).round();
            (q.x as i64, q.y as i64, q.z as i64)
        };
        let mut map: BTreeMap<(i64, i64, i64), u32> = BTreeMap::new();
        let mut out = Vec::new();
        let mut index = Vec::with_capacity(self.positions.len());
        for p in &self.positions {
            let id = *map.entry(key(*p)).or_insert_with(|| {
                out.push(*p);
                (out.len() - 1) as u32
            });
            index.push(id);
        }
        (out, index)
    }
}
