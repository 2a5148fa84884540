//! A drop on a leaf: its state and, for its shape (SPEC.md section 6, drop
//! shape), a spherical cap of given volume and contact angle.

use std::f64::consts::PI;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::WATER_DENSITY;

/// `2 - 3 cos theta + cos^3 theta`: the cap's volume is `pi r^3 / 3` times
/// this.
fn cap_factor(theta: f64) -> f64 {
    let c = theta.cos();
    2.0 - 3.0 * c + c * c * c
}

/// Radius of the sphere of a cap of volume `volume` (m^3) and contact angle
/// `theta` (rad), m.
#[must_use]
pub fn sphere_radius(volume: f64, theta: f64) -> f64 {
    (3.0 * volume / (PI * cap_factor(theta))).cbrt()
}

/// Footprint (contact) radius of the cap, `a = r sin theta`, m.
#[must_use]
pub fn footprint_radius(volume: f64, theta: f64) -> f64 {
    sphere_radius(volume, theta) * theta.sin()
}

/// Height of the cap at distance `r1` (m) from its centre, `h'(r1) =
/// sqrt(r^2 - r1^2) - r cos theta`, zero outside the footprint, m. For
/// theta above pi/2 the cap overhangs its footprint; the height field holds
/// what is above the footprint.
#[must_use]
pub fn cap_height(volume: f64, theta: f64, r1: f64) -> f64 {
    let r = sphere_radius(volume, theta);
    let a = r * theta.sin();
    if r1 >= a {
        return 0.0;
    }
    ((r * r - r1 * r1).sqrt() - r * theta.cos()).max(0.0)
}

/// Furmidge's retention force of a drop on a surface, N: `k gamma w (cos
/// theta_R - cos theta_A)` with `k = pi / 2` for a circular contact line
/// (De Coninck et al. 2017) and `w = 2a` the footprint width.
#[must_use]
pub fn furmidge_retention(
    volume: f64,
    theta: f64,
    advancing: f64,
    receding: f64,
    surface_tension: f64,
) -> f64 {
    let w = 2.0 * footprint_radius(volume, theta);
    PI / 2.0 * surface_tension * w * (receding.cos() - advancing.cos())
}

/// What a drop on a leaf is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DropState {
    /// Held by retention.
    Resting,
    /// Running over the leaf.
    Moving,
    /// Hanging at the leaf's edge (alpha = 1).
    Hanging,
}

/// A drop on a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeafDrop {
    /// Position in the leaf plane (x along the vein, y across), m.
    pub position: DVec2,
    /// Velocity in the leaf plane, m/s.
    pub velocity: DVec2,
    /// Volume, m^3.
    pub volume: f64,
    /// State.
    pub state: DropState,
    /// Path run since it last rested, m (sets the tail's length).
    pub travelled: f64,
}

impl LeafDrop {
    /// Mass, kg.
    #[must_use]
    pub fn mass(&self) -> f64 {
        WATER_DENSITY * self.volume
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_holds_its_volume() {
        // Integrate h' over the footprint in rings: the volume comes back
        // (for theta up to pi/2; beyond, the cap overhangs its footprint
        // and a height field holds only the part above it).
        for theta in [
            0.3,
            1.0,
            std::f64::consts::FRAC_PI_3,
            std::f64::consts::FRAC_PI_2,
        ] {
            let v = 10e-9;
            let a = footprint_radius(v, theta);
            let n = 20_000;
            let mut sum = 0.0;
            for i in 0..n {
                let r1 = (i as f64 + 0.5) / n as f64 * a;
                sum += cap_height(v, theta, r1) * 2.0 * PI * r1 * a / n as f64;
            }
            assert!((sum / v - 1.0).abs() < 1e-6, "{theta}: {sum} vs {v}");
        }
    }

    #[test]
    fn furmidge_gives_the_spec_s_critical_volumes() {
        // SPEC.md section 6: with theta = 60 deg and 70 / 50 deg a drop must
        // hold about 18 mm^3 to run down a vertical leaf.
        let (t, ta, tr) = (60f64.to_radians(), 70f64.to_radians(), 50f64.to_radians());
        let weight = |v: f64| 998.2 * 9.81 * v;
        let (mut lo, mut hi): (f64, f64) = (1e-10, 1e-6);
        for _ in 0..100 {
            let mid = (lo * hi).sqrt();
            if weight(mid) > furmidge_retention(mid, t, ta, tr, 0.072) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        eprintln!("critical volume on a vertical leaf: {:.2} mm^3", lo * 1e9);
        assert!((lo * 1e9 - 18.0).abs() < 1.0);
    }
}
