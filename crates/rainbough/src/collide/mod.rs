//! Collision of falling drops with the branch and its leaves (SPEC.md
//! section 5).
//!
//! Testing N drops against M leaves of P triangles each is O(N M P). Here
//! a two-level bounding volume hierarchy (parry's [`Bvh`]) brings it to
//! about O(N log(M P)):
//!
//! - one tree per kind of leaf over its triangles in the leaf's own frame,
//!   built once (a leaf is a rigid plate, so its triangles never move in
//!   that frame);
//! - one tree over the leaves (their boxes swept from the last pose to
//!   this one) and chunks of bark triangles (likewise swept), refitted
//!   every step.
//!
//! The bark is skinned to the rods' rings (each vertex a blend of the rigid
//! motions of two rings), and only where a drop may hit it: a chunk's box
//! is bounded from the motions of the rings its vertices follow (a blend of
//! rigid motions of a point lies between the points they carry it to), and
//! the vertices of a chunk are placed when a drop's sweep meets that box.
//!
//! Each drop is tested as the segment it swept in the step, so a fast drop
//! cannot pass through a thin leaf between two steps. The test is made in
//! the moving leaf's frame: the segment runs from the drop's old position
//! in the leaf's old frame to its new position in the leaf's new frame,
//! which is exact for the relative motion when it is linear in that frame.
//! A bark triangle is tested at its new position against the segment
//! shifted by the triangle's own displacement in the step. Leaf hits
//! outside the outline (the texture's alpha) are discarded, and the nearest
//! remaining hit along the segment wins.

pub mod impact;

use glam::{DAffine3, DMat3, DVec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhLeafUpdateStatus, BvhWorkspace};
use parry3d_f64::query::Ray;
use rayon::prelude::*;

use crate::leaf::LeafTemplate;
use crate::rod::{Frame, RingId};
use crate::skeleton::skin::Skin;

/// Fewest boxes (or the leaf frames they come from) a thread takes at a
/// time when they are found in parallel; under twice as many are found on
/// the calling thread (handing work to the pool costs more than finding a
/// few hundred boxes).
pub(crate) const PAR_MIN: usize = 512;

/// Boxes are padded by this share of the scene's size against rounding.
const PAD: f64 = 1e-9;

/// What a drop hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// A leaf.
    Leaf {
        /// Index of the leaf.
        leaf: usize,
        /// The hit point in the leaf's frame, m.
        local: DVec3,
        /// Texture coordinates of the hit, in [0, 1]^2.
        uv: [f64; 2],
    },
    /// A bark triangle (or a foliage triangle of a mesh file, carried
    /// with the bark).
    Bark {
        /// Index of the triangle in [`Collider`]'s bark triangles.
        triangle: usize,
        /// Barycentric weights of the hit point on its corners.
        weights: [f64; 3],
    },
}

/// A drop's first hit in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the drop.
    pub drop: usize,
    /// Share of the step's segment at the hit, in [0, 1].
    pub t: f64,
    /// The hit point now, world coordinates, m.
    pub point: DVec3,
    /// What was hit.
    pub target: Target,
}

/// Where a segment crosses a triangle: the segment parameter and the
/// barycentric weights of the corners, both sides of the triangle counted.
/// Inclusive at the edges, so a segment through a shared edge hits one of
/// its triangles.
#[must_use]
pub fn segment_triangle(p0: DVec3, p1: DVec3, tri: [DVec3; 3]) -> Option<(f64, [f64; 3])> {
    // Moller and Trumbore (1997).
    let dir = p1 - p0;
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let h = dir.cross(e2);
    let det = e1.dot(h);
    let scale = e1.length_squared().max(e2.length_squared()) * dir.length();
    if det.abs() <= 1e-14 * scale || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = p0 - tri[0];
    let u = inv * s.dot(h);
    const EDGE: f64 = 1e-12;
    if !(-EDGE..=1.0 + EDGE).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = inv * dir.dot(q);
    if v < -EDGE || u + v > 1.0 + EDGE {
        return None;
    }
    let t = inv * e2.dot(q);
    if !(0.0..=1.0).contains(&t) {
        return None;
    }
    Some((t, [1.0 - u - v, u, v]))
}

