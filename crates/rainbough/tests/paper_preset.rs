//! The paper preset's own paths (SPEC.md section 9), each against the
//! expectation its formula gives: the drop-count schedule and its
//! perturbation, the constant hydrophilic force H, the pressure scaled by
//! phi = d / L, the slope height omega = lambda^kappa, mass-proportional
//! damping under the paper's (symplectic) Euler, and that integrator on a
//! Table 1 scene.

use std::path::Path;

use glam::{DVec2, DVec3};
use rainbough::bench::rod::{CantileverConfig, CantileverMode, run_cantilever};
use rainbough::leaf::{LeafParams, LeafTemplate};
use rainbough::rain::{DragModel, Rain, RainParams, Schedule};
use rainbough::rod::{DampingModel, Integrator};
use rainbough::scene::builtin::builtin;
use rainbough::scene::{Preset, PressureModel, RetentionModel};
use rainbough::water::drop::{cap_height, sphere_radius};
use rainbough::water::{DropState, LeafDrop, LeafMotion, LeafWater, WATER_DENSITY, WaterParams};
use rainbough::world::World;

const G: f64 = 9.81;

fn flat_leaf(resolution: usize) -> LeafTemplate {
    let params = LeafParams {
        fold_deg: 0.0,
        curl: 0.0,
        resolution,
        ..LeafParams::default()
    };
    LeafTemplate::new(&params, Path::new(".")).unwrap()
}

fn resting(x: f64, y: f64, volume: f64) -> LeafDrop {
    LeafDrop {
        position: DVec2::new(x, y),
        velocity: DVec2::ZERO,
        volume,
        state: DropState::Resting,
        travelled: 0.0,
    }
}

fn drop_count_rain(perturbation: f64, seed: u64) -> Rain {
    let params = RainParams {
        schedule: Some(Schedule::DropCount),
        peak_drops_per_s: 400.0,
        peak_time: 5.0,
        spread: 2.0,
        perturbation,
        ..RainParams::default()
    };
    let lo = DVec3::new(-0.1, -0.1, 0.0);
    let hi = DVec3::new(0.1, 0.1, 0.1);
    Rain::new(&params, Schedule::DropCount, DragModel::None, lo, hi, seed).0
}

#[test]
fn the_drop_count_schedule_spawns_the_normal_curve() {
    // Without perturbation the expected count over [t0, t1] is the integral
    // of 400 exp(-(t - 5)^2 / 8) drops per second; the spawned count is
    // Poisson about it, within 4 standard deviations.
    let mut rain = drop_count_rain(0.0, 3);
    let dt = 1.0 / 240.0;
    for (t0, t1) in [(1.0, 3.0), (4.0, 6.0), (7.0, 8.0)] {
        let (mut count, mut expected) = (0u64, 0.0);
        let mut t = t0;
        while t < t1 - 1e-9 {
            count += rain.spawn(t, dt).count;
            expected += 400.0 * rain.params.curve(t + 0.5 * dt) * dt;
            t += dt;
        }
        let sigma = expected.sqrt();
        eprintln!("[{t0}, {t1}] s: {count} drops, expected {expected:.1} +- {sigma:.1}");
        assert!((count as f64 - expected).abs() < 4.0 * sigma);
    }
}

#[test]
fn the_perturbation_stays_within_its_amplitude_and_repeats_with_its_seed() {
    // rate = peak curve(t) (1 + p s(t)), s a seeded signal in [-1, 1]
    // linear between knots: the ratio to the curve stays in [1 - p, 1 + p],
    // its long-run mean is 1 (knots uniform in [-1, 1]: mean 0, standard
    // error 0.58 / sqrt(knots)), the same seed gives the same rates and
    // another seed others.
    let p = 0.2;
    let (mut a, mut b, mut c) = (
        drop_count_rain(p, 11),
        drop_count_rain(p, 11),
        drop_count_rain(p, 12),
    );
    let (mut sum, mut n, mut differs) = (0.0, 0usize, false);
    let mut t = 0.0;
    while t < 200.0 {
        let rate = a.rate_at(t);
        assert_eq!(rate.to_bits(), b.rate_at(t).to_bits());
        differs |= rate != c.rate_at(t);
        if a.params.curve(t) > 1e-12 {
            let ratio = rate / (400.0 * a.params.curve(t));
            assert!(
                (1.0 - p - 1e-9..=1.0 + p + 1e-9).contains(&ratio),
                "{t}: {ratio}"
            );
            sum += ratio;
            n += 1;
        }
        t += 0.05;
    }
    let mean = sum / n as f64;
    // Only where the curve is above 1e-12 counts (about 20 s, 40 knots):
    // 4 standard errors of the knots' mean, 4 * 0.2 * 0.58 / sqrt(40) =
    // 0.07.
    eprintln!("mean ratio {mean:.4} over {n} samples");
    assert!((mean - 1.0).abs() < 0.07, "{mean}");
    assert!(differs);
}

