//! A pole-vault pole: a long slender rod bent by an axial load, then
//! released. The ETPSM is not only for branches: any slender rod works.
//!
//! Run: `cargo run --release -p rainbough --example pole_vault`
//!
//! A 4.5 m solid rod (r = 12 mm, E = 40 GPa, 1900 kg/m^3: the bending
//! stiffness of a glass-fibre pole), clamped at its foot, horizontal, no
//! gravity. A compressive force at its tip, along the rod toward the foot,
//! is held for 3 s and then released. Below Euler's critical load of a
//! clamped-free column, `P_cr = pi^2 E I / (4 L^2)`, the straight pole only
//! shortens; above it, the pole buckles into a bow, and once released it
//! springs back straight and rings down.

use glam::DVec3;
use rainbough::rod::{DampingModel, RodMaterial, RodParams, RodSpec, RodSystem};
use std::f64::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (length, radius): (f64, f64) = (4.5, 0.012);
    let material = RodMaterial {
        youngs_modulus: 40.0e9,
        poisson_ratio: 0.3,
        density: 1900.0,
        damping_ratio: 0.05,
        damping_model: Some(DampingModel::AlongSprings),
        ..RodMaterial::default()
    };
    let ei = material.youngs_modulus * PI * radius.powi(4) / 4.0;
    let p_cr = PI * PI * ei / (4.0 * length * length);
    println!("Euler critical load (clamped-free): {p_cr:.1} N");

    for load_factor in [0.8, 1.5] {
        let params = RodParams {
            gravity: DVec3::ZERO,
            ..RodParams::default()
        };
        let mut pole = RodSystem::new(params)?;
        let rod = pole.add_rod(RodSpec::straight(
            DVec3::ZERO,
            DVec3::X * length,
            40,
            radius,
            material.clone(),
        ))?;
        let rings = pole.rod(rod)?.rings.clone();
        let tip = *rings.last().expect("rings");
        let mid = rings[rings.len() / 2];
        let force = load_factor * p_cr;
        println!("\naxial load {force:.1} N ({load_factor} P_cr), held for 3 s, then released");
        println!(
            "{:>6} {:>16} {:>18}",
            "t (s)", "mid bow (mm)", "tip shortening (mm)"
        );
        let dt = 2e-3;
        let mut max_bow = 0.0f64;
        for step in 0..=2500 {
            let t = pole.time();
            if t < 3.0 {
                // A dead load along -x, with a tiny sideways nudge to break
                // the symmetry. (A follower load along the tip's own
                // direction would be Beck's column: it does not buckle at
                // P_cr at all, it flutters near 20 E I / L^2.)
                let nudge = if t < 0.05 {
                    DVec3::Y * 1e-3 * force
                } else {
                    DVec3::ZERO
                };
                pole.apply_ring_force(tip, -force * DVec3::X + nudge)?;
            }
            let bow = pole.ring_frame(mid)?.origin.y.abs();
            max_bow = max_bow.max(bow);
            if step % 125 == 0 {
                let shortening = length - pole.ring_frame(tip)?.origin.x;
                println!("{t:6.2} {:16.2} {:18.2}", bow * 1e3, shortening * 1e3);
            }
            pole.step(dt)?;
        }
        println!("largest bow {:.1} mm", max_bow * 1e3);
    }
    Ok(())
}
