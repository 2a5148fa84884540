//! The Rosenbrock steps, ROS2 and ROS34, on the system linearised at the
//! step's start (see the module docs of [`super`]).

use glam::DVec3;

use super::implicit::Implicit;
use crate::rod::{RodError, RodSystem};

impl RodSystem {
    /// The first stage of either Rosenbrock step with `c = gamma h`: the
    /// system linearised at the current state and factored, with its
    /// right-hand side for `W^-1 F(y)` in `sys.rhs` (the caller solves it:
    /// its solution is `c k_v` by block); with the largest strain at this
    /// state. `scratch_positions` holds `c v` after it.
    fn first_stage(&mut self, c: f64) -> Result<(Implicit, f64), RodError> {
        let mut sys = self.take_implicit();
        let mut d = std::mem::take(&mut self.scratch_positions);
        d.clear();
        d.extend(self.velocities.iter().map(|v| c * *v));
        let result = self.linearise(&mut sys, c, &d);
        self.scratch_positions = d;
        match result {
            Ok(strain) => Ok((sys, strain)),
            Err(e) => {
                self.cache.implicit = Some(sys);
                Err(e)
            }
        }
    }

    /// One ROS2 step (Verwer et al. 1999) on the system linearised at the
    /// current state, with `W = I - gamma h J` and `J` the Jacobian of the
    /// first-order system there: `W k1 = F(y)`, `W k2 = F(y) + h J k1 - 2
    /// k1` (ROS2 proper takes `F(y + h k1)`; see the module docs), `y' = y
    /// + h (3 k1 + k2) / 2`. With `c = gamma h`, each stage's velocity part
    /// solves `(M + c D + c^2 K) s = c M r_v - c K (c r_x)` for `s = c k_v`
    /// (the one factorisation serves both) and `k_x = r_x + s`.
    pub(super) fn ros2_step(&mut self, h: f64) -> Result<f64, RodError> {
        const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
        let c = GAMMA * h;
        let inv_c = 1.0 / c;
        let n = self.positions.len();
        // Stage 1: r = F(y) = (v, M^-1 f).
        let (mut sys, strain) = self.first_stage(c)?;
        sys.solve_again();
        let mut d = std::mem::take(&mut self.scratch_positions);
        let mut stage = std::mem::take(&mut self.cache.stage);
        stage.resize(n);
        let Stage { k1_x, k1_v, e, .. } = &mut stage;
        k1_x.fill(DVec3::ZERO);
        k1_v.fill(DVec3::ZERO);
        for (blk, &i) in sys.block_node.iter().enumerate() {
            let s1 = sys.rhs[blk];
            k1_v[i] = inv_c * s1;
            k1_x[i] = self.velocities[i] + s1;
        }
        // Stage 2, with the forces at the stage state linearised, F(y + h
        // k1) = F(y) + h J k1 = k1 + (1 - gamma) h J k1 (as W k1 = F(y)):
        // r = -k1 + (1 - gamma) h J k1, so r_x = -k1_x + (1 - gamma) h k1_v
        // and c M r_v = -c M k1_v - c (1 - gamma) h (K k1_x + D k1_v).
        let b = (1.0 - GAMMA) * h;
        for i in 0..n {
            let r_x = b * k1_v[i] - k1_x[i];
            d[i] = b * k1_x[i] + c * r_x;
            e[i] = b * k1_v[i];
        }
        self.stiffness_rhs(&mut sys, c, &d, e);
        for (blk, &i) in sys.block_node.iter().enumerate() {
            sys.rhs[blk] -= (c * self.masses[i]) * k1_v[i];
        }
        sys.solve_again();
        for (blk, &i) in sys.block_node.iter().enumerate() {
            let s2 = sys.rhs[blk];
            let k2_v = inv_c * s2;
            let k2_x = (b * k1_v[i] - k1_x[i]) + s2;
            self.positions[i] += h * (1.5 * k1_x[i] + 0.5 * k2_x);
            self.velocities[i] += h * (1.5 * k1_v[i] + 0.5 * k2_v);
        }
        self.scratch_positions = d;
        self.cache.stage = stage;
        self.cache.implicit = Some(sys);
        Ok(strain)
    }
}

