//! What an impact hands to the branch system (SPEC.md section 5), and how
//! a force or impulse at a point is shared by the rod nodes around it.
//!
//! The nodes under a hit (a leaf's three nodes and its petiole's tip ring;
//! the rings a bark triangle is skinned to) move together for the instant
//! of an impact, so the impulse is shared as on a rigid body of those
//! nodes: node `i` gets `m_i (dV + dw x r_i)` with `dV = J / M` and
//! `dw = I^-1 (r_p x J)`, `r` measured from the nodes' centre of mass and
//! `I` their inertia tensor. The shares sum to `J` and their moment is
//! `r_p x J`: linear and angular momentum are handed over exactly, and no
//! stiff internal mode is excited. (Barycentric weights on the corners of
//! the hit triangle would give the same net force, but a leaf is one rigid
//! plate on three nodes, not a triangle of its mesh.)
//!
//! - `paper`: the drop's kinetic energy `Eg = m v^2 / 2` loses a share
//!   `eps` to heat and `Ek = (1 - eps) Eg` goes in, as an impulse `J = s d`
//!   along the drop's direction `d`, `s` the root of the kinetic energy the
//!   impulse adds: `a s^2 / 2 + b s = Ek`, `a = sum m_i |A_i d|^2`, `b =
//!   sum m_i v_i . A_i d`.
//! - `physical`: a perfectly inelastic impact. The drop ends up moving
//!   with the surface, so it hands over `J = m (v - v_p)`, `v_p` the
//!   surface's velocity at the hit (`m v` on a leaf at rest). A drop that
//!   splashes off wood is assumed to leave with the surface's velocity on
//!   average (no rebound).

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::rod::{NodeId, RodError, RodSystem};

/// Impact model (SPEC.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImpactModel {
    /// Momentum handed over, conserved exactly.
    Physical,
    /// The drop's kinetic energy, less a share lost to heat.
    Paper,
}

/// The free nodes under a hit, as a rigid body for the instant of an
/// impact.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidPatch {
    nodes: Vec<NodeId>,
    masses: Vec<f64>,
    /// Positions relative to the centre of mass.
    arms: Vec<DVec3>,
    centre: DVec3,
    total_mass: f64,
    /// Inverse inertia about the centre of mass; none when the nodes are
    /// too few or on a line (the patch then only translates).
    inverse_inertia: Option<DMat3>,
}

impl RigidPatch {
    /// The patch of `nodes` (duplicates and fixed nodes dropped) in the
    /// system's current pose; none if every node is fixed.
    pub fn new(system: &RodSystem, nodes: &[NodeId]) -> Result<Option<Self>, RodError> {
        let mut ids: Vec<NodeId> = Vec::with_capacity(nodes.len());
        for &n in nodes {
            if n.0 as usize >= system.node_count() {
                return Err(RodError::NoSuch {
                    kind: "node",
                    index: n.0,
                });
            }
            if !system.is_fixed(n) && !ids.contains(&n) {
                ids.push(n);
            }
        }
        if ids.is_empty() {
            return Ok(None);
        }
        let masses: Vec<f64> = ids.iter().map(|n| system.masses()[n.0 as usize]).collect();
        let total_mass: f64 = masses.iter().sum();
        let positions: Vec<DVec3> = ids
            .iter()
            .map(|n| system.positions()[n.0 as usize])
            .collect();
        let centre = positions
            .iter()
            .zip(&masses)
            .map(|(p, m)| *p * *m)
            .sum::<DVec3>()
            / total_mass;
        let arms: Vec<DVec3> = positions.iter().map(|p| *p - centre).collect();
        let mut inertia = DMat3::ZERO;
        let mut extent: f64 = 0.0;
        for (r, m) in arms.iter().zip(&masses) {
            inertia += *m
                * (DMat3::from_diagonal(DVec3::splat(r.length_squared()))
                    - DMat3::from_cols(*r * r.x, *r * r.y, *r * r.z));
            extent = extent.max(r.length());
        }
        // On a line (or a point) the inertia is singular: translate only.
        let det = inertia.determinant();
        let scale = (total_mass * extent * extent).powi(3);
        let inverse_inertia = (ids.len() >= 3 && det > 1e-9 * scale).then(|| inertia.inverse());
        Ok(Some(Self {
            nodes: ids,
            masses,
            arms,
            centre,
            total_mass,
            inverse_inertia,
        }))
    }

