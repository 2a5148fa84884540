//! One frame of a world as every renderer draws it ([`FrameScene`]): the
//! camera and the light, the bark and foliage deformed to the pose, each
//! leaf's mesh with its texture of the frame, the water on it, and the
//! falling rain's streaks. It is built once per frame, reading the world;
//! the software preview, the GPU preview and the POV-Ray writer each draw
//! from it, so the three cannot drift apart in what they show.
//!
//! - [`camera`]: the scene's camera pose and the preview projection;
//! - [`water`]: the water on a leaf as triangles (caps, hanging drops);
//! - [`texture`]: a leaf's texture of the frame from its maps.

pub mod camera;
pub mod texture;
pub mod water;

use glam::DVec3;
use image::{GrayImage, RgbaImage};
use rayon::prelude::*;

pub(crate) use camera::Camera;
pub use camera::{ViewCamera, camera_pose};
pub use texture::{leaf_texture, leaf_texture_and_wetness, leaf_texture_with_water};
pub use water::{leaf_water_from_maps, leaf_water_mesh};

use crate::scene::WaterRoute;
use crate::world::{LeafId, World};

/// The bark's colour in the previews (linear RGB).
pub const BARK_COLOUR: [f64; 3] = [0.36, 0.25, 0.16];

/// The colour of a mesh file's own foliage in the previews (linear RGB).
pub const FOLIAGE_COLOUR: [f64; 3] = [0.2, 0.4, 0.12];

/// How a renderer draws the water: the leaf's colour under it, and the
/// water's own triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaterLook {
    /// The previews' caps route: glassy caps of the drops and tails
    /// blended over the leaf, the leaf under them wet (eq. 10 at full
    /// wetness).
    GlassyCaps,
    /// POV-Ray's caps route: caps as refracting bodies, the leaf under a
    /// drop in its dry colour, since the darkening of eq. 10 belongs to
    /// the film a drop leaves behind, not to the leaf seen through it.
    RefractingCaps,
    /// The previews' maps route: under the water, the leaf's texture
    /// magnified and darkened from its height and normal maps
    /// ([`texture::leaf_texture_with_water`]); over it, the water surface
    /// of the height map ([`water::leaf_water_from_maps`]) drawn glassy,
    /// with Fresnel reflection of the sky and a highlight; the hanging
    /// drops as glassy spheres.
    ShadedMaps,
    /// POV-Ray's maps route: the water body of the maps as a refracting
    /// mesh ([`water::leaf_water_from_maps`]), over the dry colour.
    RefractingMaps,
}

impl WaterLook {
    /// The previews' look for a scene's `render.water`.
    #[must_use]
    pub fn preview(route: WaterRoute) -> Self {
        match route {
            WaterRoute::Auto | WaterRoute::Maps => Self::ShadedMaps,
            WaterRoute::Caps => Self::GlassyCaps,
        }
    }

    /// POV-Ray's look for a scene's `render.water`.
    #[must_use]
    pub fn povray(route: WaterRoute) -> Self {
        match route {
            WaterRoute::Auto | WaterRoute::Caps => Self::RefractingCaps,
            WaterRoute::Maps => Self::RefractingMaps,
        }
    }
}

/// The light as the previews use it: the direction towards the scene's
/// first light, the ground's height, the scene's centre and size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Unit direction towards the first light (or a default sun).
    pub light: DVec3,
    /// Height of the ground the shadows fall on, m.
    pub floor: f64,
    /// Centre of the scene's rest bounds, m.
    pub centre: DVec3,
    /// Diagonal of the scene's rest bounds (at least 5 cm), m.
    pub size: f64,
}

impl Lighting {
    /// The lighting of a world's scene.
    #[must_use]
    pub fn of(world: &World) -> Self {
        let (lo, hi) = world.rest_bounds();
        let centre = 0.5 * (lo + hi);
        let light = world
            .scene
            .lights
            .first()
            .map_or(DVec3::new(0.3, -0.4, 1.0), |l| {
                DVec3::from_array(l.position) - centre
            })
            .normalize_or(DVec3::Z);
        Self {
            light,
            floor: world.rain.floor_z.min(lo.z),
            centre,
            size: (hi - lo).length().max(0.05),
        }
    }

    /// Where `p`'s shadow falls: `p` pressed onto the ground along the
    /// light.
    #[must_use]
    pub fn press(&self, p: DVec3) -> DVec3 {
        p - self.light * ((p.z - self.floor) / self.light.z.max(1e-3))
    }
}

/// A leaf's texture of the frame when it is wet.
#[derive(Clone, Debug)]
pub struct WetTexture {
    /// Colour (dry and wet layers blended), the outline as alpha.
    pub colour: RgbaImage,
    /// Wetness `gamma` of each texel as grey (255 wet).
    pub wetness: GrayImage,
}

/// One leaf of a frame.
#[derive(Clone, Debug)]
pub struct LeafPaint {
    /// Its kind (`World::templates`): triangles, texture coordinates and
    /// the dry texture.
    pub template: usize,
    /// Its mesh's vertices in the pose, m.
    pub positions: Vec<DVec3>,
    /// Its texture of the frame; none while it is dry.
    pub wet: Option<WetTexture>,
    /// The water on it as triangles (positions, m; triangles); empty when
    /// it holds no water.
    pub water: (Vec<DVec3>, Vec<[u32; 3]>),
}

