//! Time integration of the rod system: `M x'' + D x' + K x = F(t)`
//! (SPEC.md eq. 3-5).
//!
//! Six schemes:
//! - [`Integrator::ExplicitEuler`], the paper's: `x += h v; v += h a(x, v)`
//!   with the old state. Kept for faithful reproduction; it amplifies every
//!   undamped oscillation a little each step, so stiff rods blow up under
//!   it unless damped (the blow-up check then stops the run).
//! - [`Integrator::SymplecticEuler`]: `v += h a(x, v); x += h v`. Energy
//!   stays bounded for steps under the stability limit.
//! - [`Integrator::BackwardEuler`]: one Newton step of
//!   `v' = v + h M^-1 f(x', v')`, `x' = x + h v'` (Baraff and Witkin 1998),
//!   solving `(M + h D + h^2 K) dv = h (f - h K v)` with a sparse LDL^T
//!   factorisation. Stable at any step, but first order: its numerical
//!   damping ratio is about `omega h / 2`, so it rings an 8 Hz cantilever
//!   with a damping ratio of 0.08 at 300 steps a second and damps it out
//!   in one period at one step a frame.
//! - [`Integrator::Bdf2`]: the two-step backward
//!   differentiation formula, `v' = (4 v - v_-) / 3 + c a'`, `x' = (4 x -
//!   x_-) / 3 + c v'` with `c = 2 h / 3`, linearised as backward Euler is
//!   (one Newton step, the same sparse LDL^T of `M + c D + c^2 K`). Second
//!   order and L-stable: the stiff ring and axial modes die within a step
//!   or two, while an 8 Hz cantilever at 240 steps a second keeps its
//!   frequency to 1.6 % with a numerical damping ratio of 0.003
//!   (docs/rod-model.md has the table). Its first step, and any step whose
//!   length differs from the last, is a backward Euler step.
//! - [`Integrator::Ros2`]: the two-stage Rosenbrock method ROS2 (Verwer,
//!   Spee, Blom and Hundsdorfer 1999, SIAM J. Sci. Comput. 20, 1456) with
//!   `gamma = 1 - 1/sqrt(2)`, applied to the system linearised at the
//!   step's start: `W k1 = F(y)`, `W k2 = F(y) + h J k1 - 2 k1`, `y' = y +
//!   h (3 k1 + k2) / 2`, `W = I - gamma h J`. One factorisation of the
//!   same `M + c D + c^2 K` (`c = gamma h`) serves both stages. Second
//!   order where the Jacobian is exact (as for BDF2, the parts it leaves
//!   out, the dashpots' turning and the geometric stiffness of springs
//!   compressed far past their modelled prestress, are first order) and
//!   L-stable, one step (no history), and
//!   with a much smaller
//!   error constant than BDF2: an 8 Hz cantilever keeps its frequency to
//!   0.8 % at 4 steps a frame, where BDF2 needs 8 for 1.6 %. The second
//!   stage's forces are linearised (`F(y + h k1)` as `F(y) + h J k1`)
//!   because evaluating them at the stage state, as ROS2 proper does, puts
//!   the stiff modes' stage values at `1 - 1/gamma = -2.4` times their
//!   size, and on the branch scenes the springs' turning then fed energy
//!   into them: every built-in scene blew up within a second at 3 and 4
//!   steps a frame.
//! - [`Integrator::Ros34`] (the default): a four-stage Rosenbrock method
//!   of the same linearisation, `u_1 = W^-1 F(y)`, `u_k = W^-1 u_(k-1)`,
//!   `y' = y + h sum_k beta_k u_k`, whose stability function is Norsett's
//!   restricted Pade approximation with a single pole, `R(z) = N(z) / (1 -
//!   gamma z)^4` with `N` the terms of `(1 - gamma z)^4 e^z` up to `z^3`:
//!   third order, L-stable, A-stable for `gamma` above about 0.2236, here
//!   0.23 (Hairer and Wanner, Solving ODEs II, section IV.6). The step
//!   never evaluates the forces away from its start, so on nonlinear
//!   forces it is second order, as ROS2 is; only its stability function,
//!   which rules the ringing, is third order. One factorisation and four
//!   solves a step; the stages after the first need no stiffness
//!   products. An 8 Hz cantilever keeps its frequency within 0.3 % of
//!   beam theory at 2 steps a frame with a damping ratio of 0.006, where
//!   ROS2 at 2 steps is 2.6 % off; a 15 Hz mode, by the linear analysis,
//!   is 0.6 % off with 0.003 of damping ratio, against ROS2's 2.4 % at 4
//!   steps. Only the linearisation's stability function enters the step:
//!   no stage vector is ever a state, so ROS2 proper's blow-up cannot
//!   occur.
//!   A Rosenbrock method of order 3 on nonlinear forces with the same
//!   stability function, its second and third stages' forces evaluated
//!   away from the step's start, damped the cantilever 12 times less at 2
//!   steps a frame but blew up on the branch scenes as ROS2 proper did
//!   (docs/rod-model.md).
//!
//! Every implicit system keeps the springs' exact geometric stiffness `k
//! (1 - l0 / l) (I - n n^T)`, negative across a compressed spring, down to
//! the spring's compression in the modelled shape less 0.3 %, and falls
//! back to keeping it under tension only (positive definite at any step)
//! where the system it gives is not positive definite. Dropping it under
//! every compression, as the implicit steps once did, damped a leaf held
//! up by its prestressed petiole with a damping ratio of 0.34 at 4 steps a
//! frame and 0.94 at 2, against 0.03 (0.04 now).
//!
//! Generalized-alpha (Chung and Hulbert 1993) was tried first: on the
//! cantilever it is more accurate per step, but one linearised step of it
//! is not robust on the branch scenes, since its velocity overshoots in the
//! stiff modes (first order in `omega h`) and the springs' turning then
//! drives the step far from its linearisation: the built-in scenes blew up
//! at frame-size steps.
//!
//! Explicit schemes substep automatically. The limit comes from
//! Gershgorin bounds `lambda_K >= max eig(M^-1 K)`, `lambda_C >= max
//! eig(M^-1 D)`: symplectic Euler on `x'' + c x' + k x = 0` is stable for
//! `k h^2 + 2 c h < 4` and `c h < 2`, so the substep is the root of
//! `lambda_K h^2 + 2 lambda_C h = 4`, times a safety factor.