    /// Total mass of the patch, kg.
    #[must_use]
    pub fn mass(&self) -> f64 {
        self.total_mass
    }

    /// The velocity change of each node per unit impulse `d` at `point`.
    fn response(&self, point: DVec3, d: DVec3) -> Vec<DVec3> {
        let dv = d / self.total_mass;
        let dw = self
            .inverse_inertia
            .map_or(DVec3::ZERO, |inv| inv * (point - self.centre).cross(d));
        self.arms.iter().map(|r| dv + dw.cross(*r)).collect()
    }

    /// The rigid motion of the patch: its centre of mass, the velocity
    /// there and the angular velocity (the momentum-preserving fit of its
    /// nodes' velocities).
    #[must_use]
    pub fn rigid_motion(&self, system: &RodSystem) -> (DVec3, DVec3, DVec3) {
        let v = |i: usize| system.velocities()[self.nodes[i].0 as usize];
        let momentum: DVec3 = (0..self.nodes.len()).map(|i| self.masses[i] * v(i)).sum();
        let linear = momentum / self.total_mass;
        let Some(inv) = self.inverse_inertia else {
            return (self.centre, linear, DVec3::ZERO);
        };
        let angular: DVec3 = (0..self.nodes.len())
            .map(|i| self.masses[i] * self.arms[i].cross(v(i) - linear))
            .sum();
        (self.centre, linear, inv * angular)
    }

    /// The velocity of the patch at `point` as a rigid body, m/s.
    #[must_use]
    pub fn velocity_at(&self, system: &RodSystem, point: DVec3) -> DVec3 {
        let (c, v, w) = self.rigid_motion(system);
        v + w.cross(point - c)
    }

    /// The node shares of a force (or impulse) `f` at `point`: same net
    /// force, same moment.
    #[must_use]
    pub fn shares(&self, point: DVec3, f: DVec3) -> Vec<(NodeId, DVec3)> {
        let r = self.response(point, f);
        self.nodes
            .iter()
            .zip(&self.masses)
            .zip(r)
            .map(|((n, m), a)| (*n, *m * a))
            .collect()
    }

    /// The node shares of a wrench: net force `force` (N) and moment
    /// `moment` about the world origin (N m).
    #[must_use]
    pub fn wrench_shares(&self, force: DVec3, moment: DVec3) -> Vec<(NodeId, DVec3)> {
        let about_centre = moment - self.centre.cross(force);
        let dv = force / self.total_mass;
        let dw = self
            .inverse_inertia
            .map_or(DVec3::ZERO, |inv| inv * about_centre);
        self.nodes
            .iter()
            .zip(&self.masses)
            .zip(&self.arms)
            .map(|((n, m), r)| (*n, *m * (dv + dw.cross(*r))))
            .collect()
    }

    /// Applies an impulse `j` at `point`; returns the kinetic energy it
    /// added, J.
    pub fn apply_impulse(
        &self,
        system: &mut RodSystem,
        point: DVec3,
        j: DVec3,
    ) -> Result<f64, RodError> {
        let mut gained = 0.0;
        for (n, share) in self.shares(point, j) {
            gained += system.apply_impulse(&[(n, 1.0)], share)?;
        }
        Ok(gained)
    }

    /// The impulse along the unit vector `d` at `point` that adds exactly
    /// `energy` J of kinetic energy to the patch as it moves now.
    #[must_use]
    pub fn impulse_for_energy(
        &self,
        system: &RodSystem,
        point: DVec3,
        d: DVec3,
        energy: f64,
    ) -> DVec3 {
        let resp = self.response(point, d);
        let (mut a, mut b) = (0.0, 0.0);
        for (i, r) in resp.iter().enumerate() {
            let v = system.velocities()[self.nodes[i].0 as usize];
            a += self.masses[i] * r.length_squared();
            b += self.masses[i] * v.dot(*r);
        }
        if a <= 0.0 || energy <= 0.0 {
            return DVec3::ZERO;
        }
        // a s^2 / 2 + b s - E = 0, the root s >= 0.
        let s = (-b + (b * b + 2.0 * a * energy).sqrt()) / a;
        d * s
    }
}

