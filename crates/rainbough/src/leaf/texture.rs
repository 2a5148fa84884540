//! The four texture layers of a kind of leaf: dry colour, wet colour,
//! alpha (the outline) and normal map, N x N texels over the leaf's texture
//! space (texel column i along the vein, row j across it).

use std::path::{Path, PathBuf};

use image::{Rgba, RgbaImage};

use super::LeafParams;

/// Errors of leaf textures.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The file could not be read or decoded as PNG.
    #[error("leaf texture {path}: {message}")]
    Unreadable {
        /// File.
        path: String,
        /// Cause.
        message: String,
    },
    /// The file has the wrong size.
    #[error(
        "leaf texture {path} is {width} x {height} texels; the leaf's resolution asks for {expected} x {expected}"
    )]
    WrongSize {
        /// File.
        path: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The resolution.
        expected: usize,
    },
}

/// The layers of a kind of leaf.
#[derive(Clone, Debug)]
pub struct LeafTextures {
    n: usize,
    /// Dry colour, RGBA.
    pub dry: RgbaImage,
    /// Wet colour, RGBA.
    pub wet: RgbaImage,
    /// Alpha: 255 inside the outline, 0 outside.
    pub alpha: Vec<u8>,
    /// Tangent-space normal map, RGB = (n + 1) / 2.
    pub normal: RgbaImage,
    /// The relief the generated normal map was made from, as grey (255
    /// the highest; the veins are grooves), for renderers that bump by
    /// height (POV-Ray); flat grey with a normal map from a file.
    relief: image::GrayImage,
}

/// Alpha above this is inside the outline.
const ALPHA_INSIDE: u8 = 127;

fn load_png(path: &Path, n: usize) -> Result<RgbaImage, TextureError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| TextureError::Unreadable {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err(TextureError::Unreadable {
            path: shown,
            message: "not a PNG file (leaf textures must be PNG)".into(),
        });
    }
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| TextureError::Unreadable {
            path: shown.clone(),
            message: e.to_string(),
        })?
        .to_rgba8();
    if img.width() as usize != n || img.height() as usize != n {
        return Err(TextureError::WrongSize {
            path: shown,
            width: img.width(),
            height: img.height(),
            expected: n,
        });
    }
    Ok(img)
}

fn resolve(base: &Path, p: &PathBuf) -> PathBuf {
    if p.is_absolute() {
        p.clone()
    } else {
        base.join(p)
    }
}

/// Distance-like measure of how close a point is to a vein, in texture
/// units: the main vein along t = 0 and secondary veins leaving it toward
/// the apex every `spacing`.
fn vein_distance(s: f64, t: f64) -> f64 {
    let main = t.abs() * 0.5;
    let spacing = 0.13;
    // Secondary veins: s - s0 = 0.6 |t| for s0 on a lattice.
    let along = s - 0.6 * t.abs();
    let phase = (along / spacing).fract().abs();
    let secondary = phase.min(1.0 - phase) * spacing * 0.8;
    main.min(secondary + 0.004 * (1.0 - t.abs()))
}

