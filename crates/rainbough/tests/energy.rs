//! Energy of the free cantilever: bounded without damping, decaying at the
//! requested rate with it, and a blow-up stopped with a clear error.
//!
//! Physics: an undamped elastic system conserves `kinetic + elastic`
//! energy; symplectic Euler keeps the discrete energy within O(omega h) of
//! its initial value for all time (Hairer, Lubich and Wanner, "Geometric
//! numerical integration", ch. IX). A mode of damping ratio zeta decays in
//! amplitude as `exp(-zeta omega t)`, in energy as `exp(-2 zeta omega t)`.

use rainbough::bench::rod::{
    CantileverConfig, CantileverMode, build_cantilever, set_first_mode_shape,
};
use rainbough::rod::{DampingModel, Integrator, RodError};

fn free_cantilever(
    elements: usize,
    integrator: Integrator,
    damping: f64,
) -> (rainbough::rod::RodSystem, CantileverConfig) {
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, elements, integrator);
    cfg.material.damping_ratio = damping;
    cfg.material.damping_model = Some(DampingModel::AlongSprings);
    let (mut sys, _) = build_cantilever(&cfg).expect("builds");
    set_first_mode_shape(&mut sys, &cfg).expect("mode shape");
    (sys, cfg)
}

#[test]
fn undamped_energy_stays_bounded_over_10_s_with_symplectic_euler() {
    let (mut sys, _) = free_cantilever(10, Integrator::SymplecticEuler, 0.0);
    // At half the stability limit the stiffest modes have omega h <= 1, so
    // the modified energy that symplectic Euler conserves stays within a few
    // per cent of the true one (at 0.9 of the limit it swings by about 12 %,
    // still without drift).
    let mut params = sys.params().clone();
    params.explicit_safety = 0.5;
    sys.set_params(params).unwrap();
    let e0 = sys.energy().total();
    assert!(e0 > 0.0);
    // 10 s in frames of 1/100 s, far longer than the 0.12 s period. The
    // discrete energy oscillates (symplectic Euler conserves a modified
    // energy, O(omega h) away for the stiff modes near the step limit) but
    // must not drift: compare the mean of the first and the last second.
    let mut worst = 0.0f64;
    let mut means = Vec::new();
    for _second in 0..10 {
        let mut mean = 0.0;
        for _ in 0..100 {
            sys.step(1e-2).expect("stable");
            let e = sys.energy().total() / e0 - 1.0;
            worst = worst.max(e.abs());
            mean += e / 100.0;
        }
        means.push(mean);
    }
    eprintln!(
        "symplectic energy: swing {:.3} %, drift {:.4} %",
        worst * 100.0,
        (means[9] - means[0]).abs() * 100.0
    );
    assert!(worst < 0.05, "energy oscillates by {:.3} %", worst * 100.0);
    let drift = (means[9] - means[0]).abs();
    assert!(
        drift < 1e-3,
        "energy drifted by {:.4} % in 9 s (means {means:?})",
        drift * 100.0
    );
}

#[test]
fn damped_energy_decays_at_the_requested_ratio() {
    // Kelvin-Voigt damping of ratio 0.05 on the first mode (rod/material.rs).
    let zeta = 0.05;
    let (mut sys, cfg) = free_cantilever(20, Integrator::BackwardEuler, zeta);
    let omega = 2.0 * std::f64::consts::PI * cfg.reference();
    let dt = 5e-5;
    let e0 = sys.energy().total();
    let t = 0.5;
    for _ in 0..(t / dt) as usize {
        sys.step(dt).expect("stable");
    }
    let e1 = sys.energy().total();
    // Energy ratio over whole periods is exp(-2 zeta omega t) to within the
    // intra-period oscillation; measure the damping ratio from it.
    let measured = -(e1 / e0).ln() / (2.0 * omega * t);
    // Backward Euler adds numerical damping of about omega h / 2 = 0.0013.
    let numerical = omega * dt / 2.0;
    eprintln!("damping: measured {measured:.4}, requested {zeta} + numerical {numerical:.4}");
    assert!(
        (measured - zeta - numerical).abs() < 0.1 * zeta,
        "measured damping ratio {measured:.4} vs {zeta} (+ {numerical:.4} numerical)"
    );
}

#[test]
fn explicit_euler_blow_up_stops_with_a_clear_error() {
    // The paper's explicit Euler amplifies every undamped oscillation; on a
    // stiff rod it must stop with an error, not write garbage.
    let (mut sys, _) = free_cantilever(20, Integrator::ExplicitEuler, 0.0);
    let mut result = Ok(());
    for _ in 0..2000 {
        if let Err(e) = sys.step(1e-3) {
            result = Err(e);
            break;
        }
    }
    match result {
        Err(RodError::Unstable { reason, .. }) => {
            assert!(reason.contains("ros34"), "unhelpful message: {reason}");
        }
        other => panic!("expected an instability error, got {other:?}"),
    }
    assert!(
        sys.positions().iter().all(|p| p.is_finite()),
        "the state was left non-finite"
    );
}

#[test]
fn explicit_integrator_refuses_a_step_that_needs_too_many_substeps() {
    let (mut sys, _) = free_cantilever(20, Integrator::SymplecticEuler, 0.05);
    let mut params = sys.params().clone();
    params.max_substeps = 10;
    sys.set_params(params).expect("valid");
    match sys.step(1e-2) {
        Err(RodError::Unstable { reason, .. }) => assert!(reason.contains("substeps"), "{reason}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
}
