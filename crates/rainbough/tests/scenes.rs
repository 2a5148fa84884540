//! Scenes: built-in scenes and real meshes build, validate and settle to
//! rest; skeletons follow the geometry they come from; skins follow the
//! rods; runs are deterministic.
//!
//! Physics: a damped elastic structure under gravity has a static
//! equilibrium and comes to rest there. "At rest" here: every node slower
//! than 1e-7 m/s (a thousandth of `rainbough::run::REST_SPEED`, which
//! summaries report), and no node moving more than 1e-6 m in the
//! following second.
//! Geometry: the axis of a straight tube is its centre line; a Y has one
//! stem and two arms.

use std::path::{Path, PathBuf};

use glam::DVec3;
use rainbough::mesh::{MeshImport, load_obj};
use rainbough::rod::Integrator;
use rainbough::scene::builtin::{BUILTIN, TABLE1_COUNTS, builtin};
use rainbough::scene::{BranchSource, MeshBranch, Scene, StartState};
use rainbough::skeleton::{SkeletonParams, extract};
use rainbough::world::World;

/// A built-in scene without its rain, started unloaded: these tests watch
/// the branch sag and settle (the sag-free start has nothing to settle;
/// tests/rest_state.rs holds it still).
fn dry(name: &str) -> Scene {
    let mut scene = builtin(name).unwrap();
    scene.rain.enabled = false;
    scene.simulation.start = StartState::Rest;
    scene
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(name)
}

const MESHES: [&str; 5] = [
    "quaternius-dead-tree-forked.obj",
    "quaternius-leafy-tree-material-split.obj",
    "quaternius-willow-y-fork-branch.obj",
    "kaykit-dead-twig-small.obj",
    "maya-pine-canopy-trunk-groups.obj",
];

/// Speed below which the tests call a node at rest, m/s.
const SETTLED: f64 = 1e-7;

/// Steps the world until every node is slower than SETTLED, at most
/// `max_time` seconds; returns when it got there, then checks no drift in
/// the next second.
fn settle(world: &mut World, max_time: f64) -> f64 {
    let mut at = None;
    while world.time() < max_time {
        world.step_frame().expect("stable");
        if world.max_speed() < SETTLED {
            at = Some(world.time());
            break;
        }
    }
    let at = at.unwrap_or_else(|| {
        panic!(
            "{}: still moving at {:.2e} m/s after {max_time} s",
            world.scene.name,
            world.max_speed()
        )
    });
    let before = world.rods.positions().to_vec();
    let frames = (1.0 / world.frame_dt()).round() as usize;
    for _ in 0..frames {
        world.step_frame().expect("stable");
    }
    let drift = world
        .rods
        .positions()
        .iter()
        .zip(&before)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(
        drift < 1e-6,
        "{}: drifted {drift:e} m in 1 s at rest",
        world.scene.name
    );
    at
}

