//! A leaf's texture of the frame, from its maps: the dry and wet layers
//! blended by the wetness of each texel (SPEC.md eq. 10), the outline as
//! alpha, and the wetness itself as a mask.

use image::{GrayImage, Luma, Rgba, RgbaImage};

use crate::world::{LeafId, World};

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
