//! Skeletons: the polylines with radii that rods are built on, extracted
//! from a branch mesh or generated procedurally (SPEC.md section 2,
//! "Skeleton from a mesh").
//!
//! Extraction clusters the mesh's distinct vertices with seeded K-means;
//! the cluster centres are the skeleton points. A minimum spanning tree
//! over the centres, rooted at the lowest one, orders them: at a fork a
//! chain goes on into the branch in line with it (within 30 degrees, and
//! clearly the most in line), and every other branch starts a child rod
//! attached there; a symmetric fork ends the chain. The radius of a point is the mean
//! distance of its cluster's vertices from the local axis.
//!
//! [`skin`] binds mesh vertices to rings; [`procedural`] grows branches.

mod kmeans;
pub mod procedural;
pub mod skin;

use crate::param::ParamError;
use glam::DVec3;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::rod::{RodError, RodId, RodMaterial, RodSpec, RodSystem};

pub use kmeans::{Clusters, kmeans};

/// Errors of skeleton extraction.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SkeletonError {
    /// The mesh cannot give a skeleton.
    #[error("cannot extract a skeleton: {0}")]
    Unusable(String),
    /// A parameter is out of range.
    #[error("invalid skeleton.{}: {} (expected {})", .0.field, .0.value, .0.expected)]
    InvalidParameter(ParamError),
}

/// Fewest distinct vertices per cluster: a cluster must span a whole
/// cross-section for its centre to lie on the axis, and the coarsest
/// cross-section of a low-poly branch is a square (a box trunk).
const MIN_VERTICES_PER_CLUSTER: usize = 4;

/// A chain continues through a fork only into a branch within this angle
/// of its own direction, degrees.
const CONTINUE_ANGLE_DEG: f64 = 30.0;

/// Extracted segments longer than this many radii are subdivided: up to
/// about 3.5 radii the rod calibration matches EA, EI and GJ at once with
/// nodes near the surface; much longer prisms put the nodes far outside
/// the wood and make the joints between rods of different girth flat.
const MAX_SEGMENT_RADII: f64 = 3.0;

/// Cluster centres closer than this many mean radii are one cross-section
/// split in two (see `merge_close`).
const SPLIT_SECTION_RADII: f64 = 1.5;

/// Least radius of a skeleton point, as a share of the mesh's mean girth:
/// a twig tip made of a handful of vertices has no measurable girth.
const MIN_GIRTH_SHARE: f64 = 0.1;

/// K-means restarts of the final clustering.
const KMEANS_RESTARTS: usize = 4;

/// Clusters of the pilot pass that estimates length and girth.
const PILOT_CLUSTERS: usize = 4;

/// Fewest distinct vertices a mesh needs for a skeleton (two clusters).
pub const MIN_SKELETON_VERTICES: usize = 2 * MIN_VERTICES_PER_CLUSTER;

/// A mesh whose vertices spread along their main axis less than this
/// multiple of their spread across it is too round to be a branch: a
/// sphere or a cube gives 1, the stubbiest test trunk (a box) about 2.
const MIN_ELONGATION: f64 = 1.25;

/// How to extract a skeleton.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkeletonParams {
    /// Target distance between skeleton points, m; none derives it as
    /// three times the mesh's mean radius, where the rod calibration is
    /// exact in all of EA, EI and GJ (default: none).
    pub ring_spacing: Option<f64>,
    /// Number of clusters, overriding `ring_spacing` (default: none).
    pub clusters: Option<usize>,
    /// Lloyd iterations of K-means at most (default: 100).
    pub iterations: usize,
}

impl Default for SkeletonParams {
    fn default() -> Self {
        Self {
            ring_spacing: None,
            clusters: None,
            iterations: 100,
        }
    }
}

/// One rod of a skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct SkeletonRod {
    /// Points from root to tip, m.
    pub points: Vec<DVec3>,
    /// Radius at each point, m.
    pub radii: Vec<f64>,
    /// Parent rod and the index of the parent's point this rod starts at;
    /// none for the root rod.
    pub parent: Option<(usize, usize)>,
}

