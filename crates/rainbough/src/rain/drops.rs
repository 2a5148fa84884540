//! The falling drops, as parallel arrays.

use glam::DVec3;

use super::drop_volume;

/// Falling drops, as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drops {
    /// Positions now, m.
    pub position: Vec<DVec3>,
    /// Positions at the start of the last step, m: the swept segment of
    /// the collision test runs from here to `position`.
    pub previous: Vec<DVec3>,
    /// Velocities, m/s.
    pub velocity: Vec<DVec3>,
    /// Diameters, m.
    pub diameter: Vec<f64>,
    /// Drag coefficients `k`, 1/m (0 without drag).
    pub drag: Vec<f64>,
}

impl Drops {
    /// Number of drops.
    #[must_use]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a drop.
    pub fn push(&mut self, position: DVec3, velocity: DVec3, diameter: f64, drag: f64) {
        self.position.push(position);
        self.previous.push(position);
        self.velocity.push(velocity);
        self.diameter.push(diameter);
        self.drag.push(drag);
    }

    /// Volume of drop `i`, m^3.
    #[must_use]
    pub fn volume(&self, i: usize) -> f64 {
        drop_volume(self.diameter[i])
    }

    /// Keeps the drops for which `keep(i)` is true, in order.
    pub fn retain(&mut self, mut keep: impl FnMut(usize) -> bool) {
        let mut j = 0;
        for i in 0..self.len() {
            if keep(i) {
                self.position[j] = self.position[i];
                self.previous[j] = self.previous[i];
                self.velocity[j] = self.velocity[i];
                self.diameter[j] = self.diameter[i];
                self.drag[j] = self.drag[i];
                j += 1;
            }
        }
        self.position.truncate(j);
        self.previous.truncate(j);
        self.velocity.truncate(j);
        self.diameter.truncate(j);
        self.drag.truncate(j);
    }

    /// The streak a renderer draws for drop `i`: a cylinder from its
    /// position back along its velocity, speed x shutter long.
    #[must_use]
    pub fn streak(&self, i: usize, shutter: f64) -> (DVec3, DVec3, f64) {
        let p = self.position[i];
        (p - self.velocity[i] * shutter, p, 0.5 * self.diameter[i])
    }
}
