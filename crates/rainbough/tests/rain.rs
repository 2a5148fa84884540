//! Rain: terminal velocities against Gunn and Kinzer (1949), no tunnelling
//! through thin leaves, impacts that hand over what the model says, the
//! water ledger, determinism, and bad input.

use glam::{DQuat, DVec3};
use rainbough::bench::rain::terminal_velocity;
use rainbough::collide::impact::{RigidPatch, impact};
use rainbough::collide::{Collider, Target};
use rainbough::leaf::{LeafParams, LeafTemplate, blade_point};
use rainbough::rain::ScriptedDrop;
use rainbough::rain::drag::{GUNN_KINZER, terminal_velocity as fit};
use rainbough::rod::Frame;
use rainbough::scene::builtin::builtin;
use rainbough::scene::{ImpactModel, Scene};
use rainbough::water::WATER_DENSITY;
use rainbough::world::{LeafId, World};
use rand::{RngExt, SeedableRng};

fn dry(name: &str) -> Scene {
    let mut scene = builtin(name).unwrap();
    scene.rain.enabled = false;
    scene
}

#[test]
fn drops_settle_at_gunn_kinzer_terminal_velocities() {
    // Gunn and Kinzer (1949) table 2, 0.5 to 5.8 mm: within 3 % (the
    // tolerance asked of the drag law; the calibration fit is within 2 %).
    let mut worst: (f64, f64) = (0.0, 0.0);
    for (mm, v) in GUNN_KINZER.iter().filter(|p| p.0 >= 0.5) {
        let r = terminal_velocity(mm * 1e-3, 1e-3);
        let err = r.terminal_velocity_m_s / v - 1.0;
        assert_eq!(r.reference_m_s, Some(*v));
        if err.abs() > worst.1.abs() {
            worst = (*mm, err);
        }
        assert!(
            err.abs() < 0.03,
            "{mm} mm: {} m/s vs {v}",
            r.terminal_velocity_m_s
        );
    }
    eprintln!(
        "largest terminal-velocity error {:+.3} % at {} mm",
        worst.1 * 100.0,
        worst.0
    );
}

/// Random points of a leaf's mesh inside its outline, at least two
/// texels from the outline's edge and away from the base (where the
/// petiole is), in the leaf frame, with their texture coordinates.
fn points_on_blade(template: &LeafTemplate, n: usize, seed: u64) -> Vec<(DVec3, [f64; 2])> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mesh = &template.mesh;
    let texel = 2.0 / template.params.resolution as f64;
    let mut out = Vec::new();
    while out.len() < n {
        let tri = mesh.triangles[rng.random_range(0..mesh.triangles.len())];
        let (mut a, mut b): (f64, f64) = (rng.random(), rng.random());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let w = [1.0 - a - b, a, b];
        let local: DVec3 = (0..3).map(|j| w[j] * mesh.positions[tri[j] as usize]).sum();
        let uv = [0, 1].map(|c| {
            (0..3)
                .map(|j| w[j] * mesh.uvs[tri[j] as usize][c])
                .sum::<f64>()
        });
        let clear = [
            (0.0, 0.0),
            (texel, 0.0),
            (-texel, 0.0),
            (0.0, texel),
            (0.0, -texel),
        ]
        .iter()
        .all(|(du, dv)| template.textures.inside_uv(uv[0] + du, uv[1] + dv));
        if uv[0] > 0.2 && clear {
            out.push((local, uv));
        }
    }
    out
}

