//! Writing results: deformed meshes as OBJ, summaries as JSON, the
//! animation for other tools as glTF ([`gltf`]) and USD ([`usd`]), both
//! from one [`recording::Recording`]. Every file is written under a
//! temporary name and renamed, so an interrupted run leaves only complete
//! files.

pub mod gltf;
pub mod recording;
pub mod usd;

use glam::DVec3;

pub use crate::files::{ExportError, Journal, write_atomic};

use crate::world::World;

/// Running counts of `v` and `vt` lines, for global OBJ indices.
#[derive(Default)]
struct Bases {
    v: usize,
    vt: usize,
}

fn push_group(
    out: &mut String,
    name: &str,
    positions: &[DVec3],
    uvs: &[[f64; 2]],
    triangles: &[[u32; 3]],
    bases: &mut Bases,
) {
    use std::fmt::Write as _;
    let _ = writeln!(out, "o {name}");
    for p in positions {
        let _ = writeln!(out, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    let has_uv = uvs.len() == positions.len() && !uvs.is_empty();
    if has_uv {
        for uv in uvs {
            let _ = writeln!(out, "vt {:.6} {:.6}", uv[0], uv[1]);
        }
    }
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize + bases.v + 1);
        if has_uv {
            let [ta, tb, tc] = t.map(|i| i as usize + bases.vt + 1);
            let _ = writeln!(out, "f {a}/{ta} {b}/{tb} {c}/{tc}");
        } else {
            let _ = writeln!(out, "f {a} {b} {c}");
        }
    }
    bases.v += positions.len();
    if has_uv {
        bases.vt += uvs.len();
    }
}

/// The world's deformed meshes now, as OBJ text (z up, metres): objects
/// `bark`, `foliage` (if the mesh file had some) and `leaf_N`.
#[must_use]
pub fn world_obj(world: &World) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# rainbough frame {} at t = {:.6} s (z up, metres)\n",
        world.frame,
        world.time()
    ));
    let (mut bark, mut foliage) = (Vec::new(), Vec::new());
    world.deformed_bark(&mut bark, &mut foliage);
    let mut bases = Bases::default();
    push_group(
        &mut out,
        "bark",
        &bark,
        &world.bark.uvs,
        &world.bark.triangles,
        &mut bases,
    );
    if !foliage.is_empty() {
        push_group(
            &mut out,
            "foliage",
            &foliage,
            &world.foliage.uvs,
            &world.foliage.triangles,
            &mut bases,
        );
    }
    let mut leaf_pos = Vec::new();
    for (i, leaf) in world.leaves.iter().enumerate() {
        let t = &world.templates[leaf.template];
        leaf.world_mesh(&world.rods, t, &mut leaf_pos);
        push_group(
            &mut out,
            &format!("leaf_{i}"),
            &leaf_pos,
            &t.mesh.uvs,
            &t.mesh.triangles,
            &mut bases,
        );
    }
    out
}