#[test]
fn builtin_scenes_have_their_counts() {
    for (name, _) in BUILTIN {
        let scene = builtin(name).unwrap();
        let world = World::build(&scene, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let c = world.counts();
        match *name {
            "default" => assert!((5..=8).contains(&c.leaves), "{c:?}"),
            "single-leaf" | "closeup" => assert_eq!(c.leaves, 1),
            "tree" => assert!(c.leaves >= 1000, "{c:?}"),
            _ => {
                let (_, v, f, l) = TABLE1_COUNTS
                    .iter()
                    .find(|t| t.0 == *name)
                    .copied()
                    .unwrap();
                assert_eq!(
                    (c.vertices, c.facets, c.leaves),
                    (v, f, l),
                    "{name} must match the paper's Table 1"
                );
            }
        }
        assert_eq!(c.petioles, c.leaves);
        assert!(c.nodes > 3 * c.rings, "{name}: leaf nodes missing");
    }
}

#[test]
fn the_closeup_shows_the_water_within_its_first_seconds() {
    // What the close-up is for: from about 12 cm, water landing, running,
    // merging and hanging at the edge, and wet traces, in its 4 s.
    let scene = builtin("closeup").unwrap();
    let mut world = World::build(&scene, "closeup").unwrap();
    let apex = world.leaf_apices()[0];
    let eye = DVec3::from_array(scene.camera.position.unwrap());
    let distance = (eye - apex).length();
    assert!(
        (0.08..=0.2).contains(&distance),
        "camera {distance:.3} m from the tip"
    );
    let mut on_leaf_at_2s = 0;
    let mut hanging_seen = false;
    while world.frame < world.frame_count() {
        world.step_frame().unwrap();
        let w = world.leaves.water(rainbough::world::LeafId(0));
        hanging_seen |= w
            .drops
            .iter()
            .any(|d| d.state == rainbough::water::DropState::Hanging);
        if world.frame == 60 {
            on_leaf_at_2s = w.drops.len();
        }
    }
    let w = world.leaves.water(rainbough::world::LeafId(0));
    let e = world.events;
    eprintln!(
        "closeup: {on_leaf_at_2s} drops on the leaf at 2 s, {} at 4 s; {} landed, {} merges, {} drips; \
         largest hanging {:.1} mg; {} wet cells",
        w.drops.len(),
        e.landed,
        e.merges,
        e.drips,
        world.largest_hanging_mass * 1e6,
        w.traced_cells()
    );
    assert!(
        on_leaf_at_2s >= 10,
        "{on_leaf_at_2s} drops on the leaf at 2 s"
    );
    assert!(e.merges >= 1, "drops merge");
    assert!(
        hanging_seen && world.largest_hanging_mass > 0.0,
        "a drop hangs"
    );
    assert!(w.traced_cells() > 500, "wet traces");
}

#[test]
fn small_builtin_scenes_settle_without_drift() {
    for name in ["default", "single-leaf", "table1-1", "table1-2", "table1-3"] {
        let mut scene = dry(name);
        // The paper preset's explicit integrator needs microsecond steps on
        // these petioles; the rest is the same under backward Euler.
        scene.model.integrator = Some(Integrator::BackwardEuler);
        let mut world = World::build(&scene, name).unwrap();
        let at = settle(&mut world, 20.0);
        eprintln!("{name}: at rest from {at:.2} s");
    }
}

#[test]
fn the_tree_settles() {
    // One backward Euler step a frame: its numerical damping brings the
    // 1000 leaves to rest within the test's time.
    let mut scene = dry("tree");
    scene.model.integrator = Some(Integrator::BackwardEuler);
    scene.simulation.steps_per_frame = Some(1);
    let mut world = World::build(&scene, "tree").unwrap();
    let at = settle(&mut world, 30.0);
    eprintln!("tree: at rest from {at:.2} s");
}

fn mesh_scene(file: &str) -> Scene {
    let mut scene = dry("default");
    scene.name = file.to_string();
    scene.branch.source = BranchSource::Mesh(MeshBranch {
        file: data(file),
        import: MeshImport::default(),
        skeleton: SkeletonParams::default(),
    });
    // Two backward Euler steps per frame: its numerical damping brings the
    // large low-poly trees to rest within the test's time.
    scene.model.integrator = Some(Integrator::BackwardEuler);
    scene.simulation.steps_per_frame = Some(2);
    scene
}

#[test]
fn every_test_mesh_loads_validates_and_settles() {
    for file in MESHES {
        let loaded =
            load_obj(data(file), &MeshImport::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(loaded.bark.triangle_count() > 0, "{file}");
        let mut world =
            World::build(&mesh_scene(file), file).unwrap_or_else(|e| panic!("{file}: {e}"));
        let c = world.counts();
        assert!(c.rods > c.leaves && c.leaves == 6, "{file}: {c:?}");
        let at = settle(&mut world, 40.0);
        eprintln!("{file}: {} rods, at rest from {at:.2} s", c.rods);
    }
}

#[test]
fn bark_and_foliage_split_as_the_files_say() {
    // Tree_1 splits leaves from bark by material, tree.obj by group.
    let leafy = load_obj(
        data("quaternius-leafy-tree-material-split.obj"),
        &MeshImport::default(),
    )
    .unwrap();
    assert_eq!(
        leafy.foliage.triangle_count(),
        360,
        "180 leaf faces, triangulated"
    );
    let bare = load_obj(
        data("quaternius-dead-tree-forked.obj"),
        &MeshImport::default(),
    )
    .unwrap();
    assert_eq!(leafy.bark, bare.bark, "the bark of Tree_1 is DeadTree_1");
    let pine = load_obj(
        data("maya-pine-canopy-trunk-groups.obj"),
        &MeshImport::default(),
    )
    .unwrap();
    assert_eq!(pine.bark.triangle_count(), 12, "the trunk box: 6 quads");
    assert_eq!(pine.foliage.triangle_count(), 72);
    // Y up becomes z up: the trees stand 5.2 units tall along z.
    let (lo, hi) = bare.bark.bounds();
    assert!((hi.z - lo.z - 5.171).abs() < 0.01, "{lo} {hi}");
}

/// Vertices of a tube: `loops` rings of `sides` vertices around the axis
/// from `a` to `b`.
fn tube(a: DVec3, b: DVec3, radius: f64, loops: usize, sides: usize) -> Vec<DVec3> {
    let axis = (b - a).normalize();
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let mut pts = Vec::new();
    for i in 0..loops {
        let c = a.lerp(b, i as f64 / (loops - 1) as f64);
        for s in 0..sides {
            let t = std::f64::consts::TAU * s as f64 / sides as f64;
            pts.push(c + radius * (t.cos() * u + t.sin() * v));
        }
    }
    pts
}

#[test]
fn a_straight_tube_gives_its_axis_within_2_percent() {
    let (a, b) = (DVec3::new(0.1, -0.2, 0.0), DVec3::new(0.5, 0.3, 1.2));
    let length = (b - a).length();
    for seed in [1, 2, 3] {
        let pts = tube(a, b, 0.04, 60, 10);
        let s = extract(&pts, &SkeletonParams::default(), seed).unwrap();
        let axis = (b - a).normalize();
        let mut worst = 0.0f64;
        for rod in &s.rods {
            for p in &rod.points {
                let d = *p - a;
                worst = worst.max((d - axis * d.dot(axis)).length());
            }
        }
        eprintln!(
            "tube seed {seed}: worst point {:.3} % of the length off the axis",
            100.0 * worst / length
        );
        assert!(
            worst < 0.02 * length,
            "seed {seed}: a skeleton point is {worst} m off the axis"
        );
        assert_eq!(s.rods.len(), 1, "seed {seed}: a tube is one rod");
        // And it spans the tube: within a ring spacing of each end.
        let span = s.length();
        assert!(
            span > 0.8 * length,
            "seed {seed}: skeleton spans {span} of {length}"
        );
    }
}

#[test]
fn a_y_shaped_mesh_gives_one_parent_and_two_children() {
    let fork = DVec3::new(0.0, 0.0, 1.0);
    let left = fork + DVec3::new(-0.5, 0.0, 0.8);
    let right = fork + DVec3::new(0.5, 0.0, 0.8);
    let mut pts = tube(DVec3::ZERO, fork, 0.05, 30, 10);
    pts.extend(tube(fork, left, 0.04, 28, 10).into_iter().skip(10));
    pts.extend(tube(fork, right, 0.04, 28, 10).into_iter().skip(10));
    let s = extract(&pts, &SkeletonParams::default(), 5).unwrap();
    let roots = s.rods.iter().filter(|r| r.parent.is_none()).count();
    let children: Vec<_> = s.rods.iter().filter(|r| r.parent.is_some()).collect();
    assert_eq!(roots, 1);
    assert_eq!(
        children.len(),
        2,
        "{:?}",
        s.rods
            .iter()
            .map(|r| (r.parent, r.points.len()))
            .collect::<Vec<_>>()
    );
    // Both arms hang off the stem's last point, and reach their tips.
    for c in &children {
        assert_eq!(c.parent.unwrap().0, 0);
        let tip = *c.points.last().unwrap();
        let reach = tip.distance(left).min(tip.distance(right));
        assert!(reach < 0.15, "an arm ends {reach} m from its tip");
    }
}

#[test]
fn the_skin_follows_the_rods() {
    // The willow branch, skinned to the nearest segments with two ring
    // weights, bends under gravity: every vertex stays within 2 mm of the
    // position its heavier ring carries it to rigidly (linear blend
    // skinning differs from rigid carrying by the relative rotation of the
    // two rings times the distance from the axis).
    let mut world =
        World::build(&mesh_scene("quaternius-willow-y-fork-branch.obj"), "willow").unwrap();
    settle(&mut world, 40.0);
    let (mut bark, mut foliage) = (Vec::new(), Vec::new());
    world.deformed_bark(&mut bark, &mut foliage);
    let moved = bark
        .iter()
        .zip(&world.bark.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "the branch hardly moved ({moved} m)");
    // The file's own vertices come first; petiole tubes follow them.
    let file = load_obj(
        data("quaternius-willow-y-fork-branch.obj"),
        &MeshImport::default(),
    )
    .unwrap();
    let own = &world.bark.positions[..file.bark.vertex_count()];
    let skin = rainbough::skeleton::skin::Skin::bind_nearest(&world.rods, &world.branch_rods, own)
        .unwrap();
    let mut worst = 0.0f64;
    for (i, inf) in skin.influences().iter().enumerate() {
        let ring = if inf[0].1 >= inf[1].1 {
            inf[0].0
        } else {
            inf[1].0
        };
        let rigid = world
            .rods
            .carry_with_ring(ring, world.bark.positions[i])
            .unwrap();
        worst = worst.max((rigid - bark[i]).length());
    }
    eprintln!(
        "skinning: worst vertex {worst:.3e} m from its rigid carry, branch moved {moved:.3e} m"
    );
    assert!(
        worst < 2e-3,
        "a vertex is {worst} m from its rigidly carried position (branch moved {moved} m)"
    );
}

#[test]
fn leaves_ride_on_their_petiole_tips() {
    let mut world = World::build(&dry("default"), "default").unwrap();
    settle(&mut world, 20.0);
    for leaf in &world.leaves {
        let tip = world.rods.ring_frame(leaf.ring).unwrap().origin;
        let base = leaf.frame(&world.rods).origin;
        eprintln!(
            "leaf base {:.3e} m from its petiole tip",
            tip.distance(base)
        );
        assert!(
            tip.distance(base) < 1e-4,
            "leaf base {} m from its petiole tip",
            tip.distance(base)
        );
        let rest = leaf.rest_frame.origin;
        assert!(tip.distance(rest) > 1e-3, "the leaves should sag");
    }
}

#[test]
fn same_scene_and_seed_give_the_same_bytes() {
    let dir = std::env::temp_dir().join(format!("rainbough-det-{}", std::process::id()));
    let run = |sub: &str| {
        let mut scene = builtin("default").unwrap();
        scene.simulation.duration = 0.5;
        let mut world = World::build(&scene, "default").unwrap();
        let opts = rainbough::run::RunOptions {
            out_dir: dir.join(sub),
            obj_every: 5,
            pov: false,
            gltf: false,
            gltf_wet_textures: false,
            usd: false,
            preview: None,
            checkpoint_every: 0.0,
        };
        rainbough::run::run(&mut world, &opts, |_, _| {}).unwrap();
        (
            std::fs::read(dir.join(sub).join("summary.json")).unwrap(),
            std::fs::read(dir.join(sub).join("frames/frame_00015.obj")).unwrap(),
        )
    };
    let (a, b) = (run("a"), run("b"));
    assert_eq!(a, b, "two runs differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_poked_leaf_springs_back_and_rings_down() {
    // An impulse on a leaf at rest moves it; damping brings it back to the
    // same rest pose (a linear elastic system has one equilibrium). The
    // sag-free leaf is at rest from the start (it moved 9e-12 m by the
    // poke); the poke moved its apex 8.8 mm under ROS34 at 2 steps a frame
    // (13 mm at 64, where the first millisecond's fast modes still show),
    // and its largest offset in the last of the eight seconds after was
    // 1.0e-7 m (6.0e-6 m at 64 steps: the finer steps keep more of the
    // fast modes ringing).
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    scene.simulation.pokes = vec![rainbough::scene::Poke {
        time: 0.5,
        leaf: 0,
        impulse: [0.0, 0.0, -2e-4],
    }];
    let mut world = World::build(&scene, "single-leaf").unwrap();
    let start = world.leaf_apices()[0];
    while world.time() < 0.45 {
        world.step_frame().unwrap();
    }
    let rest = world.leaf_apices()[0];
    assert!(
        rest.distance(start) < 1e-9,
        "the sag-free leaf moved before the poke"
    );
    let (mut peak, mut last_second) = (0.0f64, 0.0f64);
    while world.time() < 8.45 {
        world.step_frame().unwrap();
        let offset = world.leaf_apices()[0].distance(rest);
        peak = peak.max(offset);
        if world.time() > 7.45 {
            last_second = last_second.max(offset);
        }
    }
    assert!(peak > 1e-3, "the poke moved the apex only {peak} m");
    assert!(
        last_second < 1e-3 * peak,
        "the apex was still {last_second} m from rest in the last second (peak {peak} m)"
    );
}
