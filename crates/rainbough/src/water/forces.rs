//! What the water does to the leaf: the forces of the drops on it, and the
//! leaf's own motion, which makes its frame non-inertial for the drops.

use glam::DVec3;

use super::drop::footprint_radius;
use super::{DropState, LeafWater, PressureModel, RetentionModel, WaterParams, surface};
use crate::leaf::LeafTemplate;

/// The rigid motion of a leaf, in its own frame: what makes it a
/// non-inertial frame for the drops on it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LeafMotion {
    /// Acceleration of the frame's origin, m/s^2.
    pub acceleration: DVec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration: DVec3,
}

impl LeafMotion {
    /// Acceleration of the leaf point `p` (leaf frame), m/s^2.
    #[must_use]
    pub fn acceleration_at(&self, p: DVec3) -> DVec3 {
        let w = self.angular_velocity;
        self.acceleration + self.angular_acceleration.cross(p) + w.cross(w.cross(p))
    }
}

impl LeafWater {
    /// The forces the water puts on the leaf, as (point, force) in the
    /// leaf frame: `gravity` is real gravity there, `motion` the leaf's.
    #[must_use]
    pub fn forces(
        &self,
        template: &LeafTemplate,
        params: &WaterParams,
        pressure: PressureModel,
        retention: RetentionModel,
        gravity: DVec3,
        motion: &LeafMotion,
    ) -> Vec<(DVec3, DVec3)> {
        let length = template.params.length;
        self.drops
            .iter()
            .map(|d| {
                let m = d.mass();
                let (point, px, py, normal) = surface(template, d.position);
                let force = match (d.state, pressure) {
                    // Hanging: the whole weight pulls at the edge.
                    (DropState::Hanging, _) => m * gravity,
                    // The paper: P = -G2 pressed on the leaf, scaled by
                    // phi = d / L capped at phi_t.
                    (_, PressureModel::Paper) => {
                        let phi = (d.position.x / length).clamp(0.0, params.phi_cap);
                        let gn = (m * gravity).dot(normal);
                        phi * normal * gn
                    }
                    // Physical, at rest: the leaf holds the whole weight.
                    (DropState::Resting, PressureModel::Physical) => m * gravity,
                    // Physical, running: the normal push and the
                    // resistances' reaction along the motion.
                    (DropState::Moving, PressureModel::Physical) => {
                        let weight = m * (gravity - motion.acceleration_at(point));
                        let gn = weight.dot(normal);
                        let pressing = (-gn).max(0.0);
                        let hold = Self::resistance(params, retention, d.volume, pressing);
                        let v3 = px * d.velocity.x + py * d.velocity.y;
                        let a = footprint_radius(d.volume, params.theta());
                        normal * gn.min(0.0)
                            + v3.normalize_or_zero() * hold
                            + v3 * params.viscous_drag * a
                    }
                };
                (point, force)
            })
            .collect()
    }
}