use crate::param::ParamError;
use glam::{DAffine3, DVec3};
use serde::{Deserialize, Serialize};

use super::{RodError, RodId, RodSystem};

/// The time integrator of a rod system.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// The paper's explicit (forward) Euler.
    ExplicitEuler,
    /// Symplectic (semi-implicit) Euler.
    SymplecticEuler,
    /// Linearised backward Euler with a sparse direct solve.
    BackwardEuler,
    /// The two-step backward differentiation formula (BDF2), linearised,
    /// with the same sparse direct solve: second order, L-stable.
    Bdf2,
    /// The two-stage Rosenbrock method ROS2 (Verwer, Spee, Blom and
    /// Hundsdorfer 1999) with `gamma = 1 - 1/sqrt(2)`, on the system
    /// linearised at the step's start: second order, L-stable; one
    /// factorisation and two solves a step.
    Ros2,
    /// A four-stage Rosenbrock method of the system linearised at the
    /// step's start, with the L-stable, third-order stability function of
    /// a single pole `1 / gamma`, `gamma = 0.23` (Norsett's restricted
    /// Pade approximation): one factorisation and four solves a step, and
    /// accurate at one or two steps a frame (the default).
    #[default]
    Ros34,
}

impl Integrator {
    /// All integrators, for listings and benchmarks.
    pub const ALL: [Self; 6] = [
        Self::ExplicitEuler,
        Self::SymplecticEuler,
        Self::BackwardEuler,
        Self::Bdf2,
        Self::Ros2,
        Self::Ros34,
    ];