/// A tree of rods; parents come before their children.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    /// The rods.
    pub rods: Vec<SkeletonRod>,
}

impl Skeleton {
    /// Total length of all rods, m.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.rods
            .iter()
            .map(|r| {
                r.points
                    .windows(2)
                    .map(|w| (w[1] - w[0]).length())
                    .sum::<f64>()
            })
            .sum()
    }

    /// Subdivides every segment longer than `max_radii` times its mean
    /// radius by linear interpolation (points and radii), keeping a child's
    /// first segment at least as long as its parent is thick there so the
    /// joint prism is not flat. Fork indices of children follow.
    pub fn refine(&mut self, max_radii: f64) {
        let mut maps: Vec<Vec<usize>> = Vec::with_capacity(self.rods.len());
        for i in 0..self.rods.len() {
            let parent_radius = self.rods[i].parent.map(|(p, at)| {
                let new_at = maps[p][at];
                self.rods[i].parent = Some((p, new_at));
                self.rods[p].radii[new_at]
            });
            let rod = &self.rods[i];
            let mut points = vec![rod.points[0]];
            let mut radii = vec![rod.radii[0]];
            let mut map = vec![0usize];
            for j in 0..rod.points.len() - 1 {
                let (a, b) = (rod.points[j], rod.points[j + 1]);
                let (ra, rb) = (rod.radii[j], rod.radii[j + 1]);
                let mut max_len = max_radii * 0.5 * (ra + rb);
                if j == 0
                    && let Some(pr) = parent_radius
                {
                    max_len = max_len.max(1.2 * pr);
                }
                let pieces = ((a - b).length() / max_len).ceil().max(1.0) as usize;
                for p in 1..=pieces {
                    let t = p as f64 / pieces as f64;
                    points.push(a.lerp(b, t));
                    radii.push(ra + (rb - ra) * t);
                }
                map.push(points.len() - 1);
            }
            self.rods[i].points = points;
            self.rods[i].radii = radii;
            maps.push(map);
        }
    }

    /// Builds the rods into a system (the root clamped), in order, and
    /// returns their handles. `material` gives each rod's material from
    /// its index and depth (0 for the root rod).
    pub fn build(
        &self,
        system: &mut RodSystem,
        material: impl Fn(usize, usize) -> RodMaterial,
    ) -> Result<Vec<RodId>, RodError> {
        let mut ids: Vec<RodId> = Vec::with_capacity(self.rods.len());
        let mut depth = vec![0usize; self.rods.len()];
        for (i, rod) in self.rods.iter().enumerate() {
            if let Some((p, _)) = rod.parent {
                depth[i] = depth[p] + 1;
            }
            let mut spec = RodSpec {
                skeleton: rod.points.clone(),
                radii: rod.radii.clone(),
                material: material(i, depth[i]),
                root: crate::rod::RodRoot::Clamped,
                springs: None,
            };
            if let Some((p, at)) = rod.parent {
                let ring = system.rod(ids[p])?.rings[at];
                spec = spec.attached_to(ring);
            }
            let id = system.add_rod(spec).map_err(|e| match e {
                RodError::Skeleton(msg) => {
                    RodError::Skeleton(format!("rod {i} of the skeleton: {msg}"))
                }
                other => other,
            })?;
            ids.push(id);
        }
        Ok(ids)
    }
}

