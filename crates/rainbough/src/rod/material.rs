//! Rod materials and the derivation of ETPSM spring constants from them.
//!
//! Users describe wood and petioles by physical parameters ([`RodMaterial`]);
//! this module turns a round section of radius `r` and a segment of length
//! `L` into the constants of the springs of one prism (SPEC.md section 2).
//!
//! # Derivation
//!
//! A ring of three nodes always spans a plane, and its three edge springs
//! keep it (nearly) rigid, so a chain of rings is a discrete rod with rigid
//! cross-sections: a discrete Timoshenko/Cosserat rod. Put the nodes of a
//! ring at `rho (cos phi_k, sin phi_k)`, `phi_k = 2 pi k / 3`, rings `L`
//! apart. Impose a uniform strain field on the rigid sections and sum the
//! energy `k e^2 / 2` of the springs of one segment, where the elongation
//! of a spring of direction `n` and length `l` is `e = l n^T E n`:
//!
//! | mode | strain | longitudinal `k_l` (3 per segment) | diagonal `k_d` (6) | flexion `k_f` (3, span `2L`) |
//! |---|---|---|---|---|
//! | axial `EA` | `eps_zz = eps` | `3 k_l L` | `6 b L` | `12 k_f L` |
//! | bending `EI` | `eps_zz = -kappa y` | `3/2 k_l L rho^2` | `3/4 b L rho^2` | `6 k_f L rho^2` |
//! | torsion `GJ` | `eps_xz, eps_yz = tau (-y, x)/2` | 0 | `9/2 b rho^4 / L` | 0 |
//! | shear `GA` | `eps_yz = gamma / 2` | 0 | `9 b rho^2 / L` | 0 |
//!
//! with `b = k_d L^2 / l_d^2` and `l_d = sqrt(L^2 + 3 rho^2)` the diagonal's
//! length. The flexion springs have the same `EI/EA` ratio as the
//! longitudinal ones, so only `a = k_l + 4 k_f` matters for uniform modes;
//! [`FLEXION_SHARE`] of `a` is given to the flexion springs.
//!
//! The diagonals are the only springs that resist torsion, so `GJ` fixes
//! `b = GJ L / (9/2 rho^4)`; `EI` then fixes `a`, and `EA` is matched by the
//! choice of `rho`: `rho^2` solves `EA = 2 EI / rho^2 + s GJ L^2 / rho^4`
//! (`s` below). For a solid round rod and short segments this gives
//! `rho -> r / sqrt(2)`, where the ring also carries the section's polar
//! and bending moments of inertia exactly (`m rho^2 = m r^2 / 2`).
//!
//! Long segments make the diagonals nearly axial: past about `L = 3.5 r`
//! (for Poisson ratio 0.5) matching `EA` would need negative longitudinal
//! springs. There the calibration keeps `EI` and `GJ` exact, keeps
//! [`MIN_LONGITUDINAL_SHARE`] of the axial stiffness in the longitudinal
//! springs, and lets the rod be axially softer than `EA` (reported in
//! [`SegmentSprings::achieved`]). Branches and petioles are practically
//! inextensible, so this changes neither their bending nor their twisting.
//!
//! Two further facts enter. The rings are not infinitely rigid: under
//! axial and bending strain each face's two diagonals squeeze the ring edge
//! between them, a spring in series that makes the diagonals act with
//! `s k_d`, `s = 1 / (1 + 2 (3 rho^2 / l_d^2) / RING_TO_SHEAR)`, in `EA`
//! and `EI` (torsion does not load the rings of a uniformly twisted rod,
//! so `GJ` sees the full `k_d`). The ring edges get `RING_TO_SHEAR` times
//! `k_d`. And since the shear stiffness
//! `GA_eff = 2 GJ / rho^2` is of the order of the real `G A`, shear
//! deformation stays negligible for slender rods, as in Euler-Bernoulli
//! theory.
//!
//! Nodes sit at `rho`, which can exceed `r`: the rod's own polar inertia
//! is then `rho^2 / (r^2 / 2)` times the real one. This shifts only the
//! rod's own torsional vibration frequencies; a leaf's inertia usually
//! dominates those.

use crate::param::ParamError;
use serde::{Deserialize, Serialize};

use super::RodError;

