//! The connected pieces of a bark mesh. Low-poly trees are often modelled
//! as shells that pierce one another (a branch pushed into the trunk),
//! which are one structure; a piece that touches nothing would become a
//! rod held by nothing and fall as debris, dragging the skin with it.
//! [`attached_pieces`] keeps the largest piece and every piece that
//! touches it, or touches a piece already kept, and reports the rest.

use glam::DVec3;
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::TriMesh as ParryMesh;
use serde::{Deserialize, Serialize};

use super::TriMesh;

/// What to do with bark pieces that touch no other piece.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PiecePolicy {
    /// Refuse the mesh, listing them.
    #[default]
    Attached,
    /// Keep the largest piece and what touches it; drop the rest with a
    /// warning.
    Largest,
}

impl PiecePolicy {
    /// Every policy.
    pub const ALL: [Self; 2] = [Self::Attached, Self::Largest];

    /// The name used in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Attached => "attached",
            Self::Largest => "largest",
        }
    }

    /// Parses a name as written by [`PiecePolicy::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// Two pieces closer than this share of the mesh's size touch: welding
/// and rounding in the file leave gaps of that order where a modeller
/// meant contact.
const TOUCH_SHARE: f64 = 1e-3;

/// Vertices closer than this share of the mesh's size are one vertex when
/// pieces are found (files repeat a vertex per UV seam).
const WELD_SHARE: f64 = 1e-9;

/// One connected piece: its triangles (indices into the mesh's).
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Triangle indices.
    pub triangles: Vec<usize>,
    /// Distinct vertices.
    pub vertices: usize,
    /// Centre of its bounding box, m.
    pub centre: DVec3,
}