/// Extracts a skeleton from the distinct vertices of a branch mesh.
pub fn extract(
    points: &[DVec3],
    params: &SkeletonParams,
    seed: u64,
) -> Result<Skeleton, SkeletonError> {
    if let Some(s) = params.ring_spacing
        && !(s.is_finite() && s > 0.0)
    {
        return Err(SkeletonError::InvalidParameter(ParamError::new(
            "ring_spacing",
            s,
            "a finite length > 0 m",
        )));
    }
    if params.iterations == 0 {
        return Err(SkeletonError::InvalidParameter(ParamError::new(
            "iterations",
            0.0,
            "at least 1",
        )));
    }
    if points.len() < MIN_SKELETON_VERTICES {
        return Err(SkeletonError::Unusable(format!(
            "the mesh has {} distinct vertices, at least {MIN_SKELETON_VERTICES} are needed",
            points.len()
        )));
    }
    let max_k = points.len() / MIN_VERTICES_PER_CLUSTER;
    if let Some(k) = params.clusters
        && !(2..=max_k).contains(&k)
    {
        return Err(SkeletonError::InvalidParameter(ParamError::new(
            "clusters",
            k as f64,
            "at least 2 and at most a quarter of the mesh's distinct vertices",
        )));
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let k = match params.clusters {
        Some(k) => k,
        None => {
            // A pilot of a few long clusters estimates the mean radius (a
            // cluster shorter than the branch is thick would split the
            // cross-section).
            let pilot_k = PILOT_CLUSTERS.min(max_k);
            let pilot = kmeans(points, pilot_k, params.iterations, &mut rng);
            let radius = mean_cluster_radius(points, &pilot);
            let spacing = params
                .ring_spacing
                .unwrap_or(3.0 * radius)
                .max(2.0 * radius);
            // A second pilot at that spacing over the main extent sees the
            // side branches too and measures the total length: k centres of
            // a chain sit half a cluster in from each end, so their tree is
            // (k - 1) / k of it.
            let k1 = ((main_extent(points) / spacing).round() as usize + 1).clamp(2, max_k);
            let second = kmeans(points, k1, params.iterations, &mut rng);
            let k1 = second.centres.len().max(2) as f64;
            let length: f64 = spanning_tree(&second.centres)
                .iter()
                .map(|&(a, b)| (second.centres[a] - second.centres[b]).length())
                .sum::<f64>()
                * k1
                / (k1 - 1.0);
            ((length / spacing).round() as usize + 1).clamp(2, max_k)
        }
    };
    // Restarts from different seeds; the lowest within-cluster sum of
    // squares wins (a cross-section split in two costs more than whole
    // slabs).
    let clusters = (0..KMEANS_RESTARTS)
        .map(|_| kmeans(points, k, params.iterations, &mut rng))
        .min_by(|a, b| inertia(points, a).total_cmp(&inertia(points, b)))
        .expect("at least one restart");
    let girth = mean_cluster_radius(points, &clusters);
    let clusters = merge_close(points, clusters, SPLIT_SECTION_RADII * girth);
    let mut skeleton = order(points, &clusters)?;
    skeleton.refine(MAX_SEGMENT_RADII);
    Ok(skeleton)
}

/// Sum of squared distances of points to their cluster centres.
fn inertia(points: &[DVec3], clusters: &Clusters) -> f64 {
    points
        .iter()
        .zip(&clusters.labels)
        .map(|(p, &l)| p.distance_squared(clusters.centres[l]))
        .sum()
}

/// Merges clusters whose centres are closer than `tol`, and recomputes
/// the merged centres. K-means sometimes splits one cross-section into two
/// halves, whose centroids lie `4 r / pi` (1.27 radii) apart across the
/// axis; genuine neighbours are about three radii apart along it.
fn merge_close(points: &[DVec3], mut clusters: Clusters, tol: f64) -> Clusters {
    let n = clusters.centres.len();
    let mut target: Vec<usize> = (0..n).collect();
    for i in 0..n {
        for j in 0..i {
            if target[j] == j && clusters.centres[i].distance(clusters.centres[j]) <= tol {
                target[i] = j;
                break;
            }
        }
    }
    let mut remap = vec![0usize; n];
    let mut kept = 0;
    for i in 0..n {
        if target[i] == i {
            remap[i] = kept;
            kept += 1;
        }
    }
    let mut sum = vec![DVec3::ZERO; kept];
    let mut count = vec![0usize; kept];
    for (p, l) in points.iter().zip(clusters.labels.iter_mut()) {
        *l = remap[target[*l]];
        sum[*l] += *p;
        count[*l] += 1;
    }
    clusters.centres = sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| *s / c.max(1) as f64)
        .collect();
    clusters
}