/// Share of the longitudinal-type stiffness `a` given to the flexion
/// (bending) springs `S_fl`. They reach two rings ahead, which stiffens the
/// prism structure against kinks; half of `a` keeps the longitudinal
/// springs strong at the ends of a rod, where only one flexion spring set
/// covers a segment.
pub const FLEXION_SHARE: f64 = 0.5;

/// Least share of the axial stiffness carried by longitudinal springs; see
/// the module docs (long segments).
pub const MIN_LONGITUDINAL_SHARE: f64 = 0.1;

/// Ring edge stiffness as a multiple of the diagonal stiffness. The
/// rings' series compliance is compensated analytically, so this sets
/// only how far non-uniform states (near clamps and loads) stray from the
/// uniform-strain calibration, and how stiff the stiffest springs are.
/// Two keeps the cantilever checks as accurate as eight did (within
/// 0.02 % of each other at 50 rings) while almost doubling the stable step
/// of the explicit integrators.
pub const RING_TO_SHEAR: f64 = 2.0;

/// How a rod's damping acts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DampingModel {
    /// Kelvin-Voigt viscoelasticity: each spring has a dashpot along its
    /// direction, proportional to its stiffness (SPEC.md section 2). High
    /// modes are damped more than low ones, as in wood. Explicit
    /// integrators need very small steps with it; the implicit one does not.
    #[default]
    AlongSprings,
    /// Mass-proportional damping (a drag `-c m v` on every node, like
    /// still air). Cheap for explicit integrators; damps low modes most.
    Mass,
}

/// Physical material of a rod (wood of a branch, tissue of a petiole).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RodMaterial {
    /// Young's modulus `E` along the grain, in Pa (default: 1.0e9, a green
    /// twig).
    pub youngs_modulus: f64,
    /// Poisson ratio `nu`, used to derive the shear modulus
    /// `G = E / (2 (1 + nu))` when `shear_modulus` is not given
    /// (default: 0.3).
    pub poisson_ratio: f64,
    /// Shear modulus `G` in Pa; overrides `poisson_ratio` when set. Petioles
    /// twist far more easily than isotropic theory says, so give it for
    /// them (default: none).
    pub shear_modulus: Option<f64>,
    /// Density in kg/m^3 (default: 900, green wood).
    pub density: f64,
    /// Damping ratio of the rod's first bending mode, with everything the
    /// rod carries (see `Rod::reference_omega`), dimensionless
    /// (default: 0.05).
    pub damping_ratio: f64,
    /// How the damping acts; none follows the scene's model preset
    /// (physical: along springs; paper: mass), and along springs outside a
    /// scene (default: none).
    pub damping_model: Option<DampingModel>,
}

impl Default for RodMaterial {
    fn default() -> Self {
        Self {
            youngs_modulus: 1.0e9,
            poisson_ratio: 0.3,
            shear_modulus: None,
            density: 900.0,
            damping_ratio: 0.05,
            damping_model: None,
        }
    }
}

impl RodMaterial {
    /// The shear modulus `G` in Pa: the given one, or `E / (2 (1 + nu))`.
    #[must_use]
    pub fn shear_modulus(&self) -> f64 {
        self.shear_modulus
            .unwrap_or(self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio)))
    }

    /// Checks that every parameter is finite and in its physical range.
    pub fn validate(&self) -> Result<(), RodError> {
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("density", self.density)?;
        // Past diamond's stiffness and osmium's density the numbers mean
        // a typo, and spring constants leave floating point's range.
        at_most(
            "youngs_modulus",
            self.youngs_modulus,
            MAX_MODULUS,
            "at most 1e13 Pa (diamond: 1.2e12)",
        )?;
        at_most(
            "density",
            self.density,
            MAX_DENSITY,
            "at most 1e5 kg/m^3 (osmium: 22,590)",
        )?;
        if let Some(g) = self.shear_modulus {
            positive("shear_modulus", g)?;
            at_most("shear_modulus", g, MAX_MODULUS, "at most 1e13 Pa")?;
        } else if !(self.poisson_ratio.is_finite()
            && self.poisson_ratio > -1.0
            && self.poisson_ratio <= 0.5)
        {
            return Err(RodError::InvalidParameter(ParamError::new(
                "poisson_ratio",
                self.poisson_ratio,
                "a number in (-1, 0.5]",
            )));
        }
        if !(self.damping_ratio.is_finite() && self.damping_ratio >= 0.0) {
            return Err(RodError::InvalidParameter(ParamError::new(
                "damping_ratio",
                self.damping_ratio,
                "a finite number >= 0",
            )));
        }
        Ok(())
    }
}

