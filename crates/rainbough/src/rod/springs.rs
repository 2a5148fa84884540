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

    /// Adds spring and dashpot forces to `f`; returns the largest absolute
    /// strain `|l / l0 - 1|` met (for blow-up detection).
    pub fn accumulate_forces(&self, x: &[DVec3], v: &[DVec3], f: &mut [DVec3]) -> f64 {
        let mut max_strain = 0.0f64;
        for s in 0..self.len() {
            let (a, b) = (self.a[s] as usize, self.b[s] as usize);
            let d = x[b] - x[a];
            let l = d.length();
            let l0 = self.rest_length[s];
            let n = d / l;
            let stretch = l - l0;
            let strain = stretch.abs() / l0;
            // NaN (a non-finite node) is kept, unlike with `f64::max`.
            if strain > max_strain || strain.is_nan() {
                max_strain = strain;
            }
            let rate = (v[b] - v[a]).dot(n);
            let force = n * (self.stiffness[s] * stretch + self.damping[s] * rate);
            f[a] += force;
            f[b] -= force;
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

    /// The stiffness block `K_e` of spring `s` (the derivative of the force
    /// on `b` by the position of `a`), with the geometric part dropped under
    /// compression so that the implicit system stays positive definite
    /// (Choi and Ko 2002), and its unit direction.
    #[inline]
    pub(crate) fn stiffness_block(&self, s: usize, x: &[DVec3]) -> (DMat3, DVec3) {
        let d = x[self.b[s] as usize] - x[self.a[s] as usize];
        let l = d.length();
        let n = d / l;
        let k = self.stiffness[s];
        let nn = DMat3::from_cols(n * n.x, n * n.y, n * n.z);
        let geometric = (1.0 - self.rest_length[s] / l).max(0.0);
        let block = k * (nn + geometric * (DMat3::IDENTITY - nn));
        (block, n)
    }
}
