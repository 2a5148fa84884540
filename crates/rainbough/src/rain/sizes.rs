//! Drop sizes: volumes, the Marshall-Palmer slope, the mean volume of a
//! spawned drop, and sampling a diameter from the flux distribution.

use rand::RngExt;

use super::{DropSizes, Rain, drag};

/// Volume of a sphere of diameter `d`, m^3.
#[must_use]
pub fn drop_volume(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

/// Marshall-Palmer slope Lambda for rain rate `r` mm/h, 1/mm.
#[must_use]
pub fn marshall_palmer_lambda(r: f64) -> f64 {
    4.1 * r.max(1e-3).powf(-0.21)
}

/// A diameter to estimate drifts with, m.
pub(super) fn typical_diameter(sizes: &DropSizes) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
        DropSizes::Uniform { min_mm, max_mm } | DropSizes::MarshallPalmer { min_mm, max_mm } => {
            (0.5 * (min_mm + max_mm)).min(2.0).max(min_mm) * 1e-3
        }
    }
}

pub(super) fn smallest_diameter(sizes: &DropSizes) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
        DropSizes::Uniform { min_mm, .. } | DropSizes::MarshallPalmer { min_mm, .. } => {
            min_mm * 1e-3
        }
    }
}

/// Mean volume of a spawned drop, m^3, at rain rate `r` mm/h (which sets
/// the Marshall-Palmer slope).
#[must_use]
pub fn mean_volume(sizes: &DropSizes, r: f64) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => drop_volume(diameter_mm * 1e-3),
        DropSizes::Uniform { min_mm, max_mm } => {
            // Mean of pi D^3 / 6 over a uniform D.
            let (a, b) = (min_mm * 1e-3, max_mm * 1e-3);
            std::f64::consts::PI / 24.0 * (b.powi(4) - a.powi(4)) / (b - a)
        }
        DropSizes::MarshallPalmer { min_mm, max_mm } => {
            // Flux-weighted: integral V N v dD / integral N v dD, Simpson.
            let lambda = marshall_palmer_lambda(r);
            let n = 400;
            let h = (max_mm - min_mm) / n as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..=n {
                let d = min_mm + i as f64 * h;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let f = (-lambda * d).exp() * drag::terminal_velocity(d * 1e-3);
                num += w * f * drop_volume(d * 1e-3);
                den += w * f;
            }
            num / den
        }
    }
}

impl Rain {
    pub(super) fn sample_diameter(&mut self, r: f64) -> f64 {
        match self.params.sizes {
            DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
            DropSizes::Uniform { min_mm, max_mm } => self.rng.random_range(min_mm..=max_mm) * 1e-3,
            DropSizes::MarshallPalmer { min_mm, max_mm } => {
                let lambda = marshall_palmer_lambda(r);
                let vmax = drag::terminal_velocity(max_mm * 1e-3);
                let span = 1.0 - (-lambda * (max_mm - min_mm)).exp();
                loop {
                    // Truncated exponential by inversion, then accept with
                    // v(D) / v(D_max): the flux N(D) v(D).
                    let u: f64 = self.rng.random();
                    let d = min_mm - (1.0 - u * span).ln() / lambda;
                    let a: f64 = self.rng.random();
                    if a * vmax <= drag::terminal_velocity(d * 1e-3) {
                        return d.clamp(min_mm, max_mm) * 1e-3;
                    }
                }
            }
        }
    }
}