/// Largest elastic modulus accepted, Pa.
const MAX_MODULUS: f64 = 1e13;

/// Largest density accepted, kg/m^3.
const MAX_DENSITY: f64 = 1e5;

fn at_most(field: &'static str, value: f64, max: f64, expected: &str) -> Result<(), RodError> {
    if value <= max {
        Ok(())
    } else {
        Err(RodError::InvalidParameter(ParamError::new(
            field,
            format!("{value:e}"),
            expected,
        )))
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), RodError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RodError::InvalidParameter(ParamError::new(
            field,
            value,
            "a finite number > 0",
        )))
    }
}

/// Axial, bending and torsional stiffness of a section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectionStiffness {
    /// Axial stiffness `EA`, N.
    pub axial: f64,
    /// Bending stiffness `EI`, N m^2.
    pub bending: f64,
    /// Torsional stiffness `GJ`, N m^2.
    pub torsion: f64,
}

impl SectionStiffness {
    /// A solid round section of radius `r`: `EA = E pi r^2`,
    /// `EI = E pi r^4 / 4`, `GJ = G pi r^4 / 2`.
    #[must_use]
    pub fn round(material: &RodMaterial, radius: f64) -> Self {
        let area = std::f64::consts::PI * radius * radius;
        let i = area * radius * radius / 4.0;
        Self {
            axial: material.youngs_modulus * area,
            bending: material.youngs_modulus * i,
            torsion: material.shear_modulus() * 2.0 * i,
        }
    }

    /// Every stiffness times `factor`.
    #[must_use]
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            axial: self.axial * factor,
            bending: self.bending * factor,
            torsion: self.torsion * factor,
        }
    }
}

/// Spring constants of one prism segment (SPEC.md section 2, calibrated as
/// the module docs derive).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentSprings {
    /// Stiffness of each diagonal shear spring, N/m.
    pub shear: f64,
    /// Longitudinal-type stiffness `a = k_l + 4 k_f` of the segment, N/m;
    /// the builder splits it between longitudinal and flexion springs.
    pub axial_type: f64,
    /// Stiffness of the ring edges, N/m.
    pub ring: f64,
    /// What the springs give for a uniform strain of rigid rings.
    pub achieved: SectionStiffness,
}

/// Ring series factor `s` of the module docs. Each of the segment's two
/// rings gives half of the series compliance; a rigid (clamped) ring gives
/// none.
fn ring_series_factor(q: f64, length: f64, rigid_rings: u8) -> f64 {
    let ld2 = length * length + 3.0 * q;
    let compliant = 1.0 - 0.5 * f64::from(rigid_rings.min(2));
    1.0 / (1.0 + compliant * 2.0 * (3.0 * q / ld2) / RING_TO_SHEAR)
}

/// Springs of a segment of length `length` whose node radius squared is
/// `q`, with `EI` and `GJ` of `target` matched exactly. `rigid_rings`
/// counts the segment's rings that cannot deform (0, 1 or 2), such as a
/// clamped root ring.
#[must_use]
pub fn segment_springs(
    target: SectionStiffness,
    length: f64,
    q: f64,
    rigid_rings: u8,
) -> SegmentSprings {
    let l = length;
    let s = ring_series_factor(q, l, rigid_rings);
    let b = target.torsion * l / (4.5 * q * q);
    let ld2 = l * l + 3.0 * q;
    let shear = b * ld2 / (l * l);
    let a = ((target.bending - 0.75 * s * b * l * q) / (1.5 * l * q)).max(0.0);
    let achieved = SectionStiffness {
        axial: 3.0 * a * l + 6.0 * s * b * l,
        bending: 1.5 * a * l * q + 0.75 * s * b * l * q,
        torsion: 4.5 * b * q * q / l,
    };
    SegmentSprings {
        shear,
        axial_type: a,
        ring: RING_TO_SHEAR * shear,
        achieved,
    }
}