#[test]
fn fast_drops_never_tunnel_through_a_moving_leaf() {
    // 5000 drops at 10 m/s, each sweeping a frame step of 1/30 s (0.33 m)
    // through a random point of a leaf's blade (zero thickness, thinner
    // than the 0.2 mm of a real leaf) from a random direction within 60
    // degrees of straight down, while the leaf itself jumps by 0.35 m and
    // turns by 20 degrees in the same step: more than the drop's sweep, so
    // a test against either pose alone would miss most of them.
    let template = LeafTemplate::new(&LeafParams::default(), std::path::Path::new(".")).unwrap();
    let before = Frame {
        origin: DVec3::new(0.01, -0.02, 0.0),
        rotation: DQuat::from_rotation_z(0.3),
    };
    let after = Frame {
        origin: before.origin + DVec3::new(0.02, 0.0, 0.35),
        rotation: DQuat::from_rotation_x(20f64.to_radians()) * before.rotation,
    };
    let mut collider = Collider::new(
        std::slice::from_ref(&template),
        vec![0],
        vec![before],
        Vec::new(),
        rainbough::skeleton::skin::Skin::default(),
        Vec::new(),
        0.1,
    );
    collider.update(&[after], &[]);
    let templates = [template];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let dt = 1.0 / 30.0;
    let mut p0s = Vec::new();
    let mut p1s = Vec::new();
    let aims = points_on_blade(&templates[0], 5000, 5);
    let mut expected = Vec::new();
    for (local, uv) in &aims {
        // A direction within 60 degrees of straight down.
        let theta = rng.random_range(0.0..60f64.to_radians());
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let dir = DVec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            -theta.cos(),
        );
        let sweep = 10.0 * dt;
        // It crosses the blade point at share s of its sweep, where the
        // leaf is the interpolation of its two poses: in the leaf's frame
        // the crossing is at `local` exactly when the drop's start is
        // given in the old frame and its end in the new one.
        let s: f64 = rng.random_range(0.05..0.95);
        let p0 = before.transform_point(*local - dir * (s * sweep));
        let p1 = after.transform_point(*local + dir * ((1.0 - s) * sweep));
        p0s.push(p0);
        p1s.push(p1);
        expected.push(*uv);
    }
    let hits = collider.cast_all(&templates, &p0s, &p1s);
    eprintln!("{} of {} drops hit the moving leaf", hits.len(), aims.len());
    assert_eq!(hits.len(), aims.len(), "some drops passed through");
    for h in &hits {
        let Target::Leaf { uv, .. } = h.target else {
            panic!("hit something else")
        };
        // The first hit is the aimed point or a fold of the blade in front
        // of it; either way on the blade.
        assert!(templates[0].textures.inside_uv(uv[0], uv[1]));
    }
    let aimed = hits
        .iter()
        .filter(|h| {
            let Target::Leaf { uv, .. } = h.target else {
                return false;
            };
            let e = expected[h.drop];
            (uv[0] - e[0]).abs() < 1e-9 && (uv[1] - e[1]).abs() < 1e-9
        })
        .count();
    eprintln!("{aimed} hit at the aimed point");
    assert!(aimed as f64 > 0.95 * aims.len() as f64);
}

#[test]
fn falling_drops_all_land_on_a_leaf_in_their_path() {
    // The whole pipeline: 2000 small scripted drops at 10 m/s aimed from
    // 0.05 to 0.3 m above random blade points of the single-leaf scene,
    // frame steps of 1/30 s: every one lands on the leaf in the first step.
    // Without drag (air would slow a 0.2 mm drop from 10 m/s to 1.4 m/s
    // within that step) and without gravity (which would bend the path by
    // 1 cm over the step), so that the path is the straight line aimed.
    let mut scene = dry("single-leaf");
    scene.simulation.gravity = [0.0; 3];
    scene.simulation.steps_per_frame = Some(1);
    scene.model.drag = Some(rainbough::rain::DragModel::None);
    let world = World::build(&scene, "single-leaf").unwrap();
    let leaf = &world.leaves[LeafId(0)];
    let frame = leaf.frame(&world.rods);
    let template = &world.templates[0];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for (local, _) in points_on_blade(template, 2000, 9) {
        let aim = frame.transform_point(local);
        let theta = rng.random_range(0.0..30f64.to_radians());
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let dir = DVec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            -theta.cos(),
        );
        let back = rng.random_range(0.05..0.3);
        scene.rain.drops.push(ScriptedDrop {
            time: 0.0,
            position: (aim - dir * back).to_array(),
            velocity: Some((dir * 10.0).to_array()),
            diameter_mm: 0.2,
        });
    }
    let mut world = World::build(&scene, "single-leaf").unwrap();
    world.step_frame().unwrap();
    let e = world.events;
    eprintln!(
        "{} spawned, {} landed, {} splashed",
        e.spawned, e.landed, e.splashed
    );
    assert_eq!(e.spawned, 2000);
    assert_eq!(e.landed, 2000, "drops passed the leaf");
    assert!(world.rain.drops.is_empty());
}

