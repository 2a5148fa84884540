//! The preview renderer: a small software rasteriser that draws a frame in
//! milliseconds, with no outside program. Bark, leaves with their wet
//! textures of the frame (the outline from the texture's alpha), the water
//! on the leaves with a glassy, specular look (by default from the leaf
//! maps: the leaf magnified and darkened under the height map's surface;
//! or caps of the drops and their tails, `render.water = "caps"`), hanging
//! drops, rain streaks, and a ground with the scene's shadow. It draws the
//! frame's [`FrameScene`]; the camera and first light are the scene's, as
//! for POV-Ray.
//!
//! It is deterministic: the same world gives the same pixels.

use glam::DVec3;
use image::{Rgb, RgbImage, RgbaImage};

use super::frame::{BARK_COLOUR, Camera, FOLIAGE_COLOUR, FrameScene, WaterLook};
use crate::world::World;

/// How a triangle's pixels are coloured.
enum Paint<'a> {
    /// A flat colour, lit.
    Solid([f64; 3]),
    /// A texture (alpha below one half is cut away), lit.
    Texture(&'a RgbaImage, [[f64; 2]; 3]),
    /// Water: blended over what is behind, not hiding it.
    Water,
    /// The shadow mask, cut by a texture's alpha if it has one.
    Shadow(Option<(&'a RgbaImage, [[f64; 2]; 3])>),
}

struct Target {
    w: usize,
    h: usize,
    colour: Vec<[f64; 3]>,
    depth: Vec<f64>,
    shadow: Vec<bool>,
}

impl Target {
    /// Rasterises a world triangle; `normal` its unit normal.
    fn triangle(&mut self, cam: &Camera, tri: [DVec3; 3], paint: &Paint, light: DVec3) {
        let (Some(a), Some(b), Some(c)) = (
            cam.project(tri[0]),
            cam.project(tri[1]),
            cam.project(tri[2]),
        ) else {
            return;
        };
        let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        if area.abs() < 1e-12 {
            return;
        }
        let normal = (tri[1] - tri[0])
            .cross(tri[2] - tri[0])
            .normalize_or(DVec3::Z);
        let view = (cam.eye - tri[0]).normalize_or(DVec3::Z);
        // Two-sided: light the side that faces the camera.
        let n = if normal.dot(view) < 0.0 {
            -normal
        } else {
            normal
        };
        let lit = 0.35 + 0.65 * n.dot(light).max(0.0);
        let half = (light + view).normalize_or(n);
        let spec = n.dot(half).max(0.0).powi(60);
        let fresnel = 0.08 + 0.92 * (1.0 - n.dot(view).abs()).powi(5);
        let x0 = a.0.min(b.0).min(c.0).floor().max(0.0) as usize;
        let x1 = (a.0.max(b.0).max(c.0).ceil() as isize).min(self.w as isize - 1);
        let y0 = a.1.min(b.1).min(c.1).floor().max(0.0) as usize;
        let y1 = (a.1.max(b.1).max(c.1).ceil() as isize).min(self.h as isize - 1);
        if x1 < 0 || y1 < 0 {
            return;
        }
        let inv = [1.0 / a.2, 1.0 / b.2, 1.0 / c.2];
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((b.0 - px) * (c.1 - py) - (b.1 - py) * (c.0 - px)) / area;
                let w1 = ((c.0 - px) * (a.1 - py) - (c.1 - py) * (a.0 - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let iz = w0 * inv[0] + w1 * inv[1] + w2 * inv[2];
                let z = 1.0 / iz;
                let k = y * self.w + x;
                // A shadow lies on the ground itself: no depth test.
                if let Paint::Shadow(cut) = paint {
                    let inside = cut.is_none_or(|(img, uv)| {
                        let u = w0 * uv[0][0] + w1 * uv[1][0] + w2 * uv[2][0];
                        let v = w0 * uv[0][1] + w1 * uv[1][1] + w2 * uv[2][1];
                        let n = f64::from(img.width());
                        let tx = ((u * n) as u32).min(img.width() - 1);
                        let ty = ((v * n) as u32).min(img.height() - 1);
                        img.get_pixel(tx, ty)[3] >= 128
                    });
                    self.shadow[k] |= inside;
                    continue;
                }
                if z >= self.depth[k] {
                    continue;
                }
                match paint {
                    Paint::Shadow(_) => {}
                    Paint::Solid(col) => {
                        self.colour[k] = [col[0] * lit, col[1] * lit, col[2] * lit];
                        self.depth[k] = z;
                    }
                    Paint::Texture(img, uv) => {
                        // Perspective-correct texture coordinates.
                        let p = [w0 * inv[0] / iz, w1 * inv[1] / iz, w2 * inv[2] / iz];
                        let u = p[0] * uv[0][0] + p[1] * uv[1][0] + p[2] * uv[2][0];
                        let v = p[0] * uv[0][1] + p[1] * uv[1][1] + p[2] * uv[2][1];
                        let n = img.width() as f64;
                        let tx = ((u * n) as u32).min(img.width() - 1);
                        let ty = ((v * n) as u32).min(img.height() - 1);
                        let t = img.get_pixel(tx, ty);
                        if t[3] < 128 {
                            continue;
                        }
                        let c = |i: usize| f64::from(t[i]) / 255.0 * lit + 0.25 * spec;
                        self.colour[k] = [c(0), c(1), c(2)];
                        self.depth[k] = z;
                    }
                    Paint::Water => {
                        let under = self.colour[k];
                        let sky = [0.78, 0.84, 0.92];
                        let a = 0.35 + 0.5 * fresnel;
                        for i in 0..3 {
                            self.colour[k][i] =
                                (1.0 - a) * under[i] * 0.9 + a * sky[i] + 0.9 * spec;
                        }
                    }
                }
            }
        }
    }

    /// A falling drop's streak from its tail `a` to the drop `b`: a wedge
    /// one pixel wide, its strength (the share blended over what is
    /// behind) rising from 0 at the tail to [`STREAK_STRENGTH`] at the
    /// drop. A raindrop is under a pixel across at the preview's
    /// distances, so the wedge's taper shows as this fading; POV-Ray draws
    /// it as a cone. The GPU preview draws the same line.
    fn streak(&mut self, cam: &Camera, a: DVec3, b: DVec3) {
        let (Some(p), Some(q)) = (cam.project(a), cam.project(b)) else {
            return;
        };
        let steps = (q.0 - p.0).abs().max((q.1 - p.1).abs()).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (p.0 + (q.0 - p.0) * t, p.1 + (q.1 - p.1) * t);
            let z = 1.0 / ((1.0 - t) / p.2 + t / q.2);
            if x < 0.0 || y < 0.0 || x >= self.w as f64 || y >= self.h as f64 {
                continue;
            }
            let k = y as usize * self.w + x as usize;
            if z < self.depth[k] {
                let alpha = STREAK_STRENGTH * t;
                for i in 0..3 {
                    self.colour[k][i] = (1.0 - alpha) * self.colour[k][i] + alpha * 0.92;
                }
            }
        }
    }
}

/// The share of a streak's colour blended over what is behind it, at the
/// drop (its tail fades to nothing).
const STREAK_STRENGTH: f64 = 0.4;

/// Renders the world as it is now into a `width` x `height` image.
#[must_use]
pub fn render_frame(world: &World, width: u32, height: u32) -> RgbImage {
    draw_frame(
        &FrameScene::of(world, WaterLook::preview(world.scene.render.water)),
        width,
        height,
    )
}

/// Draws a frame into a `width` x `height` image from the scene's camera.
#[must_use]
pub fn draw_frame(scene: &FrameScene<'_>, width: u32, height: u32) -> RgbImage {
    let world = scene.world;
    let cam = Camera::looking(&scene.camera, world.rest_bounds(), width, height);
    let (w, h) = (width as usize, height as usize);
    let lighting = scene.lighting;
    let (light, floor, centre, size) = (
        lighting.light,
        lighting.floor,
        lighting.centre,
        lighting.size,
    );
    let mut t = Target {
        w,
        h,
        colour: vec![[0.0; 3]; w * h],
        depth: vec![f64::INFINITY; w * h],
        shadow: vec![false; w * h],
    };
    // Sky and ground.
    for j in 0..h {
        for i in 0..w {
            let d = cam.ray(i, j);
            let k = j * w + i;
            let s = 0.5 + 0.5 * d.z;
            t.colour[k] = [0.55 - 0.3 * s, 0.6 - 0.28 * s, 0.66 - 0.24 * s];
            if d.z < -1e-6 {
                let dist = (floor - cam.eye.z) / d.z;
                let p = cam.eye + d * dist;
                let fade = (-(p - centre).truncate().length() / (8.0 * size)).exp();
                let g = 0.42 * fade + 0.3 * (1.0 - fade);
                t.colour[k] = [g, g * 0.92, g * 0.78];
                t.depth[k] = dist * d.dot(cam.forward);
            }
        }
    }
    // The ground shadow: every solid triangle pressed onto the ground along
    // the light.
    for tri in scene.bark_triangles() {
        t.triangle(
            &cam,
            tri.map(|p| lighting.press(p)),
            &Paint::Shadow(None),
            light,
        );
    }
    for k in 0..scene.leaves.len() {
        let dry = scene.dry_texture(k);
        for (tri, uv) in scene.leaf_triangles(k) {
            let pts = tri.map(|p| lighting.press(p));
            t.triangle(&cam, pts, &Paint::Shadow(Some((dry, uv))), light);
        }
    }
    for k in 0..w * h {
        if t.shadow[k] && t.depth[k].is_finite() {
            for c in &mut t.colour[k] {
                *c *= 0.55;
            }
        }
    }
    for tri in scene.bark_triangles() {
        t.triangle(&cam, tri, &Paint::Solid(BARK_COLOUR), light);
    }
    for tri in scene.foliage_triangles() {
        t.triangle(&cam, tri, &Paint::Solid(FOLIAGE_COLOUR), light);
    }
    for k in 0..scene.leaves.len() {
        let img = scene.texture(k);
        for (tri, uv) in scene.leaf_triangles(k) {
            t.triangle(&cam, tri, &Paint::Texture(img, uv), light);
        }
    }
    // Water on the leaves, then the falling rain.
    for k in 0..scene.leaves.len() {
        for tri in scene.water_triangles(k) {
            t.triangle(&cam, tri, &Paint::Water, light);
        }
    }
    for streak in &scene.streaks {
        t.streak(&cam, streak.tail, streak.head);
    }
    let mut img = RgbImage::new(width, height);
    for (k, c) in t.colour.iter().enumerate() {
        let px = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        img.put_pixel((k % w) as u32, (k / w) as u32, Rgb(px));
    }
    img
}

/// Renders the world now and writes it as PNG to `path` (under a
/// temporary name, then renamed).
pub fn write_frame(
    world: &World,
    path: &std::path::Path,
    width: u32,
    height: u32,
) -> Result<(), crate::files::ExportError> {
    write_image(&render_frame(world, width, height), path)
}

/// Writes a frame as PNG to `path` (under a temporary name, then renamed).
pub fn write_image(
    img: &RgbImage,
    path: &std::path::Path,
) -> Result<(), crate::files::ExportError> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| crate::files::ExportError {
        path: path.display().to_string(),
        reason: std::io::Error::other(e),
    })?;
    crate::files::write_atomic(path, &bytes)
}

/// The software preview as a [`super::FrameRenderer`].
#[derive(Clone, Copy, Debug, Default)]
pub struct SoftwarePreview;

impl super::FrameRenderer for SoftwarePreview {
    fn draw(&mut self, world: &World, width: u32, height: u32) -> Result<RgbImage, String> {
        Ok(render_frame(world, width, height))
    }
}
