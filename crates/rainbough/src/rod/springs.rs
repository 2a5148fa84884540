//! The spring set of a rod system: Hookean springs with dashpots along
//! their direction (SPEC.md section 2), stored as structures of arrays.
//!
//! Back springs are per node and live in [`RodSystem`](super::RodSystem),
//! since their anchor moves with a frame rather than with one other node.

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

/// The kinds of springs of the ETPSM (SPEC.md section 2 table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringKind {
    /// Structural `S_st`: an edge of a ring.
    RingEdge,
    /// Structural `S_st`: a node to the same node of the next ring.
    Longitudinal,
    /// Shear `S_sh`: a diagonal of a prism's side face.
    Shear,
    /// Bending (flexion) `S_fl`: a node to the same node two rings further.
    Flexion,
    /// A stiff link of a rigid attachment (a leaf's nodes to its ring).
    Attachment,
}

/// All springs of a system.
#[derive(Clone, Debug, Default)]
pub struct SpringSet {
    /// First node of each spring.
    pub a: Vec<u32>,
    /// Second node of each spring.
    pub b: Vec<u32>,
    /// Rest length, m.
    pub rest_length: Vec<f64>,
    /// Stiffness, N/m.
    pub stiffness: Vec<f64>,
    /// Dashpot coefficient along the spring, N s/m.
    pub damping: Vec<f64>,
    /// Kind.
    pub kind: Vec<SpringKind>,
}

impl SpringSet {
    /// Number of springs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// Number of springs of one kind.
    #[must_use]
    pub fn count(&self, kind: SpringKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    pub(crate) fn push(
        &mut self,
        a: u32,
        b: u32,
        rest_length: f64,
        stiffness: f64,
        kind: SpringKind,
    ) {
        self.a.push(a);
        self.b.push(b);
        self.rest_length.push(rest_length);
        self.stiffness.push(stiffness);
        self.damping.push(0.0);
        self.kind.push(kind);
    }

    /// Elastic energy `sum k (l - l0)^2 / 2`, J.
    #[must_use]
    pub fn elastic_energy(&self, x: &[DVec3]) -> f64 {
        (0..self.len())
            .map(|s| {
                let l = (x[self.b[s] as usize] - x[self.a[s] as usize]).length();
                let e = l - self.rest_length[s];
                0.5 * self.stiffness[s] * e * e
            })
            .sum()
    }

    /// The length of every spring at positions `x` and its reciprocal,
    /// into `out`. The squared lengths come first, then the square roots
    /// and reciprocals in a pass of their own over contiguous memory, so
    /// that they run in vector registers and overlap instead of each
    /// waiting for the last. Large sets go in chunks on the threads (each
    /// spring's arithmetic is its own, so the bits do not depend on them).
    pub(crate) fn lengths(&self, x: &[DVec3], out: &mut Vec<[f64; 2]>) {
        use rayon::prelude::*;
        let chunk = |a: &[u32], b: &[u32], out: &mut [[f64; 2]]| {
            for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
                *o = [(x[b as usize] - x[a as usize]).length_squared(), 0.0];
            }
            for o in out.iter_mut() {
                let l = o[0].sqrt();
                *o = [l, 1.0 / l];
            }
        };
        out.resize(self.a.len(), [0.0; 2]);
        if self.a.len() < 2 * LENGTHS_CHUNK {
            chunk(&self.a, &self.b, out);
            return;
        }
        out.par_chunks_mut(LENGTHS_CHUNK)
            .zip(self.a.par_chunks(LENGTHS_CHUNK))
            .zip(self.b.par_chunks(LENGTHS_CHUNK))
            .for_each(|((out, a), b)| chunk(a, b, out));
    }

    /// [`Self::lengths`], and the largest strain `|l - l0| / l0` met (NaN
    /// if a position is not finite), in one pass.
    pub(crate) fn lengths_and_max_strain(&self, x: &[DVec3], out: &mut Vec<[f64; 2]>) -> f64 {
        self.lengths(x, out);
        // The largest ratio, compared by cross-multiplication, so that
        // only the winner is divided.
        let (mut e_max, mut l0_max) = (0.0f64, 1.0f64);
        for (&[l, _], &l0) in out.iter().zip(&self.rest_length) {
            let e = (l - l0).abs();
            if e * l0_max > e_max * l0 || e.is_nan() {
                (e_max, l0_max) = (e, l0);
            }
        }
        e_max / l0_max
    }

