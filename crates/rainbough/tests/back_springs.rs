//! What the back springs S_sb add (SPEC.md section 2): the paper's claim is
//! that without them long rods return to rest too slowly and the prism
//! structure tangles. Checked here on a 1 m rod released from a large
//! bend, with and without them, and on a forked rod whose child's rest pose
//! must ride on the parent's ring.
//!
//! Physics: a zero-length spring of frequency `omega_b` on every node acts
//! like an elastic (Winkler) foundation; the first mode's frequency rises
//! to `sqrt(omega_1^2 + omega_b^2)`, and with stiffness-proportional
//! (Kelvin-Voigt) dashpots its decay rate `zeta omega` grows by
//! `1 + (omega_b / omega_1)^2`, here 2.

use glam::DVec3;
use rainbough::bench::rod::{
    CantileverConfig, CantileverMode, build_cantilever, set_first_mode_shape,
};
use rainbough::rod::{DampingModel, Integrator, RodMaterial, RodParams, RodSpec, RodSystem};

/// Releases a 1 m rod from a bend of 10 cm at the tip; returns the time
/// after which the tip stays within 2 % of that, and the worst ring
/// distortion met (largest relative change of a ring edge, smallest cosine
/// between a ring's normal and the rod's local direction).
fn release(back_spring_ratio: f64) -> (f64, f64, f64) {
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 40, Integrator::BackwardEuler);
    cfg.length = 1.0;
    cfg.radius = 5e-3;
    cfg.amplitude = 0.1;
    cfg.back_spring_ratio = back_spring_ratio;
    cfg.material.damping_ratio = 0.1;
    cfg.material.damping_model = Some(DampingModel::AlongSprings);
    let (mut sys, tip) = build_cantilever(&cfg).unwrap();
    set_first_mode_shape(&mut sys, &cfg).unwrap();
    let rod = sys.rod(rainbough::rod::RodId(0)).unwrap().clone();
    let rest_tip = sys.ring_rest_frame(tip).unwrap().origin;
    let (mut settled_at, mut worst_edge, mut worst_cos) = (0.0, 0.0f64, 1.0f64);
    let dt = 1e-3;
    for step in 1..=8000 {
        sys.step(dt).unwrap();
        let w = (sys.ring_frame(tip).unwrap().origin - rest_tip).length();
        if w > 0.02 * cfg.amplitude {
            settled_at = step as f64 * dt;
        }
        if step % 20 == 0 {
            for (i, ring) in rod.rings.iter().enumerate() {
                let nodes = sys.ring_nodes(*ring).unwrap();
                let p = nodes.map(|n| sys.positions()[n.0 as usize]);
                let p0 = nodes.map(|n| sys.rest_positions()[n.0 as usize]);
                for k in 0..3 {
                    let l = (p[(k + 1) % 3] - p[k]).length();
                    let l0 = (p0[(k + 1) % 3] - p0[k]).length();
                    worst_edge = worst_edge.max((l / l0 - 1.0).abs());
                }
                let next = rod.rings[(i + 1).min(rod.rings.len() - 1)];
                let prev = rod.rings[i.saturating_sub(1)];
                let axis = (sys.ring_frame(next).unwrap().origin
                    - sys.ring_frame(prev).unwrap().origin)
                    .normalize();
                let normal = sys.ring_frame(*ring).unwrap().rotation * DVec3::Z;
                worst_cos = worst_cos.min(normal.dot(axis));
            }
        }
    }
    (settled_at, worst_edge, worst_cos)
}

#[test]
fn back_springs_bring_a_long_rod_to_rest_faster_and_keep_it_untangled() {
    let (t_without, edge_without, cos_without) = release(0.0);
    let (t_with, edge_with, cos_with) = release(1.0);
    eprintln!(
        "without: settles at {t_without:.3} s, ring edge change {edge_without:.2e}, min cos {cos_without:.5}"
    );
    eprintln!(
        "with:    settles at {t_with:.3} s, ring edge change {edge_with:.2e}, min cos {cos_with:.5}"
    );
    assert!(
        t_without > 0.0 && t_without < 8.0,
        "the bare rod must settle within the run: {t_without}"
    );
    // The decay rate doubles (module docs): allow for the transient.
    assert!(
        t_with < 0.7 * t_without,
        "with back springs {t_with} s vs without {t_without} s"
    );
    // Untangled: rings keep their shape and stay across the rod.
    assert!(
        edge_with < 0.01,
        "ring edges changed by {:.2} %",
        edge_with * 100.0
    );
    assert!(
        cos_with > 0.99,
        "a ring tilted out of the cross-section: cos {cos_with}"
    );
}

