//! Water on leaves (SPEC.md section 6): the Furmidge threshold, flow to
//! the apex and the vein, tails, merging, hanging and Tate's law, shedding,
//! the ledger, and a 10 s run of the default scene.

use std::path::Path;

use glam::{DVec2, DVec3};
use rainbough::leaf::{LeafParams, LeafTemplate};
use rainbough::scene::builtin::builtin;
use rainbough::scene::{RetentionModel, Scene};
use rainbough::water::WATER_DENSITY;
use rainbough::water::drop::furmidge_retention;
use rainbough::water::{DropState, LeafDrop, LeafMotion, LeafWater, Release, WaterParams};
use rainbough::world::{LeafId, World};

const G: f64 = 9.81;

fn leaf(fold_deg: f64, curl: f64) -> LeafTemplate {
    let params = LeafParams {
        fold_deg,
        curl,
        ..LeafParams::default()
    };
    LeafTemplate::new(&params, Path::new(".")).unwrap()
}

/// Gravity in the leaf frame of a leaf tilted apex-down by `deg`.
fn tilted(deg: f64) -> DVec3 {
    let a = deg.to_radians();
    DVec3::new(G * a.sin(), 0.0, -G * a.cos())
}

fn drop_at(x: f64, y: f64, volume: f64) -> LeafDrop {
    LeafDrop {
        position: DVec2::new(x, y),
        velocity: DVec2::ZERO,
        volume,
        state: DropState::Resting,
        travelled: 0.0,
    }
}

/// Whether a resting drop of `volume` starts to slide in one step.
fn slides(template: &LeafTemplate, params: &WaterParams, gravity: DVec3, volume: f64) -> bool {
    let mut w = LeafWater::default();
    w.drops
        .push(drop_at(0.4 * template.params.length, 0.0, volume));
    let mut out = Vec::new();
    w.step(
        template,
        params,
        RetentionModel::Furmidge,
        gravity,
        &LeafMotion::default(),
        1e-3,
        0.0,
        &mut out,
    );
    w.drops[0].state == DropState::Moving
}