impl LeafTextures {
    /// Builds the layers: from the PNGs the parameters name (relative to
    /// `base_dir`), procedurally otherwise.
    pub fn build(params: &LeafParams, base_dir: &Path) -> Result<Self, TextureError> {
        let n = params.resolution;
        let outline = params
            .outline_png
            .as_ref()
            .map(|p| load_png(&resolve(base_dir, p), n))
            .transpose()?;
        let colour = params
            .colour_png
            .as_ref()
            .map(|p| load_png(&resolve(base_dir, p), n))
            .transpose()?;
        let wet = params
            .wet_png
            .as_ref()
            .map(|p| load_png(&resolve(base_dir, p), n))
            .transpose()?;
        let normal = params
            .normal_png
            .as_ref()
            .map(|p| load_png(&resolve(base_dir, p), n))
            .transpose()?;

        let mut alpha = vec![0u8; n * n];
        let mut height = vec![0.0f64; n * n];
        let mut dry_img = RgbaImage::new(n as u32, n as u32);
        for j in 0..n {
            for i in 0..n {
                let s = (i as f64 + 0.5) / n as f64;
                let t = ((j as f64 + 0.5) / n as f64 - 0.5) * 2.0;
                let inside = match &outline {
                    Some(img) => img.get_pixel(i as u32, j as u32)[3] > ALPHA_INSIDE,
                    None => params.shape.contains(s, t),
                };
                let a = if inside { 255 } else { 0 };
                alpha[j * n + i] = a;
                let d = vein_distance(s, t);
                let vein = (1.0 - d / 0.012).clamp(0.0, 1.0);
                height[j * n + i] = -vein;
                let px = match &colour {
                    Some(img) => {
                        let p = img.get_pixel(i as u32, j as u32);
                        Rgba([p[0], p[1], p[2], a])
                    }
                    None => {
                        // Darker toward the edge, lighter veins; a little
                        // deterministic mottling.
                        let edge = 1.0 - 0.25 * t.abs();
                        let mottle = 0.04 * ((37.0 * s).sin() * (23.0 * t).cos());
                        let g = (0.42 * edge + mottle + 0.25 * vein).clamp(0.0, 1.0);
                        let r = (0.16 * edge + 0.2 * vein).clamp(0.0, 1.0);
                        let b = (0.08 * edge + 0.1 * vein).clamp(0.0, 1.0);
                        Rgba([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8, a])
                    }
                };
                dry_img.put_pixel(i as u32, j as u32, px);
            }
        }
        let wet_img = match wet {
            Some(img) => {
                let mut img = img;
                for (k, p) in img.pixels_mut().enumerate() {
                    p[3] = alpha[k];
                }
                img
            }
            None => {
                // Wet leaves are darker and a little more saturated.
                let mut img = dry_img.clone();
                for p in img.pixels_mut() {
                    p[0] = (f64::from(p[0]) * 0.45) as u8;
                    p[1] = (f64::from(p[1]) * 0.62) as u8;
                    p[2] = (f64::from(p[2]) * 0.5) as u8;
                }
                img
            }
        };
        let relief = match normal {
            Some(_) => image::GrayImage::from_pixel(n as u32, n as u32, image::Luma([128])),
            None => image::GrayImage::from_fn(n as u32, n as u32, |i, j| {
                // height is -1 on a vein's centre line to 0 away from it.
                image::Luma([(255.0 * (1.0 + height[j as usize * n + i as usize])).round() as u8])
            }),
        };
        let normal_img = match normal {
            Some(img) => img,
            None => {
                let mut img = RgbaImage::new(n as u32, n as u32);
                let depth = 0.6;
                let h = |i: usize, j: usize| height[j.min(n - 1) * n + i.min(n - 1)];
                for j in 0..n {
                    for i in 0..n {
                        let dx = depth * (h(i + 1, j) - h(i.saturating_sub(1), j));
                        let dy = depth * (h(i, j + 1) - h(i, j.saturating_sub(1)));
                        let v = glam::DVec3::new(-dx, -dy, 1.0).normalize();
                        let c = |x: f64| ((x * 0.5 + 0.5) * 255.0).round() as u8;
                        img.put_pixel(i as u32, j as u32, Rgba([c(v.x), c(v.y), c(v.z), 255]));
                    }
                }
                img
            }
        };
        Ok(Self {
            n,
            dry: dry_img,
            wet: wet_img,
            alpha,
            normal: normal_img,
            relief,
        })
    }

    /// The relief of the leaf's surface (see the field).
    #[must_use]
    pub fn relief(&self) -> &image::GrayImage {
        &self.relief
    }

    /// Texels a side.
    #[must_use]
    pub fn resolution(&self) -> usize {
        self.n
    }

    /// Whether texel (i, j) is inside the outline.
    #[must_use]
    pub fn inside(&self, i: usize, j: usize) -> bool {
        self.alpha[j * self.n + i] > ALPHA_INSIDE
    }

    /// Whether texture coordinates (u, v) in [0, 1]^2 are inside.
    #[must_use]
    pub fn inside_uv(&self, u: f64, v: f64) -> bool {
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return false;
        }
        let i = ((u * self.n as f64) as usize).min(self.n - 1);
        let j = ((v * self.n as f64) as usize).min(self.n - 1);
        self.inside(i, j)
    }

    /// Bytes held by the four layers.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.n * self.n * (3 * 4 + 1)
    }
}
