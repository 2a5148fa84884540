//! The calibrated ETPSM cantilever against Euler-Bernoulli beam theory.
//!
//! Physics: a uniform cantilever of length L, bending stiffness EI, mass per
//! length mu, clamped at x = 0 (Timoshenko and Gere, "Theory of elastic
//! stability"; any strength-of-materials text):
//! - tip deflection under its own weight `mu g L^4 / (8 EI)`;
//! - tip deflection under a tip force `F L^3 / (3 EI)`;
//! - first natural frequency `1.8751^2 / (2 pi L^2) sqrt(EI / mu)`;
//! - tip twist under a tip torque `T L / (GJ)` (Saint-Venant torsion of a
//!   round bar, `J = pi r^4 / 2`).
//!
//! The rod: L = 0.30 m, r = 2.5 mm, E = 1 GPa, Poisson ratio 0.5, 900 kg/m^3,
//! g = 9.81 m/s^2, so the sag is 5.721 mm and f1 = 8.193 Hz. Back springs
//! are off: they are not part of a real beam. Tolerances: 3 % for bending
//! and frequency, 5 % for torsion, as the project's validation targets.

use rainbough::bench::rod::{CantileverConfig, CantileverMode, run_cantilever};
use rainbough::rod::Integrator;

fn rel_error(mode: CantileverMode, elements: usize) -> f64 {
    let cfg = CantileverConfig::new(mode, elements, Integrator::BackwardEuler);
    let r = run_cantilever(&cfg).expect("cantilever runs");
    if mode != CantileverMode::Freq {
        // A static answer only counts once the rod is at rest.
        assert!(
            r.final_tip_speed < 1e-9,
            "{mode:?} not settled: {} m/s",
            r.final_tip_speed
        );
    }
    r.rel_error
}

#[test]
fn reference_values_are_the_textbook_numbers() {
    // Euler-Bernoulli by hand for this rod: w = q L^4 / (8 EI), about
    // 5.72 mm, and f1 = (1.875^2 / 2 pi) sqrt(EI / (rho A L^4)), about
    // 8.19 Hz.
    let sag = CantileverConfig::new(CantileverMode::Sag, 50, Integrator::BackwardEuler).reference();
    let f1 = CantileverConfig::new(CantileverMode::Freq, 50, Integrator::BackwardEuler).reference();
    assert!((sag - 5.721e-3).abs() < 1e-6, "{sag}");
    assert!((f1 - 8.1925).abs() < 1e-3, "{f1}");
}

#[test]
fn sag_under_own_weight_within_3_percent_at_50_rings() {
    let e = rel_error(CantileverMode::Sag, 49);
    assert!(e.abs() < 0.03, "sag error {:.3} %", e * 100.0);
}

#[test]
fn tip_load_deflection_within_3_percent() {
    let e = rel_error(CantileverMode::TipLoad, 49);
    assert!(e.abs() < 0.03, "tip-load error {:.3} %", e * 100.0);
}

#[test]
fn first_frequency_within_3_percent() {
    let e = rel_error(CantileverMode::Freq, 49);
    assert!(e.abs() < 0.03, "f1 error {:.3} %", e * 100.0);
}

#[test]
fn twist_under_tip_torque_within_5_percent() {
    let e = rel_error(CantileverMode::Twist, 49);
    assert!(e.abs() < 0.05, "twist error {:.3} %", e * 100.0);
}

/// The discretisation error must fall as the ring count grows.
#[test]
fn error_falls_as_rings_grow() {
    for mode in [
        CantileverMode::Sag,
        CantileverMode::TipLoad,
        CantileverMode::Freq,
    ] {
        let errors: Vec<f64> = [10, 20, 40, 80]
            .iter()
            .map(|&n| rel_error(mode, n).abs())
            .collect();
        for w in errors.windows(2) {
            assert!(w[1] < w[0], "{mode:?}: errors {errors:?} do not fall");
        }
        // Second order in the ring spacing: doubling the rings should at
        // least halve the error (a first-order scheme would only halve it).
        assert!(
            errors[3] < errors[0] / 8.0,
            "{mode:?}: errors {errors:?} converge too slowly"
        );
    }
}

/// Backward Euler's frequency error falls with the time step (its phase
/// error is second order in omega h).
#[test]
fn frequency_error_falls_as_dt_shrinks() {
    let mut errors = Vec::new();
    for dt in [4e-3, 2e-3, 1e-3, 5e-4] {
        let mut cfg = CantileverConfig::new(CantileverMode::Freq, 40, Integrator::BackwardEuler);
        cfg.dt = dt;
        cfg.sim_time = 1.0;
        errors.push(run_cantilever(&cfg).expect("runs").rel_error.abs());
    }
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "errors {errors:?} do not fall with dt");
    }
}

/// Symplectic Euler and backward Euler solve the same equations: their
/// first frequencies agree (to the small phase error of backward Euler).
#[test]
fn symplectic_and_backward_euler_agree_on_f1() {
    let f = |integrator| {
        let mut cfg = CantileverConfig::new(CantileverMode::Freq, 20, integrator);
        cfg.sim_time = 0.5;
        cfg.dt = 1e-4;
        run_cantilever(&cfg).expect("runs").value
    };
    let (fs, fb) = (f(Integrator::SymplecticEuler), f(Integrator::BackwardEuler));
    assert!(
        (fs / fb - 1.0).abs() < 2e-3,
        "symplectic {fs} Hz vs backward {fb} Hz"
    );
}

/// A static answer does not depend on the integrator that reached it.
#[test]
fn symplectic_euler_sags_like_backward_euler() {
    let run = |integrator| {
        let mut cfg = CantileverConfig::new(CantileverMode::TipLoad, 10, integrator);
        cfg.sim_time = 0.6;
        run_cantilever(&cfg).expect("runs").value
    };
    let (s, b) = (
        run(Integrator::SymplecticEuler),
        run(Integrator::BackwardEuler),
    );
    assert!(
        (s / b - 1.0).abs() < 1e-3,
        "symplectic {s} m vs backward {b} m"
    );
}