/// The collision structure of a world.
pub struct Collider {
    /// Per leaf kind: its triangles' tree in the leaf frame.
    template_trees: Vec<Bvh>,
    /// Per leaf kind: the bounds of its mesh in the leaf frame.
    template_bounds: Vec<Corners>,
    /// The kind of each leaf.
    leaf_template: Vec<usize>,
    /// Leaf frames at the start and the end of the step.
    leaf_previous: Vec<Frame>,
    leaf_now: Vec<Frame>,
    /// Bark (and file foliage) triangles, as vertex indices.
    bark_triangles: Vec<[u32; 3]>,
    /// The bark's vertices at rest and the rings each follows.
    bark_skin: Skin,
    /// Per chunk of [`BARK_CHUNK`] bark triangles: the vertices of its
    /// triangles, each once, `chunk_vertices[chunk_start[c]..chunk_start[c
    /// + 1]]`, and its triangles' corners as indices into that list.
    chunk_start: Vec<usize>,
    chunk_vertices: Vec<u32>,
    chunk_corners: Vec<[u8; 3]>,
    /// Per chunk: for each ring its vertices follow, the box (centre,
    /// half size) of those vertices at rest, `ring_boxes[ring_box_start[c]
    /// ..ring_box_start[c + 1]]`.
    ring_box_start: Vec<usize>,
    ring_boxes: Vec<(RingId, DVec3, DVec3)>,
    /// The rings' rigid motions from rest at the start and the end of the
    /// step.
    maps_previous: Vec<DAffine3>,
    maps_now: Vec<DAffine3>,
    /// Per chunk: its box (low and high corners) under `maps_previous`
    /// and under `maps_now`, so that each step moves each box once.
    chunk_previous: Vec<Corners>,
    chunk_now: Vec<Corners>,
    top: Bvh,
    workspace: BvhWorkspace,
    /// The top tree's entries' new boxes (by entry: its box, its index
    /// and no margin), kept from step to step.
    updates: Vec<(Aabb, u32, f64)>,
    /// What parry's parallel update did to each entry (scratch kept from
    /// step to step): an update in place, since the entries never change.
    statuses: Vec<BvhLeafUpdateStatus>,
    pad: f64,
}

/// What of a [`Collider`] changes as the world moves.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct ColliderState {
    leaf_previous: Vec<Frame>,
    leaf_now: Vec<Frame>,
    maps_previous: Vec<DAffine3>,
    maps_now: Vec<DAffine3>,
}

/// Bark triangles per entry of the top tree: consecutive triangles of a
/// tube are neighbours, and testing a few more triangles per candidate is
/// cheaper than keeping thousands of entries up to date every step. At
/// most 48 vertices, so a chunk's corners fit in a byte.
const BARK_CHUNK: usize = 16;
const _: () = assert!(
    3 * BARK_CHUNK <= 256,
    "a chunk's corners must fit in a byte"
);

/// A box by its low and high corners.
type Corners = (DVec3, DVec3);

/// The box (centre, half size) holding the box `(c, h)` moved by `map`.
fn moved_box(map: &DAffine3, c: DVec3, h: DVec3) -> (DVec3, DVec3) {
    let m = map.matrix3;
    let abs = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
    (map.transform_point3(c), abs * h)
}

fn aabb_of(points: impl IntoIterator<Item = DVec3>, pad: f64) -> Aabb {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    Aabb::new(lo - DVec3::splat(pad), hi + DVec3::splat(pad))
}

