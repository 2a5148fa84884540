//! What the drops on a leaf feel of the leaf's motion: the filter that
//! turns the leaf's step-to-step velocities into the accelerations the
//! drops respond to ([`LeafMotionFilter`]), and where a drop that leaves
//! the leaf starts its fall ([`release_point`]).

use glam::{DQuat, DVec3};

use super::{LeafMotion, Released};
use crate::rod::Frame;

/// How far clear of the leaf a released drop starts, beyond its radius,
/// m. The first sweep of the drop's fall starts there, so it must not find
/// the leaf it left: 0.1 mm is far above the collision tree's padding
/// (1e-9 of the scene) and the rounding of a leaf point, and far below a
/// drop's size (1 to 6 mm) and the distance it falls in a step, so the
/// shift does not show.
pub const RELEASE_CLEARANCE: f64 = 1e-4;

/// The motion of a leaf's frame at the last step it carried water, world
/// axes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Sample {
    /// Velocity of the frame's origin, m/s.
    velocity: DVec3,
    /// Angular velocity, rad/s.
    angular_velocity: DVec3,
    /// Filtered acceleration of the origin, m/s^2.
    acceleration: DVec3,
    /// Filtered angular acceleration, rad/s^2.
    angular_acceleration: DVec3,
}

/// Drops feel their leaf's acceleration averaged over their response time
/// (`water.response_time`): a first-order filter of the step's finite
/// difference of the frame's velocity and angular velocity, in world axes.
/// A dry leaf forgets its history ([`LeafMotionFilter::reset`]); its first
/// wet step feels no acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LeafMotionFilter {
    last: Option<Sample>,
}

impl LeafMotionFilter {
    /// Forgets the history (the leaf is dry).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Feeds one step of length `dt`, s: the frame origin's `velocity` and
    /// the `angular_velocity` now (world axes), with the drops' response
    /// time `tau`, s. Returns the motion the drops feel, in the leaf axes
    /// that `to_leaf` rotates world vectors into.
    pub fn update(
        &mut self,
        velocity: DVec3,
        angular_velocity: DVec3,
        to_leaf: DQuat,
        dt: f64,
        tau: f64,
    ) -> LeafMotion {
        let (a, alpha) = match self.last {
            Some(last) => {
                let s = dt / (tau + dt);
                (
                    last.acceleration + ((velocity - last.velocity) / dt - last.acceleration) * s,
                    last.angular_acceleration
                        + ((angular_velocity - last.angular_velocity) / dt
                            - last.angular_acceleration)
                            * s,
                )
            }
            None => (DVec3::ZERO, DVec3::ZERO),
        };
        self.last = Some(Sample {
            velocity,
            angular_velocity,
            acceleration: a,
            angular_acceleration: alpha,
        });
        LeafMotion {
            acceleration: to_leaf * a,
            angular_velocity: to_leaf * angular_velocity,
            angular_acceleration: to_leaf * alpha,
        }
    }
}

/// Where a drop that left the leaf with frame `frame` starts to fall,
/// world coordinates: its point on the leaf moved [`RELEASE_CLEARANCE`]
/// beyond its radius along the pull it feels there (`gravity`, world
/// axes, less the leaf's `motion`).
#[must_use]
pub fn release_point(
    released: &Released,
    frame: &Frame,
    gravity: DVec3,
    motion: &LeafMotion,
) -> DVec3 {
    let point = frame.transform_point(released.local);
    let radius = 0.5 * (6.0 * released.volume / std::f64::consts::PI).cbrt();
    let pull = (gravity - frame.rotation * motion.acceleration_at(released.local))
        .normalize_or(gravity.normalize_or(-DVec3::Z));
    point + pull * (radius + RELEASE_CLEARANCE)
}
