//! The integrators at frame-size steps (SPEC.md section 2, "Time
//! integration at frame-size steps"): a viewer sees the slow modes, so the
//! default integrator must keep an 8 Hz cantilever's first frequency within
//! 2 % and add under 0.01 of damping ratio at the step the scenes use (2
//! steps of a 1/30 s frame for ROS34, 4 for ROS2), while backward Euler at
//! those steps damps it many times more.
//!
//! The cantilever is `bench rod --mode freq --elements 20`: L = 0.30 m, r =
//! 2.5 mm, E = 1 GPa, 900 kg/m^3, f1 = 8.1925 Hz by Euler-Bernoulli. The
//! damping ratio is measured from the decay of the tip's amplitude over
//! the run; the measurement itself is checked against a known material
//! damping ratio.

use rainbough::bench::rod::{CantileverConfig, CantileverMode, CantileverResult, run_cantilever};
use rainbough::rod::{DampingModel, Integrator};
use rainbough::scene::Scene;

fn free_vibration(integrator: Integrator, dt: f64, damping_ratio: f64) -> CantileverResult {
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 20, integrator);
    cfg.dt = dt;
    cfg.material.damping_ratio = damping_ratio;
    cfg.material.damping_model = Some(DampingModel::Mass);
    run_cantilever(&cfg).unwrap()
}

/// The rod step of the built-in scenes: a frame over its steps.
fn scene_step() -> f64 {
    let scene = Scene::default();
    1.0 / scene.simulation.frame_rate / scene.steps_per_frame() as f64
}

#[test]
fn the_default_integrator_rings_true_at_the_scenes_step_and_backward_euler_does_not() {
    // ROS34 at its 2 steps a frame: measured +0.30 % and a damping ratio
    // of 0.0063. The linear analysis of its stability function accounts
    // for 0.0006; the rest grows with the amplitude (0.0007 in all at a
    // tenth of this 1 mm tip amplitude, 0.011 at three times it), the
    // price of linearising each step at its start. ROS2 at this step
    // gives -2.6 % and 0.0074, and backward Euler -17 % and 0.36
    // (docs/rod-model.md).
    let h = scene_step();
    assert_eq!(Integrator::default(), Integrator::Ros34);
    assert_eq!(Integrator::Ros34.steps_per_frame(), 2);
    assert!((h - 1.0 / 60.0).abs() < 1e-12, "{h}");
    let ros34 = free_vibration(Integrator::Ros34, h, 0.0);
    let z34 = ros34.damping_ratio.unwrap();
    let be = free_vibration(Integrator::BackwardEuler, h, 0.0);
    let ze = be.damping_ratio.unwrap();
    eprintln!(
        "h = {h:.5} s: ros34 f1 error {:+.3} %, damping {z34:.4}; backward Euler {:+.2} %, {ze:.4}",
        ros34.rel_error * 100.0,
        be.rel_error * 100.0
    );
    // The goal, and closer bounds that would show a regression.
    assert!(ros34.rel_error.abs() <= 0.02, "{ros34:?}");
    assert!(z34 <= 0.01, "{ros34:?}");
    assert!(ros34.rel_error.abs() < 0.006 && z34 < 0.008, "{ros34:?}");
    assert!(ze > 0.1, "{be:?}");
}

#[test]
fn ros2_rings_true_at_four_steps_a_frame_and_bdf2_and_backward_euler_do_not() {
    // ROS2 at 4 steps a frame: measured -0.82 % and a damping ratio of
    // 0.0017; BDF2 at this step gives -5.1 % and 0.015, backward Euler
    // -5.7 % and 0.20 (docs/rod-model.md).
    let h = 1.0 / 120.0;
    assert_eq!(Integrator::Ros2.steps_per_frame(), 4);
    let ros2 = free_vibration(Integrator::Ros2, h, 0.0);
    let bdf2 = free_vibration(Integrator::Bdf2, h, 0.0);
    let be = free_vibration(Integrator::BackwardEuler, h, 0.0);
    let (zr, zb, ze) = (
        ros2.damping_ratio.unwrap(),
        bdf2.damping_ratio.unwrap(),
        be.damping_ratio.unwrap(),
    );
    eprintln!(
        "h = {h:.5} s: ros2 f1 error {:+.2} %, damping {zr:.4}; bdf2 {:+.2} %, {zb:.4}; backward Euler {:+.2} %, {ze:.4}",
        ros2.rel_error * 100.0,
        bdf2.rel_error * 100.0,
        be.rel_error * 100.0
    );
    assert!(ros2.rel_error.abs() <= 0.02, "{ros2:?}");
    assert!(zr <= 0.01, "{ros2:?}");
    assert!(bdf2.rel_error.abs() > 0.04, "{bdf2:?}");
    // Backward Euler's damping ratio is about omega h / 2 = 0.21 here.
    assert!(ze > 0.1, "{be:?}");
}

