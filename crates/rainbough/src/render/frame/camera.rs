//! Where a frame is seen from: the scene's camera pose (as POV-Ray, the
//! previews and the exports all take it), a movable [`ViewCamera`] and the
//! projection both preview renderers use.

use glam::DVec3;

use crate::world::World;

/// The camera: the scene's position and target, or framed on the world's
/// rest bounds; and its horizontal field of view, degrees.
#[must_use]
pub fn camera_pose(world: &World) -> (DVec3, DVec3, f64) {
    let (lo, hi) = world.rest_bounds();
    let centre = 0.5 * (lo + hi);
    let size = (hi - lo).length().max(0.05);
    let cam = &world.scene.camera;
    let look = cam.look_at.map_or(centre, DVec3::from_array);
    let position = cam.position.map_or(
        centre + DVec3::new(0.35, -1.3, 0.55) * size,
        DVec3::from_array,
    );
    (position, look, cam.fov_deg)
}

/// Where a picture is taken from: the eye, the point looked at, and the
/// horizontal field of view; up is +z. The renderers start from the
/// scene's ([`ViewCamera::of_scene`]); the viewer moves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewCamera {
    /// The eye, m.
    pub eye: DVec3,
    /// The point looked at, m.
    pub target: DVec3,
    /// Horizontal field of view, degrees.
    pub fov_deg: f64,
}

impl ViewCamera {
    /// The scene's camera (`[camera]`, or the framing of the scene's
    /// bounds it defaults to), as POV-Ray gets it.
    #[must_use]
    pub fn of_scene(world: &World) -> Self {
        let (eye, target, fov_deg) = camera_pose(world);
        Self {
            eye,
            target,
            fov_deg,
        }
    }

    /// The view ray (origin, unit direction) through the point `(x, y)`
    /// of a `width` x `height` picture, in pixels from its top left corner.
    #[must_use]
    pub fn ray(&self, x: f64, y: f64, width: u32, height: u32) -> (DVec3, DVec3) {
        let c = Camera::looking(self, (DVec3::ZERO, DVec3::ONE), width, height);
        let sx = (x / c.width * 2.0 - 1.0) * c.tan_h;
        let sy = (1.0 - y / c.height * 2.0) * c.tan_v;
        (self.eye, (c.forward + c.right * sx + c.up * sy).normalize())
    }
}

/// The scene's camera as both preview renderers use it.
pub(crate) struct Camera {
    pub(crate) eye: DVec3,
    pub(crate) right: DVec3,
    pub(crate) up: DVec3,
    pub(crate) forward: DVec3,
    pub(crate) tan_h: f64,
    pub(crate) tan_v: f64,
    pub(crate) near: f64,
    width: f64,
    height: f64,
}

impl Camera {
    /// The camera `view` over a scene whose rest bounds are `(lo, hi)`
    /// (they set the near plane).
    pub(crate) fn looking(
        view: &ViewCamera,
        (lo, hi): (DVec3, DVec3),
        width: u32,
        height: u32,
    ) -> Self {
        let (eye, look, fov) = (view.eye, view.target, view.fov_deg);
        let forward = (look - eye).normalize_or(DVec3::Y);
        let right = forward.cross(DVec3::Z).normalize_or(DVec3::X);
        let up = right.cross(forward);
        let tan_h = (0.5 * fov.to_radians()).tan();
        Self {
            eye,
            right,
            up,
            forward,
            tan_h,
            tan_v: tan_h * f64::from(height) / f64::from(width),
            near: 1e-3 * (hi - lo).length().max(0.05),
            width: f64::from(width),
            height: f64::from(height),
        }
    }

    /// Screen x, y and view depth of a point; none behind the near plane.
    pub(crate) fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z <= self.near {
            return None;
        }
        let x = d.dot(self.right) / (z * self.tan_h);
        let y = d.dot(self.up) / (z * self.tan_v);
        Some((
            (x + 1.0) * 0.5 * self.width,
            (1.0 - y) * 0.5 * self.height,
            z,
        ))
    }

    /// The view ray through pixel centre (i, j).
    pub(crate) fn ray(&self, i: usize, j: usize) -> DVec3 {
        let x = ((i as f64 + 0.5) / self.width * 2.0 - 1.0) * self.tan_h;
        let y = (1.0 - (j as f64 + 0.5) / self.height * 2.0) * self.tan_v;
        (self.forward + self.right * x + self.up * y).normalize()
    }
}
