//! The viewer's orbit camera: turns about its target (yaw about +z,
//! pitch above the horizon), pans in the picture's plane and zooms along
//! its line of sight, starting from the scene's camera.

use glam::DVec3;
use rainbough::render::ViewCamera;

/// The steepest pitch, degrees: at 90 the line of sight is vertical and
/// the picture's right (line of sight x up) is undefined.
const MAX_PITCH_DEG: f64 = 89.0;
/// Closest the eye comes to its target, m (a zoom cannot pass through it).
const MIN_DISTANCE: f64 = 1e-3;

/// The camera the window draws from.
#[derive(Clone, Debug)]
pub struct Orbit {
    home: ViewCamera,
    now: ViewCamera,
}

impl Orbit {
    pub fn new(home: ViewCamera) -> Self {
        Self { home, now: home }
    }

    pub fn view(&self) -> ViewCamera {
        self.now
    }

    /// Back to the scene's camera (R).
    pub fn reset(&mut self) {
        self.now = self.home;
    }

    /// Distance, yaw and pitch (radians) of the eye about the target.
    fn spherical(&self) -> (f64, f64, f64) {
        let d = self.now.eye - self.now.target;
        let r = d.length().max(MIN_DISTANCE);
        (r, d.y.atan2(d.x), (d.z / r).clamp(-1.0, 1.0).asin())
    }

    fn place(&mut self, r: f64, yaw: f64, pitch: f64) {
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        self.now.eye = self.now.target + r * DVec3::new(cp * cy, cp * sy, sp);
    }

    /// Turns the eye by `yaw_deg` about the vertical through the target
    /// and `pitch_deg` up (relative).
    pub fn orbit(&mut self, yaw_deg: f64, pitch_deg: f64) {
        let (r, yaw, pitch) = self.spherical();
        let max = MAX_PITCH_DEG.to_radians();
        let pitch = (pitch + pitch_deg.to_radians()).clamp(-max, max);
        self.place(r, yaw + yaw_deg.to_radians(), pitch);
    }

    /// Moves the eye `factor` times closer to the target.
    pub fn zoom(&mut self, factor: f64) {
        let (r, yaw, pitch) = self.spherical();
        self.place((r / factor).max(MIN_DISTANCE), yaw, pitch);
    }

    /// Drags the scene by `(dx, dy)` pixels of a picture `width` pixels
    /// wide: the point under the cursor at the target's depth stays under
    /// it.
    pub fn pan(&mut self, dx: f64, dy: f64, width: u32) {
        let v = self.now;
        let forward = (v.target - v.eye).normalize_or(DVec3::Y);
        let right = forward.cross(DVec3::Z).normalize_or(DVec3::X);
        let up = right.cross(forward);
        // Half the picture's width at the target's depth, m (the field of
        // view is horizontal).
        let half = (v.target - v.eye).length() * (0.5 * v.fov_deg.to_radians()).tan();
        let metres_per_pixel = 2.0 * half / f64::from(width.max(1));
        let shift = (-right * dx + up * dy) * metres_per_pixel;
        self.now.eye += shift;
        self.now.target += shift;
    }

    /// Looks at `point` from the current direction, from far enough that a
    /// sphere of `radius` fills about a third of the picture (F).
    pub fn frame(&mut self, point: DVec3, radius: f64) {
        let (_, yaw, pitch) = self.spherical();
        self.now.target = point;
        let half = (0.5 * self.now.fov_deg.to_radians()).tan();
        self.place((3.0 * radius / half).max(MIN_DISTANCE), yaw, pitch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orbit() -> Orbit {
        Orbit::new(ViewCamera {
            eye: DVec3::new(0.0, -2.0, 0.0),
            target: DVec3::ZERO,
            fov_deg: 40.0,
        })
    }

    #[test]
    fn orbit_keeps_the_distance_and_zoom_halves_it() {
        let mut o = orbit();
        o.orbit(90.0, 30.0);
        let v = o.view();
        assert!((v.eye.length() - 2.0).abs() < 1e-12);
        assert!((v.eye.z - 1.0).abs() < 1e-12);
        o.zoom(2.0);
        assert!((o.view().eye.length() - 1.0).abs() < 1e-12);
        o.orbit(0.0, 200.0);
        let v = o.view();
        assert!(v.eye.z / v.eye.length() < 1.0 - 1e-6, "pitch is clamped");
        o.reset();
        assert_eq!(o.view(), orbit().view());
    }

    #[test]
    fn a_pan_moves_eye_and_target_together() {
        let mut o = orbit();
        o.pan(10.0, 0.0, 100);
        let v = o.view();
        assert!(v.target.x < 0.0);
        assert!(((v.eye - v.target).length() - 2.0).abs() < 1e-12);
    }
}
