//! Tapered and forked rods: beam theory with a varying section, and a
//! branched system that settles to a still rest.
//!
//! Physics: the tip deflection of a cantilever with bending stiffness
//! EI(x) under a distributed load q(x) is, by the unit-load method
//! (Timoshenko and Gere), `w = int_0^L M(x) (L - x) / EI(x) dx` with
//! `M(x) = int_x^L q(s) (s - x) ds`. Here it is integrated numerically
//! (Simpson, 4000 intervals, far finer than the rod), independently of the
//! spring model. A branched elastic system under gravity with damping has
//! one static equilibrium and must come to rest there without drift.

use glam::DVec3;
use rainbough::rod::{DampingModel, Integrator, RodMaterial, RodParams, RodSpec, RodSystem};
use std::f64::consts::PI;

fn material() -> RodMaterial {
    RodMaterial {
        youngs_modulus: 1.0e9,
        poisson_ratio: 0.5,
        density: 900.0,
        damping_ratio: 0.5,
        damping_model: Some(DampingModel::Mass),
        ..RodMaterial::default()
    }
}

fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn tapered_cantilever_sags_as_beam_theory_says() {
    let (l, r0, r1, g) = (0.4, 4e-3, 1.5e-3, 9.81);
    let m = material();
    let radius = |x: f64| r0 + (r1 - r0) * x / l;
    let q = |x: f64| m.density * g * PI * radius(x).powi(2);
    let ei = |x: f64| m.youngs_modulus * PI * radius(x).powi(4) / 4.0;
    let moment = |x: f64| simpson(|s| q(s) * (s - x), x, l, 400);
    let reference = simpson(|x| moment(x) * (l - x) / ei(x), 0.0, l, 4000);

    let mut sys = RodSystem::new(RodParams::default()).unwrap();
    let skeleton: Vec<DVec3> = (0..=60).map(|i| DVec3::X * l * i as f64 / 60.0).collect();
    let rod = sys.add_rod(RodSpec::tapered(skeleton, r0, r1, m)).unwrap();
    let tip = *sys.rod(rod).unwrap().rings.last().unwrap();
    let z0 = sys.ring_frame(tip).unwrap().origin.z;
    for _ in 0..600 {
        sys.step(5e-3).unwrap();
    }
    let sag = z0 - sys.ring_frame(tip).unwrap().origin.z;
    let err = sag / reference - 1.0;
    eprintln!(
        "tapered sag {sag:.6e} m vs {reference:.6e} m ({:+.3} %)",
        err * 100.0
    );
    assert!(
        err.abs() < 0.03,
        "tapered sag {sag:.6e} m vs {reference:.6e} m ({:.2} %)",
        err * 100.0
    );
}

/// A branch (tapered, curved) with a child branch at a fork and a petiole
/// on the child, all one system under gravity.
fn forked_system(integrator: Integrator) -> (RodSystem, Vec<rainbough::rod::RodId>) {
    let params = RodParams {
        integrator,
        ..RodParams::default()
    };
    let mut sys = RodSystem::new(params).unwrap();
    let parent_skel: Vec<DVec3> = (0..=20)
        .map(|i| {
            let s = i as f64 / 20.0;
            DVec3::new(0.4 * s, 0.0, 0.05 * s * s)
        })
        .collect();
    let parent = sys
        .add_rod(RodSpec::tapered(parent_skel, 4e-3, 2e-3, material()))
        .unwrap();
    let fork = sys.rod(parent).unwrap().rings[10];
    let base = sys.ring_frame(fork).unwrap().origin;
    let dir = DVec3::new(1.0, 1.0, 0.5).normalize();
    let child_skel: Vec<DVec3> = (0..=10)
        .map(|i| base + dir * 0.2 * i as f64 / 10.0)
        .collect();
    let child = sys
        .add_rod(RodSpec::tapered(child_skel, 1.8e-3, 1.0e-3, material()).attached_to(fork))
        .unwrap();
    let tip = *sys.rod(child).unwrap().rings.last().unwrap();
    let base = sys.ring_frame(tip).unwrap().origin;
    let pdir = DVec3::new(0.3, -0.2, -1.0).normalize();
    let petiole_skel: Vec<DVec3> = (0..=6)
        .map(|i| base + pdir * 0.04 * i as f64 / 6.0)
        .collect();
    let petiole_mat = RodMaterial {
        youngs_modulus: 0.2e9,
        shear_modulus: Some(0.01e9),
        ..material()
    };
    let petiole = sys
        .add_rod(RodSpec::tapered(petiole_skel, 0.8e-3, 0.6e-3, petiole_mat).attached_to(tip))
        .unwrap();
    (sys, vec![parent, child, petiole])
}