/// The node radius squared `rho^2` for a segment of length `length` with
/// section stiffness `target`: the one that matches `EA` as well, or, for
/// long segments, the least one that keeps [`MIN_LONGITUDINAL_SHARE`].
#[must_use]
pub fn node_radius_squared(target: SectionStiffness, length: f64) -> f64 {
    let axial_of = |q: f64| segment_springs(target, length, q, 0).achieved.axial;
    let share_of = |q: f64| {
        let sp = segment_springs(target, length, q, 0);
        3.0 * sp.axial_type * length / sp.achieved.axial
    };
    // A natural scale for the radius: r^2 from EI/EA = r^2/4.
    let r2 = 4.0 * target.bending / target.axial;
    let (lo, hi) = (r2 * 1e-3, r2 * 1e3 + 100.0 * length * length);
    // EA(q) decreases with q: find where it meets the target.
    let q_axial = bisect(lo, hi, |q| axial_of(q) - target.axial, false);
    // The longitudinal share increases with q.
    if share_of(q_axial) >= MIN_LONGITUDINAL_SHARE {
        q_axial
    } else {
        bisect(q_axial, hi, |q| share_of(q) - MIN_LONGITUDINAL_SHARE, true)
    }
}

/// Root of a monotone function on `[lo, hi]` by geometric bisection;
/// `increasing` says the sign of its slope. Clamps to the interval.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64, increasing: bool) -> f64 {
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        let above = f(mid) > 0.0;
        if above == increasing {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi / lo < 1.0 + 1e-13 {
            break;
        }
    }
    (lo * hi).sqrt()
}

/// First natural frequency (rad/s) of a uniform Euler-Bernoulli cantilever
/// of length `length`: `1.8751^2 / L^2 sqrt(EI / mu)`.
#[must_use]
pub fn cantilever_omega1(bending: f64, mass_per_length: f64, length: f64) -> f64 {
    const BETA1_L: f64 = 1.875_104_068_711_961;
    BETA1_L * BETA1_L / (length * length) * (bending / mass_per_length).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twig() -> RodMaterial {
        RodMaterial {
            poisson_ratio: 0.5,
            ..RodMaterial::default()
        }
    }

    #[test]
    fn short_segments_match_all_three_stiffnesses() {
        let target = SectionStiffness::round(&twig(), 2.5e-3);
        for length in [1e-3, 3e-3, 6e-3] {
            let q = node_radius_squared(target, length);
            let sp = segment_springs(target, length, q, 0);
            for (got, want) in [
                (sp.achieved.axial, target.axial),
                (sp.achieved.bending, target.bending),
                (sp.achieved.torsion, target.torsion),
            ] {
                assert!(
                    (got / want - 1.0).abs() < 1e-9,
                    "L={length}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn short_segments_put_nodes_near_r_over_sqrt2() {
        // As L -> 0 the calibration tends to rho = r / sqrt(2) (module docs).
        let r = 2.5e-3;
        let target = SectionStiffness::round(&twig(), r);
        let q = node_radius_squared(target, 1e-5);
        assert!((q / (r * r / 2.0) - 1.0).abs() < 0.01, "rho^2 = {q}");
    }

    #[test]
    fn long_segments_keep_bending_and_torsion() {
        let target = SectionStiffness::round(&twig(), 2.5e-3);
        let length = 0.03;
        let q = node_radius_squared(target, length);
        let sp = segment_springs(target, length, q, 0);
        assert!((sp.achieved.bending / target.bending - 1.0).abs() < 1e-9);
        assert!((sp.achieved.torsion / target.torsion - 1.0).abs() < 1e-9);
        assert!(sp.achieved.axial < target.axial);
        let share = 3.0 * sp.axial_type * length / sp.achieved.axial;
        assert!((share - MIN_LONGITUDINAL_SHARE).abs() < 1e-6);
    }

    #[test]
    fn shear_modulus_from_poisson() {
        let m = twig();
        assert!((m.shear_modulus() - 1.0e9 / 3.0).abs() < 1e-3);
    }

    #[test]
    fn omega1_of_the_test_cantilever() {
        // SPEC.md / issue: L = 0.3 m, r = 2.5 mm, E = 1 GPa, 900 kg/m^3: 8.19 Hz.
        let r: f64 = 2.5e-3;
        let ei = 1e9 * std::f64::consts::PI * r.powi(4) / 4.0;
        let mu = 900.0 * std::f64::consts::PI * r * r;
        let f = cantilever_omega1(ei, mu, 0.3) / (2.0 * std::f64::consts::PI);
        assert!((f - 8.19).abs() < 0.01, "{f}");
    }
}