/// Ratio of the largest to the second principal standard deviation of a
/// surface, weighting every triangle by its area (1 for a sphere or a
/// cube, large for a rod). Vertex counts would bias it: a UV sphere's
/// vertices crowd at its poles.
#[must_use]
pub fn surface_elongation(mesh: &crate::mesh::TriMesh) -> f64 {
    let tri = |t: &[u32; 3]| t.map(|i| mesh.positions[i as usize]);
    let area = |p: [DVec3; 3]| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let total: f64 = mesh.triangles.iter().map(|t| area(tri(t))).sum();
    if total <= 0.0 {
        return 0.0;
    }
    let mean = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = tri(t);
            area(p) * (p[0] + p[1] + p[2]) / 3.0
        })
        .sum::<DVec3>()
        / total;
    let mut cov = glam::DMat3::ZERO;
    for t in &mesh.triangles {
        let p = tri(t);
        let w = area(p) / total;
        // The second moment of a triangle about `mean`, from its vertices
        // and its centroid (exact for the uniform density of a triangle).
        let c = (p[0] + p[1] + p[2]) / 3.0 - mean;
        cov += glam::DMat3::from_cols(c * c.x, c * c.y, c * c.z) * (0.75 * w);
        for q in p {
            let d = q - mean;
            cov += glam::DMat3::from_cols(d * d.x, d * d.y, d * d.z) * (w / 12.0);
        }
    }
    let a1 = principal_of(cov);
    let l1 = a1.dot(cov * a1);
    let deflated = cov - glam::DMat3::from_cols(a1 * a1.x, a1 * a1.y, a1 * a1.z) * l1;
    let a2 = principal_of(deflated);
    let l2 = a2.dot(deflated * a2).max(f64::MIN_POSITIVE);
    (l1 / l2).sqrt()
}

/// Checks that a branch mesh is elongated enough to be a branch.
pub fn check_elongation(mesh: &crate::mesh::TriMesh) -> Result<(), SkeletonError> {
    let aspect = surface_elongation(mesh);
    if aspect < MIN_ELONGATION {
        return Err(SkeletonError::Unusable(format!(
            "the mesh is too round for a branch: its surface spreads {aspect:.2} times as far along its main \
             axis as across it (at least {MIN_ELONGATION} expected)"
        )));
    }
    Ok(())
}

fn principal_of(cov: glam::DMat3) -> DVec3 {
    let mut axis = DVec3::new(0.577, 0.578, 0.579);
    for _ in 0..100 {
        let next = cov * axis;
        if next.length_squared() == 0.0 {
            return axis;
        }
        axis = next.normalize();
    }
    axis
}