/// The pieces of `mesh` connected through shared (welded) vertices,
/// largest (most triangles) first.
#[must_use]
pub fn pieces(mesh: &TriMesh) -> Vec<Piece> {
    let (lo, hi) = mesh.bounds();
    let size = (hi - lo).length().max(f64::MIN_POSITIVE);
    let (_, welded) = mesh.welded(WELD_SHARE * size);
    let n = welded.iter().map(|&w| w as usize + 1).max().unwrap_or(0);
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for t in &mesh.triangles {
        let w = t.map(|i| welded[i as usize] as usize);
        for k in 1..3 {
            let (a, b) = (root(&mut parent, w[0]), root(&mut parent, w[k]));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, t) in mesh.triangles.iter().enumerate() {
        let r = root(&mut parent, welded[t[0] as usize] as usize);
        by_root.entry(r).or_default().push(i);
    }
    let mut out: Vec<Piece> = by_root
        .into_values()
        .map(|triangles| {
            let mut ids: Vec<u32> = triangles
                .iter()
                .flat_map(|&i| mesh.triangles[i])
                .map(|v| welded[v as usize])
                .collect();
            ids.sort_unstable();
            ids.dedup();
            let (mut a, mut b) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &i in &triangles {
                for v in mesh.triangles[i] {
                    let p = mesh.positions[v as usize];
                    a = a.min(p);
                    b = b.max(p);
                }
            }
            Piece {
                triangles,
                vertices: ids.len(),
                centre: 0.5 * (a + b),
            }
        })
        .collect();
    out.sort_by_key(|p| std::cmp::Reverse(p.triangles.len()));
    out
}

/// A piece as a parry triangle mesh (with its bounding volume hierarchy),
/// or `None` if it is degenerate.
fn collider(mesh: &TriMesh, piece: &Piece) -> Option<ParryMesh> {
    let mut vertices = Vec::with_capacity(3 * piece.triangles.len());
    let mut indices = Vec::with_capacity(piece.triangles.len());
    for &i in &piece.triangles {
        let base = vertices.len() as u32;
        for v in mesh.triangles[i] {
            vertices.push(mesh.positions[v as usize]);
        }
        indices.push([base, base + 1, base + 2]);
    }
    ParryMesh::new(vertices, indices).ok()
}

/// Whether piece `a` touches `b` (given as its collider): a vertex of `a`
/// within `tolerance` of `b`'s surface, or an edge of `a` through one of
/// `b`'s triangles (shells that pierce one another share no vertex).
fn touches(mesh: &TriMesh, a: &Piece, b: &ParryMesh, tolerance: f64) -> bool {
    for &i in &a.triangles {
        let t = mesh.triangles[i].map(|v| mesh.positions[v as usize]);
        for k in 0..3 {
            let (p, q) = (t[k], t[(k + 1) % 3]);
            if b.distance_to_local_point(p, false) <= tolerance {
                return true;
            }
            let d = q - p;
            let length = d.length();
            if length > 0.0
                && b.cast_local_ray(&Ray::new(p, d / length), length, false)
                    .is_some()
            {
                return true;
            }
        }
    }
    false
}

/// The pieces to keep: the largest, and every piece that touches a kept
/// one (in either direction); and the pieces left over.
#[must_use]
pub fn attached_pieces(mesh: &TriMesh) -> (Vec<Piece>, Vec<Piece>) {
    let mut rest = pieces(mesh);
    if rest.len() <= 1 {
        return (rest, Vec::new());
    }
    let (lo, hi) = mesh.bounds();
    let tolerance = TOUCH_SHARE * (hi - lo).length();
    let colliders: Vec<Option<ParryMesh>> = rest.iter().map(|p| collider(mesh, p)).collect();
    let mut kept_ids = vec![0usize];
    let mut open: Vec<usize> = (1..rest.len()).collect();
    let mut k = 0;
    while k < kept_ids.len() {
        let kept = kept_ids[k];
        open.retain(|&other| {
            let joined = match (&colliders[kept], &colliders[other]) {
                (Some(ck), Some(co)) => {
                    touches(mesh, &rest[other], ck, tolerance)
                        || touches(mesh, &rest[kept], co, tolerance)
                }
                _ => false,
            };
            if joined {
                kept_ids.push(other);
            }
            !joined
        });
        k += 1;
    }
    kept_ids.sort_unstable();
    let mut kept = Vec::new();
    let mut left = Vec::new();
    for (i, piece) in rest.drain(..).enumerate() {
        if kept_ids.binary_search(&i).is_ok() {
            kept.push(piece);
        } else {
            left.push(piece);
        }
    }
    (kept, left)
}

/// The mesh made of `pieces` only.
#[must_use]
pub fn keep(mesh: &TriMesh, pieces: &[Piece]) -> TriMesh {
    let mut out = TriMesh {
        positions: mesh.positions.clone(),
        uvs: mesh.uvs.clone(),
        triangles: Vec::new(),
    };
    let mut ids: Vec<usize> = pieces
        .iter()
        .flat_map(|p| p.triangles.iter().copied())
        .collect();
    ids.sort_unstable();
    out.triangles = ids.iter().map(|&i| mesh.triangles[i]).collect();
    out
}

/// A line per piece, for messages.
#[must_use]
pub fn describe(pieces: &[Piece]) -> String {
    pieces
        .iter()
        .map(|p| {
            format!(
                "{} triangles, {} vertices, around ({:.3}, {:.3}, {:.3}) m",
                p.triangles.len(),
                p.vertices,
                p.centre.x,
                p.centre.y,
                p.centre.z
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box from `lo` to `hi`.
    fn cuboid(mesh: &mut TriMesh, lo: DVec3, hi: DVec3) {
        let base = mesh.positions.len() as u32;
        for k in 0..8 {
            mesh.positions.push(DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ));
        }
        for q in [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ] {
            mesh.triangles.push([base + q[0], base + q[1], base + q[2]]);
            mesh.triangles.push([base + q[0], base + q[2], base + q[3]]);
        }
    }

    #[test]
    fn a_piercing_branch_is_attached_and_a_loose_one_is_not() {
        let mut mesh = TriMesh::default();
        // A trunk, a branch pushed into it (no shared vertex, no vertex
        // near the trunk's surface: only its edges cross it), and a stick
        // 10 cm away.
        cuboid(
            &mut mesh,
            DVec3::new(-0.05, -0.05, 0.0),
            DVec3::new(0.05, 0.05, 1.0),
        );
        cuboid(
            &mut mesh,
            DVec3::new(-0.02, -0.01, 0.49),
            DVec3::new(0.4, 0.01, 0.51),
        );
        cuboid(
            &mut mesh,
            DVec3::new(0.2, 0.2, 0.0),
            DVec3::new(0.22, 0.22, 0.3),
        );
        let all = pieces(&mesh);
        assert_eq!(all.len(), 3);
        assert!(
            all.iter()
                .all(|p| p.triangles.len() == 12 && p.vertices == 8)
        );
        let (kept, left) = attached_pieces(&mesh);
        assert_eq!((kept.len(), left.len()), (2, 1));
        assert!((left[0].centre - DVec3::new(0.21, 0.21, 0.15)).length() < 1e-12);
        assert_eq!(keep(&mesh, &kept).triangles.len(), 24);
    }
}
