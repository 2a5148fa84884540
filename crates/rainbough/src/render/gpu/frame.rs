//! One frame of a world as the GPU preview draws it, from any camera
//! ([`GpuFrame`]): the [`FrameScene`] of the frame as vertex buffers (the
//! bark and foliage, each leaf's mesh and shadow with its wet texture, the
//! water on the leaves, the rain streaks) and the light and ground. Taking
//! it reads the world; drawing it does not.

use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use image::RgbaImage;

use crate::render::frame::{BARK_COLOUR, FOLIAGE_COLOUR, FrameScene, WaterLook};
use crate::world::World;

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
        Self::from_scene(FrameScene::of(
            world,
            WaterLook::preview(world.scene.render.water),
        ))
    }

    /// A frame from its [`FrameScene`] (its wet textures move in).
    #[must_use]
    pub fn from_scene(scene: FrameScene<'_>) -> Self {
        let lighting = scene.lighting;
        let mut solid = Mesh::default();
        let mut bark_shadow = Mesh::default();
        let no_uv = [[0.0; 2]; 3];
        let opaque = |c: [f64; 3]| [c[0], c[1], c[2], 1.0];
        for p in scene.bark_triangles() {
            solid.triangle(p, no_uv, opaque(BARK_COLOUR));
            bark_shadow.triangle(p.map(|p| lighting.press(p)), no_uv, [1.0; 4]);
        }
        for p in scene.foliage_triangles() {
            solid.triangle(p, no_uv, opaque(FOLIAGE_COLOUR));
        }
        let mut water = Mesh::default();
        let mut leaves = Vec::with_capacity(scene.leaves.len());
        for k in 0..scene.leaves.len() {
            let (mut mesh, mut shadow) = (Mesh::default(), Mesh::default());
            for (p, uv) in scene.leaf_triangles(k) {
                mesh.triangle(p, uv, [1.0; 4]);
                shadow.triangle(p.map(|p| lighting.press(p)), uv, [1.0; 4]);
            }
            for p in scene.water_triangles(k) {
                water.triangle(p, no_uv, [1.0; 4]);
            }
            leaves.push((mesh, shadow));
        }
        let mut streaks = Mesh::default();
        for streak in &scene.streaks {
            // Tail transparent, head (the drop) at full strength: a wedge,
            // as the software preview draws it.
            streaks.push(streak.tail, [0.0; 2], [1.0, 1.0, 1.0, 0.0]);
            streaks.push(streak.head, [0.0; 2], [1.0; 4]);
        }
        let world = scene.world;
        let leaves = leaves
            .into_iter()
            .zip(scene.leaves)
            .map(|((mesh, shadow), paint)| LeafFrame {
                template: paint.template,
                mesh,
                shadow,
                wet: paint.wet.map(|w| w.colour),
            })
            .collect();
        Self {
            serial: SERIAL.fetch_add(1, Ordering::Relaxed),
            frame: scene.frame,
            time: scene.time,
            bounds: world.rest_bounds(),
            light: lighting.light,
            floor: lighting.floor,
            centre: lighting.centre,
            size: lighting.size,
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