    /// The name used in files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::ExplicitEuler => "explicit-euler",
            Self::SymplecticEuler => "symplectic-euler",
            Self::BackwardEuler => "backward-euler",
            Self::Bdf2 => "bdf2",
            Self::Ros2 => "ros2",
            Self::Ros34 => "ros34",
        }
    }

    /// Parses a name as written by [`Integrator::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == name)
    }

    /// The steps a 1/30 s frame takes under this scheme unless a scene
    /// says otherwise (`simulation.steps_per_frame`): 2 for ROS34, whose
    /// 8 Hz cantilever is then within 0.3 % of its frequency with a
    /// damping ratio of 0.006 (docs/rod-model.md); 4 for the others (ROS2:
    /// 0.8 % and 0.002; the explicit schemes substep the rods further).
    #[must_use]
    pub fn steps_per_frame(self) -> usize {
        match self {
            Self::Ros34 => 2,
            _ => 4,
        }
    }

    /// Whether the scheme is explicit (and so substeps).
    #[must_use]
    pub fn is_explicit(self) -> bool {
        !matches!(
            self,
            Self::BackwardEuler | Self::Bdf2 | Self::Ros2 | Self::Ros34
        )
    }
}

/// What one call of [`RodSystem::step`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepStats {
    /// Substeps taken.
    pub substeps: u32,
    /// Length of each substep (of the shortest, after a refinement), s.
    pub substep_dt: f64,
    /// Largest spring strain met, dimensionless.
    pub max_strain: f64,
    /// Substeps that strained a spring past [`RodParams::max_strain`](super::RodParams::max_strain) and
    /// were taken again as two of half the length (implicit integrators;
    /// see [`RodSystem::step`]). Zero in a step that went as planned.
    pub refined: u32,
}

/// Most halvings of an implicit substep that left a spring strained past
/// the limit: 2^5 = 32 substeps in its place, before the step is called
/// unstable.
pub const MAX_REFINEMENTS: u32 = 5;

/// Derived data that depend on the structure and the masses only.
#[derive(Clone, Debug, Default)]
pub(crate) struct Cache {
    pub(crate) bounds: Option<(f64, f64)>,
    implicit: Option<implicit::Implicit>,
    /// BDF2's previous state: positions, velocities and the step that led
    /// from them to the current state (cleared by
    /// [`RodSystem::set_state`](super::RodSystem::set_state)).
    pub(crate) previous: Option<Previous>,
    /// The Rosenbrock methods' stage vectors.
    stage: Stage,
}

impl Cache {
    /// Forgets what depends on the rest lengths' values only (the explicit
    /// stability bounds and the schemes' history), keeping the implicit
    /// system's sparsity analysis, which depends on the structure alone.
    pub(crate) fn rest_lengths_changed(&mut self) {
        self.bounds = None;
        self.previous = None;
        if let Some(sys) = &mut self.implicit {
            sys.rest_lengths_changed();
        }
    }

    /// Adds an impulsive velocity change of node `i` to BDF2's previous
    /// state too, so that the step after an impulse carries exactly the
    /// impulse's momentum: BDF2's `(4 v - v_-) / 3` would otherwise hand
    /// on 4/3 of a jump that happened between two steps.
    pub(crate) fn shift_previous_velocity(&mut self, i: usize, dv: DVec3) {
        if let Some(p) = &mut self.previous {
            p.velocities[i] += dv;
        }
    }
}

/// The state one step back, for BDF2.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Previous {
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    step: f64,
}

/// Power iterations for the largest eigenvalue of the stability bound.
const POWER_ITERATIONS: usize = 200;

/// Margin over the power iteration's estimate, which approaches the
/// largest eigenvalue from below.
const POWER_MARGIN: f64 = 1.05;

impl RodSystem {
    /// Estimated stable substep of the explicit integrators, s (before the
    /// safety factor).
    pub fn explicit_stability_limit(&mut self) -> f64 {
        let (lk, lc) = self.bounds();
        let h = if lk > 0.0 {
            (-2.0 * lc + (4.0 * lc * lc + 16.0 * lk).sqrt()) / (2.0 * lk)
        } else if lc > 0.0 {
            2.0 / lc
        } else {
            f64::INFINITY
        };
        if lc > 0.0 { h.min(2.0 / lc) } else { h }
    }