    /// What spring `s` contributes at positions `x` and velocities `v`,
    /// given its length `l` and `1 / l` ([`Self::lengths`]): its force on
    /// `a` (and minus it on `b`), its strain and its stiffness block.
    #[inline(always)]
    pub(crate) fn terms(
        &self,
        s: usize,
        x: &[DVec3],
        v: &[DVec3],
        [l, inv_l]: [f64; 2],
    ) -> SpringTerms {
        self.terms_between(
            s,
            self.a[s] as usize,
            self.b[s] as usize,
            x,
            v,
            [l, inv_l],
            0.0,
        )
    }

    /// [`Self::terms`], given the spring's ends `a` and `b`, with the
    /// geometric part `g = 1 - l0 / l` of the stiffness block kept down to
    /// `geometric_floor` (<= 0; 0 keeps it under tension only).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn terms_between(
        &self,
        s: usize,
        a: usize,
        b: usize,
        x: &[DVec3],
        v: &[DVec3],
        [l, inv_l]: [f64; 2],
        geometric_floor: f64,
    ) -> SpringTerms {
        let l0 = self.rest_length[s];
        let n = (x[b] - x[a]) * inv_l;
        let stretch = l - l0;
        let rate = (v[b] - v[a]).dot(n);
        let k = self.stiffness[s];
        let geometric = (stretch * inv_l).max(geometric_floor);
        SpringTerms {
            force: n * (k * stretch + self.damping[s] * rate),
            n,
            strain: stretch.abs() / l0,
            axial: k * (1.0 - geometric),
            lateral: k * geometric,
        }
    }

    /// [`Self::terms`], finding the length itself.
    #[inline(always)]
    fn terms_here(&self, s: usize, x: &[DVec3], v: &[DVec3]) -> SpringTerms {
        let l = (x[self.b[s] as usize] - x[self.a[s] as usize]).length();
        self.terms(s, x, v, [l, 1.0 / l])
    }

    /// Adds spring and dashpot forces to `f`; returns the largest absolute
    /// strain `|l / l0 - 1|` met (for blow-up detection).
    pub fn accumulate_forces(&self, x: &[DVec3], v: &[DVec3], f: &mut [DVec3]) -> f64 {
        let mut max_strain = 0.0f64;
        for s in 0..self.len() {
            let t = self.terms_here(s, x, v);
            max_strain = max_keeping_nan(max_strain, t.strain);
            f[self.a[s] as usize] += t.force;
            f[self.b[s] as usize] -= t.force;
        }
        max_strain
    }

    /// The largest strain `|l - l0| / l0` of any spring at positions `x`;
    /// NaN if a position is not finite.
    #[must_use]
    pub fn max_strain(&self, x: &[DVec3]) -> f64 {
        self.most_strained(x).map_or(0.0, |(_, strain)| strain)
    }

    /// The most strained spring at positions `x` and its strain (the first
    /// NaN strain, if a position is not finite); none without springs.
    #[must_use]
    pub fn most_strained(&self, x: &[DVec3]) -> Option<(usize, f64)> {
        let mut worst: Option<(usize, f64)> = None;
        for s in 0..self.len() {
            let l = (x[self.b[s] as usize] - x[self.a[s] as usize]).length();
            let l0 = self.rest_length[s];
            let strain = (l - l0).abs() / l0;
            // NaN (a non-finite node) is kept, unlike with `f64::max`.
            if worst.is_none_or(|(_, m)| strain > m || (strain.is_nan() && !m.is_nan())) {
                worst = Some((s, strain));
            }
        }
        worst
    }

    /// Per spring, the least geometric part `g = 1 - l0 / l` its stiffness
    /// block keeps under [`Geometric::Full`]: its compression in the
    /// modelled shape `rest` (the prestress that holds a sag-free branch
    /// up, up to 2 % on the tree's petioles), less [`GEOMETRIC_MARGIN`].
    /// Dropping the geometric stiffness of prestressed springs, as
    /// [`Geometric::TensionOnly`] does, is an error of the Jacobian that
    /// damps the ringing by a share growing with the step: a leaf of the
    /// `single-leaf` scene flapping at 5.4 Hz with a damping ratio of 0.03
    /// rang with 0.34 at 1/120 s steps and 0.94 at 1/60 s; with these
    /// floors, 0.04 at both.
    #[must_use]
    pub(crate) fn geometric_floors(&self, rest: &[DVec3]) -> Vec<f64> {
        (0..self.len())
            .map(|s| {
                let l = (rest[self.b[s] as usize] - rest[self.a[s] as usize]).length();
                (1.0 - self.rest_length[s] / l).min(0.0) - GEOMETRIC_MARGIN
            })
            .collect()
    }

    /// The stiffness block `K_e` of spring `s` (the derivative of the force
    /// on `b` by the position of `a`) at positions `x`, with the geometric
    /// part dropped under compression.
    pub(crate) fn stiffness_block(&self, s: usize, x: &[DVec3]) -> DMat3 {
        // The velocities only enter the force, which is not used here.
        self.terms_here(s, x, x).stiffness()
    }
}

