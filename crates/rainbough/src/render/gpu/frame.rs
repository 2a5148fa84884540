//! One frame of a world as the GPU preview draws it, from any camera
//! ([`GpuFrame`]): the bark and foliage deformed to the pose, each leaf's
//! mesh and shadow with its wet texture, the water on the leaves, the rain
//! streaks, and the light and ground. Taking it reads the world; drawing it
//! does not.

use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use image::RgbaImage;
use rayon::prelude::*;

use crate::render::pov::{leaf_texture, leaf_water_mesh};
use crate::render::preview::lighting;
use crate::world::{LeafId, World};

/// Vertices of triangles: position, texture coordinates, colour, as the
/// shader's vertex layout reads them (f32, little-endian).
#[derive(Default)]
pub(super) struct Mesh {
    pub(super) bytes: Vec<u8>,
    pub(super) count: u32,
}

impl Mesh {
    fn push(&mut self, p: DVec3, uv: [f64; 2], colour: [f64; 4]) {
        for v in p
            .to_array()
            .into_iter()
            .chain(uv)
            .chain(colour)
            .map(|x| x as f32)
        {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        self.count += 1;
    }

    fn triangle(&mut self, p: [DVec3; 3], uv: [[f64; 2]; 3], colour: [f64; 4]) {
        for k in 0..3 {
            self.push(p[k], uv[k], colour);
        }
    }

    /// The positions of triangle `t`.
    fn positions(&self, t: usize) -> [DVec3; 3] {
        let stride = super::VERTEX_BYTES as usize;
        [0, 1, 2].map(|k| {
            let at = (3 * t + k) * stride;
            let f = |i: usize| {
                let b = &self.bytes[at + 4 * i..at + 4 * i + 4];
                f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            };
            DVec3::new(f(0), f(1), f(2))
        })
    }
}

/// A leaf of the frame.
pub(super) struct LeafFrame {
    /// Its kind (the dry texture).
    pub(super) template: usize,
    pub(super) mesh: Mesh,
    /// The mesh pressed onto the ground along the light.
    pub(super) shadow: Mesh,
    /// Its wet texture, when it is wet.
    pub(super) wet: Option<RgbaImage>,
}

/// Numbers the frames taken, so a renderer knows a frame it drew before.
static SERIAL: AtomicU64 = AtomicU64::new(0);

/// A frame of a world, ready to draw from any camera.
pub struct GpuFrame {
    /// Which frame taken this is, in this process.
    pub(super) serial: u64,
    /// The world's frame number when it was taken.
    pub frame: u64,
    /// Simulated time when it was taken, s.
    pub time: f64,
    /// The scene's rest bounds (they set the near plane), m.
    pub(super) bounds: (DVec3, DVec3),
    pub(super) light: DVec3,
    pub(super) floor: f64,
    pub(super) centre: DVec3,
    pub(super) size: f64,
    pub(super) solid: Mesh,
    pub(super) bark_shadow: Mesh,
    pub(super) leaves: Vec<LeafFrame>,
    pub(super) water: Mesh,
    pub(super) streaks: Mesh,
}

impl GpuFrame {
    /// The world as it is now.
    #[must_use]
    pub fn of(world: &World) -> Self {
        let (light, floor, centre, size) = lighting(world);
        let (mut bark, mut foliage) = (Vec::new(), Vec::new());
        world.deformed_bark(&mut bark, &mut foliage);
        let mut solid = Mesh::default();
        let mut bark_shadow = Mesh::default();
        let press = |p: DVec3| p - light * ((p.z - floor) / light.z.max(1e-3));
        let no_uv = [[0.0; 2]; 3];
        for tri in &world.bark.triangles {
            let p = tri.map(|i| bark[i as usize]);
            solid.triangle(p, no_uv, [0.36, 0.25, 0.16, 1.0]);
            bark_shadow.triangle(p.map(press), no_uv, [1.0; 4]);
        }
        for tri in &world.foliage.triangles {
            let p = tri.map(|i| foliage[i as usize]);
            solid.triangle(p, no_uv, [0.2, 0.4, 0.12, 1.0]);
        }
        // Leaf by leaf on the worker threads (each leaf's wet texture is
        // most of a frame's work on a large tree), collected in leaf order.
        let leaf_list: Vec<_> = world.leaves.iter().collect();
        let leaves: Vec<LeafFrame> = leaf_list
            .par_iter()
            .enumerate()
            .map(|(k, leaf)| {
                let template = &world.templates[leaf.template];
                let mut pos = Vec::new();
                leaf.world_mesh(&world.rods, template, &mut pos);
                let (mut mesh, mut shadow) = (Mesh::default(), Mesh::default());
                for tri in &template.mesh.triangles {
                    let uv = tri.map(|i| template.mesh.uvs[i as usize]);
                    let p = tri.map(|i| pos[i as usize]);
                    mesh.triangle(p, uv, [1.0; 4]);
                    shadow.triangle(p.map(press), uv, [1.0; 4]);
                }
                let wet = world
                    .leaves
                    .water(LeafId::new(k))
                    .is_wet()
                    .then(|| leaf_texture(world, k));
                LeafFrame {
                    template: leaf.template,
                    mesh,
                    shadow,
                    wet,
                }
            })
            .collect();
        let mut water = Mesh::default();
        for k in 0..world.leaves.len() {
            if world.leaves.water(LeafId::new(k)).drops.is_empty() {
                continue;
            }
            let (pts, tris) = leaf_water_mesh(world, k);
            for tri in tris {
                water.triangle(tri.map(|i| pts[i as usize]), no_uv, [1.0; 4]);
            }
        }
        let mut streaks = Mesh::default();
        let drops = &world.rain.drops;
        for i in 0..drops.len() {
            // Tail `a` transparent, head `b` (the drop) at full strength:
            // a wedge, as the software preview draws it.
            let (a, b, _) = drops.streak(i, world.scene.rain.shutter);
            streaks.push(a, [0.0; 2], [1.0, 1.0, 1.0, 0.0]);
            streaks.push(b, [0.0; 2], [1.0; 4]);
        }
        Self {
            serial: SERIAL.fetch_add(1, Ordering::Relaxed),
            frame: world.frame,
            time: world.time(),
            bounds: world.rest_bounds(),
            light,
            floor,
            centre,
            size,
            solid,
            bark_shadow,
            leaves,
            water,
            streaks,
        }
    }