/// Whether a resting drop of `volume` starts to slide in one step on a
/// leaf tilted apex-down by `deg`, under the constant H.
fn slides_under_constant_h(params: &WaterParams, deg: f64, volume: f64) -> bool {
    let template = flat_leaf(128);
    let a = deg.to_radians();
    let gravity = DVec3::new(G * a.sin(), 0.0, -G * a.cos());
    let mut w = LeafWater::default();
    w.drops
        .push(resting(0.4 * template.params.length, 0.0, volume));
    let mut out = Vec::new();
    w.step(
        &template,
        params,
        RetentionModel::Constant,
        gravity,
        &LeafMotion::default(),
        1e-3,
        0.0,
        &mut out,
    );
    w.drops[0].state == DropState::Moving
}

#[test]
fn under_the_constant_h_a_drop_slides_past_its_critical_slope() {
    // m g sin(a) > H + mu m g cos(a): with H = 1e-4 N, mu = 0.05 and a
    // 20 mm^3 drop (m g = 1.96e-4 N) the critical slope solves
    // sin a - 0.05 cos a = 0.510, a = 33.5 degrees.
    let params = WaterParams::default();
    let volume = 20e-9;
    let mg = WATER_DENSITY * volume * G;
    let (h, mu) = (params.hydrophilic_force, params.friction);
    // Solve sin a - mu cos a = H / mg by bisection.
    let (mut lo, mut hi) = (0.0f64, 90.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let r = mid.to_radians();
        if mg * r.sin() - mu * mg * r.cos() > h {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    eprintln!("critical slope {lo:.2} degrees");
    assert!(!slides_under_constant_h(&params, lo - 0.5, volume));
    assert!(slides_under_constant_h(&params, lo + 0.5, volume));
}

#[test]
fn the_papers_pressure_is_minus_g2_scaled_by_phi_capped() {
    // P = -G2 applied at the drop, scaled by phi = d / L capped at phi_t =
    // 0.8: on a level leaf a resting drop presses with phi m g.
    let template = flat_leaf(128);
    let params = WaterParams::default();
    let length = template.params.length;
    let volume = 10e-9;
    let mg = WATER_DENSITY * volume * G;
    for x in [0.25, 0.5, 0.79, 0.95] {
        let mut w = LeafWater::default();
        w.drops.push(resting(x * length, 0.0, volume));
        let f = w.forces(
            &template,
            &params,
            PressureModel::Paper,
            RetentionModel::Constant,
            DVec3::new(0.0, 0.0, -G),
            &LeafMotion::default(),
        );
        let phi = x.min(params.phi_cap);
        let expected = DVec3::new(0.0, 0.0, -phi * mg);
        eprintln!("d / L = {x}: force {:?}, phi m g {:?}", f[0].1, expected);
        assert!((f[0].1 - expected).length() < 1e-12 * mg);
    }
}

#[test]
fn the_slope_height_scales_each_cell_by_lambda_to_the_kappa() {
    // omega = lambda^kappa, kappa = sqrt(r^2 - r1^2) / r the cosine between
    // the leaf's normal and the cap's: the height map holds the integral of
    // lambda^kappa h'(r1) over the footprint, within 2 % (the grid's
    // sampling of the cap's edge, as for the constant omega), and the cell
    // at the centre is lambda h'(0) there.
    let n = 512;
    let template = flat_leaf(n);
    let params = WaterParams {
        slope_height: true,
        ..WaterParams::default()
    };
    let volume = 20e-9;
    let theta = params.theta();
    let r = sphere_radius(volume, theta);
    let a = r * theta.sin();
    let lambda = params.height_base;
    // Quadrature of 2 pi r1 lambda^kappa h'(r1) over [0, a].
    let steps = 100_000;
    let expected: f64 = (0..steps)
        .map(|k| {
            let r1 = (k as f64 + 0.5) * a / steps as f64;
            let kappa = (r * r - r1 * r1).sqrt() / r;
            2.0 * std::f64::consts::PI * r1 * lambda.powf(kappa) * cap_height(volume, theta, r1) * a
                / steps as f64
        })
        .sum();
    let p = &template.params;
    // The centre of a cell, so that one cell samples r1 near 0.
    let (cx, cy) = (p.length / n as f64, p.width / n as f64);
    let (i0, j0) = (200usize, n / 2 + 10);
    let q = DVec2::new(
        (i0 as f64 + 0.5) * cx,
        (j0 as f64 + 0.5) * cy - 0.5 * p.width,
    );
    let mut w = LeafWater::default();
    w.drops.push(resting(q.x, q.y, volume));
    let (h, _) = w.height_map(&template, &params);
    let integral: f64 = h.iter().map(|x| f64::from(*x) * cx * cy).sum();
    eprintln!(
        "slope height: map holds {:.3} mm^3, lambda^kappa h' integrates to {:.3} mm^3",
        integral * 1e9,
        expected * 1e9
    );
    assert!((integral / expected - 1.0).abs() < 0.02);
    let centre = f64::from(h[j0 * n + i0]);
    let peak = lambda * cap_height(volume, theta, 0.0);
    assert!((centre / peak - 1.0).abs() < 1e-6, "{centre} vs {peak}");
}

#[test]
fn mass_damping_under_the_papers_euler_decays_at_its_ratio() {
    // The paper's diagonal damping D = 2 zeta omega_ref M: the free
    // vibration's logarithmic decrement gives zeta back. Symplectic Euler
    // adds no damping of its own below its stability limit, so the ratio
    // measured is the material's, 0.05, within 10 %.
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 20, Integrator::SymplecticEuler);
    cfg.material.damping_ratio = 0.05;
    cfg.material.damping_model = Some(DampingModel::Mass);
    let r = run_cantilever(&cfg).unwrap();
    let z = r.damping_ratio.unwrap();
    eprintln!(
        "symplectic Euler, mass damping 0.05: measured {z:.4}, f1 {:.3} Hz",
        r.value
    );
    assert!((z / 0.05 - 1.0).abs() < 0.1, "{z}");
}

#[test]
fn a_table1_scene_under_the_papers_integrator_holds_still_and_takes_rain() {
    // Table 1's scene 2 as the paper ran it (symplectic Euler, mass
    // damping, back springs 0.5): sag-free and dry, nothing moves faster
    // than 1 mm/s over 0.2 s; in its rain it stays finite and catches
    // drops.
    let mut dry = builtin("table1-2").unwrap();
    assert_eq!(dry.preset, Preset::Paper);
    dry.rain.enabled = false;
    let mut world = World::build(&dry, "table1-2").unwrap();
    assert_eq!(world.model.integrator, Integrator::SymplecticEuler);
    let mut fastest = 0.0f64;
    while world.time() < 0.2 {
        world.step_frame().unwrap();
        fastest = fastest.max(world.max_speed());
    }
    eprintln!("table1-2, paper preset, dry: fastest node {fastest:.2e} m/s");
    assert!(fastest < 1e-3);
    let mut wet = builtin("table1-2").unwrap();
    wet.rain.peak_time = 0.0;
    let mut world = World::build(&wet, "table1-2").unwrap();
    while world.time() < 0.5 {
        world.step_frame().unwrap();
    }
    eprintln!(
        "table1-2 in rain: {} impacts, {} drops on leaves",
        world.events.impacts,
        world.leaves.drop_count()
    );
    assert!(world.events.impacts > 0);
    assert!(world.max_speed().is_finite());
}