#[test]
fn drops_slide_above_the_furmidge_critical_volume() {
    // On a flat leaf tilted by alpha, a drop slides when its weight along
    // the slope beats Furmidge's retention plus friction:
    // rho V g sin(alpha) = (pi/2) gamma 2a(V) (cos theta_R - cos theta_A)
    // + mu rho V g cos(alpha). The simulated threshold (bisection on the
    // volume, each probe one step) against that equation solved apart,
    // within 5 %; SPEC.md quotes about 18 mm^3 on a vertical leaf.
    let template = leaf(0.0, 0.0);
    let params = WaterParams::default();
    let (t, ta, tr) = (
        params.theta(),
        params.advancing_angle_deg.to_radians(),
        params.receding_angle_deg.to_radians(),
    );
    for alpha in [30.0f64, 60.0, 90.0] {
        let bisect = |f: &dyn Fn(f64) -> bool| -> f64 {
            let (mut lo, mut hi): (f64, f64) = (1e-11, 1e-5);
            for _ in 0..60 {
                let mid = (lo * hi).sqrt();
                if f(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        let simulated = bisect(&|v| slides(&template, &params, tilted(alpha), v));
        let a = alpha.to_radians();
        let analytic = bisect(&|v| {
            WATER_DENSITY * v * G * a.sin()
                > furmidge_retention(v, t, ta, tr, params.surface_tension)
                    + params.friction * WATER_DENSITY * v * G * a.cos()
        });
        eprintln!(
            "tilt {alpha} deg: slides from {:.2} mm^3, analytic {:.2} mm^3",
            simulated * 1e9,
            analytic * 1e9
        );
        assert!((simulated / analytic - 1.0).abs() < 0.05);
        if alpha == 90.0 {
            assert!((analytic * 1e9 - 18.0).abs() < 0.05 * 18.0);
        }
        // Below the threshold it stays, above it runs.
        assert!(!slides(&template, &params, tilted(alpha), 0.9 * analytic));
        assert!(slides(&template, &params, tilted(alpha), 1.1 * analytic));
    }
}

/// Steps `w` for `seconds` on a still leaf; returns what left it.
fn run(
    w: &mut LeafWater,
    template: &LeafTemplate,
    params: &WaterParams,
    gravity: DVec3,
    seconds: f64,
    mut each: impl FnMut(&LeafWater),
) -> Vec<rainbough::water::Released> {
    let dt = 1e-3;
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < seconds {
        w.step(
            template,
            params,
            RetentionModel::Furmidge,
            gravity,
            &LeafMotion::default(),
            dt,
            t,
            &mut out,
        );
        each(w);
        t += dt;
    }
    out
}

#[test]
fn a_large_drop_runs_to_the_apex_and_a_tail_follows_it() {
    // A 60 mm^3 drop (above the 45 degree threshold of about 30 mm^3) on a
    // flat leaf tilted apex-down runs down the vein to the apex and hangs
    // there; while it runs, drop and tail hold its volume at every step.
    let template = leaf(0.0, 0.0);
    let params = WaterParams::default();
    let mut w = LeafWater::default();
    let v = 60e-9;
    w.drops.push(drop_at(0.3 * template.params.length, 0.0, v));
    let mut worst: f64 = 0.0;
    let mut longest_tail = 0;
    run(&mut w, &template, &params, tilted(45.0), 2.0, |w| {
        for d in &w.drops {
            let parts = w.with_tail(&params, d);
            longest_tail = longest_tail.max(parts.len() - 1);
            let total: f64 = parts.iter().map(|p| p.1).sum();
            worst = worst.max((total / d.volume - 1.0).abs());
        }
    });
    let d = w.drops[0];
    eprintln!(
        "drop at x = {:.4} m of L = {} m, {:?}; tail up to {longest_tail} sub-drops, volume error {worst:.1e}",
        d.position.x, template.params.length, d.state
    );
    assert!(d.position.x > 0.95 * template.params.length, "{d:?}");
    assert_eq!(d.state, DropState::Hanging);
    assert!(longest_tail >= 3);
    assert!(worst < 1e-12);
}

#[test]
fn on_a_folded_leaf_drops_gather_at_the_vein() {
    // Each half of the blade raised by 25 degrees, the leaf tilted 30
    // degrees apex-down: 80 mm^3 drops placed off the vein run into the
    // fold's valley and along it.
    let template = leaf(25.0, 0.0);
    let params = WaterParams::default();
    let mut w = LeafWater::default();
    let (l, wd) = (template.params.length, template.params.width);
    w.drops.push(drop_at(0.35 * l, 0.18 * wd, 80e-9));
    w.drops.push(drop_at(0.5 * l, -0.15 * wd, 80e-9));
    let start: Vec<f64> = w.drops.iter().map(|d| d.position.y.abs()).collect();
    let mut closest = f64::INFINITY;
    let left = run(&mut w, &template, &params, tilted(30.0), 1.5, |w| {
        for d in &w.drops {
            closest = closest.min(d.position.y.abs());
        }
    });
    eprintln!(
        "off the vein by {:.1} and {:.1} mm at the start; {} drops at the end, the nearest came within {:.2} mm of the vein",
        start[0] * 1e3,
        start[1] * 1e3,
        w.drops.len(),
        closest * 1e3
    );
    assert!(closest < 0.5e-3);
    // Along the vein they reach the apex, hang and drip.
    for d in &w.drops {
        assert!(d.position.x > 0.5 * l, "{d:?}");
    }
    let dripped: f64 = left.iter().map(|r| r.volume).sum();
    eprintln!(
        "{:.1} mm^3 dripped from x = {:?}",
        dripped * 1e9,
        left.iter().map(|r| r.local.x).collect::<Vec<_>>()
    );
    for r in &left {
        assert_eq!(r.why, Release::Drip);
        assert!(r.local.x > 0.9 * l);
    }
}

#[test]
fn the_height_map_holds_the_water_scaled_by_omega() {
    // Drops as spherical caps on the leaf's grid (N = 512): the height map
    // integrates to omega times their volume within 2 % (the grid's
    // sampling of the caps' edges), and its normals tilt away from each
    // cap's centre.
    let params = LeafParams {
        fold_deg: 0.0,
        curl: 0.0,
        resolution: 512,
        ..LeafParams::default()
    };
    let template = LeafTemplate::new(&params, Path::new(".")).unwrap();
    let water = WaterParams::default();
    let mut w = LeafWater::default();
    w.drops.push(drop_at(0.03, 0.005, 4e-9));
    w.drops.push(drop_at(0.05, -0.006, 20e-9));
    let (h, normals) = w.height_map(&template, &water);
    let cell = (params.length / 512.0) * (params.width / 512.0);
    let integral: f64 = h.iter().map(|x| f64::from(*x) * cell).sum();
    let expected = water.height_scale * 24e-9;
    eprintln!(
        "height map holds {:.3} mm^3, omega V = {:.3} mm^3",
        integral * 1e9,
        expected * 1e9
    );
    assert!((integral / expected - 1.0).abs() < 0.02);
    // Just past the centre of the first drop along +x, the normal leans +x.
    let i = (0.0305 / params.length * 512.0) as usize;
    let j = ((0.005 / params.width + 0.5) * 512.0) as usize;
    assert!(normals[j * 512 + i][0] > 0.0);
}

#[test]
fn merging_conserves_mass_and_momentum() {
    let params = WaterParams::default();
    let mut w = LeafWater::default();
    let mut a = drop_at(0.03, 0.001, 5e-9);
    a.velocity = DVec2::new(0.02, -0.01);
    a.state = DropState::Moving;
    let mut b = drop_at(0.0315, 0.0, 7e-9);
    b.velocity = DVec2::new(-0.005, 0.03);
    b.state = DropState::Moving;
    let mass = a.mass() + b.mass();
    let momentum = a.velocity * a.mass() + b.velocity * b.mass();
    let centre = (a.position * a.mass() + b.position * b.mass()) / mass;
    w.drops = vec![a, b];
    assert_eq!(w.merge_all(&params), 1);
    let m = w.drops[0];
    let dm = (m.mass() / mass - 1.0).abs();
    let dp = (m.velocity * m.mass() - momentum).length() / momentum.length();
    eprintln!("merge: mass {dm:.1e}, momentum {dp:.1e}");
    assert!(dm < 1e-12 && dp < 1e-12);
    assert!((m.position - centre).length() < 1e-15);
}

#[test]
fn a_hanging_drop_lets_go_at_tates_mass() {
    // A drop hanging at the apex of a level leaf, fed 0.2 mm^3 at a time:
    // it lets go when its weight reaches 2 pi a gamma (Tate 1864), a the
    // edge's contact radius: M = 2 pi a gamma / g, within 2 %.
    let template = leaf(0.0, 0.0);
    let params = WaterParams::default();
    let mut w = LeafWater::default();
    let tip = DVec2::new(0.995 * template.params.length, 0.0);
    let feed = 0.2e-9;
    let down = DVec3::new(0.0, 0.0, -G);
    let mut out = Vec::new();
    let mut t = 0.0;
    while out.is_empty() && t < 100.0 {
        w.land(&template, &params, tip, feed, t);
        w.step(
            &template,
            &params,
            RetentionModel::Furmidge,
            down,
            &LeafMotion::default(),
            1e-3,
            t,
            &mut out,
        );
        t += 1e-3;
    }
    let r = out.first().expect("it never let go");
    assert_eq!(r.why, Release::Drip);
    let mass = WATER_DENSITY * r.volume;
    let tate = 2.0 * std::f64::consts::PI * params.edge_contact_radius * params.surface_tension / G;
    eprintln!(
        "let go at {:.2} mg, Tate {:.2} mg ({:+.2} %)",
        mass * 1e6,
        tate * 1e6,
        (mass / tate - 1.0) * 100.0
    );
    assert!((mass / tate - 1.0).abs() < 0.02);
}

#[test]
fn a_sharp_flick_sheds_a_drop_and_a_gentle_one_does_not() {
    // The leaf is not an inertial frame: a leaf snapping down pulls a
    // drop off when the drop's weight in the leaf's frame, m (g - a), pulls
    // away from the surface harder than its adhesion 2 pi a gamma
    // sin(theta); for 10 mm^3 that is a downward jolt of about 9.6 g.
    let template = leaf(0.0, 0.0);
    let params = WaterParams::default();
    let v = 10e-9;
    let limit = LeafWater::surface_adhesion(&params, v) / (WATER_DENSITY * v) + G;
    eprintln!("a 10 mm^3 drop is shed by a jolt of {:.1} g", limit / G);
    for (accel, shed) in [(-0.9 * limit, false), (-1.1 * limit, true)] {
        let mut w = LeafWater::default();
        w.drops.push(drop_at(0.04, 0.0, v));
        let motion = LeafMotion {
            acceleration: DVec3::new(0.0, 0.0, accel),
            ..LeafMotion::default()
        };
        let mut out = Vec::new();
        w.step(
            &template,
            &params,
            RetentionModel::Furmidge,
            DVec3::new(0.0, 0.0, -G),
            &motion,
            1e-3,
            0.0,
            &mut out,
        );
        assert_eq!(!out.is_empty(), shed, "at {} g", accel / G);
        if shed {
            assert_eq!(out[0].why, Release::Shed);
        }
    }
}

#[test]
fn the_leaf_springs_back_when_its_hanging_drop_lets_go() {
    // The single-leaf scene settled dry, then with a 30 mm^3 drop hanging
    // at its apex; water trickles into the drop until it drips. The apex
    // then rises (the pull is gone) and rings down to the unloaded rest.
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    let mut world = World::build(&scene, "single-leaf").unwrap();
    while world.time() < 2.0 {
        world.step_frame().unwrap();
    }
    let unloaded = world.leaf_apices()[0].z;
    let l = world.templates[0].params.length;
    world.leaves.water_mut(LeafId(0)).drops.push(LeafDrop {
        position: DVec2::new(0.995 * l, 0.0),
        velocity: DVec2::ZERO,
        volume: 30e-9,
        state: DropState::Hanging,
        travelled: 0.0,
    });
    while world.time() < 5.0 {
        world.step_frame().unwrap();
    }
    assert_eq!(world.events.drips, 0, "it dripped before the trickle");
    let loaded = world.leaf_apices()[0].z;
    let dt = world.frame_dt() / scene.steps_per_frame() as f64;
    // A trickle of 4.8 mm^3/s.
    let trickle = 4.8e-9;
    while world.events.drips == 0 && world.time() < 15.0 {
        if let Some(d) = world.leaves.water_mut(LeafId(0)).drops.first_mut() {
            d.volume += trickle * dt;
        }
        world.step(dt).unwrap();
    }
    assert_eq!(world.events.drips, 1, "it never dripped");
    let dripped = world.largest_hanging_mass;
    let before = world.leaf_apices()[0].z;
    let released = world.time();
    let mut z = Vec::new();
    while world.time() < released + 4.0 {
        world.step(dt).unwrap();
        z.push(world.leaf_apices()[0].z);
    }
    let peak = z.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x));
    let end = z[z.len() - 1];
    let late = &z[z.len() * 3 / 4..];
    let swing = late.iter().fold(0.0f64, |m, x| m.max((x - end).abs()));
    eprintln!(
        "apex z: {:.3} mm dry, {:.3} mm with 30 mg hanging, {:.3} mm as {:.1} mg let go; then up to {:.3} mm, resting at {:.3} mm (last second's swing {:.4} mm)",
        unloaded * 1e3,
        loaded * 1e3,
        before * 1e3,
        dripped * 1e6,
        peak * 1e3,
        end * 1e3,
        swing * 1e3
    );
    let sag = unloaded - before;
    assert!(sag > 1e-4, "the hanging drop did not load the leaf");
    assert!(peak > end, "no overshoot: it should ring");
    assert!(
        (end - unloaded).abs() < 0.05 * sag,
        "it did not come back to the dry rest"
    );
    assert!(swing < 0.1 * (peak - end));
}

#[test]
fn ten_seconds_of_default_rain_balance_and_show_every_behaviour() {
    // The default scene at its default rain for 10 s: impacts, merges, at
    // least one drip, a wet trace on every leaf that caught water, and the
    // ledger balanced to rounding at every frame.
    let mut scene: Scene = builtin("default").unwrap();
    scene.simulation.duration = 10.0;
    let mut world = World::build(&scene, "default").unwrap();
    let dir = std::env::temp_dir().join(format!("rainbough-water-{}", std::process::id()));
    let opts = rainbough::run::RunOptions {
        out_dir: dir.clone(),
        obj_every: 0,
        pov: false,
        gltf: false,
        gltf_wet_textures: false,
        usd: false,
        preview: None,
        checkpoint_every: 0.0,
    };
    let (s, _) = rainbough::run::run(&mut world, &opts, |_, _| {}).unwrap();
    let e = s.events;
    eprintln!(
        "{} impacts, {} merges, {} drips, {} shed; largest hanging {:.1} mg; ledger residual {:.1e}",
        e.impacts,
        e.merges,
        e.drips,
        e.shed,
        s.largest_hanging_mass_kg * 1e6,
        s.ledger_max_residual
    );
    assert!(e.impacts > 0 && e.merges > 0 && e.drips >= 1);
    assert!(s.ledger_max_residual < 1e-12);
    for (i, l) in s.leaf_water.iter().enumerate() {
        if l.caught > 0 {
            assert!(l.wet_cells > 0, "leaf {i} caught water but shows no trace");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn water_input_errors_name_the_field() {
    for (text, field) in [
        (
            "[water]\ncontact_angle_deg = 180.0\n",
            "water.contact_angle_deg",
        ),
        (
            "[water]\ncontact_angle_deg = 0.0\n",
            "water.contact_angle_deg",
        ),
        ("[water]\ntail_ratio = 1.5\n", "water.tail_ratio"),
        ("[water]\nfriction = -0.1\n", "water.friction"),
        (
            "[water]\nhydrophilic_force = -1.0\n",
            "water.hydrophilic_force",
        ),
        (
            "[water]\nsurface_tension = -0.07\n",
            "water.surface_tension",
        ),
        (
            "[water]\nedge_contact_radius = 0.0\n",
            "water.edge_contact_radius",
        ),
        ("[[leaves]]\nresolution = 8192\n", "leaves[0].resolution"),
    ] {
        let scene = Scene::from_toml(text, "w.toml").unwrap();
        let msg = World::build(&scene, "w.toml").err().unwrap().to_string();
        assert!(msg.contains(field) && msg.contains("w.toml"), "{msg}");
    }
}

/// The maps kept up to date frame by frame (tiles, redone only where the
/// water is or was) must hold exactly what building them from scratch
/// gives: heights and normals bit for bit, and wetness to `f32` rounding.
#[test]
fn maps_kept_up_to_date_match_maps_built_from_scratch() {
    let mut scene: Scene = builtin("default").unwrap();
    scene.rain.peak_rain_rate_mm_h = 80.0;
    let mut world = World::build(&scene, "default").unwrap();
    let (mut cells, mut wet_cells, mut worst_wet) = (0usize, 0usize, 0.0f64);
    for frame in 0..150 {
        world.step_frame().unwrap();
        if frame % 10 != 9 {
            continue;
        }
        let now = world.time();
        for (k, maps) in world.leaves.all_maps().iter().enumerate() {
            let water = &world.leaves.waters()[k];
            let template = &world.templates[world.leaves[LeafId::new(k)].template];
            let n = template.params.resolution;
            let (h, normals) = water.height_map(template, &world.scene.water);
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(maps.height(i, j), h[j * n + i], "leaf {k} cell ({i}, {j})");
                    assert_eq!(
                        maps.normal(i, j),
                        normals[j * n + i],
                        "leaf {k} cell ({i}, {j})"
                    );
                    let w = water.wetness(template, &world.scene.water, i, j, now);
                    let e = (f64::from(maps.wetness(i, j)) - w).abs();
                    worst_wet = worst_wet.max(e);
                    assert!(e <= 1e-6, "leaf {k} cell ({i}, {j}): {e}");
                    cells += 1;
                    wet_cells += usize::from(w > 0.0);
                }
            }
        }
    }
    eprintln!("{cells} cells compared, {wet_cells} wet; worst wetness error {worst_wet:.2e}");
    assert!(wet_cells > 100, "the rain wetted only {wet_cells} cells");
}

/// Two 10 mm^3 drops side by side on a level leaf, centres `gap` times the
/// sum of their spheres' radii apart; stepped for one second under
/// `retention`. Returns the drops left and the merges.
fn neighbours(params: &WaterParams, retention: RetentionModel, gap: f64) -> (Vec<LeafDrop>, u64) {
    let template = leaf(0.0, 0.0);
    let volume = 1e-8;
    let r = rainbough::water::drop::sphere_radius(volume, params.theta());
    let x = 0.5 * template.params.length;
    let mut w = LeafWater::default();
    w.drops = vec![
        drop_at(x - gap * r, 0.0, volume),
        drop_at(x + gap * r, 0.0, volume),
    ];
    let (mut out, mut merges) = (Vec::new(), 0);
    let dt = 1e-3;
    for k in 0..1000 {
        let c = w.step(
            &template,
            params,
            retention,
            tilted(0.0),
            &LeafMotion::default(),
            dt,
            k as f64 * dt,
            &mut out,
        );
        merges += c.merges;
    }
    (w.drops.clone(), merges)
}

#[test]
fn neighbouring_drops_attract_within_the_reach_of_their_spheres() {
    // SPEC.md "Merging": H(d) = -ln(d / (R1 + R2)) for d <= R1 + R2. On a
    // level leaf of small hysteresis (61/59 degrees: Furmidge's force on a
    // 10 mm^3 drop is 1.5e-5 N) the pull, 9.7e-4 N times H, wins from
    // afar: drops at 0.95 (R1 + R2) run together and merge, keeping their
    // volume. Beyond R1 + R2 nothing pulls and they stay where they are.
    // Under the paper's constant H the same holds with H = 1e-5 N.
    let slippery = WaterParams {
        advancing_angle_deg: 61.0,
        receding_angle_deg: 59.0,
        hydrophilic_force: 1e-5,
        ..WaterParams::default()
    };
    for retention in [RetentionModel::Furmidge, RetentionModel::Constant] {
        let (inside, merges) = neighbours(&slippery, retention, 0.95);
        eprintln!(
            "{retention:?}, 0.95 (R1 + R2): {merges} merge(s), {} drop(s)",
            inside.len()
        );
        assert_eq!((merges, inside.len()), (1, 1), "{retention:?}");
        assert!((inside[0].volume / 2e-8 - 1.0).abs() < 1e-12);
        let (outside, merges) = neighbours(&slippery, retention, 1.05);
        assert_eq!((merges, outside.len()), (0, 2), "{retention:?}");
        assert!(
            outside
                .iter()
                .all(|d| d.state == DropState::Resting && d.velocity == DVec2::ZERO),
            "{retention:?}: {outside:?}"
        );
    }
    // On the default 70/50 degree leaf the pull at 0.9 (R1 + R2), 0.66
    // gamma a, loses to Furmidge's 0.94 gamma a: the drops wait, as
    // drops on real leaves do until they touch.
    let (sticky, merges) = neighbours(&WaterParams::default(), RetentionModel::Furmidge, 0.9);
    assert_eq!((merges, sticky.len()), (0, 2));
    // Off, nothing pulls even on the slippery leaf.
    let off = WaterParams {
        attraction: 0.0,
        ..slippery
    };
    let (apart, merges) = neighbours(&off, RetentionModel::Furmidge, 0.95);
    assert_eq!((merges, apart.len()), (0, 2));
}

#[test]
fn the_attraction_is_equal_and_opposite() {
    // Newton's third law for the pair forces: the pulls on any set of
    // drops sum to zero, so the attraction moves no centre of mass.
    let mut w = LeafWater::default();
    w.drops = vec![
        drop_at(0.030, 0.000, 1e-8),
        drop_at(0.034, 0.001, 5e-9),
        drop_at(0.0325, -0.003, 2e-8),
    ];
    let pull = w.attraction(&WaterParams::default());
    let sum: DVec2 = pull.iter().copied().sum();
    let scale: f64 = pull.iter().map(|p| p.length()).sum();
    eprintln!("pulls {pull:?}, sum {sum:?}");
    assert!(scale > 0.0, "the drops are within reach");
    assert!(sum.length() < 1e-12 * scale);
}