/// Extent of the points along their principal axis (power iteration on the
/// covariance).
fn main_extent(points: &[DVec3]) -> f64 {
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let mut cov = glam::DMat3::ZERO;
    for p in points {
        let d = *p - mean;
        cov += glam::DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let mut axis = DVec3::new(0.577, 0.578, 0.579);
    for _ in 0..50 {
        let next = cov * axis;
        if next.length() == 0.0 {
            return 0.0;
        }
        axis = next.normalize();
    }
    let (lo, hi) = points
        .iter()
        .map(|p| (*p - mean).dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    hi - lo
}

/// Mean distance of points from their cluster centre, taken across the
/// cluster's own principal direction (so elongated clusters measure their
/// girth, not their length).
fn mean_cluster_radius(points: &[DVec3], clusters: &Clusters) -> f64 {
    let k = clusters.centres.len();
    let mut members: Vec<Vec<DVec3>> = vec![Vec::new(); k];
    for (p, &l) in points.iter().zip(&clusters.labels) {
        members[l].push(*p - clusters.centres[l]);
    }
    let mut total = 0.0;
    let mut n = 0usize;
    for m in &members {
        let axis = principal_axis(m);
        for d in m {
            total += (*d - axis * d.dot(axis)).length();
            n += 1;
        }
    }
    total / n.max(1) as f64
}

fn principal_axis(offsets: &[DVec3]) -> DVec3 {
    let mut cov = glam::DMat3::ZERO;
    for d in offsets {
        cov += glam::DMat3::from_cols(*d * d.x, *d * d.y, *d * d.z);
    }
    let mut axis = DVec3::new(0.3, 0.5, 0.8).normalize();
    for _ in 0..30 {
        let next = cov * axis;
        if next.length_squared() == 0.0 {
            return DVec3::Z;
        }
        axis = next.normalize();
    }
    axis
}

/// Prim's minimum spanning tree over `centres` (complete graph); returns
/// its edges.
fn spanning_tree(centres: &[DVec3]) -> Vec<(usize, usize)> {
    let n = centres.len();
    let mut in_tree = vec![false; n];
    let mut best = vec![(f64::INFINITY, usize::MAX); n];
    let mut edges = Vec::with_capacity(n.saturating_sub(1));
    let mut current = 0;
    in_tree[0] = true;
    for _ in 1..n {
        for j in 0..n {
            if !in_tree[j] {
                let d = centres[current].distance_squared(centres[j]);
                if d < best[j].0 {
                    best[j] = (d, current);
                }
            }
        }
        let next = (0..n)
            .filter(|&j| !in_tree[j])
            .min_by(|&a, &b| best[a].0.total_cmp(&best[b].0))
            .expect("a node left");
        in_tree[next] = true;
        edges.push((best[next].1, next));
        current = next;
    }
    edges
}

/// Orders cluster centres into rods along their spanning tree.
fn order(points: &[DVec3], clusters: &Clusters) -> Result<Skeleton, SkeletonError> {
    let girth = mean_cluster_radius(points, clusters);
    let c = &clusters.centres;
    let n = c.len();
    if n < 2 {
        return Err(SkeletonError::Unusable(
            "the vertices form a single cluster; the mesh is too small for a skeleton".into(),
        ));
    }
    let mut adj = vec![Vec::new(); n];
    for (a, b) in spanning_tree(c) {
        adj[a].push(b);
        adj[b].push(a);
    }
    // Root: the centre nearest the lowest vertex (the base of the branch).
    let lowest = points
        .iter()
        .copied()
        .min_by(|a, b| a.z.total_cmp(&b.z))
        .expect("points");
    let root = (0..n)
        .min_by(|&a, &b| {
            c[a].distance_squared(lowest)
                .total_cmp(&c[b].distance_squared(lowest))
        })
        .expect("centres");
    // Parent links and subtree sizes.
    let mut parent = vec![usize::MAX; n];
    let mut order = vec![root];
    parent[root] = root;
    let mut i = 0;
    while i < order.len() {
        let u = order[i];
        for &v in &adj[u] {
            if parent[v] == usize::MAX {
                parent[v] = u;
                order.push(v);
            }
        }
        i += 1;
    }
    let mut size = vec![1usize; n];
    for &u in order.iter().rev() {
        if u != root {
            size[parent[u]] += size[u];
        }
    }
    let children = |u: usize| -> Vec<usize> {
        let mut ch: Vec<usize> = adj[u]
            .iter()
            .copied()
            .filter(|&v| parent[v] == u && v != root)
            .collect();
        // Largest subtree first: the main axis continues there.
        ch.sort_by(|&a, &b| size[b].cmp(&size[a]).then(a.cmp(&b)));
        ch
    };
    // Walk chains: (start centre, parent rod and point index).
    // Where a rod hangs: parent rod and point index.
    type Attach = Option<(usize, usize)>;
    let mut rods: Vec<(Vec<usize>, Attach)> = Vec::new();
    let mut pending: Vec<(usize, Attach, Option<usize>)> = vec![(root, None, None)];
    while let Some((start, attach, fork)) = pending.pop() {
        let mut chain: Vec<usize> = fork.into_iter().collect();
        let mut u = start;
        let rod_index = rods.len();
        loop {
            chain.push(u);
            let mut ch = children(u);
            if ch.is_empty() {
                break;
            }
            let at = chain.len() - 1;
            // The chain goes on through the child most in line with it, if
            // that one is within CONTINUE_ANGLE and clearly more in line than
            // any other; a symmetric fork ends the chain and every branch
            // starts a child rod.
            let incoming = if chain.len() >= 2 {
                (c[u] - c[chain[chain.len() - 2]]).normalize_or_zero()
            } else {
                DVec3::ZERO
            };
            let cosine = |v: usize| (c[v] - c[u]).normalize_or_zero().dot(incoming);
            ch.sort_by(|&a, &b| cosine(b).total_cmp(&cosine(a)).then(size[b].cmp(&size[a])));
            let limit = CONTINUE_ANGLE_DEG.to_radians().cos();
            let goes_on = incoming == DVec3::ZERO
                || (cosine(ch[0]) >= limit
                    && ch.get(1).is_none_or(|&o| cosine(o) < cosine(ch[0]) - 0.1));
            let sides: Vec<usize> = if goes_on {
                ch[1..].to_vec()
            } else {
                ch.clone()
            };
            for &side in sides.iter().rev() {
                pending.push((side, Some((rod_index, at)), Some(u)));
            }
            if !goes_on {
                break;
            }
            u = ch[0];
        }
        rods.push((chain, attach));
    }
    // Children must come after parents: they do, since a rod is pushed
    // before anything that hangs off it is popped.
    let radius_of = |j: usize, tangent: DVec3| -> f64 {
        let mut sum = 0.0;
        let mut count = 0usize;
        for (p, &l) in points.iter().zip(&clusters.labels) {
            if l == j {
                let d = *p - c[j];
                sum += (d - tangent * d.dot(tangent)).length();
                count += 1;
            }
        }
        sum / count.max(1) as f64
    };
    let mut out = Vec::with_capacity(rods.len());
    for (chain, attach) in rods {
        if chain.len() < 2 {
            continue;
        }
        let pts: Vec<DVec3> = chain.iter().map(|&j| c[j]).collect();
        let m = pts.len();
        let mut radii = Vec::with_capacity(m);
        for (k, &j) in chain.iter().enumerate() {
            let prev = pts[k.saturating_sub(1)];
            let next = pts[(k + 1).min(m - 1)];
            let t = (next - prev).normalize_or_zero();
            radii.push(radius_of(j, t).max(f64::MIN_POSITIVE));
        }
        if attach.is_some() {
            // The fork point's cluster belongs to the parent: use the
            // child's own girth next to it.
            radii[0] = radii[1].min(radii[0]);
        }
        // A cluster lying on the axis (a cone's apex, a cap) has no girth
        // of its own: keep a quarter of the rod's mean.
        let mean = radii.iter().sum::<f64>() / m as f64;
        for r in &mut radii {
            *r = r.max(0.25 * mean).max(MIN_GIRTH_SHARE * girth);
        }
        out.push(SkeletonRod {
            points: pts,
            radii,
            parent: attach,
        });
    }
    straighten_turns(&mut out);
    Ok(Skeleton { rods: out })
}

/// Drops interior points where a chain turns back by more than 100
/// degrees (a K-means artefact at tips and forks), keeping fork points.
fn straighten_turns(rods: &mut [SkeletonRod]) {
    let forks: Vec<(usize, usize)> = rods.iter().filter_map(|r| r.parent).collect();
    // Per rod, the new index of every original point (removed points map
    // to the point before them), so children keep hanging where they did.
    let mut maps: Vec<Vec<usize>> = Vec::with_capacity(rods.len());
    for (ri, rod) in rods.iter_mut().enumerate() {
        let original = rod.points.len();
        let mut keep = vec![true; original];
        let mut last_kept = 0usize;
        for k in 1..original.saturating_sub(1) {
            let d0 = (rod.points[k] - rod.points[last_kept]).normalize();
            let d1 = (rod.points[k + 1] - rod.points[k]).normalize();
            let is_fork = forks.contains(&(ri, k));
            let remaining = keep.iter().filter(|&&x| x).count();
            if d0.dot(d1) < (100f64).to_radians().cos() && !is_fork && remaining > 2 {
                keep[k] = false;
            } else {
                last_kept = k;
            }
        }
        let mut map = Vec::with_capacity(original);
        let mut next = 0usize;
        for &kept in &keep {
            map.push(if kept { next } else { next.saturating_sub(1) });
            if kept {
                next += 1;
            }
        }
        let mut i = 0;
        rod.points.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        let mut i = 0;
        rod.radii.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        maps.push(map);
    }
    for rod in rods.iter_mut() {
        if let Some((p, at)) = rod.parent {
            rod.parent = Some((p, maps[p][at]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tube(length: f64, radius: f64, loops: usize, sides: usize) -> Vec<DVec3> {
        let mut pts = Vec::new();
        for i in 0..loops {
            let z = length * i as f64 / (loops - 1) as f64;
            for s in 0..sides {
                let a = std::f64::consts::TAU * s as f64 / sides as f64;
                pts.push(DVec3::new(radius * a.cos(), radius * a.sin(), z));
            }
        }
        pts
    }

    #[test]
    fn spanning_tree_of_a_line_is_the_line() {
        let c: Vec<DVec3> = (0..5).map(|i| DVec3::X * i as f64).collect();
        let mut e = spanning_tree(&c);
        e.sort();
        assert_eq!(e, vec![(0, 1), (1, 2), (2, 3), (3, 4)]);
    }

    #[test]
    fn tube_gives_one_rod_with_its_radius() {
        let pts = tube(1.0, 0.05, 41, 12);
        let s = extract(&pts, &SkeletonParams::default(), 7).unwrap();
        assert_eq!(
            s.rods.len(),
            1,
            "{:?}",
            s.rods.iter().map(|r| r.points.len()).collect::<Vec<_>>()
        );
        let r = &s.rods[0];
        let mean_r = r.radii.iter().sum::<f64>() / r.radii.len() as f64;
        assert!((mean_r / 0.05 - 1.0).abs() < 0.05, "{mean_r}");
    }

    #[test]
    fn straightening_keeps_children_on_their_fork() {
        // A parent whose point 2 turns back, with a child on point 4.
        let mut rods = vec![
            SkeletonRod {
                points: vec![
                    DVec3::ZERO,
                    DVec3::Z,
                    DVec3::new(0.05, 0.0, 0.2),
                    DVec3::new(0.1, 0.0, 2.0),
                    DVec3::new(0.1, 0.0, 3.0),
                ],
                radii: vec![0.1; 5],
                parent: None,
            },
            SkeletonRod {
                points: vec![DVec3::new(0.1, 0.0, 3.0), DVec3::new(1.0, 0.0, 3.5)],
                radii: vec![0.05; 2],
                parent: Some((0, 4)),
            },
        ];
        straighten_turns(&mut rods);
        assert_eq!(rods[0].points.len(), 4, "the turning point goes");
        let (p, at) = rods[1].parent.unwrap();
        assert_eq!(
            rods[p].points[at], rods[1].points[0],
            "the child still hangs at its fork"
        );
    }

    #[test]
    fn too_few_vertices_is_refused() {
        let pts: Vec<DVec3> = (0..7).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        assert!(matches!(
            extract(&pts, &SkeletonParams::default(), 1),
            Err(SkeletonError::Unusable(_))
        ));
    }
}