impl Collider {
    /// Builds the trees: leaf kinds (`templates`), the leaves (`leaf_template`
    /// the kind of each, `leaf_frames` their frames now), and the bark
    /// triangles over the vertices of `bark_skin` with the rings' motions
    /// from rest now (`ring_motions`). `size` is the scene's size, m.
    #[must_use]
    pub fn new(
        templates: &[LeafTemplate],
        leaf_template: Vec<usize>,
        leaf_frames: Vec<Frame>,
        bark_triangles: Vec<[u32; 3]>,
        bark_skin: Skin,
        ring_motions: Vec<DAffine3>,
        size: f64,
    ) -> Self {
        let pad = PAD * size.max(1e-3);
        let mut template_trees = Vec::new();
        let mut template_bounds = Vec::new();
        for t in templates {
            let m = &t.mesh;
            let boxes: Vec<Aabb> = m
                .triangles
                .iter()
                .map(|tri| aabb_of(tri.map(|i| m.positions[i as usize]), pad))
                .collect();
            template_trees.push(Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes));
            template_bounds.push(m.bounds());
        }
        let mut chunk_start = vec![0];
        let mut chunk_vertices = Vec::new();
        let mut chunk_corners = Vec::with_capacity(bark_triangles.len());
        let mut ring_box_start = vec![0];
        let mut ring_boxes = Vec::new();
        let (rest, influence) = (bark_skin.rest(), bark_skin.influences());
        for chunk in bark_triangles.chunks(BARK_CHUNK) {
            let first = chunk_vertices.len();
            for tri in chunk {
                chunk_corners.push(tri.map(|v| {
                    let local = match chunk_vertices[first..].iter().position(|&u| u == v) {
                        Some(k) => k,
                        None => {
                            chunk_vertices.push(v);
                            chunk_vertices.len() - 1 - first
                        }
                    };
                    local as u8
                }));
            }
            chunk_start.push(chunk_vertices.len());
            // The rest box of the vertices that follow each ring.
            let mut boxes: Vec<(RingId, DVec3, DVec3)> = Vec::new();
            for &v in &chunk_vertices[first..] {
                let p = rest[v as usize];
                for &(ring, w) in &influence[v as usize] {
                    if w <= 0.0 {
                        continue;
                    }
                    match boxes.iter_mut().find(|b| b.0 == ring) {
                        Some(b) => {
                            b.1 = b.1.min(p);
                            b.2 = b.2.max(p);
                        }
                        None => boxes.push((ring, p, p)),
                    }
                }
            }
            ring_boxes.extend(
                boxes
                    .into_iter()
                    .map(|(ring, lo, hi)| (ring, 0.5 * (lo + hi), 0.5 * (hi - lo))),
            );
            ring_box_start.push(ring_boxes.len());
        }
        let mut collider = Self {
            template_trees,
            template_bounds,
            leaf_template,
            leaf_previous: leaf_frames.clone(),
            leaf_now: leaf_frames,
            bark_triangles,
            bark_skin,
            chunk_start,
            chunk_vertices,
            chunk_corners,
            ring_box_start,
            ring_boxes,
            maps_previous: ring_motions.clone(),
            maps_now: ring_motions,
            chunk_previous: Vec::new(),
            chunk_now: Vec::new(),
            top: Bvh::new(),
            workspace: BvhWorkspace::default(),
            updates: Vec::new(),
            statuses: Vec::new(),
            pad,
        };
        collider.chunk_previous = collider.chunk_boxes(&collider.maps_previous);
        collider.chunk_now = collider.chunk_previous.clone();
        let mut updates = Vec::new();
        collider.top_updates(&mut updates);
        let boxes: Vec<Aabb> = updates.iter().map(|u| u.0).collect();
        collider.top = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        collider.updates = updates;
        collider
    }

    /// Number of leaves.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.leaf_now.len()
    }

    /// Number of bark triangles.
    #[must_use]
    pub fn bark_triangle_count(&self) -> usize {
        self.bark_triangles.len()
    }

    /// The corners of bark triangle `k`, vertex indices.
    #[must_use]
    pub fn bark_triangle(&self, k: usize) -> [u32; 3] {
        self.bark_triangles[k]
    }

    /// The swept boxes of every top-level object, leaves then chunks of
    /// bark triangles, as updates of the top tree's entries (the box, the
    /// entry's index, no margin), into `out`.
    fn top_updates(&self, out: &mut Vec<(Aabb, u32, f64)>) {
        let leaves = self.leaf_template.len();
        let leaf = |(i, &t): (usize, &usize)| (self.leaf_box(i, t), i as u32, 0.0);
        // Bark chunks: their boxes at both ends of the step.
        let chunk = |(k, (a, b)): (usize, (&Corners, &Corners))| {
            let bounds = Aabb::new(
                a.0.min(b.0) - DVec3::splat(self.pad),
                a.1.max(b.1) + DVec3::splat(self.pad),
            );
            (bounds, (leaves + k) as u32, 0.0)
        };
        let chunks = self.chunk_previous.iter().zip(&self.chunk_now);
        out.clear();
        if leaves + self.chunk_now.len() < 2 * PAR_MIN {
            out.extend(self.leaf_template.iter().enumerate().map(leaf));
            out.extend(chunks.enumerate().map(chunk));
            return;
        }
        let leaf_part = self
            .leaf_template
            .par_iter()
            .enumerate()
            .with_min_len(PAR_MIN)
            .map(leaf);
        let chunk_part = self
            .chunk_previous
            .par_iter()
            .zip(&self.chunk_now)
            .enumerate()
            .with_min_len(PAR_MIN)
            .map(chunk);
        leaf_part.chain(chunk_part).collect_into_vec(out);
    }

    /// The box of each chunk of bark triangles (in chunks of consecutive
    /// ones, neighbours on the tube) under the ring motions `maps`: each
    /// vertex lies between the points its rings' rigid motions carry it
    /// to, so within the union of the chunk's rest boxes per ring, each
    /// moved by its ring.
    fn chunk_boxes(&self, maps: &[DAffine3]) -> Vec<Corners> {
        let chunk = |c: usize| {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &(ring, centre, half) in
                &self.ring_boxes[self.ring_box_start[c]..self.ring_box_start[c + 1]]
            {
                let (c, h) = moved_box(&maps[ring.0 as usize], centre, half);
                lo = lo.min(c - h);
                hi = hi.max(c + h);
            }
            (lo, hi)
        };
        let chunks = self.chunk_start.len() - 1;
        if chunks < 2 * PAR_MIN {
            (0..chunks).map(chunk).collect()
        } else {
            (0..chunks)
                .into_par_iter()
                .with_min_len(PAR_MIN)
                .map(chunk)
                .collect()
        }
    }

    fn leaf_box(&self, i: usize, template: usize) -> Aabb {
        let (lo, hi) = self.template_bounds[template];
        let (centre, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        let (a, b) = (self.leaf_previous[i], self.leaf_now[i]);
        // Between the two poses the blade may swing outside both boxes by
        // up to the largest displacement of a point of its box: at most
        // the origin's plus |R_b - R_a| = 2 sin(theta / 2) times the
        // farthest corner's distance, with theta the turn between them.
        // The relative rotation's vector part has length sin(theta / 2),
        // which, unlike sqrt(1 - cos^2), keeps small turns.
        let turn = 2.0
            * (b.rotation * a.rotation.conjugate())
                .xyz()
                .length()
                .min(1.0);
        let swing = a.origin.distance(b.origin) + turn * (centre.length() + half.length());
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for f in [a, b] {
            let (c, h) = moved_box(
                &DAffine3::from_rotation_translation(f.rotation, f.origin),
                centre,
                half,
            );
            lo = lo.min(c - h);
            hi = hi.max(c + h);
        }
        let pad = DVec3::splat(self.pad + 0.5 * swing);
        Aabb::new(lo - pad, hi + pad)
    }

    /// The poses at the start and the end of the last step, for a
    /// checkpoint.
    pub(crate) fn dynamic_state(&self) -> ColliderState {
        ColliderState {
            leaf_previous: self.leaf_previous.clone(),
            leaf_now: self.leaf_now.clone(),
            maps_previous: self.maps_previous.clone(),
            maps_now: self.maps_now.clone(),
        }
    }

    /// Puts back the poses of a checkpoint and refits the top tree to
    /// them (its shape, made at build, is the same).
    pub(crate) fn restore_dynamic_state(&mut self, state: ColliderState) -> Result<(), String> {
        if state.leaf_now.len() != self.leaf_now.len()
            || state.maps_now.len() != self.maps_now.len()
            || state.leaf_previous.len() != state.leaf_now.len()
            || state.maps_previous.len() != state.maps_now.len()
        {
            return Err("the saved collision geometry has another size".into());
        }
        self.leaf_previous = state.leaf_previous;
        self.leaf_now = state.leaf_now;
        self.maps_previous = state.maps_previous;
        self.maps_now = state.maps_now;
        self.chunk_previous = self.chunk_boxes(&self.maps_previous);
        self.chunk_now = self.chunk_boxes(&self.maps_now);
        self.refit();
        Ok(())
    }

    /// Moves the geometry to its new pose (leaf frames, and the rings'
    /// rigid motions from rest that the bark follows) and refits the top
    /// tree; the old pose becomes the start of the next sweep.
    pub fn update(&mut self, leaf_frames: &[Frame], ring_motions: &[DAffine3]) {
        self.update_with(|frames, motions| {
            frames.extend_from_slice(leaf_frames);
            motions.extend_from_slice(ring_motions);
        });
    }

    /// [`Self::update`] with the new pose written by `fill` straight into
    /// the collider's buffers (emptied first, kept from step to step):
    /// the leaf frames into the first, the ring motions into the second.
    pub fn update_with(&mut self, fill: impl FnOnce(&mut Vec<Frame>, &mut Vec<DAffine3>)) {
        std::mem::swap(&mut self.leaf_previous, &mut self.leaf_now);
        std::mem::swap(&mut self.maps_previous, &mut self.maps_now);
        self.leaf_now.clear();
        self.maps_now.clear();
        fill(&mut self.leaf_now, &mut self.maps_now);
        std::mem::swap(&mut self.chunk_previous, &mut self.chunk_now);
        self.chunk_now = self.chunk_boxes(&self.maps_now);
        self.refit();
    }

    /// Gives every entry of the top tree its new box and refits the
    /// tree. Many entries update and refit on the threads: parry's
    /// parallel update writes each entry's own box and its parallel refit
    /// gives the sequential one's tree, so the tree is the same on any
    /// number of threads.
    fn refit(&mut self) {
        let mut updates = std::mem::take(&mut self.updates);
        self.top_updates(&mut updates);
        if updates.len() < 2 * PAR_MIN {
            for &(b, k, margin) in &updates {
                self.top.insert_or_update_partially(b, k, margin);
            }
            self.top.refit(&mut self.workspace);
        } else {
            self.top
                .insert_or_update_batch_partially_parallel(&updates, &mut self.statuses);
            // An insertion would come after every update rather than in
            // its turn, and the tree would no longer be the sequential
            // path's.
            debug_assert!(!self.statuses.contains(&BvhLeafUpdateStatus::Inserted));
            self.top.refit_parallel(&mut self.workspace);
        }
        self.updates = updates;
    }

    /// The first hit of the segment `p0 -> p1` (a drop's sweep in the
    /// step), if any.
    #[must_use]
    pub fn cast(
        &self,
        templates: &[LeafTemplate],
        p0: DVec3,
        p1: DVec3,
    ) -> Option<(f64, DVec3, Target)> {
        let query = aabb_of([p0, p1], self.pad);
        let leaves = self.leaf_now.len();
        let mut best: Option<(f64, DVec3, Target)> = None;
        for k in self.top.intersect_aabb(&query) {
            let k = k as usize;
            if k < leaves {
                if let Some(h) = self.cast_leaf(templates, k, p0, p1)
                    && best.is_none_or(|b| h.0 < b.0)
                {
                    best = Some(h);
                }
            } else if let Some(h) = self.cast_chunk(k - leaves, p0, p1)
                && best.is_none_or(|b| h.0 < b.0)
            {
                best = Some(h);
            }
        }
        best
    }

    fn cast_leaf(
        &self,
        templates: &[LeafTemplate],
        leaf: usize,
        p0: DVec3,
        p1: DVec3,
    ) -> Option<(f64, DVec3, Target)> {
        let t = self.leaf_template[leaf];
        let template = &templates[t];
        let q0 = self.leaf_previous[leaf].inverse_transform_point(p0);
        let q1 = self.leaf_now[leaf].inverse_transform_point(p1);
        let mesh = &template.mesh;
        let ray = Ray::new(q0, q1 - q0);
        let (_, (s, (local, uv))) = self.template_trees[t].find_best(
            1.0,
            |node, best| node.cast_ray(&ray, best),
            |tri, best| {
                let tri = mesh.triangles[tri as usize];
                let corners = tri.map(|i| mesh.positions[i as usize]);
                let (s, w) = segment_triangle(q0, q1, corners)?;
                if s > best {
                    return None;
                }
                let uv = [0, 1].map(|c| {
                    (0..3)
                        .map(|j| w[j] * mesh.uvs[tri[j] as usize][c])
                        .sum::<f64>()
                        .clamp(0.0, 1.0)
                });
                // The outline: a hit where the alpha cuts the blade away
                // is no hit.
                if !template.textures.inside_uv(uv[0], uv[1]) {
                    return None;
                }
                let local = (0..3).map(|j| w[j] * corners[j]).sum::<DVec3>();
                Some((s, (local, uv)))
            },
        )?;
        let point = self.leaf_now[leaf].transform_point(local);
        Some((s, point, Target::Leaf { leaf, local, uv }))
    }

    /// The first hit of the segment on a chunk of bark triangles, whose
    /// vertices are placed now at both ends of the step. Each triangle is
    /// tested at its new position against the segment shifted by the
    /// triangle's own displacement in the step.
    fn cast_chunk(&self, chunk: usize, p0: DVec3, p1: DVec3) -> Option<(f64, DVec3, Target)> {
        let vertices = &self.chunk_vertices[self.chunk_start[chunk]..self.chunk_start[chunk + 1]];
        let mut now = [DVec3::ZERO; 3 * BARK_CHUNK];
        let mut before = [DVec3::ZERO; 3 * BARK_CHUNK];
        for (k, &v) in vertices.iter().enumerate() {
            now[k] = self.bark_skin.vertex(v as usize, &self.maps_now);
            before[k] = self.bark_skin.vertex(v as usize, &self.maps_previous);
        }
        let first = chunk * BARK_CHUNK;
        let last = (first + BARK_CHUNK).min(self.bark_triangles.len());
        let mut best: Option<(f64, DVec3, Target)> = None;
        for triangle in first..last {
            let corners = self.chunk_corners[triangle];
            let tri_now = corners.map(|c| now[c as usize]);
            let tri_before = corners.map(|c| before[c as usize]);
            let shift = (tri_now[0] + tri_now[1] + tri_now[2]
                - tri_before[0]
                - tri_before[1]
                - tri_before[2])
                / 3.0;
            let Some((s, weights)) = segment_triangle(p0 + shift, p1, tri_now) else {
                continue;
            };
            if best.is_some_and(|b| b.0 <= s) {
                continue;
            }
            let point = (0..3).map(|j| weights[j] * tri_now[j]).sum::<DVec3>();
            best = Some((s, point, Target::Bark { triangle, weights }));
        }
        best
    }

    /// The first hit of every drop's sweep (`previous[i] -> position[i]`),
    /// in drop order; the queries run in parallel and the result does not
    /// depend on the number of threads.
    #[must_use]
    pub fn cast_all(
        &self,
        templates: &[LeafTemplate],
        previous: &[DVec3],
        position: &[DVec3],
    ) -> Vec<Hit> {
        let hits: Vec<Option<Hit>> = previous
            .par_iter()
            .zip(position.par_iter())
            .enumerate()
            .with_min_len(256)
            .map(|(i, (&p0, &p1))| {
                self.cast(templates, p0, p1).map(|(t, point, target)| Hit {
                    drop: i,
                    t,
                    point,
                    target,
                })
            })
            .collect();
        hits.into_iter().flatten().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_through_a_shared_edge_hits_one_of_its_triangles() {
        let a = DVec3::new(0.0, 0.0, 0.0);
        let b = DVec3::new(1.0, 0.0, 0.0);
        let c = DVec3::new(1.0, 1.0, 0.0);
        let d = DVec3::new(0.0, 1.0, 0.0);
        // Down through the diagonal a-c.
        let p0 = DVec3::new(0.5, 0.5, 1.0);
        let p1 = DVec3::new(0.5, 0.5, -1.0);
        let hits = [
            segment_triangle(p0, p1, [a, b, c]),
            segment_triangle(p0, p1, [a, c, d]),
        ];
        assert!(hits.iter().any(Option::is_some));
        let (t, w) = hits.iter().flatten().next().unwrap();
        assert!((t - 0.5).abs() < 1e-15);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // A segment that stops short does not hit.
        assert!(segment_triangle(p0, DVec3::new(0.5, 0.5, 0.1), [a, b, c]).is_none());
    }
}