#[test]
fn forked_rod_settles_without_drift() {
    let (mut sys, rods) = forked_system(Integrator::BackwardEuler);
    assert_eq!(sys.rods().len(), 3);
    // The child's root ring is the parent's ring: no duplicate nodes.
    assert_eq!(
        sys.rod(rods[1]).unwrap().rings[0],
        sys.rod(rods[0]).unwrap().rings[10]
    );
    for _ in 0..800 {
        sys.step(5e-3).unwrap();
    }
    let max_speed = sys
        .velocities()
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max);
    eprintln!("forked system after 4 s: max speed {max_speed:.3e} m/s");
    assert!(
        max_speed < 1e-7,
        "still moving at {max_speed:e} m/s after 4 s"
    );
    let settled = sys.positions().to_vec();
    for _ in 0..200 {
        sys.step(5e-3).unwrap();
    }
    let drift = sys
        .positions()
        .iter()
        .zip(&settled)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    eprintln!("forked system: drift {drift:.3e} m in the next second");
    assert!(drift < 1e-8, "drifted {drift:e} m in 1 s at rest");
    // It did sag: the petiole tip is lower than at rest.
    let tip = *sys.rod(rods[2]).unwrap().rings.last().unwrap();
    let drop = sys.ring_rest_frame(tip).unwrap().origin.z - sys.ring_frame(tip).unwrap().origin.z;
    assert!(drop > 1e-3, "petiole tip dropped only {drop:e} m");
}

#[test]
fn forked_rod_rest_is_the_same_under_symplectic_euler() {
    let settle = |integrator, dt: f64, steps| {
        let (mut sys, rods) = forked_system(integrator);
        for _ in 0..steps {
            sys.step(dt).unwrap();
        }
        let tip = *sys.rod(rods[2]).unwrap().rings.last().unwrap();
        sys.ring_frame(tip).unwrap().origin
    };
    let implicit = settle(Integrator::BackwardEuler, 5e-3, 600);
    let explicit = settle(Integrator::SymplecticEuler, 1e-2, 300);
    let gap = (implicit - explicit).length();
    eprintln!("forked rest: symplectic and backward Euler {gap:.3e} m apart");
    assert!(gap < 1e-5, "the two integrators settle {gap:e} m apart");
}

#[test]
fn an_impulse_changes_momentum_by_exactly_itself() {
    // Impacts (SPEC.md section 5, physical model) rely on this: an impulse
    // spread over free nodes with weights summing to one adds exactly its
    // own momentum.
    let mut sys = RodSystem::new(RodParams::default()).unwrap();
    let rod = sys
        .add_rod(RodSpec::straight(
            DVec3::ZERO,
            DVec3::X * 0.3,
            15,
            2.5e-3,
            material(),
        ))
        .unwrap();
    let momentum = |s: &RodSystem| -> DVec3 {
        (0..s.node_count())
            .map(|i| s.masses()[i] * s.velocities()[i])
            .sum()
    };
    let p0 = momentum(&sys);
    let weights = sys.prism_point_weights(rod, 7, 1, 0.3, 0.6).unwrap();
    let sum: f64 = weights.iter().map(|w| w.1).sum();
    assert!((sum - 1.0).abs() < 1e-15);
    let j = DVec3::new(0.0, 1e-4, -2e-4);
    let gained = sys.apply_impulse(&weights, j).unwrap();
    let p1 = momentum(&sys);
    assert!(
        ((p1 - p0) - j).length() < 1e-18,
        "impulse {j} changed momentum by {}",
        p1 - p0
    );
    // And the kinetic energy it reports is the one the nodes now carry.
    let ke = sys.energy().kinetic;
    assert!(
        (gained - ke).abs() < 1e-15 * ke.max(1.0),
        "{gained} vs {ke}"
    );
}