/// The single-leaf scene settled, with one 2 mm drop at terminal velocity
/// aimed at a point near the leaf tip, arriving at `arrival` s.
fn drop_on_the_tip(model: ImpactModel) -> (Scene, f64) {
    let mut scene = dry("single-leaf");
    scene.model.impact = Some(model);
    let world = World::build(&scene, "single-leaf").unwrap();
    let leaf = &world.leaves[LeafId(0)];
    let p = &world.templates[0].params;
    let near_tip = leaf
        .rest_frame
        .transform_point(blade_point(p, 0.85 * p.length, 0.0));
    let d = 2e-3;
    let vt = fit(d);
    let arrival = 3.0;
    let fall = 0.05;
    scene.rain.drops.push(ScriptedDrop {
        time: arrival - fall / vt,
        position: (near_tip + DVec3::Z * fall).to_array(),
        velocity: None,
        diameter_mm: d * 1e3,
    });
    (scene, arrival)
}

#[test]
fn a_drop_near_the_tip_deflects_the_leaf_and_it_rings_down() {
    // A 2 mm drop at terminal velocity (6.5 m/s, 4.2 mg) strikes the leaf
    // near its tip after it has settled under gravity. The leaf deflects
    // and rings down at its own frequency, which must lie in 1 to 20 Hz
    // (leaves flutter at a few hertz).
    let (mut scene, arrival) = drop_on_the_tip(ImpactModel::Physical);
    scene.simulation.steps_per_frame = Some(20);
    let mut world = World::build(&scene, "single-leaf").unwrap();
    while world.events.impacts == 0 && world.time() < arrival + 0.5 {
        world.step_frame().unwrap();
    }
    assert_eq!(world.events.landed, 1, "the drop missed the leaf");
    // Record the apex height for 3 s after the impact.
    let dt = world.frame_dt() / scene.steps_per_frame() as f64;
    let mut z = Vec::new();
    let t0 = world.time();
    while world.time() < t0 + 3.0 {
        world.step(dt).unwrap();
        z.push(world.leaf_apices()[0].z);
    }
    // The drop's weight stays: the new rest is the mean of the tail.
    let tail = &z[z.len() * 2 / 3..];
    let rest = tail.iter().sum::<f64>() / tail.len() as f64;
    let dev: Vec<f64> = z.iter().map(|x| x - rest).collect();
    let first = dev[..dev.len() / 6]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let last = dev[dev.len() / 2..dev.len() * 2 / 3]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    // Frequency from the crossings of the rest height in the first second.
    let window = &dev[..(1.0 / dt) as usize];
    let crossings: Vec<usize> = (1..window.len())
        .filter(|&i| (window[i - 1] < 0.0) != (window[i] < 0.0))
        .collect();
    let periods = (crossings.len() - 1) as f64 / 2.0;
    let freq = periods / ((crossings[crossings.len() - 1] - crossings[0]) as f64 * dt);
    eprintln!(
        "apex deflection {:.3} mm in the first 0.5 s, {:.4} mm 1.5 to 2 s later; ring-down at {freq:.2} Hz",
        first * 1e3,
        last * 1e3
    );
    assert!(first > 1e-5, "the drop barely moved the leaf: {first} m");
    assert!(last < 0.5 * first, "no ring-down: {first} then {last}");
    assert!((1.0..=20.0).contains(&freq), "{freq} Hz");
}