#[test]
fn a_child_rest_pose_rides_on_its_parent_ring() {
    // No gravity; a force bends the parent. The unloaded child must follow
    // its attachment ring rigidly: if its back springs pulled toward a
    // world-fixed rest pose, it would bend back toward where it started.
    let params = RodParams {
        gravity: DVec3::ZERO,
        back_spring_ratio: 1.0,
        ..RodParams::default()
    };
    let mut sys = RodSystem::new(params).unwrap();
    let m = RodMaterial {
        poisson_ratio: 0.5,
        damping_ratio: 0.5,
        damping_model: Some(DampingModel::Mass),
        ..RodMaterial::default()
    };
    let parent = sys
        .add_rod(RodSpec::straight(
            DVec3::ZERO,
            DVec3::X * 0.4,
            20,
            4e-3,
            m.clone(),
        ))
        .unwrap();
    let fork = sys.rod(parent).unwrap().rings[12];
    let base = sys.ring_frame(fork).unwrap().origin;
    let child = sys
        .add_rod(
            RodSpec::straight(base, base + DVec3::new(0.1, 0.15, 0.0), 10, 1.5e-3, m)
                .attached_to(fork),
        )
        .unwrap();
    let ctip = *sys.rod(child).unwrap().rings.last().unwrap();
    let ptip = *sys.rod(parent).unwrap().rings.last().unwrap();
    let rest_local = sys
        .ring_rest_frame(fork)
        .unwrap()
        .inverse_transform_point(sys.ring_rest_frame(ctip).unwrap().origin);
    for _ in 0..600 {
        sys.apply_ring_force(ptip, DVec3::new(0.0, 0.0, 2.0))
            .unwrap();
        sys.step(5e-3).unwrap();
    }
    let moved =
        (sys.ring_frame(ptip).unwrap().origin - sys.ring_rest_frame(ptip).unwrap().origin).length();
    let now_local = sys
        .ring_frame(fork)
        .unwrap()
        .inverse_transform_point(sys.ring_frame(ctip).unwrap().origin);
    let relative = (now_local - rest_local).length();
    assert!(moved > 0.01, "the parent tip moved only {moved} m");
    // World-fixed anchors would pull the child back by a good share of the
    // parent's motion; riding anchors leave only the slight distortion of
    // the parent's ring under this large bend (a quarter of its length).
    assert!(
        relative < 1e-2 * moved,
        "the child bent by {relative:e} m relative to its ring (parent moved {moved} m)"
    );
}

/// A cantilever benchmark's measured value with back springs of `ratio`.
fn measured(mode: CantileverMode, ratio: f64) -> f64 {
    let mut cfg = CantileverConfig::new(mode, 50, Integrator::BackwardEuler);
    cfg.back_spring_ratio = ratio;
    rainbough::bench::rod::run_cantilever(&cfg).unwrap().value
}

#[test]
fn back_springs_scale_statics_and_the_first_frequency_by_known_factors() {
    // The factor docs/rod-model.md gives for each ratio. Back springs of
    // frequency omega_b = ratio * omega_ref (omega_ref the first bending
    // frequency, within 0.02 % for a bare rod) form a Winkler foundation
    // of mu omega_b^2 per length. In Rayleigh's estimate with the first
    // mode, the mode's stiffness grows by 1 + ratio^2: a static load's
    // deflection shrinks by 1 / (1 + ratio^2) (exact for a load of the
    // mode's own shape, within 1 % for a tip force and 4 % for the weight
    // at ratio <= 1, since the foundation stiffens the higher modes less),
    // and f1 grows by sqrt(1 + ratio^2).
    let tip0 = measured(CantileverMode::TipLoad, 0.0);
    let sag0 = measured(CantileverMode::Sag, 0.0);
    let f0 = measured(CantileverMode::Freq, 0.0);
    for ratio in [0.25, 0.5, 1.0] {
        let factor = 1.0 / (1.0 + ratio * ratio);
        let tip = measured(CantileverMode::TipLoad, ratio) / tip0 / factor - 1.0;
        let sag = measured(CantileverMode::Sag, ratio) / sag0 / factor - 1.0;
        let f = measured(CantileverMode::Freq, ratio) / f0 * factor.sqrt() - 1.0;
        eprintln!(
            "ratio {ratio}: tip load {:+.2} %, sag {:+.2} %, f1 {:+.2} % from the factors",
            tip * 100.0,
            sag * 100.0,
            f * 100.0
        );
        assert!(tip.abs() < 0.01, "{ratio}: {tip}");
        assert!(sag.abs() < 0.04, "{ratio}: {sag}");
        assert!(f.abs() < 0.015, "{ratio}: {f}");
    }
}