#[test]
fn raw_spring_constants_override_the_calibration() {
    use rainbough::rod::{RawSprings, SpringKind};
    let raw = RawSprings {
        ring: 5.0e5,
        longitudinal: 1.0e5,
        shear: 2.0e5,
        flexion: 3.0e4,
        node_radius: 2e-3,
    };
    let mut spec = RodSpec::straight(DVec3::ZERO, DVec3::X * 0.2, 8, 2.5e-3, material());
    spec.springs = Some(raw);
    let mut sys = RodSystem::new(RodParams::default()).unwrap();
    let rod = sys.add_rod(spec).unwrap();
    let springs = sys.springs();
    for s in 0..springs.len() {
        let want = match springs.kind[s] {
            SpringKind::RingEdge => raw.ring,
            SpringKind::Longitudinal => raw.longitudinal,
            SpringKind::Shear => raw.shear,
            SpringKind::Flexion => raw.flexion,
            SpringKind::Attachment => unreachable!("no attachments here"),
        };
        assert_eq!(springs.stiffness[s], want);
    }
    // The nodes sit at the given radius from the axis.
    let ring = sys.rod(rod).unwrap().rings[3];
    let f = sys.ring_frame(ring).unwrap();
    for n in sys.ring_nodes(ring).unwrap() {
        let d = (sys.positions()[n.0 as usize] - f.origin).length();
        assert!((d - raw.node_radius).abs() < 1e-12, "{d}");
    }
    // Negative constants are refused.
    let mut bad = RodSpec::straight(DVec3::ZERO, DVec3::X * 0.2, 8, 2.5e-3, material());
    bad.springs = Some(RawSprings { shear: -1.0, ..raw });
    let msg = sys.add_rod(bad).unwrap_err().to_string();
    assert!(msg.contains("springs.shear"), "{msg}");
}

#[test]
fn a_carried_mass_lowers_the_reference_frequency_as_rayleigh_says() {
    // Rayleigh, cantilever with a tip mass M: omega^2 = 3 EI / (L^3 (33/140 m + M)).
    let (l, r) = (0.05, 1e-3);
    let m_mat = material();
    let mut sys = RodSystem::new(RodParams::default()).unwrap();
    let rod = sys
        .add_rod(RodSpec::straight(
            DVec3::ZERO,
            DVec3::X * l,
            6,
            r,
            m_mat.clone(),
        ))
        .unwrap();
    let own = m_mat.density * PI * r * r * l;
    let tip = *sys.rod(rod).unwrap().rings.last().unwrap();
    let at = sys.ring_frame(tip).unwrap().origin + DVec3::X * 0.01;
    let carried = 10.0 * own;
    let points = [
        (at, carried / 2.0),
        (at + DVec3::new(-0.005, 0.004, 0.0), carried / 4.0),
        (at + DVec3::new(-0.005, -0.004, 0.0), carried / 4.0),
    ];
    sys.add_rigid_attachment(tip, rod, &points, 1e4).unwrap();
    sys.update_derived();
    let ei = m_mat.youngs_modulus * PI * r.powi(4) / 4.0;
    // The rod's own mass as lumped: the clamped half-ring at the root does
    // not move, so count only the free nodes' wood.
    let expected = (3.0 * ei / (l.powi(3) * (33.0 / 140.0 * own + carried))).sqrt();
    let got = sys.rod(rod).unwrap().reference_omega;
    assert!(
        (got / expected - 1.0).abs() < 0.05,
        "reference {got} rad/s vs Rayleigh {expected} rad/s"
    );
    // Nothing may be added once the system has stepped.
    sys.step(1e-3).unwrap();
    let err = sys
        .add_rod(RodSpec::straight(
            DVec3::Y,
            DVec3::Y + DVec3::X * l,
            4,
            r,
            m_mat,
        ))
        .unwrap_err()
        .to_string();
    assert!(err.contains("before the first step"), "{err}");
}

