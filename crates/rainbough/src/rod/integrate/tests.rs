//! One step of each implicit scheme against the equations that define
//! it, evaluated with the system's own forces at the new state.

use super::*;
use crate::bench::rod::{CantileverConfig, CantileverMode, build_cantilever, set_first_mode_shape};

/// A 20-element cantilever under gravity, swinging in its first mode.
fn swinging(integrator: Integrator) -> RodSystem {
    let cfg = CantileverConfig::new(CantileverMode::Freq, 20, integrator);
    let (mut sys, _) = build_cantilever(&cfg).unwrap();
    set_first_mode_shape(&mut sys, &cfg).unwrap();
    // Give it speed as well as shape, so damping and the velocity
    // terms take part.
    let v: Vec<DVec3> = sys
        .positions()
        .iter()
        .zip(sys.rest_positions.iter())
        .map(|(p, r)| 50.0 * (*p - *r))
        .collect();
    let x = sys.positions().to_vec();
    sys.set_state(&x, &v).unwrap();
    sys
}

/// `|M (v1 - v_ref) - c f(x1, v1)|` over `|c f(x1, v1)|`, largest over
/// the free nodes.
fn residual(sys: &mut RodSystem, v_ref: &[DVec3], c: f64) -> f64 {
    let mut f = Vec::new();
    sys.total_forces(&mut f);
    let scale = f.iter().map(|v| (c * *v).length()).fold(0.0, f64::max);
    (0..f.len())
        .filter(|&i| sys.inv_masses[i] != 0.0)
        .map(|i| (sys.masses[i] * (sys.velocities[i] - v_ref[i]) - c * f[i]).length())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn a_backward_euler_step_solves_its_equation() {
    // x1 = x0 + h v1 and M (v1 - v0) = h f(x1, v1), to the accuracy
    // of one Newton step on a mildly nonlinear system: relative to
    // h f, the residual (the linearisation error) falls faster than h
    // (measured: 8.7e-4 at 1 ms, 3.3e-5 at 0.1 ms).
    for h in [1e-3, 1e-4] {
        let mut sys = swinging(Integrator::BackwardEuler);
        let (x0, v0) = (sys.positions().to_vec(), sys.velocities().to_vec());
        sys.step(h).unwrap();
        for i in 0..x0.len() {
            let expect = x0[i] + h * sys.velocities[i];
            assert!(
                (sys.positions[i] - expect).length() < 1e-12,
                "x1 = x0 + h v1"
            );
        }
        let r = residual(&mut sys, &v0, h);
        eprintln!("backward Euler, h = {h:e}: relative residual {r:.2e}");
        assert!(r < 2e-3, "h = {h}: residual {r}");
    }
}

#[test]
fn a_bdf2_step_solves_its_equation() {
    // After a first (backward Euler) step: x2 = (4 x1 - x0) / 3 + c v2
    // and M (v2 - (4 v1 - v0) / 3) = c f(x2, v2), c = 2 h / 3.
    let h = 1e-4;
    let mut sys = swinging(Integrator::Bdf2);
    let (x0, v0) = (sys.positions().to_vec(), sys.velocities().to_vec());
    sys.step(h).unwrap();
    let (x1, v1) = (sys.positions().to_vec(), sys.velocities().to_vec());
    sys.step(h).unwrap();
    let c = 2.0 * h / 3.0;
    for i in 0..x0.len() {
        if sys.inv_masses[i] == 0.0 {
            continue;
        }
        let expect = (4.0 * x1[i] - x0[i]) / 3.0 + c * sys.velocities[i];
        assert!((sys.positions[i] - expect).length() < 1e-12, "node {i}");
    }
    let v_ref: Vec<DVec3> = (0..v0.len()).map(|i| (4.0 * v1[i] - v0[i]) / 3.0).collect();
    let r = residual(&mut sys, &v_ref, c);
    eprintln!("BDF2, h = {h:e}: relative residual {r:.2e}");
    assert!(r < 2e-3, "residual {r}");
}

/// A petiole (4.4 cm, radius 0.8 mm, 4 prisms) carrying a leaf-like
/// plate of 0.3 g, the plate and the petiole's tip ring spun about the
/// petiole's axis at `omega` rad/s, as a heavy drop on the edge of a
/// small leaf spins it.
fn spun_leaf(integrator: Integrator, omega: f64) -> RodSystem {
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 4, integrator);
    (cfg.length, cfg.radius) = (0.044, 0.8e-3);
    let (mut sys, tip) = build_cantilever(&cfg).unwrap();
    let ring = sys.ring_nodes(tip).unwrap().map(|n| n.0 as usize);
    let centre = ring.iter().map(|&i| sys.positions[i]).sum::<DVec3>() / 3.0;
    let axis = (centre - sys.positions[0]).normalize();
    let side = axis.any_orthonormal_vector();
    let plate = [
        (centre + 0.03 * axis, 1e-4),
        (centre + 0.015 * axis + 0.012 * side, 1e-4),
        (centre + 0.015 * axis - 0.012 * side, 1e-4),
    ];
    let stiffest = sys.springs.stiffness.iter().copied().fold(0.0, f64::max);
    let nodes = sys
        .add_rigid_attachment(tip, RodId(0), &plate, 10.0 * stiffest)
        .unwrap();
    let x = sys.positions().to_vec();
    let mut v = vec![DVec3::ZERO; x.len()];
    for i in ring.into_iter().chain(nodes.iter().map(|n| n.0 as usize)) {
        let arm = x[i] - centre;
        v[i] = omega * axis.cross(arm - axis * arm.dot(axis));
    }
    sys.set_state(&x, &v).unwrap();
    sys
}

