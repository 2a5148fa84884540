//! The built-in scenes: `rainbough scenes` lists them, `--builtin NAME`
//! runs one.

use crate::leaf::{LeafParams, LeafShape};
use crate::skeleton::procedural::ProceduralBranch;

use super::{BranchSource, Preset, Scene, SceneError};

/// Names and one-line descriptions of the built-in scenes.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "default",
        "a young branch with two side shoots and 6 ovate leaves (the main job's scene)",
    ),
    (
        "single-leaf",
        "one leaf on one petiole on a short stiff twig, for experiments",
    ),
    (
        "closeup",
        "one leaf filling the frame from 15 cm in a heavy shower: drops, tails, merges, a hanging drop, wet darkening",
    ),
    (
        "table1-1",
        "the paper's scene 1: 3409 vertices, 4500 facets, 5 leaves (paper preset)",
    ),
    (
        "table1-2",
        "the paper's scene 2: 2046 vertices, 3046 facets, 5 leaves (paper preset)",
    ),
    (
        "table1-3",
        "the paper's scene 3: 2626 vertices, 3533 facets, 6 leaves (paper preset)",
    ),
    (
        "tree",
        "a whole tree: trunk, 10 limbs, 50 twigs and 1000 leaves at 256 texels",
    ),
];

/// The paper's Table 1 mesh counts: vertices, facets, leaves.
pub const TABLE1_COUNTS: [(&str, usize, usize, usize); 3] = [
    ("table1-1", 3409, 4500, 5),
    ("table1-2", 2046, 3046, 5),
    ("table1-3", 2626, 3533, 6),
];

/// The close-up: the single leaf (blade from x = 5.9 to 13 cm, hanging
/// to z = -4.3 cm at its tip) seen from 15 cm, a little above and to the
/// side, in a shower that peaks early, with drops of 2 to 3.6 mm placed
/// over the blade in the first second and a half so that water is on the
/// leaf, running to the tip and hanging there within the first seconds.
fn closeup(scene: &mut Scene) {
    scene.simulation.duration = 4.0;
    scene.camera.position = Some([0.062, -0.098, 0.042]);
    scene.camera.look_at = Some([0.095, 0.0, -0.022]);
    scene.camera.fov_deg = 42.0;
    // The blade sharp, the ground and the far rain soft.
    scene.camera.aperture = 0.004;
    // The sky's light from the front, and a low warm sun behind the leaf
    // that lights it from below: seen from above, the blade glows through
    // (the preview uses the first light only).
    scene.lights = vec![
        super::Light {
            position: [2.0, -3.0, 5.0],
            colour: [0.8, 0.82, 0.85],
        },
        super::Light {
            position: [0.4, 2.0, -0.6],
            colour: [1.0, 0.82, 0.55],
        },
    ];
    let rain = &mut scene.rain;
    rain.peak_rain_rate_mm_h = 80.0;
    rain.peak_time = 2.0;
    rain.spread = 2.0;
    rain.height = 0.15;
    // (time s, x, y m, diameter mm): over the blade, near the vein and on
    // both halves, the later ones nearer the tip.
    let placed: [(f64, f64, f64, f64); 10] = [
        (0.05, 0.078, 0.004, 3.2),
        (0.20, 0.092, -0.008, 2.6),
        (0.35, 0.085, 0.010, 2.2),
        (0.50, 0.104, 0.002, 3.6),
        (0.65, 0.070, -0.006, 2.4),
        (0.80, 0.112, -0.004, 3.0),
        (0.95, 0.097, 0.007, 2.0),
        (1.10, 0.118, 0.001, 3.4),
        (1.30, 0.088, -0.002, 2.8),
        (1.50, 0.108, 0.006, 3.2),
    ];
    rain.drops = placed
        .iter()
        .map(|&(time, x, y, d)| crate::rain::ScriptedDrop {
            time,
            position: [x, y, 0.03],
            velocity: None,
            diameter_mm: d,
        })
        .collect();
}

/// A built-in scene by name.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    let mut scene = Scene {
        name: name.to_string(),
        ..Scene::default()
    };
    match name {
        "default" => {}
        "single-leaf" | "closeup" => {
            scene.branch.source = BranchSource::Procedural(ProceduralBranch {
                length: 0.03,
                base_radius: 3e-3,
                tip_radius: 2.5e-3,
                points: 4,
                inclination_deg: 0.0,
                droop_deg: 0.0,
                children: 0,
                jitter: 0.0,
                ..ProceduralBranch::default()
            });
            scene.branch.petioles.bare_base = 0.0;
            scene.branch.petioles.angle_deg = 0.0;
            scene.leaves = vec![LeafParams {
                count: 1,
                ..LeafParams::default()
            }];
            if name == "closeup" {
                closeup(&mut scene);
            }
        }
        "table1-1" | "table1-2" | "table1-3" => {
            // Tessellations found by search so that the bark tubes and the
            // leaf meshes together have exactly the paper's counts (one
            // faceted leaf, the others smooth).
            let (sides, petiole_sides, main, child, petiole, faceted, smooth) = match name {
                "table1-1" => (10, 6, 34, 17, 7, (29, 10), (25, 11)),
                "table1-2" => (12, 6, 32, 16, 6, (16, 6), (16, 8)),
                _ => (9, 6, 24, 12, 6, (19, 10), (24, 8)),
            };
            let leaves = TABLE1_COUNTS
                .iter()
                .find(|c| c.0 == name)
                .map_or(5, |c| c.3);
            scene.preset = Preset::Paper;
            scene.branch.bark_sides = sides;
            scene.branch.petiole_sides = petiole_sides;
            scene.branch.petioles.points = petiole;
            scene.branch.source = BranchSource::Procedural(ProceduralBranch {
                points: main,
                child_points: child,
                children: 2,
                ..ProceduralBranch::default()
            });
            let kind = |count, faceted: bool, (rows, cols): (usize, usize), shape| LeafParams {
                count,
                shape,
                faceted,
                mesh_rows: rows,
                mesh_cols: cols,
                ..LeafParams::default()
            };
            scene.leaves = vec![
                kind(1, true, faceted, LeafShape::Elliptic),
                kind(leaves - 1, false, smooth, LeafShape::Ovate),
            ];
        }
        "tree" => {
            scene.branch.source = BranchSource::Procedural(ProceduralBranch {
                length: 2.0,
                base_radius: 0.04,
                tip_radius: 0.004,
                points: 24,
                inclination_deg: 80.0,
                droop_deg: 10.0,
                children: 10,
                child_points: 10,
                grandchildren: 5,
                child_length_ratio: 0.45,
                child_angle_deg: 55.0,
                jitter: 0.08,
            });
            scene.branch.bark_sides = 8;
            scene.branch.petiole_sides = 4;
            scene.branch.petioles.bare_base = 0.5;
            scene.branch.petioles.points = 4;
            scene.leaves = vec![LeafParams {
                count: 1000,
                length: 0.06,
                width: 0.035,
                resolution: 256,
                mesh_rows: 6,
                mesh_cols: 3,
                ..LeafParams::default()
            }];
        }
        _ => {
            return Err(SceneError::UnknownBuiltin {
                name: name.to_string(),
                known: BUILTIN.iter().map(|b| b.0).collect::<Vec<_>>().join(", "),
            });
        }
    }
    Ok(scene)
}
