//! A cantilever twig sagging under its own weight, built with the rod API.
//!
//! Run: `cargo run --release -p rainbough --example cantilever`
//!
//! The rod: L = 0.30 m, r = 2.5 mm, E = 1 GPa, 900 kg/m^3, clamped at the
//! origin, lying along +x under gravity -z. It is released straight, swings
//! down, rings at its first natural frequency and settles at the
//! Euler-Bernoulli sag `mu g L^4 / (8 E I)`.

use glam::DVec3;
use rainbough::rod::{DampingModel, RodMaterial, RodParams, RodSpec, RodSystem};
use std::f64::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (length, radius): (f64, f64) = (0.30, 2.5e-3);
    let material = RodMaterial {
        youngs_modulus: 1.0e9,
        poisson_ratio: 0.5,
        density: 900.0,
        damping_ratio: 0.05,
        damping_model: Some(DampingModel::AlongSprings),
        ..RodMaterial::default()
    };
    let mut rods = RodSystem::new(RodParams::default())?;
    let rod = rods.add_rod(RodSpec::straight(
        DVec3::ZERO,
        DVec3::X * length,
        49,
        radius,
        material.clone(),
    ))?;
    let tip = *rods.rod(rod)?.rings.last().expect("rings");
    println!(
        "{} rings, {} nodes, {} springs; first mode {:.3} Hz",
        rods.ring_count(),
        rods.node_count(),
        rods.springs().len(),
        rods.rod(rod)?.omega1 / (2.0 * PI)
    );

    let z0 = rods.ring_frame(tip)?.origin.z;
    let dt = 1e-3;
    println!(
        "{:>8} {:>14} {:>12}",
        "t (s)", "tip sag (mm)", "energy (uJ)"
    );
    for frame in 0..=3000 {
        if frame % 100 == 0 {
            let sag = z0 - rods.ring_frame(tip)?.origin.z;
            println!(
                "{:8.2} {:14.4} {:12.3}",
                rods.time(),
                sag * 1e3,
                rods.energy().total() * 1e6
            );
        }
        rods.step(dt)?;
    }

    let ei = material.youngs_modulus * PI * radius.powi(4) / 4.0;
    let mu = material.density * PI * radius * radius;
    let reference = mu * 9.81 * length.powi(4) / (8.0 * ei);
    let sag = z0 - rods.ring_frame(tip)?.origin.z;
    println!(
        "settled sag {:.4} mm, Euler-Bernoulli {:.4} mm ({:+.3} %)",
        sag * 1e3,
        reference * 1e3,
        (sag / reference - 1.0) * 100.0
    );
    Ok(())
}