#[test]
fn a_step_that_overstrains_a_spring_is_taken_again_in_halves() {
    // A plate spun at 1500 rad/s turns through 6 rad in one step of
    // 1/240 s: one linearised step stretches it
    // along the chords, past the 50 % limit. Refined, the step goes
    // through, ends within the limit, and (being implicit) takes
    // energy out rather than putting it in. Measured against 64 plain
    // steps of h / 64 (which never refine): the plate's corner ends
    // 1.6 cm from there after a travel of 2 cm, so the motion of such
    // a step is robust but not accurate; what the refinement buys is a
    // run that goes on.
    let (h, omega) = (1.0 / 240.0, 1500.0);
    for integrator in [
        Integrator::BackwardEuler,
        Integrator::Bdf2,
        Integrator::Ros2,
        Integrator::Ros34,
    ] {
        let mut coarse = spun_leaf(integrator, omega);
        let before = coarse.energy().total();
        let stats = coarse.step(h).unwrap();
        let mut fine = spun_leaf(integrator, omega);
        let mut fine_refined = 0;
        for _ in 0..64 {
            fine_refined += fine.step(h / 64.0).unwrap().refined;
        }
        let strain = coarse.springs.max_strain(coarse.positions());
        let after = coarse.energy().total();
        let x0 = spun_leaf(integrator, omega).positions().to_vec();
        let n = x0.len();
        let travel = (fine.positions[n - 1] - x0[n - 1]).length();
        let gap = (coarse.positions[n - 1] - fine.positions[n - 1]).length();
        eprintln!(
            "{}: {} refinements, {} substeps, strain {strain:.3}, energy {before:.3e} -> {after:.3e} J, \
             plate corner travel {travel:.2e} m, gap to the fine run {gap:.2e} m",
            integrator.name(),
            stats.refined,
            stats.substeps
        );
        assert!(stats.refined > 0, "the step was not refined");
        assert_eq!(fine_refined, 0, "the fine steps refined");
        // Well inside the limit, not just under it (measured 0.012).
        assert!(strain < 0.1, "strain {strain}");
        assert!(after <= before, "energy {before} -> {after}");
    }
}

#[test]
fn a_step_within_the_limit_is_not_refined() {
    // The swinging cantilever at a frame-size step: nothing to refine.
    for integrator in [Integrator::Bdf2, Integrator::Ros2, Integrator::Ros34] {
        let mut sys = swinging(integrator);
        for _ in 0..10 {
            let stats = sys.step(1.0 / 30.0).unwrap();
            assert_eq!((stats.refined, stats.substeps), (0, 1));
        }
    }
}