    fn bounds(&mut self) -> (f64, f64) {
        self.ensure_damping();
        if let Some(b) = self.cache.bounds {
            return b;
        }
        let n = self.positions.len();
        let mut rk = vec![0.0f64; n];
        let mut rc = vec![0.0f64; n];
        let m = &self.masses;
        let free = |i: usize| self.inv_masses[i] != 0.0;
        for s in 0..self.springs.len() {
            let (a, b) = (self.springs.a[s] as usize, self.springs.b[s] as usize);
            let (k, d) = (self.springs.stiffness[s], self.springs.damping[s]);
            for (i, j) in [(a, b), (b, a)] {
                if !free(i) {
                    continue;
                }
                let off = if free(j) {
                    1.0 / (m[i] * m[j]).sqrt()
                } else {
                    0.0
                };
                rk[i] += k * (1.0 / m[i] + off);
                rc[i] += d * (1.0 / m[i] + off);
            }
        }
        let (mut lk, mut lc) = (0.0f64, 0.0f64);
        for i in 0..n {
            if free(i) {
                lk = lk.max(rk[i] + self.back_stiffness[i] / m[i]);
                lc = lc.max(rc[i] + self.back_damping[i] / m[i] + self.mass_damping[i]);
            }
        }
        // Gershgorin bounds are safe but loose; the power iteration's
        // Rayleigh quotient approaches the largest eigenvalue from below.
        let pk = POWER_MARGIN
            * self.largest_eigenvalue(&self.springs.stiffness, &self.back_stiffness, None);
        let pc = POWER_MARGIN
            * self.largest_eigenvalue(
                &self.springs.damping,
                &self.back_damping,
                Some(&self.mass_damping),
            );
        let bounds = (lk.min(pk), lc.min(pc));
        self.cache.bounds = Some(bounds);
        bounds
    }