#[test]
fn a_physical_impact_hands_over_the_drops_momentum() {
    // Perfectly inelastic: a leaf at rest gets J = m v exactly; the rods'
    // momentum changes by that, to rounding.
    let (scene, _) = drop_on_the_tip(ImpactModel::Physical);
    let mut world = World::build(&scene, "single-leaf").unwrap();
    let leaf = world.leaves[LeafId(0)].clone();
    let mut nodes = leaf.nodes.to_vec();
    nodes.extend(world.rods.ring_nodes(leaf.ring).unwrap());
    let patch = RigidPatch::new(&world.rods, &nodes).unwrap().unwrap();
    let momentum = |w: &World| -> DVec3 {
        w.rods
            .velocities()
            .iter()
            .zip(w.rods.masses())
            .map(|(v, m)| *v * *m)
            .sum()
    };
    let point = leaf.rest_frame.transform_point(DVec3::new(0.06, 0.0, 0.0));
    let m = WATER_DENSITY * std::f64::consts::PI / 6.0 * 8e-9;
    let v = DVec3::new(0.3, -0.1, -fit(2e-3));
    let before = momentum(&world);
    let t = impact(
        &mut world.rods,
        &patch,
        point,
        m,
        v,
        ImpactModel::Physical,
        0.1,
    )
    .unwrap();
    let gained = momentum(&world) - before;
    let err = (gained - m * v).length() / (m * v).length();
    eprintln!("momentum handed over: relative error {err:.2e}");
    assert!(err < 1e-12, "{gained} vs {}", m * v);
    assert_eq!(t.impulse, m * v);
}

#[test]
fn a_paper_impact_hands_over_one_minus_eps_of_the_drops_energy() {
    // Through a whole world step: the drop's Eg = m v^2 / 2 at impact, and
    // the rods' total energy (kinetic, elastic, gravitational) across the
    // step of the impact rises by (1 - eps) Eg within 5 %.
    let (mut scene, arrival) = drop_on_the_tip(ImpactModel::Paper);
    // The paper's damping (mass-proportional, its diagonal D): Kelvin-Voigt
    // dashpots, stiffness-proportional, would take a share of the energy
    // within the step itself, from the strain rate the impulse puts into
    // the petiole's last prism.
    scene.model.damping = Some(rainbough::rod::DampingModel::Mass);
    scene.simulation.steps_per_frame = Some(100);
    let eps = scene.rain.impact_loss;
    let mut world = World::build(&scene, "single-leaf").unwrap();
    // The sag-free leaf waits where the drop was aimed: stop the frames
    // well before the arrival.
    while world.time() < arrival - 0.05 {
        world.step_frame().unwrap();
    }
    // Short steps around the impact: backward Euler damps what a step
    // cannot resolve, and the impulse's sudden start puts some energy into
    // the petiole's fast modes.
    let dt = 1e-5;
    loop {
        let e0 = world.rods.energy().total();
        world.step(dt).unwrap();
        if let Some(hit) = world.last_impacts.first() {
            let gained = world.rods.energy().total() - e0;
            let expected = (1.0 - eps) * hit.transfer.drop_energy;
            let rel = gained / expected - 1.0;
            eprintln!(
                "Eg {:.4e} J, handed over {gained:.4e} J, (1 - eps) Eg {expected:.4e} J: {:+.3} %",
                hit.transfer.drop_energy,
                rel * 100.0
            );
            assert!(hit.leaf.is_some());
            assert!(rel.abs() < 0.05, "{rel}");
            break;
        }
        assert!(world.time() < arrival + 0.5, "the drop never hit");
    }
}