/// The Rosenbrock methods' stage vectors, kept between steps: ROS2's by
/// node, ROS34's by block.
#[derive(Clone, Debug, Default)]
pub(crate) struct Stage {
    k1_x: Vec<DVec3>,
    k1_v: Vec<DVec3>,
    e: Vec<DVec3>,
    blocks: Vec<Ros34Block>,
}

/// What ROS34 keeps of one block between its stages.
#[derive(Clone, Copy, Debug, Default)]
struct Ros34Block {
    /// The last solve's `sigma = c u_v`.
    sigma: DVec3,
    /// The last stage's `u_x`.
    u_x: DVec3,
    /// The weighted sums of the stages' `u_x` and `u_v`.
    sum_x: DVec3,
    sum_v: DVec3,
    /// `M sigma` of the last solve: the next stage's `c M r_v`.
    carry: DVec3,
}

impl Stage {
    /// Sizes ROS2's buffers by node.
    pub(super) fn resize(&mut self, n: usize) {
        for buf in [&mut self.k1_x, &mut self.k1_v, &mut self.e] {
            buf.resize(n, DVec3::ZERO);
        }
    }
}

/// ROS34's `gamma`: the single pole of its stability function is at `1 /
/// gamma`. The function is A-stable for `gamma` above about 0.2236
/// (Hairer and Wanner, Solving ODEs II, section IV.6); just above that
/// bound the visible modes are least damped (0.0034 of damping ratio for
/// an 8.19 Hz mode at one step of 1/30 s, by the linear analysis) while
/// the stiff ones still lose a factor of three a step at `omega h = 30`.
pub const ROS34_GAMMA: f64 = 0.23;

/// The weights `beta_k` of ROS34's step `y' = y + h sum_k beta_k W^-k
/// F(y)`, `W = I - gamma h J`, for the stability function `R(z) = N(z) /
/// (1 - gamma z)^4` with `N` the terms of `(1 - gamma z)^4 e^z` up to
/// `z^3` (Norsett's restricted Pade approximation: `R(z) = e^z + O(z^4)`,
/// `R(infinity) = 0`). With `u = 1 - gamma z`, `N = sum_m a_m u^m` and
/// `R - 1 = sum_m a_m u^(m - 4) - 1`, a polynomial in `w = 1 / u` that
/// vanishes at `w = 1`; `(R - 1) / z = gamma w (R - 1) / (w - 1)`.
pub fn ros34_weights(gamma: f64) -> [f64; 4] {
    // n_j: the coefficient of z^j in (1 - gamma z)^4 e^z.
    let binomial = [1.0, 4.0, 6.0, 4.0, 1.0];
    let factorial = [1.0, 1.0, 2.0, 6.0];
    let n: [f64; 4] = std::array::from_fn(|j| {
        (0..=j)
            .map(|i| binomial[i] * (-gamma).powi(i as i32) / factorial[j - i])
            .sum()
    });
    // z = (1 - u) / gamma: N as a polynomial in u, a_m.
    let mut a = [0.0f64; 4];
    for (j, nj) in n.iter().enumerate() {
        // ((1 - u) / gamma)^j = gamma^-j sum_m C(j, m) (-u)^m.
        let mut c = 1.0;
        for m in 0..=j {
            a[m] += nj * c * (-1.0f64).powi(m as i32) / gamma.powi(j as i32);
            c = c * (j - m) as f64 / (m + 1) as f64;
        }
    }
    // R - 1 as a polynomial in w: p_4 = a_0, p_3 = a_1, p_2 = a_2,
    // p_1 = a_3, p_0 = -1; divided by (w - 1), highest power first.
    let p = [a[0], a[1], a[2], a[3], -1.0];
    let mut q = [0.0f64; 4];
    let mut carry = 0.0;
    for k in 0..4 {
        carry += p[k];
        q[k] = carry;
    }
    // q[0] w^3 + q[1] w^2 + q[2] w + q[3]; beta_k multiplies w^k.
    [gamma * q[3], gamma * q[2], gamma * q[1], gamma * q[0]]
}