/// A petiole-like child on a stiff parent: its first segment runs from the
/// parent's axis to its bark, inside the wood, so the child bends as a
/// cantilever clamped at the bark. Against `F Lo^3 / (3 E I)` with `Lo`
/// the length outside, at 2 to 16 segments outside; the child leaves at
/// right angles, as far from its parent's ring plane as a child can.
/// Measured when this was written: +2.7 %, +1.0 %, +1.7 % and +1.8 % at
/// 2, 4, 8 and 16 segments (+1.9 % at 32). What stays above beam theory is
/// the shear that Euler-Bernoulli leaves out (G is E / 30 here) and the
/// parent's own compliance. Before the embedded segment was made stiff, the
/// child bent as a cantilever clamped at the parent's axis.
#[test]
fn a_child_embedded_in_its_parent_bends_as_if_clamped_at_the_bark() {
    let (r_parent, r_child, outside): (f64, f64, f64) = (3e-3, 0.8e-3, 0.035);
    let child = RodMaterial {
        youngs_modulus: 0.3e9,
        poisson_ratio: 0.3,
        shear_modulus: Some(0.01e9),
        density: 1000.0,
        damping_ratio: 0.5,
        damping_model: Some(DampingModel::Mass),
    };
    // Stiff in bending and twisting alike.
    let parent = RodMaterial {
        youngs_modulus: 0.3e12,
        shear_modulus: None,
        ..child.clone()
    };
    let ei = child.youngs_modulus * PI * r_child.powi(4) / 4.0;
    let f = 1e-5;
    let expected = f * outside.powi(3) / (3.0 * ei);
    for m in [2usize, 4, 8, 16] {
        let params = RodParams {
            gravity: DVec3::ZERO,
            integrator: Integrator::BackwardEuler,
            ..RodParams::default()
        };
        let mut sys = RodSystem::new(params).unwrap();
        let base = sys
            .add_rod(RodSpec::straight(
                DVec3::ZERO,
                DVec3::X * 0.03,
                3,
                r_parent,
                parent.clone(),
            ))
            .unwrap();
        let ring = sys.rod(base).unwrap().rings[2];
        let axis = sys.ring_rest_frame(ring).unwrap().origin;
        let stub = 1.05 * r_parent;
        let mut points = vec![axis, axis + DVec3::Y * stub];
        for j in 1..=m {
            points.push(axis + DVec3::Y * (stub + outside * j as f64 / m as f64));
        }
        let spec = RodSpec {
            radii: vec![r_child; points.len()],
            skeleton: points,
            material: child.clone(),
            root: rainbough::rod::RodRoot::Clamped,
            springs: None,
        }
        .attached_to(ring);
        let id = sys.add_rod(spec).unwrap();
        let tip = *sys.rod(id).unwrap().rings.last().unwrap();
        let rest = sys.ring_rest_frame(tip).unwrap().origin;
        for _ in 0..3000 {
            sys.apply_ring_force(tip, DVec3::new(0.0, 0.0, -f)).unwrap();
            sys.step(2e-3).unwrap();
        }
        let w = rest.z - sys.ring_frame(tip).unwrap().origin.z;
        let error = w / expected - 1.0;
        eprintln!("{m} segments outside: {w:.5e} m against {expected:.5e} ({error:+.4})");
        assert!(error.abs() < 0.03, "{m} segments: {error:+.4}");
    }
}
