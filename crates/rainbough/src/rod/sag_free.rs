//! The sag-free rest state (SPEC.md section 2, "Rest state"): a modelled
//! or scanned branch is the shape it has *under* gravity, so the springs'
//! rest lengths are chosen so that the modelled geometry is in static
//! equilibrium under gravity and everything the rods carry.
//!
//! Of all the rest lengths that balance the weights at the modelled
//! geometry, this takes the one of least prestress energy `sum t_s^2 /
//! (2 k_s)` (`t_s` the spring tensions), the minimum-norm solution of the
//! equilibrium `B t = -F` weighted by the stiffnesses, as in Twigg and
//! Kacic-Alesic 2011 ("Optimization for sag-free simulations", SCA) where
//! the rest state is a free variable. With `K = B W B^T` the springs'
//! stiffness matrix at the modelled geometry, that solution is `t = W B^T
//! K^-1 F`: the tensions are those of the linear static sag `K u = F`, and
//! each rest length shortens by the stretch `n_s . (u_b - u_a)` the sag
//! would have given the spring. Because `B` is taken at the modelled
//! geometry itself, the balance holds there exactly (to the solver's
//! rounding), not only to first order: the rods start at rest and, with no
//! rain, stay.
//!
//! Back springs pull toward the modelled positions and carry no load.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{RodError, RodId, RodSystem};

/// What making a system sag-free changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SagFreeReport {
    /// Largest prestrain of a spring, `|l - l_rest| / l_rest` at the
    /// modelled geometry, dimensionless.
    pub max_prestrain: f64,
    /// The rod of that spring.
    pub max_prestrain_rod: Option<RodId>,
    /// Largest node displacement of the linear sag that the prestress
    /// removes, m: how far the branch would have fallen.
    pub removed_sag: f64,
}

impl RodSystem {
    /// Each free node's weight (its mass and what it carries under
    /// gravity), N; zero on fixed nodes.
    fn weights(&self) -> Vec<DVec3> {
        (0..self.positions.len())
            .map(|i| {
                if self.inv_masses[i] == 0.0 {
                    DVec3::ZERO
                } else {
                    self.masses[i] * self.params.gravity
                }
            })
            .collect()
    }

    /// For a start unloaded (`simulation.start = "rest"`): refuses a
    /// structure that its own weight would stretch past the spring limit:
    /// the largest spring strain of the linear static sag `K u = F`
    /// against [`RodParams::max_strain`](super::RodParams::max_strain). (A
    /// load switched on at t = 0 swings an undamped structure out to twice
    /// its static sag; damping and the stiffening of large deflections
    /// keep real branches below that, so the static sag is the test.)
    pub fn check_rest_start(&mut self) -> Result<(), RodError> {
        let loads = self.weights();
        if loads.iter().all(|f| *f == DVec3::ZERO) {
            return Ok(());
        }
        let Some(u) = self.static_displacement(&loads) else {
            // Not held rigidly: the step says what happens.
            return Ok(());
        };
        let (mut worst, mut rod) = (0.0f64, 0);
        for s in 0..self.springs.rest_length.len() {
            let (a, b) = (self.springs.a[s] as usize, self.springs.b[s] as usize);
            let d = self.positions[b] - self.positions[a];
            let strain = ((d / d.length()).dot(u[b] - u[a]) / self.springs.rest_length[s]).abs();
            if strain > worst {
                (worst, rod) = (strain, self.spring_rod[s].0);
            }
        }
        if worst > self.params.max_strain {
            return Err(RodError::Skeleton(format!(
                "rod {rod} is too weak to carry its own weight from an unloaded start: its static sag \
                 would stretch a spring by {:.0} % (limit {:.0} %); make it stiffer or thicker, or \
                 lighten what it carries",
                worst * 100.0,
                self.params.max_strain * 100.0
            )));
        }
        Ok(())
    }

    /// Sets the springs' rest lengths so that the current (modelled)
    /// geometry is in static equilibrium under gravity and the masses the
    /// nodes carry (see the module docs). Call once, after every rod,
    /// attachment and mass is added and before the first step. A
    /// prestrain past [`RodParams::max_strain`](super::RodParams::max_strain)
    /// means the structure is too weak to hold its own shape, and is
    /// refused naming the rod.
    pub fn make_sag_free(&mut self) -> Result<SagFreeReport, RodError> {
        self.check_unstepped()?;
        let loads = self.weights();
        if loads.iter().all(|f| *f == DVec3::ZERO) {
            return Ok(SagFreeReport::default());
        }
        let u = self.static_displacement(&loads).ok_or_else(|| {
            RodError::Skeleton(
            "the sag-free rest state has no solution: the rods are too weak to hold their modelled \
             shape to working precision (some far softer than others they carry), or are not held \
             rigidly by a clamped root; make them stiffer, or use simulation.start = \"rest\" to \
             start unloaded"
                .to_string(),
        )
        })?;
        let mut report = SagFreeReport {
            removed_sag: u.iter().map(|v| v.length()).fold(0.0, f64::max),
            ..SagFreeReport::default()
        };
        let mut rest = self.springs.rest_length.clone();
        for (s, rest_s) in rest.iter_mut().enumerate() {
            let (a, b) = (self.springs.a[s] as usize, self.springs.b[s] as usize);
            let d = self.positions[b] - self.positions[a];
            let l = d.length();
            let stretch = (d / l).dot(u[b] - u[a]);
            let new_rest = *rest_s - stretch;
            let prestrain = if new_rest > 0.0 {
                (l - new_rest).abs() / new_rest
            } else {
                f64::INFINITY
            };
            if prestrain > report.max_prestrain {
                report.max_prestrain = prestrain;
                report.max_prestrain_rod = Some(self.spring_rod[s]);
            }
            *rest_s = new_rest;
        }
        if report.max_prestrain > self.params.max_strain {
            let rod = report.max_prestrain_rod.map_or(0, |r| r.0);
            let need = if report.max_prestrain.is_finite() {
                format!(
                    "a spring prestrain of {:.0} %",
                    report.max_prestrain * 100.0
                )
            } else {
                "a spring shorter than nothing".to_string()
            };
            return Err(RodError::Skeleton(format!(
                "rod {rod} is too weak to hold its modelled shape under gravity: holding it needs \
                 {need} (limit {:.0} %); make it stiffer or thicker, lighten what it carries, or use \
                 simulation.start = \"rest\"",
                self.params.max_strain * 100.0
            )));
        }
        self.springs.rest_length = rest;
        // The stability bounds see the new rest lengths; the sparsity
        // analysis of the static solve serves the steps.
        self.cache.rest_lengths_changed();
        Ok(report)
    }
}