#[test]
fn bdf2_rings_true_at_eight_steps_a_frame() {
    // Measured -1.57 % and a damping ratio of 0.0026.
    let h = 1.0 / 240.0;
    let bdf2 = free_vibration(Integrator::Bdf2, h, 0.0);
    let zb = bdf2.damping_ratio.unwrap();
    eprintln!(
        "h = {h:.5} s: bdf2 f1 error {:+.2} %, damping {zb:.4}",
        bdf2.rel_error * 100.0
    );
    assert!(bdf2.rel_error.abs() <= 0.02, "{bdf2:?}");
    assert!(zb <= 0.01, "{bdf2:?}");
}

/// The time-converged frequency of the 20-prism rod under `integrator`,
/// after checking that the error of the step alone at h = 1/120 s, h / 2
/// and h / 4 falls by four at each halving (second order).
fn converges_at_second_order(integrator: Integrator) -> f64 {
    let f0 = free_vibration(integrator, 1e-4, 0.0).value;
    let e = |h: f64| (free_vibration(integrator, h, 0.0).value - f0) / f0;
    let (e1, e2, e3) = (e(1.0 / 120.0), e(1.0 / 240.0), e(1.0 / 480.0));
    let (r1, r2) = (e1 / e2, e2 / e3);
    eprintln!(
        "{} step errors {e1:.3e}, {e2:.3e}, {e3:.3e}: ratios {r1:.2}, {r2:.2}",
        integrator.name()
    );
    assert!((3.0..5.0).contains(&r1), "{r1}");
    assert!((3.0..5.0).contains(&r2), "{r2}");
    f0
}

#[test]
fn bdf2_converges_at_second_order_in_the_step() {
    // Measured ratios 3.5 and 3.8.
    converges_at_second_order(Integrator::Bdf2);
}

#[test]
fn ros2_converges_at_second_order_in_the_step() {
    // Measured ratios 3.8 and 4.0; and the time-converged frequencies of
    // the two schemes agree.
    let f0 = converges_at_second_order(Integrator::Ros2);
    let g0 = free_vibration(Integrator::Bdf2, 1e-4, 0.0).value;
    assert!((f0 - g0).abs() < 1e-3 * f0, "{f0} against {g0}");
}

#[test]
fn ros34_keeps_the_frequency_from_one_to_four_steps_a_frame() {
    // Its stability function is third order, so the step's own frequency
    // error is below what the zero crossings of a run of a few periods
    // resolve (their spacing varies with the phase at which a step lands):
    // measured -0.21 %, +0.44 % and +0.06 % at 1, 2 and 4 steps of 1/30 s
    // against the time-converged frequency, ROS2's -9.6 %, -2.5 % and
    // -0.68 %; the time-converged frequency agrees with BDF2's.
    let f0 = free_vibration(Integrator::Ros34, 1e-4, 0.0).value;
    let g0 = free_vibration(Integrator::Bdf2, 1e-4, 0.0).value;
    assert!((f0 - g0).abs() < 1e-3 * f0, "{f0} against {g0}");
    for steps in [1.0, 2.0, 4.0] {
        let h = 1.0 / (30.0 * steps);
        let ros34 = free_vibration(Integrator::Ros34, h, 0.0).value;
        let ros2 = free_vibration(Integrator::Ros2, h, 0.0).value;
        let (e34, e2) = ((ros34 - f0) / f0, (ros2 - f0) / f0);
        eprintln!(
            "{steps} steps a frame: ros34 {:+.3} %, ros2 {:+.3} %",
            e34 * 100.0,
            e2 * 100.0
        );
        assert!(e34.abs() < 0.005, "{e34}");
        assert!(e34.abs() < e2.abs(), "{e34} against ros2's {e2}");
    }
}

#[test]
fn the_damping_ratio_measurement_recovers_a_known_material_damping() {
    // Mass-proportional damping of ratio 0.02 on the first mode, at a step
    // small enough for no numerical damping (2e-4 s: 0.0002 by the
    // zero-damping run). Rayleigh's estimate of the reference frequency is
    // within 0.02 % of f1, so the ratio on the mode is 0.02.
    let r = free_vibration(Integrator::Bdf2, 2e-4, 0.02);
    let z = r.damping_ratio.unwrap();
    eprintln!("material damping 0.02: measured {z:.5}");
    assert!((z - 0.02).abs() < 0.002, "{z}");
}
