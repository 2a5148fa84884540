//! Golden images of the preview renderer. Each test renders a scene and
//! compares it with a committed reference in `tests/data/golden/`: the mean
//! absolute difference must stay under 1 level of 255 and at most 0.2 % of
//! the pixels may differ by more than 24 levels in a channel (room for the
//! last bits of floating point, none for a changed picture). On failure the
//! difference image is written and its path printed. `RAINBOUGH_BLESS=1`
//! writes new references instead.
//!
//! The references were blessed when the previews began to draw the water
//! from the leaf maps (`render.water = "auto"`: the leaf magnified and
//! darkened under the water, the height map's surface drawn glassy), and
//! again when the rods' end rings came to follow the curve's tangent (the
//! leaves hang 2.25 degrees lower on the scenes' 6-point petioles); the
//! closeup is held under both routes, maps and caps.

use std::path::PathBuf;

use image::{Rgb, RgbImage};
use rainbough::render::preview::render_frame;
use rainbough::scene::builtin::builtin;
use rainbough::world::World;

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden")
        .join(format!("{name}.png"))
}

fn compare(name: &str, img: &RgbImage) {
    let path = golden(name);
    if std::env::var_os("RAINBOUGH_BLESS").is_some() {
        img.save(&path).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (RAINBOUGH_BLESS=1 writes it)", path.display()))
        .to_rgb8();
    assert_eq!(reference.dimensions(), img.dimensions(), "{name}: size");
    let mut diff = RgbImage::new(img.width(), img.height());
    let (mut sum, mut big) = (0u64, 0usize);
    for (x, y, p) in img.enumerate_pixels() {
        let q = reference.get_pixel(x, y);
        let d: [u8; 3] = std::array::from_fn(|c| p[c].abs_diff(q[c]));
        sum += d.iter().map(|v| u64::from(*v)).sum::<u64>();
        if d.iter().any(|v| *v > 24) {
            big += 1;
        }
        diff.put_pixel(x, y, Rgb(d.map(|v| v.saturating_mul(8))));
    }
    let n = (img.width() * img.height()) as f64;
    let mean = sum as f64 / (3.0 * n);
    let share = big as f64 / n;
    eprintln!(
        "{name}: mean difference {mean:.3} levels, {:.3} % of pixels off by more than 24",
        share * 100.0
    );
    if mean >= 1.0 || share > 0.002 {
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-diff.png"));
        diff.save(&out).unwrap();
        let got = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-got.png"));
        img.save(&got).unwrap();
        panic!(
            "{name} differs from {} (mean {mean:.3}, {:.3} % off): see {} and {}",
            path.display(),
            share * 100.0,
            out.display(),
            got.display()
        );
    }
}

#[test]
fn the_single_leaf_at_rest_matches_its_golden_image() {
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    let world = World::build(&scene, "single-leaf").unwrap();
    compare("single-leaf-rest", &render_frame(&world, 200, 150));
}

#[test]
fn the_default_scene_in_the_rain_matches_its_golden_image() {
    // Half a second of the default rain: streaks, water on the leaves,
    // wet traces, shadows.
    let scene = builtin("default").unwrap();
    let mut world = World::build(&scene, "default").unwrap();
    for _ in 0..15 {
        world.step_frame().unwrap();
    }
    assert!(world.leaves.waters().iter().any(|w| !w.drops.is_empty()));
    compare("default-rain-0.5s", &render_frame(&world, 200, 150));
}

/// The closeup after two seconds of rain, its water drawn by `route`.
fn closeup_in_the_rain(route: rainbough::scene::WaterRoute) -> RgbImage {
    let mut scene = builtin("closeup").unwrap();
    scene.render.water = route;
    let mut world = World::build(&scene, "closeup").unwrap();
    for _ in 0..60 {
        world.step_frame().unwrap();
    }
    assert!(world.leaves.waters().iter().any(|w| !w.drops.is_empty()));
    render_frame(&world, 320, 240)
}

#[test]
fn the_closeup_with_its_water_from_the_maps_matches_its_golden_image() {
    compare(
        "closeup-maps-2s",
        &closeup_in_the_rain(rainbough::scene::WaterRoute::Auto),
    );
}

#[test]
fn the_closeup_with_caps_matches_its_golden_image() {
    compare(
        "closeup-caps-2s",
        &closeup_in_the_rain(rainbough::scene::WaterRoute::Caps),
    );
}

#[test]
fn the_two_routes_draw_the_same_leaf_and_different_water() {
    // The routes differ only in the water: the share of pixels that differ
    // is the water's share of the picture, some but far from all (measured
    // 1.26 %: the drops on the leaf, a few pixels across each).
    let maps = closeup_in_the_rain(rainbough::scene::WaterRoute::Maps);
    let caps = closeup_in_the_rain(rainbough::scene::WaterRoute::Caps);
    let differ = maps
        .pixels()
        .zip(caps.pixels())
        .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 8))
        .count();
    let share = differ as f64 / f64::from(maps.width() * maps.height());
    eprintln!(
        "maps and caps differ in {:.2} % of the pixels",
        share * 100.0
    );
    assert!((0.005..0.05).contains(&share), "share {share}");
}