/// The larger of two strains, NaN (a non-finite node) if either is, unlike
/// `f64::max`.
#[inline(always)]
pub(crate) fn max_keeping_nan(a: f64, b: f64) -> f64 {
    if b > a || b.is_nan() { b } else { a }
}

/// Springs a thread takes at a time in [`SpringSet::lengths`]; sets of
/// fewer than twice as many are done on the calling thread.
const LENGTHS_CHUNK: usize = 8192;

/// How far past its compression in the modelled shape a spring keeps its
/// exact geometric stiffness in the implicit steps
/// ([`SpringSet::geometric_floors`]): 0.3 %, thirty times a ringing
/// cantilever's strain. Beyond it (a leaf spun through a large angle in
/// one linearised step, whose chords come out far too short) the exact
/// term's negative stiffness feeds the step energy rather than describing
/// a real state: with 1 %, the spun plate of the integrators' refinement
/// test gained half its energy in a BDF2 step.
pub(crate) const GEOMETRIC_MARGIN: f64 = 0.003;

/// Which geometric stiffness an implicit system is assembled with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Geometric {
    /// The exact derivative of the springs' forces, negative across a
    /// compressed spring, down to each spring's floor
    /// ([`SpringSet::geometric_floors`]).
    Full,
    /// Only under tension, so that every block is positive semidefinite
    /// and the implicit system positive definite at any step (Choi and Ko
    /// 2002).
    TensionOnly,
}

/// One spring's force, strain and stiffness at a state
/// ([`SpringSet::terms`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SpringTerms {
    /// Spring and dashpot force on the spring's first node, N.
    pub force: DVec3,
    /// Unit direction from the first node to the second.
    pub n: DVec3,
    /// `|l - l0| / l0` (NaN if a position is not finite).
    pub strain: f64,
    /// The stiffness block is `axial n n^T + lateral I`, N/m: `k (1 - g)`
    /// and `k g`, with the geometric part `g = 1 - l0 / l` kept down to a
    /// floor ([`SpringSet::terms_between`]).
    pub axial: f64,
    /// See `axial`.
    pub lateral: f64,
}

impl SpringTerms {
    /// `alpha n n^T + beta I`.
    #[inline]
    pub fn outer_plus_identity(n: DVec3, alpha: f64, beta: f64) -> DMat3 {
        let a = n * alpha;
        DMat3::from_cols(
            DVec3::new(a.x * n.x + beta, a.y * n.x, a.z * n.x),
            DVec3::new(a.x * n.y, a.y * n.y + beta, a.z * n.y),
            DVec3::new(a.x * n.z, a.y * n.z, a.z * n.z + beta),
        )
    }

    /// The stiffness block `K_e`.
    #[inline]
    pub fn stiffness(&self) -> DMat3 {
        Self::outer_plus_identity(self.n, self.axial, self.lateral)
    }
}
