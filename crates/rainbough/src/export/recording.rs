//! What the interchange files animate, recorded frame by frame in
//! rainbough's axes (z up, metres): the pose of every ring and leaf, the
//! water on the leaves and the falling rain as spheres, and, for formats
//! that do not skin, the deformed bark. `anim.glb` and `anim.usda` are
//! both written from one [`Recording`].

use glam::DVec3;

use crate::rod::{Frame, RingId};
use crate::water::DropState;
use crate::world::World;

/// A drop drawn as a sphere of its volume.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DropSphere {
    /// Centre, world coordinates, m.
    pub centre: DVec3,
    /// Radius, m.
    pub radius: f64,
}

/// Radius of the sphere of volume `v`, m.
fn sphere_radius(v: f64) -> f64 {
    (3.0 * v / (4.0 * std::f64::consts::PI)).cbrt()
}

/// The water on the leaves now, one sphere per drop (hanging ones
/// included), in the order of the leaves and their drops: a resting or
/// running drop sits a little above the blade, as a cap of the contact
/// angle would; a hanging one below its edge point, along gravity, as
/// the POV-Ray frames draw it.
#[must_use]
pub fn leaf_drop_spheres(world: &World) -> Vec<DropSphere> {
    let theta = world.scene.water.theta();
    let mut out = Vec::new();
    for (k, leaf) in world.leaves.iter().enumerate() {
        let template = &world.templates[leaf.template];
        let f = leaf.frame(&world.rods);
        for d in &world.leaves.waters()[k].drops {
            let (p, _, _, n) = crate::water::surface(template, d.position);
            let r = sphere_radius(d.volume);
            let c = if d.state == DropState::Hanging {
                let down = f.rotation.inverse() * world.scene_gravity().normalize_or(-DVec3::Z);
                p + down * r * 0.8
            } else {
                p + n * r * (1.0 - theta.cos()) * 0.5
            };
            out.push(DropSphere {
                centre: f.transform_point(c),
                radius: r,
            });
        }
    }
    out
}

/// The falling rain now, one sphere per drop.
#[must_use]
pub fn rain_spheres(world: &World) -> Vec<DropSphere> {
    let d = &world.rain.drops;
    d.position
        .iter()
        .zip(&d.diameter)
        .map(|(p, dia)| DropSphere {
            centre: *p,
            radius: 0.5 * dia,
        })
        .collect()
}

/// Joint frames now: every ring, then every leaf.
#[must_use]
pub fn joint_frames(world: &World) -> Vec<Frame> {
    let mut out: Vec<Frame> = (0..world.rods.ring_count())
        .map(|i| {
            world
                .rods
                .ring_frame(RingId(i as u32))
                .expect("ring in range")
        })
        .collect();
    out.extend(world.leaves.iter().map(|l| l.frame(&world.rods)));
    out
}

/// Joint frames at rest: every ring, then every leaf.
#[must_use]
pub fn rest_joint_frames(world: &World) -> Vec<Frame> {
    let mut out: Vec<Frame> = (0..world.rods.ring_count())
        .map(|i| {
            world
                .rods
                .ring_rest_frame(RingId(i as u32))
                .expect("ring in range")
        })
        .collect();
    out.extend(world.leaves.iter().map(|l| l.rest_frame));
    out
}

/// The animation so far, one entry per recorded frame.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Recording {
    /// Also record the deformed bark (USD writes it as time-sampled
    /// points; glTF skins it and does not need it).
    pub with_bark: bool,
    /// Simulated time of each frame, s.
    pub times: Vec<f64>,
    /// Frame numbers.
    pub frames: Vec<u64>,
    /// Per frame, every ring's and every leaf's frame ([`joint_frames`]).
    pub joints: Vec<Vec<Frame>>,
    /// Per frame, the water on the leaves ([`leaf_drop_spheres`]).
    pub drops: Vec<Vec<DropSphere>>,
    /// Per frame, the falling rain ([`rain_spheres`]).
    pub rain: Vec<Vec<DropSphere>>,
    /// Per frame (with `with_bark`), the bark's and file foliage's
    /// deformed vertices, in the order of `World::bark_influences_rest`.
    pub bark: Vec<Vec<DVec3>>,
}

impl Recording {
    /// A recording that also keeps the bark when `with_bark`.
    #[must_use]
    pub fn new(with_bark: bool) -> Self {
        Self {
            with_bark,
            ..Self::default()
        }
    }

    /// Records the world now.
    pub fn record(&mut self, world: &World) {
        self.times.push(world.time());
        self.frames.push(world.frame);
        self.joints.push(joint_frames(world));
        self.drops.push(leaf_drop_spheres(world));
        self.rain.push(rain_spheres(world));
        if self.with_bark {
            let (mut bark, mut foliage) = (Vec::new(), Vec::new());
            world.deformed_bark(&mut bark, &mut foliage);
            bark.extend(foliage);
            self.bark.push(bark);
        }
    }

    /// Frames recorded.
    #[must_use]
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether no frame was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}