    /// Largest eigenvalue of `M^-1/2 A M^-1/2` by power iteration, where `A`
    /// is assembled from per-spring coefficients along the springs' current
    /// directions plus per-node coefficients (`node / m`, and `mass_rate`
    /// already per unit mass).
    fn largest_eigenvalue(&self, spring: &[f64], node: &[f64], mass_rate: Option<&[f64]>) -> f64 {
        let n = self.positions.len();
        let free: Vec<bool> = (0..n).map(|i| self.inv_masses[i] != 0.0).collect();
        let isqrt_m: Vec<f64> = (0..n)
            .map(|i| {
                if free[i] {
                    self.inv_masses[i].sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        let dirs: Vec<DVec3> = (0..self.springs.len())
            .map(|s| {
                (self.positions[self.springs.b[s] as usize]
                    - self.positions[self.springs.a[s] as usize])
                    .normalize()
            })
            .collect();
        // A deterministic start with components along every direction.
        let mut x: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = i as f64;
                if free[i] {
                    DVec3::new(
                        (1.3 * t + 0.1).sin(),
                        (0.7 * t + 0.3).cos(),
                        (2.1 * t + 0.5).sin(),
                    )
                } else {
                    DVec3::ZERO
                }
            })
            .collect();
        let mut y = vec![DVec3::ZERO; n];
        let mut lambda = 0.0;
        for _ in 0..POWER_ITERATIONS {
            let norm = x.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            if norm == 0.0 {
                return 0.0;
            }
            x.iter_mut().for_each(|v| *v /= norm);
            for i in 0..n {
                let mut yi = node[i] * self.inv_masses[i] * x[i];
                if let Some(rate) = mass_rate {
                    yi += rate[i] * x[i];
                }
                y[i] = if free[i] { yi } else { DVec3::ZERO };
            }
            for s in 0..self.springs.len() {
                let (a, b) = (self.springs.a[s] as usize, self.springs.b[s] as usize);
                let d = dirs[s];
                let rel = (x[b] * isqrt_m[b] - x[a] * isqrt_m[a]).dot(d) * spring[s];
                // (K z)_a = K_e (z_a - z_b), (K z)_b = K_e (z_b - z_a).
                y[a] -= d * (rel * isqrt_m[a]);
                y[b] += d * (rel * isqrt_m[b]);
            }
            lambda = x.iter().zip(&y).map(|(a, b)| a.dot(*b)).sum::<f64>();
            std::mem::swap(&mut x, &mut y);
        }
        lambda
    }

    /// Advances the system by `dt` seconds with the configured integrator,
    /// substepping explicit ones below their stability limit. Forces given
    /// with [`apply_force`](Self::apply_force) act during the whole step and
    /// are cleared after it.
    pub fn step(&mut self, dt: f64) -> Result<StepStats, RodError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RodError::InvalidParameter(ParamError::new(
                "dt",
                dt,
                "a finite time step > 0 s",
            )));
        }
        self.ensure_damping();
        let integrator = self.params.integrator;
        let (substeps, h) = if integrator.is_explicit() && self.params.auto_substep {
            let limit = self.explicit_stability_limit() * self.params.explicit_safety;
            let needed = (dt / limit).ceil().max(1.0);
            if needed > f64::from(self.params.max_substeps) {
                return Err(RodError::Unstable {
                    time: self.time,
                    reason: format!(
                        "{} would need {needed:.0} substeps of {limit:.3e} s for a step of {dt:.3e} s \
                         (limit {}); this rod system is too stiff or too damped for an explicit \
                         integrator: use ros34, or mass damping (model.damping = \"mass\" in a scene)",
                        integrator.name(),
                        self.params.max_substeps
                    ),
                });
            }
            (needed as u32, dt / needed)
        } else {
            (1, dt)
        };
        let mut stats = StepStats {
            substeps: 0,
            substep_dt: h,
            max_strain: 0.0,
            refined: 0,
        };
        let result = self.substeps(integrator, substeps, h, &mut stats);
        // Forces are for this step only, whether it succeeded or not.
        self.external.iter_mut().for_each(|f| *f = DVec3::ZERO);
        result.map(|()| stats)
    }

    fn substeps(
        &mut self,
        integrator: Integrator,
        substeps: u32,
        h: f64,
        stats: &mut StepStats,
    ) -> Result<(), RodError> {
        for k in 0..substeps {
            let strain = if integrator.is_explicit() {
                let strain = self.explicit_substep(h, integrator == Integrator::SymplecticEuler);
                self.time += h;
                stats.substeps += 1;
                strain
            } else {
                self.implicit_substep(integrator, h, 0, stats)?
            };
            stats.max_strain = stats.max_strain.max(strain);
            // A non-finite node shows in the springs' strain at once; the
            // full scan of every position and velocity runs every 16
            // substeps and at the end of the step.
            self.check_sane(strain, k % 16 == 15 || k + 1 == substeps)?;
        }
        Ok(())
    }

    /// One implicit substep of length `h`; returns the largest strain met.
    ///
    /// The implicit steps are linearised (one Newton iteration), which is
    /// exact for small motions and stable at any step, but a node swept
    /// through a large angle in one step, such as a small leaf spun by a
    /// heavy drop on its edge, comes out stretched along the chord. A
    /// substep that leaves a spring strained past
    /// [`RodParams::max_strain`](super::RodParams::max_strain) is therefore taken again from where it
    /// started as two substeps of `h / 2`, each refined in turn, up to
    /// [`MAX_REFINEMENTS`] halvings; only then is the system called
    /// unstable. A substep that stays within the limit is kept as it was,
    /// so runs that never meet such a load are bit-identical with or
    /// without the refinement.
    fn implicit_substep(
        &mut self,
        integrator: Integrator,
        h: f64,
        depth: u32,
        stats: &mut StepStats,
    ) -> Result<f64, RodError> {
        let t0 = self.time;
        let mut start = std::mem::take(&mut self.scratch_rollback);
        start.0.clone_from(&self.positions);
        start.1.clone_from(&self.velocities);
        let before = match integrator {
            Integrator::Bdf2 => self.bdf2_step(h),
            Integrator::Ros2 => self.ros2_step(h),
            Integrator::Ros34 => self.ros34_step(h),
            _ => self.implicit_step(h),
        };
        let after = match before {
            Ok(_) => {
                // The lengths found here are the next linearisation's.
                let mut lengths = std::mem::take(&mut self.scratch_lengths);
                let strain = self
                    .springs
                    .lengths_and_max_strain(&self.positions, &mut lengths);
                self.scratch_lengths = lengths;
                self.lengths_current = true;
                strain
            }
            Err(_) => f64::INFINITY,
        };
        let fits = after <= self.params.max_strain;
        if fits || depth >= MAX_REFINEMENTS {
            self.scratch_rollback = start;
            let before = before?;
            self.time = t0 + h;
            stats.substeps += 1;
            stats.substep_dt = stats.substep_dt.min(h);
            // NaN, if any, goes on to `check_sane`.
            return Ok(if after.is_nan() {
                after
            } else {
                before.max(after)
            });
        }
        // Back to the start, without BDF2's history (its next step is a
        // backward Euler step at the new length).
        self.positions.clone_from(&start.0);
        self.velocities.clone_from(&start.1);
        self.lengths_current = false;
        self.scratch_rollback = start;
        self.cache.previous = None;
        stats.refined += 1;
        let first = self.implicit_substep(integrator, 0.5 * h, depth + 1, stats)?;
        let second = self.implicit_substep(integrator, 0.5 * h, depth + 1, stats)?;
        // The same end time as an unrefined substep, to the bit.
        self.time = t0 + h;
        Ok(if first.is_nan() || second.is_nan() {
            f64::NAN
        } else {
            first.max(second)
        })
    }

    /// What to try when a run blows up under the current integrator.
    fn remedy(&self) -> &'static str {
        match self.params.integrator {
            Integrator::ExplicitEuler => {
                "explicit-euler amplifies undamped oscillations at any step: use symplectic-euler or ros34"
            }
            Integrator::SymplecticEuler => "use ros34, or a smaller step",
            Integrator::BackwardEuler | Integrator::Bdf2 | Integrator::Ros2 | Integrator::Ros34 => {
                "implicit integrators are stable at any step, so the loads drove it there: check forces, impulses \
                 and materials, or take smaller steps"
            }
        }
    }

    fn check_sane(&self, strain: f64, scan: bool) -> Result<(), RodError> {
        let sum: f64 = if scan {
            self.velocities.iter().map(|v| v.x + v.y + v.z).sum::<f64>()
                + self.positions.iter().map(|p| p.x + p.y + p.z).sum::<f64>()
        } else {
            0.0
        };
        if !sum.is_finite() || !strain.is_finite() {
            return Err(RodError::Unstable {
                time: self.time,
                reason: format!(
                    "a position or velocity is not finite under {}; {}",
                    self.params.integrator.name(),
                    self.remedy()
                ),
            });
        }
        if strain > self.params.max_strain {
            let (rod, length) = self.worst_spring_rod();
            return Err(RodError::Unstable {
                time: self.time,
                reason: format!(
                    "a spring of rod {} (length {:.3} m) reached a strain of {:.0} % (limit {:.0} %) under {}; {}",
                    rod.0,
                    length,
                    strain * 100.0,
                    self.params.max_strain * 100.0,
                    self.params.integrator.name(),
                    self.remedy()
                ),
            });
        }
        Ok(())
    }

    /// The rod holding the most strained spring now, and that rod's length
    /// (m), for naming it in an error.
    fn worst_spring_rod(&self) -> (RodId, f64) {
        let spring = self
            .springs
            .most_strained(&self.positions)
            .map_or(0, |(s, _)| s);
        let rod = self.spring_rod[spring];
        (rod, self.rods.get(rod.0 as usize).map_or(0.0, |r| r.length))
    }

    /// All forces at the current state into `f`; returns the largest strain.
    fn total_forces(&mut self, f: &mut Vec<DVec3>) -> f64 {
        f.clear();
        f.extend((0..self.positions.len()).map(|i| {
            self.external[i]
                + self.masses[i] * (self.params.gravity - self.mass_damping[i] * self.velocities[i])
        }));
        let strain = self
            .springs
            .accumulate_forces(&self.positions, &self.velocities, f);
        self.add_back_spring_forces(f);
        strain
    }

    /// Adds the back springs' and back dashpots' forces to `f`, by node.
    fn add_back_spring_forces(&mut self, f: &mut [DVec3]) {
        if self.params.back_spring_ratio <= 0.0 {
            return;
        }
        let mut frames = std::mem::take(&mut self.scratch_frames);
        self.anchor_frames_into(&mut frames);
        for (i, fi) in f.iter_mut().enumerate() {
            if let Some(back) = self.back_spring_force(i, &frames) {
                *fi -= back;
            }
        }
        self.scratch_frames = frames;
    }

    /// Minus the force of node `i`'s back spring and back dashpot, if it
    /// has one, with the rods' anchor frames `frames` (`anchor_frames_into`).
    #[inline]
    pub(super) fn back_spring_force(&self, i: usize, frames: &[DAffine3]) -> Option<DVec3> {
        let a = self.anchors[i]?;
        let rest = frames[a.rod.0 as usize].transform_point3(a.local);
        Some(
            self.back_stiffness[i] * (self.positions[i] - rest)
                + self.back_damping[i] * self.velocities[i],
        )
    }

    fn explicit_substep(&mut self, h: f64, symplectic: bool) -> f64 {
        self.lengths_current = false;
        let mut f = std::mem::take(&mut self.scratch_forces);
        let strain = self.total_forces(&mut f);
        for i in 0..self.positions.len() {
            let w = self.inv_masses[i];
            if w == 0.0 {
                continue;
            }
            let v_old = self.velocities[i];
            let v_new = v_old + h * w * f[i];
            self.velocities[i] = v_new;
            self.positions[i] += h * if symplectic { v_new } else { v_old };
        }
        self.scratch_forces = f;
        strain
    }

    fn implicit_step(&mut self, h: f64) -> Result<f64, RodError> {
        let mut sys = self.take_implicit();
        // (M + h D + h^2 K) dv = h f - h K (h v).
        let mut hv = std::mem::take(&mut self.scratch_positions);
        hv.clear();
        hv.extend(self.velocities.iter().map(|v| h * *v));
        let result = self.linearise(&mut sys, h, &hv);
        self.scratch_positions = hv;
        if result.is_ok() {
            sys.solve_again();
            for (blk, &i) in sys.block_node.iter().enumerate() {
                let dv = sys.rhs[blk];
                self.velocities[i] += dv;
                self.positions[i] += h * self.velocities[i];
            }
        }
        self.cache.implicit = Some(sys);
        result
    }

    /// One linearised BDF2 step. With `c = 2 h / 3`, `x' = (4 x - x_-) / 3 +
    /// c v'` and `M (v' - (4 v - v_-) / 3) = c f(x', v')`; linearising `f`
    /// at the current state with `x' - x = d + c dv`, `d = (x - x_-) / 3 + c
    /// v`, gives `(M + c D + c^2 K) dv = c f - c K d - M (v_- - v) / 3`.
    /// Without a previous state of the same step length it takes a
    /// backward Euler step (BDF1) and keeps the state for the next.
    fn bdf2_step(&mut self, h: f64) -> Result<f64, RodError> {
        let previous = self.cache.previous.take().filter(|p| {
            // The same step to a relative 1e-9: a frame's steps are equal
            // up to rounding.
            (p.step - h).abs() <= 1e-9 * h && p.positions.len() == self.positions.len()
        });
        let Some(mut previous) = previous else {
            let positions = self.positions.clone();
            let velocities = self.velocities.clone();
            let strain = self.implicit_step(h)?;
            self.cache.previous = Some(Previous {
                positions,
                velocities,
                step: h,
            });
            return Ok(strain);
        };
        let c = 2.0 * h / 3.0;
        let mut sys = self.take_implicit();
        let mut d = std::mem::take(&mut self.scratch_positions);
        d.clear();
        d.extend(
            (0..self.positions.len()).map(|i| {
                (self.positions[i] - previous.positions[i]) / 3.0 + c * self.velocities[i]
            }),
        );
        let result = self.linearise(&mut sys, c, &d);
        self.scratch_positions = d;
        if result.is_ok() {
            for (blk, &i) in sys.block_node.iter().enumerate() {
                sys.rhs[blk] -=
                    self.masses[i] * (previous.velocities[i] - self.velocities[i]) / 3.0;
            }
            sys.solve_again();
            for (blk, &i) in sys.block_node.iter().enumerate() {
                let (x, v) = (self.positions[i], self.velocities[i]);
                let v_new = v + sys.rhs[blk];
                self.positions[i] = (4.0 * x - previous.positions[i]) / 3.0 + c * v_new;
                self.velocities[i] = v_new;
                previous.positions[i] = x;
                previous.velocities[i] = v;
            }
            self.cache.previous = Some(previous);
        }
        self.cache.implicit = Some(sys);
        result
    }
}

mod implicit;
pub use implicit::StepMatrix;
mod rosenbrock;

pub(crate) use rosenbrock::Stage;
pub use rosenbrock::{ROS34_GAMMA, ros34_weights};
#[cfg(test)]
mod tests;
