//! A leaf's texture of the frame, from its maps: the dry and wet layers
//! blended by the wetness of each texel (SPEC.md eq. 10), the outline as
//! alpha, and the wetness itself as a mask; for the previews, with the
//! water itself shaded in from the height and normal maps (the paper's
//! route to drawing water, SPEC.md section 6).

use glam::DVec2;
use image::{GrayImage, Luma, Rgba, RgbaImage};

use crate::world::{LeafId, World};

/// How far the leaf seen through the water is displaced toward a drop's
/// centre, per metre of water height and unit of surface slope: the lens
/// of a drop magnifies what is under it. A look, not a ray trace: it is of
/// the order of a plano-convex cap's `1 - 1 / n` (0.25 for water), raised
/// so that the magnification shows at texture resolution.
const LENS: f64 = 1.0;

/// Leaf `k`'s colour as of the last frame: dry and wet layers blended by
/// the wetness `gamma` of each texel (1 under a drop), the outline as
/// alpha, read from the leaf's maps ([`World::update_maps`]).
#[must_use]
pub fn leaf_texture(world: &World, k: usize) -> RgbaImage {
    leaf_texture_and_wetness(world, k, false).0
}

/// [`leaf_texture`] and the wetness `gamma` itself, as a grey image (255
/// wet). With `through_water`, the colour under the water itself (where
/// the height map is above zero) is the dry layer's: a renderer that
/// draws the drops as refracting bodies shows the leaf through them, and
/// the darkening of eq. 10 belongs to the thin wet film they leave, not to
/// the leaf seen through a drop.
#[must_use]
pub fn leaf_texture_and_wetness(
    world: &World,
    k: usize,
    through_water: bool,
) -> (RgbaImage, GrayImage) {
    let id = LeafId::new(k);
    let template = &world.templates[world.leaves[id].template];
    let tex = &template.textures;
    let n = tex.resolution();
    let maps = world.leaves.maps(id);
    let texel = |g: f64, i: usize, j: usize| {
        let (d, w) = (
            tex.dry.get_pixel(i as u32, j as u32),
            tex.wet.get_pixel(i as u32, j as u32),
        );
        let mix = |c: usize| ((1.0 - g) * f64::from(d[c]) + g * f64::from(w[c])).round() as u8;
        Rgba([mix(0), mix(1), mix(2), d[3]])
    };
    let g = |height: f32, wetness: f32| {
        if height > 0.0 {
            1.0
        } else {
            f64::from(wetness)
        }
    };
    let grey = |g: f64| Luma([(255.0 * g).round() as u8]);
    let colour_g = |height: f32, wetness: f32| {
        if through_water && height > 0.0 {
            0.0
        } else {
            g(height, wetness)
        }
    };
    let mut wet = GrayImage::new(n as u32, n as u32);
    if tex.dry.dimensions() != (n as u32, n as u32) {
        let mut img = RgbaImage::new(n as u32, n as u32);
        for j in 0..n {
            for i in 0..n {
                let (h, w) = (maps.height(i, j), maps.wetness(i, j));
                img.put_pixel(i as u32, j as u32, texel(colour_g(h, w), i, j));
                wet.put_pixel(i as u32, j as u32, grey(g(h, w)));
            }
        }
        return (img, wet);
    }
    // Outside the maps' tiles the leaf is dry, and a dry texel mixes to
    // the dry texture's exactly (1 d + 0 w = d): only the tiles are
    // worked out.
    let mut img = tex.dry.clone();
    maps.for_each_cell(|i, j, height, wetness| {
        img.put_pixel(i as u32, j as u32, texel(colour_g(height, wetness), i, j));
        wet.put_pixel(i as u32, j as u32, grey(g(height, wetness)));
    });
    (img, wet)
}