/// A falling drop over the shutter time: from its tail to the drop, and
/// the drop's radius, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Streak {
    /// Where the drop was when the shutter opened, m.
    pub tail: DVec3,
    /// The drop now, m.
    pub head: DVec3,
    /// The drop's radius, m.
    pub radius: f64,
}

/// One frame of a world, ready for any renderer.
pub struct FrameScene<'w> {
    /// The world it was taken from (templates, triangles, the scene).
    pub world: &'w World,
    /// The world's frame number.
    pub frame: u64,
    /// Simulated time, s.
    pub time: f64,
    /// The scene's camera.
    pub camera: ViewCamera,
    /// The light and the ground.
    pub lighting: Lighting,
    /// The bark's vertices in the pose (`world.bark.triangles`), m.
    pub bark: Vec<DVec3>,
    /// The mesh file's foliage in the pose (`world.foliage.triangles`), m.
    pub foliage: Vec<DVec3>,
    /// Every leaf, in leaf order.
    pub leaves: Vec<LeafPaint>,
    /// The falling drops, in drop order.
    pub streaks: Vec<Streak>,
}

impl<'w> FrameScene<'w> {
    /// The world as it is now, its water drawn as `look` says.
    #[must_use]
    pub fn of(world: &'w World, look: WaterLook) -> Self {
        let (mut bark, mut foliage) = (Vec::new(), Vec::new());
        world.deformed_bark(&mut bark, &mut foliage);
        let camera = ViewCamera::of_scene(world);
        let lighting = Lighting::of(world);
        // Leaf by leaf on the worker threads (each leaf's wet texture is
        // most of a frame's work on a large tree), collected in leaf order.
        let leaves: Vec<LeafPaint> = (0..world.leaves.len())
            .into_par_iter()
            .map(|k| {
                let id = LeafId::new(k);
                let leaf = &world.leaves[id];
                let mut positions = Vec::new();
                leaf.world_mesh(&world.rods, &world.templates[leaf.template], &mut positions);
                let lw = world.leaves.water(id);
                let wet = lw.is_wet().then(|| {
                    let (colour, wetness) = match look {
                        WaterLook::GlassyCaps => leaf_texture_and_wetness(world, k, false),
                        WaterLook::RefractingCaps | WaterLook::RefractingMaps => {
                            leaf_texture_and_wetness(world, k, true)
                        }
                        WaterLook::ShadedMaps => leaf_texture_with_water(world, k),
                    };
                    WetTexture { colour, wetness }
                });
                let water = if lw.drops.is_empty() {
                    (Vec::new(), Vec::new())
                } else {
                    match look {
                        WaterLook::GlassyCaps | WaterLook::RefractingCaps => {
                            leaf_water_mesh(world, k)
                        }
                        WaterLook::ShadedMaps => leaf_water_from_maps(world, k, false),
                        WaterLook::RefractingMaps => leaf_water_from_maps(world, k, true),
                    }
                };
                LeafPaint {
                    template: leaf.template,
                    positions,
                    wet,
                    water,
                }
            })
            .collect();
        let drops = &world.rain.drops;
        let shutter = world.scene.rain.shutter;
        let streaks = (0..drops.len())
            .map(|i| {
                let (tail, head, radius) = drops.streak(i, shutter);
                Streak { tail, head, radius }
            })
            .collect();
        Self {
            world,
            frame: world.frame,
            time: world.time(),
            camera,
            lighting,
            bark,
            foliage,
            leaves,
            streaks,
        }
    }

    /// The bark's triangles in the pose.
    pub fn bark_triangles(&self) -> impl Iterator<Item = [DVec3; 3]> + '_ {
        posed(&self.world.bark.triangles, &self.bark)
    }

    /// The mesh file's foliage triangles in the pose.
    pub fn foliage_triangles(&self) -> impl Iterator<Item = [DVec3; 3]> + '_ {
        posed(&self.world.foliage.triangles, &self.foliage)
    }

    /// Leaf `k`'s triangles in the pose, with their texture coordinates.
    pub fn leaf_triangles(
        &self,
        k: usize,
    ) -> impl Iterator<Item = ([DVec3; 3], [[f64; 2]; 3])> + '_ {
        let leaf = &self.leaves[k];
        let mesh = &self.world.templates[leaf.template].mesh;
        mesh.triangles.iter().map(move |t| {
            (
                t.map(|i| leaf.positions[i as usize]),
                t.map(|i| mesh.uvs[i as usize]),
            )
        })
    }

    /// Leaf `k`'s dry texture (its kind's).
    #[must_use]
    pub fn dry_texture(&self, k: usize) -> &'w RgbaImage {
        &self.world.templates[self.leaves[k].template].textures.dry
    }

    /// Leaf `k`'s texture of the frame: its wet texture, or its dry one.
    #[must_use]
    pub fn texture(&self, k: usize) -> &RgbaImage {
        self.leaves[k]
            .wet
            .as_ref()
            .map_or_else(|| self.dry_texture(k), |w| &w.colour)
    }

    /// The water on leaf `k` as triangles.
    pub fn water_triangles(&self, k: usize) -> impl Iterator<Item = [DVec3; 3]> + '_ {
        let (points, triangles) = &self.leaves[k].water;
        triangles.iter().map(|t| t.map(|i| points[i as usize]))
    }
}

/// `triangles` with their corners looked up in `positions`.
fn posed<'a>(
    triangles: &'a [[u32; 3]],
    positions: &'a [DVec3],
) -> impl Iterator<Item = [DVec3; 3]> + 'a {
    triangles.iter().map(|t| t.map(|i| positions[i as usize]))
}