    /// The centre of leaf `k`'s mesh and the radius about it that holds
    /// the mesh, m; none for a leaf the frame does not have.
    #[must_use]
    pub fn leaf_bounds(&self, k: usize) -> Option<(DVec3, f64)> {
        let mesh = &self.leaves.get(k)?.mesh;
        let points: Vec<DVec3> = (0..mesh.count as usize / 3)
            .flat_map(|t| mesh.positions(t))
            .collect();
        if points.is_empty() {
            return None;
        }
        let centre = points.iter().sum::<DVec3>() / points.len() as f64;
        let radius = points
            .iter()
            .map(|p| p.distance(centre))
            .fold(0.0, f64::max);
        Some((centre, radius))
    }

    /// The leaf the ray from `origin` along `dir` meets first, and how far
    /// along the ray (in units of `dir`); none if it meets no leaf. The
    /// leaves are tested as drawn (the whole mesh, not its texture's
    /// outline).
    #[must_use]
    pub fn leaf_at(&self, origin: DVec3, dir: DVec3) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (k, leaf) in self.leaves.iter().enumerate() {
            for t in 0..leaf.mesh.count as usize / 3 {
                if let Some(d) = ray_triangle(origin, dir, leaf.mesh.positions(t))
                    && best.is_none_or(|(_, b)| d < b)
                {
                    best = Some((k, d));
                }
            }
        }
        best
    }
}

/// Where the ray meets the triangle (Moller-Trumbore), in units of `dir`.
fn ray_triangle(origin: DVec3, dir: DVec3, [a, b, c]: [DVec3; 3]) -> Option<f64> {
    // Below this determinant the ray runs along the triangle's plane.
    const PARALLEL: f64 = 1e-15;
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < PARALLEL {
        return None;
    }
    let s = origin - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = dir.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_a_triangle_in_front_of_it_only() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let down = DVec3::NEG_Z;
        let t = ray_triangle(DVec3::new(0.2, 0.2, 2.0), down, tri).unwrap();
        assert!((t - 2.0).abs() < 1e-12);
        assert!(ray_triangle(DVec3::new(0.8, 0.8, 2.0), down, tri).is_none());
        assert!(ray_triangle(DVec3::new(0.2, 0.2, -2.0), down, tri).is_none());
    }
}