impl RodSystem {
    /// One ROS34 step on the system linearised at the current state: with
    /// `W = I - gamma h J`, `u_1 = W^-1 F(y)` and `u_k = W^-1 u_(k-1)`,
    /// `y' = y + h sum_k beta_k u_k` ([`ros34_weights`]). For the linear
    /// system this is the stability function `R(h J)` exactly, whatever
    /// the stage vectors' sizes, so no stage state is ever evaluated (see
    /// the module docs on ROS2 proper). With `c = gamma h`, each solve's
    /// velocity part is `(M + c D + c^2 K) sigma = c M r_v - c K (c r_x)`
    /// for `sigma = c u_v`, and `u_x = r_x + sigma`: one factorisation
    /// serves all four, and the stages after the first find their
    /// right-hand sides from the solve before and the dashpots alone
    /// ([`RodSystem::solve_rosenbrock_stage`]).
    pub(super) fn ros34_step(&mut self, h: f64) -> Result<f64, RodError> {
        let beta = ros34_weights(ROS34_GAMMA);
        let c = ROS34_GAMMA * h;
        let inv_c = 1.0 / c;
        let (mut sys, strain) = self.first_stage(c)?;
        let mut stage = std::mem::take(&mut self.cache.stage);
        let blocks = &mut stage.blocks;
        blocks.resize(sys.rhs.len(), Ros34Block::default());
        // After each solve, by block: the stage's sums, and the next
        // stage's right-hand side but for the springs' dashpots, `(2 M + c
        // D_node) sigma - c M r_v` ([`RodSystem::solve_rosenbrock_stage`]);
        // u_1 = W^-1 (v, M^-1 f): r_x = v, and c M r_v = c f.
        let (velocities, masses) = (&self.velocities[..], &self.masses[..]);
        let (mass_damping, back_damping) = (&self.mass_damping[..], &self.back_damping[..]);
        // The stages' solves do not read these: out of `sys` while the
        // passes borrow them.
        let block_node_owned = std::mem::take(&mut sys.block_node);
        let forces_owned = std::mem::take(&mut sys.forces);
        let (block_node, forces) = (&block_node_owned[..], &forces_owned[..]);
        let after = |k: usize| {
            let (b, last) = (beta[k], k + 1 == beta.len());
            move |start: usize, rows: &mut [DVec3], by_row: &mut [Ros34Block]| {
                for (j, (row, st)) in rows.iter_mut().zip(by_row).enumerate() {
                    let (blk, s) = (start + j, *row);
                    let i = block_node[blk];
                    st.sigma = s;
                    if k == 0 {
                        st.u_x = velocities[i] + s;
                        st.sum_x = b * st.u_x;
                        st.sum_v = (b * inv_c) * s;
                    } else {
                        st.u_x += s;
                        st.sum_x += b * st.u_x;
                        st.sum_v += (b * inv_c) * s;
                    }
                    if !last {
                        let m = masses[i];
                        let diagonal = m * mass_damping[i] + back_damping[i];
                        let c_m_r_v = if k == 0 { c * forces[blk] } else { st.carry };
                        *row = (2.0 * m + c * diagonal) * s - c_m_r_v;
                        st.carry = m * s;
                    }
                }
            }
        };
        sys.solve_then(blocks, after(0));
        for k in 1..beta.len() {
            self.solve_rosenbrock_stage(&mut sys, c, blocks, |st| st.sigma, after(k));
        }
        for (st, &i) in blocks.iter().zip(block_node) {
            self.positions[i] += h * st.sum_x;
            self.velocities[i] += h * st.sum_v;
        }
        sys.block_node = block_node_owned;
        sys.forces = forces_owned;
        self.cache.stage = stage;
        self.cache.implicit = Some(sys);
        Ok(strain)
    }
}