/// What one impact handed over.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImpactTransfer {
    /// The impulse, N s.
    pub impulse: DVec3,
    /// The kinetic energy it added to the rods, J.
    pub energy: f64,
    /// The drop's kinetic energy at impact, `m v^2 / 2`, J.
    pub drop_energy: f64,
}

/// Hands a drop of mass `mass` (kg) and velocity `velocity` (m/s) hitting
/// `point` over to `patch` under `model`; `loss` is the paper's `eps`.
pub fn impact(
    system: &mut RodSystem,
    patch: &RigidPatch,
    point: DVec3,
    mass: f64,
    velocity: DVec3,
    model: ImpactModel,
    loss: f64,
) -> Result<ImpactTransfer, RodError> {
    let drop_energy = 0.5 * mass * velocity.length_squared();
    let impulse = match model {
        ImpactModel::Physical => mass * (velocity - patch.velocity_at(system, point)),
        ImpactModel::Paper => {
            let speed = velocity.length();
            if speed == 0.0 {
                DVec3::ZERO
            } else {
                patch.impulse_for_energy(
                    system,
                    point,
                    velocity / speed,
                    (1.0 - loss) * drop_energy,
                )
            }
        }
    };
    let energy = patch.apply_impulse(system, point, impulse)?;
    Ok(ImpactTransfer {
        impulse,
        energy,
        drop_energy,
    })
}

#[cfg(test)]
mod tests {
    //! A drop's impulse shared over the nodes under the hit: the shares
    //! add up to the impulse and its moment, and applying them changes the
    //! patch's momentum by exactly the impulse.

    use glam::DVec3;

    use super::RigidPatch;
    use crate::bench::rod::{CantileverConfig, CantileverMode, build_cantilever};
    use crate::rod::{Integrator, NodeId, RingId};

    #[test]
    fn impulse_shares_keep_the_impulse_and_its_moment() {
        let cfg = CantileverConfig::new(CantileverMode::Freq, 10, Integrator::BackwardEuler);
        let (mut sys, tip) = build_cantilever(&cfg).unwrap();
        // The tip ring and the ring before it: six nodes, a rigid body.
        let mut nodes: Vec<NodeId> = sys.ring_nodes(tip).unwrap().to_vec();
        nodes.extend(sys.ring_nodes(RingId(tip.0 - 1)).unwrap());
        let patch = RigidPatch::new(&sys, &nodes).unwrap().unwrap();
        let p = sys.positions()[nodes[0].0 as usize] + DVec3::new(1e-3, 2e-3, 0.5e-3);
        let j = DVec3::new(0.2e-4, -0.5e-4, -1.3e-4);
        let shares = patch.shares(p, j);
        let net: DVec3 = shares.iter().map(|s| s.1).sum();
        let moment: DVec3 = shares
            .iter()
            .map(|(n, s)| (sys.positions()[n.0 as usize] - p).cross(*s))
            .sum();
        assert!(
            (net - j).length() < 1e-15 * j.length().max(1.0) + 1e-18,
            "net {net} vs {j}"
        );
        assert!(
            moment.length() < 1e-12 * j.length(),
            "moment about the point {moment}"
        );
        // Applied: the patch's momentum changes by j.
        let momentum = |sys: &crate::rod::RodSystem| -> DVec3 {
            nodes
                .iter()
                .map(|n| sys.masses()[n.0 as usize] * sys.velocities()[n.0 as usize])
                .sum()
        };
        let before = momentum(&sys);
        patch.apply_impulse(&mut sys, p, j).unwrap();
        let gained = momentum(&sys) - before;
        assert!(
            (gained - j).length() < 1e-12 * j.length(),
            "{gained} vs {j}"
        );
    }
}