#[test]
fn the_ledger_balances_and_runs_repeat_bit_for_bit_on_any_thread_count() {
    // Water is neither made nor lost (SPEC.md section 6): spawned = in air
    // + on leaves + hanging + splashed + fallen, to rounding, every frame.
    // And the same scene and seed give the same summary.json bytes with 1
    // and 3 threads.
    let dir = std::env::temp_dir().join(format!("rainbough-rain-{}", std::process::id()));
    let run = |threads: usize, sub: &str| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut scene = builtin("default").unwrap();
            scene.simulation.duration = 1.5;
            scene.rain.peak_rain_rate_mm_h = 60.0;
            scene.rain.gust = 1.0;
            scene.rain.wind = [0.5, 0.2, 0.0];
            let mut world = World::build(&scene, "default").unwrap();
            let opts = rainbough::run::RunOptions {
                out_dir: dir.join(sub),
                obj_every: 0,
                pov: false,
                gltf: false,
                gltf_wet_textures: false,
                usd: false,
                preview: None,
                checkpoint_every: 0.0,
            };
            let (summary, _) = rainbough::run::run(&mut world, &opts, |_, _| {}).unwrap();
            (
                summary,
                std::fs::read(dir.join(sub).join("summary.json")).unwrap(),
            )
        })
    };
    let (summary, a) = run(1, "one");
    let (_, b) = run(3, "three");
    let e = summary.events;
    eprintln!(
        "{} drops: {} landed, {} splashed, {} fell; ledger residual at most {:.2e}",
        e.spawned, e.landed, e.splashed, e.fallen, summary.ledger_max_residual
    );
    assert!(e.landed > 0 && e.splashed > 0 && e.fallen > 0);
    assert!(summary.ledger_max_residual < 1e-12);
    assert!(a == b, "summary.json differs between 1 and 3 threads");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rain_input_errors_name_the_field() {
    let cases = [
        (
            "[rain]\npeak_rain_rate_mm_h = -1.0\n",
            "rain.peak_rain_rate_mm_h",
        ),
        ("[rain]\npeak_drops_per_s = nan\n", "rain.peak_drops_per_s"),
        ("[rain]\nspread = 0.0\n", "rain.spread"),
        ("[rain]\nwind = [1.0, inf, 0.0]\n", "rain.wind"),
        (
            "[rain.sizes]\ndistribution = \"fixed\"\ndiameter_mm = -2.0\n",
            "rain.sizes.diameter_mm",
        ),
        (
            "[rain.sizes]\ndistribution = \"uniform\"\nmin_mm = 3.0\nmax_mm = 1.0\n",
            "rain.sizes.max_mm",
        ),
        ("[rain]\nimpact_loss = 1.5\n", "rain.impact_loss"),
    ];
    for (text, field) in cases {
        let scene = Scene::from_toml(text, "s.toml").unwrap();
        let msg = World::build(&scene, "s.toml").err().unwrap().to_string();
        eprintln!("{msg}");
        assert!(msg.contains(field) && msg.contains("s.toml"), "{msg}");
    }
    // A rain that would not fit in memory.
    let scene = Scene::from_toml(
        "[rain]\npeak_rain_rate_mm_h = 1000.0\nheight = 1000.0\nmargin = 100.0\n",
        "big.toml",
    )
    .unwrap();
    let msg = World::build(&scene, "big.toml").err().unwrap().to_string();
    assert!(msg.contains("fits in memory"), "{msg}");
    // A spawn area that misses the scene is a warning, and the run goes on.
    let scene = Scene::from_toml(
        "[rain]\narea = { min = [5.0, 5.0], max = [6.0, 6.0] }\n",
        "far.toml",
    )
    .unwrap();
    let world = World::build(&scene, "far.toml").unwrap();
    assert!(
        world
            .warnings
            .iter()
            .any(|w| w.contains("misses the scene")),
        "{:?}",
        world.warnings
    );
}

#[test]
fn a_tree_split_among_threads_steps_bit_for_bit_as_on_one() {
    // A tree large enough that its rods' factorisation is split into
    // subtrees factored in parallel, that its leaves' frames are found on
    // the threads (1024 leaves and more), and that the collision tree's
    // entries (leaves and bark chunks, over 2048) are updated and refitted
    // on them: the positions after a few frames of rain are the same bits
    // with 1 and 2 threads.
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut scene = rainbough::bench::speed::tree_scene(1100).unwrap();
            rainbough::bench::speed::configure(&mut scene, 32, 2000.0);
            let mut world = World::build(&scene, "tree").unwrap();
            for _ in 0..6 {
                world.step_frame().unwrap();
            }
            assert!(world.rods.node_count() > 3000, "too small to be split");
            world
                .rods
                .positions()
                .iter()
                .chain(world.rods.velocities())
                .flat_map(|p| p.to_array())
                .map(f64::to_bits)
                .collect::<Vec<u64>>()
        })
    };
    assert!(run(1) == run(2), "the rods differ between 1 and 2 threads");
}