/// Leaf `k`'s texture as seen through the water on it, from its maps: the
/// previews' maps route (SPEC.md section 6), under the glassy surface of
/// the height map that they draw over it. Away from the water it is
/// [`leaf_texture`]. Over each cell whose water height is above zero, the
/// normal map (in the blade's own axes) gives the leaf seen through the
/// drop: its dry colour displaced toward the drop's centre by `LENS` (1)
/// times height times slope (a drop magnifies what is under it), a little
/// darker under any water (0.92) and much darker where the surface is
/// steep (a drop's rim bends the dark surroundings into view, and reflects
/// more).
#[must_use]
pub fn leaf_texture_with_water(world: &World, k: usize) -> (RgbaImage, GrayImage) {
    let (base, wetness) = leaf_texture_and_wetness(world, k, true);
    let id = LeafId::new(k);
    let template = &world.templates[world.leaves[id].template];
    let maps = world.leaves.maps(id);
    let n = maps.resolution();
    if base.dimensions() != (n as u32, n as u32) {
        return (base, wetness);
    }
    let p = &template.params;
    let (cell_x, cell_y) = (p.length / n as f64, p.width / n as f64);
    let mut out = base.clone();
    maps.for_each_cell(|i, j, height, _| {
        if height <= 0.0 {
            return;
        }
        let [nx, ny, nz] = maps.normal(i, j).map(f64::from);
        let slope = DVec2::new(nx, ny) / nz.max(0.2);
        let shift = -LENS * f64::from(height) * slope;
        let (x, y) = (i as u32, j as u32);
        let (si, sj) = (
            (i as f64 + shift.x / cell_x)
                .round()
                .clamp(0.0, (n - 1) as f64) as u32,
            (j as f64 + shift.y / cell_y)
                .round()
                .clamp(0.0, (n - 1) as f64) as u32,
        );
        let seen = base.get_pixel(si, sj);
        let seen = if seen[3] >= 128 {
            seen
        } else {
            base.get_pixel(x, y)
        };
        let shade = 0.92 * (0.35 + 0.65 * nz.clamp(0.0, 1.0).powi(2));
        let c = |v: u8| (f64::from(v) * shade).round() as u8;
        let alpha = base.get_pixel(x, y)[3];
        out.put_pixel(x, y, Rgba([c(seen[0]), c(seen[1]), c(seen[2]), alpha]));
    });
    (out, wetness)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::builtin;

    #[test]
    fn a_wet_leaf_texture_is_the_blend_of_every_cell() {
        // The texture and the wetness worked out on the maps' tiles only
        // are the ones worked out cell by cell, to the bit.
        let scene = builtin("default").unwrap();
        let mut world = World::build(&scene, "default").unwrap();
        for _ in 0..20 {
            world.step_frame().unwrap();
        }
        let mut wet = 0;
        for k in 0..world.leaves.len() {
            let id = LeafId::new(k);
            let tex = &world.templates[world.leaves[id].template].textures;
            let maps = world.leaves.maps(id);
            wet += usize::from(maps.tile_count() > 0);
            let n = tex.resolution() as u32;
            let gamma = |i: usize, j: usize| {
                if maps.height(i, j) > 0.0 {
                    1.0
                } else {
                    f64::from(maps.wetness(i, j))
                }
            };
            let every = RgbaImage::from_fn(n, n, |i, j| {
                let g = gamma(i as usize, j as usize);
                let (d, w) = (tex.dry.get_pixel(i, j), tex.wet.get_pixel(i, j));
                let mix =
                    |c: usize| ((1.0 - g) * f64::from(d[c]) + g * f64::from(w[c])).round() as u8;
                Rgba([mix(0), mix(1), mix(2), d[3]])
            });
            let every_wet = GrayImage::from_fn(n, n, |i, j| {
                Luma([(255.0 * gamma(i as usize, j as usize)).round() as u8])
            });
            let (img, wetness) = leaf_texture_and_wetness(&world, k, false);
            assert!(img == every, "leaf {k}");
            assert!(wetness == every_wet, "leaf {k}'s wetness");
        }
        assert!(wet > 0, "no leaf got wet");
    }
}