#[test]
fn ros34s_stability_function_is_third_order_l_stable_and_a_stable() {
    // R(z) = 1 + z sum_k beta_k (1 - gamma z)^-k, from the weights the
    // step uses, against e^z (complex arithmetic by hand: z = x + i y).
    use super::{ROS34_GAMMA, ros34_weights};
    let beta = ros34_weights(ROS34_GAMMA);
    let r = |x: f64, y: f64| -> (f64, f64) {
        // w = 1 / (1 - gamma z).
        let (a, b) = (1.0 - ROS34_GAMMA * x, -ROS34_GAMMA * y);
        let d = a * a + b * b;
        let w = (a / d, -b / d);
        let (mut p, mut sum) = ((1.0, 0.0), (0.0, 0.0));
        for bk in beta {
            p = (p.0 * w.0 - p.1 * w.1, p.0 * w.1 + p.1 * w.0);
            sum = (sum.0 + bk * p.0, sum.1 + bk * p.1);
        }
        (1.0 + x * sum.0 - y * sum.1, x * sum.1 + y * sum.0)
    };
    // Third order: the error against e^z falls by 2^4 = 16 as z halves.
    let error = |y: f64| {
        let (re, im) = r(0.0, y);
        (re - y.cos()).hypot(im - y.sin())
    };
    for y in [0.4, 0.2, 0.1] {
        let ratio = error(y) / error(y / 2.0);
        assert!((14.0..18.0).contains(&ratio), "{y}: {ratio}");
    }
    // L-stable: R vanishes at infinity (as 1 / z).
    let (re, im) = r(-1e8, 0.0);
    assert!(re.hypot(im) < 1e-6, "R(-1e8) = {re} + {im} i");
    // A-stable: |R| <= 1 on the imaginary axis (its pole is at 1 / gamma
    // > 0); and an 8 Hz mode at one step of 1/60 s loses under 0.001 of
    // damping ratio to it.
    for k in 0..=4000 {
        let y = 10f64.powf(-3.0 + 9.0 * k as f64 / 4000.0);
        let (re, im) = r(0.0, y);
        assert!(re.hypot(im) <= 1.0 + 1e-12, "|R({y} i)| = {}", re.hypot(im));
    }
    let y = 2.0 * std::f64::consts::PI * 8.0 / 60.0;
    let (re, im) = r(0.0, y);
    let zeta = -re.hypot(im).ln() / im.atan2(re);
    assert!((0.0..0.001).contains(&zeta), "{zeta}");
}

#[test]
fn the_step_matrix_factors_and_leaves_the_steps_as_they_were() {
    // A ROS34 step, `step_matrix`, a second step: the same bits and the
    // same step statistics as two steps alone (the assembly it runs must
    // not consume the lengths the first step left for the second, whose
    // strain the second step would otherwise report again).
    let h = 1e-3;
    let mut plain = swinging(Integrator::Ros34);
    let mut probed = swinging(Integrator::Ros34);
    plain.step(h).unwrap();
    probed.step(h).unwrap();
    let lengths_current = probed.lengths_current;
    let c = ROS34_GAMMA * h;
    let m = probed.step_matrix(c);
    assert_eq!(probed.lengths_current, lengths_current);
    assert_eq!(plain.step(h).unwrap(), probed.step(h).unwrap());
    assert_eq!(plain.positions(), probed.positions());
    assert_eq!(plain.velocities(), probed.velocities());
    // The layout it promises: per column, rows sorted and at most the
    // column, the diagonal last.
    let n = m.nodes.len();
    assert_eq!(m.col_ptr.len(), n + 1);
    for j in 0..n {
        let rows = &m.row_index[m.col_ptr[j]..m.col_ptr[j + 1]];
        assert!(rows.windows(2).all(|w| w[0] < w[1]), "column {j}: {rows:?}");
        assert_eq!(rows.last(), Some(&j), "column {j}: the diagonal last");
    }
    // Its diagonal blocks are the nodes' masses plus positive stiffness
    // and damping terms, and it factors: the matrix is symmetric positive
    // definite, as every implicit step needs.
    for (j, &node) in m.nodes.iter().enumerate() {
        let diagonal = m.blocks[m.col_ptr[j + 1] - 1];
        for a in 0..3 {
            assert!(diagonal.col(a)[a] > probed.masses[node], "block {j}");
        }
    }
    let mut ldl = crate::rod::BlockLdl::symbolic(n, &m.col_ptr, &m.row_index);
    assert!(ldl.factor(&m.col_ptr, &m.row_index, &m.blocks).is_ok());
}

#[test]
fn the_step_matrix_before_any_step_has_the_damping_of_one() {
    // Damping is derived from the materials on first need; before the
    // first step the matrix must already hold it, as the step's does:
    // a cantilever with dashpots along its springs.
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 20, Integrator::Ros34);
    cfg.material.damping_ratio = 0.05;
    cfg.material.damping_model = Some(crate::rod::DampingModel::AlongSprings);
    let c = ROS34_GAMMA * 1e-3;
    let (mut fresh, _) = build_cantilever(&cfg).unwrap();
    let before = fresh.step_matrix(c);
    let (mut damped, _) = build_cantilever(&cfg).unwrap();
    damped.ensure_damping();
    assert!(
        before == damped.step_matrix(c),
        "the matrix before the first step lacks the damping"
    );
    let (mut undamped, _) = build_cantilever(&CantileverConfig::new(
        CantileverMode::Freq,
        20,
        Integrator::Ros34,
    ))
    .unwrap();
    assert!(
        before != undamped.step_matrix(c),
        "the dashpots are in the damped cantilever's matrix"
    );
}
