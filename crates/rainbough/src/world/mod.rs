//! The world: a scene built into rods, meshes and leaves, and the step that
//! advances it (SPEC.md section 1).
//!
//! Where things are: the [`World`] and what it reports here; building it
//! from a scene (skeleton, bark, leaves, collision trees) in `build.rs`;
//! the numbers the step reads, resolved once, in [`params`]; the leaves
//! and their per-leaf state in [`leaves`]; the step's stages, one method
//! each, in `step.rs`; the state a checkpoint saves in [`WorldState`].

mod build;
pub mod leaves;
pub mod params;
mod state;
mod step;

use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::collide::Collider;
use crate::collide::impact::ImpactTransfer;
use crate::leaf::{LeafError, LeafTemplate};
use crate::mesh::{MeshError, TriMesh};
use crate::rain::Rain;
use crate::rod::{RingId, RodError, RodId, RodSystem, SagFreeReport};
use crate::scene::{ResolvedModel, Scene, SceneError};
use crate::skeleton::SkeletonError;
use crate::skeleton::skin::{Skin, ring_motions};
use crate::water::{WaterEvents, WaterLedger};

pub use leaves::{LeafId, LeafSet};
pub use params::WorldParams;
pub use state::WorldState;

/// Errors of building or stepping a world.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A mesh could not be loaded.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// No skeleton could be made.
    #[error("{origin}: {reason}")]
    Skeleton {
        /// Scene or mesh file.
        origin: String,
        /// Cause.
        reason: SkeletonError,
    },
    /// A leaf could not be made.
    #[error("{origin}: {reason}")]
    Leaf {
        /// Scene.
        origin: String,
        /// Cause.
        reason: LeafError,
    },
    /// Building or stepping the rods failed.
    #[error(transparent)]
    Rod(#[from] RodError),
    /// The start state cannot be had: no sag-free rest state, or a branch
    /// too weak to start unloaded.
    #[error("{origin}: simulation.start = \"{start}\": {reason}")]
    RestState {
        /// Scene.
        origin: String,
        /// `simulation.start`.
        start: &'static str,
        /// Cause.
        reason: String,
    },
    /// A failure of a scene whose mesh looks like it was read in the wrong
    /// unit, with that hint.
    #[error("{error}; {hint}")]
    Hinted {
        /// The failure.
        error: Box<WorldError>,
        /// What looks wrong.
        hint: String,
    },
    /// The integrator cannot step this system at the scene's step.
    #[error("{origin}: model.integrator = \"{integrator}\": {reason}")]
    Integrator {
        /// Scene.
        origin: String,
        /// The integrator's name.
        integrator: &'static str,
        /// Cause, and what to do.
        reason: String,
    },
}

impl WorldError {
    /// Whether the error is bad input (exit code 2) rather than a failed
    /// simulation.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        if let Self::Hinted { error, .. } = self {
            return error.is_bad_input();
        }
        !matches!(
            self,
            Self::Rod(RodError::Unstable { .. })
                | Self::Leaf {
                    reason: LeafError::Rod(RodError::Unstable { .. }),
                    ..
                }
        )
    }
}

/// Wall time spent in each stage of [`World::step`], s, summed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    /// Stage 1: spawning and advancing falling drops.
    pub rain: f64,
    /// Stage 2: collision of the drops' sweeps with leaves and bark.
    pub collide: f64,
    /// Stage 3: impacts (and scripted pokes).
    pub impacts: f64,
    /// Stage 4: water on leaves.
    pub water: f64,
    /// Stage 5: forces on rods (gravity is inside the integrator; here the
    /// weight of the water on leaves).
    pub forces: f64,
    /// Stage 6: rod integration.
    pub integrate: f64,
    /// Stage 6: leaf frames, bark skinning and the refit of the collision
    /// tree.
    pub refit: f64,
    /// Once per frame: the height, normal and wetness maps of every leaf
    /// brought up to date for rendering.
    #[serde(default)]
    pub maps: f64,
}

impl StageTimings {
    /// All stages together, s.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.rain
            + self.collide
            + self.impacts
            + self.water
            + self.forces
            + self.integrate
            + self.refit
            + self.maps
    }
}

/// A skinned mesh in its rest pose: positions, the two rings (and
/// weights) each vertex follows, and triangles.
pub type RestSkin = (Vec<DVec3>, Vec<[(RingId, f64); 2]>, Vec<[u32; 3]>);

/// One drop's impact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactEvent {
    /// When, s (the start of the step).
    pub time: f64,
    /// The leaf hit; none for wood.
    pub leaf: Option<usize>,
    /// Where, m.
    pub point: DVec3,
    /// The drop's diameter, m.
    pub diameter: f64,
    /// The drop's velocity, m/s.
    pub velocity: DVec3,
    /// What it handed over.
    pub transfer: ImpactTransfer,
}

/// Counts that describe a built world.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WorldCounts {
    /// Rods (branches and petioles).
    pub rods: usize,
    /// Of which petioles.
    pub petioles: usize,
    /// Rings.
    pub rings: usize,
    /// Mass nodes (leaf nodes included).
    pub nodes: usize,
    /// Springs (back springs not included).
    pub springs: usize,
    /// Back springs.
    pub back_springs: usize,
    /// Leaves.
    pub leaves: usize,
    /// Vertices of the rendered meshes: bark, foliage from the file, leaves.
    pub vertices: usize,
    /// Triangles of the rendered meshes.
    pub facets: usize,
    /// Leaf texture resolutions, one per leaf kind.
    pub grid_sizes: Vec<usize>,
}

/// A scene ready to simulate.
pub struct World {
    /// The scene.
    pub scene: Scene,
    /// Its model choices after the preset.
    pub model: ResolvedModel,
    /// What the step reads of the scene and the model, resolved.
    pub params: WorldParams,
    /// All rods.
    pub rods: RodSystem,
    /// The branch rods (not petioles).
    pub branch_rods: Vec<RodId>,
    /// Bark mesh in the rest pose.
    pub bark: TriMesh,
    bark_skin: Skin,
    /// Foliage faces of a mesh file, carried rigidly with the branch.
    pub foliage: TriMesh,
    foliage_skin: Skin,
    /// Kinds of leaves.
    pub templates: Vec<LeafTemplate>,
    /// The leaves and their water, maps and counts.
    pub leaves: LeafSet,
    /// Frames stepped.
    pub frame: u64,
    /// Stage timings.
    pub timings: StageTimings,
    /// The rain and the drops in the air.
    pub rain: Rain,
    /// Rod integration substeps taken since the world was built.
    pub rod_substeps: u64,
    /// The largest mass that has hung from a leaf edge, kg.
    pub largest_hanging_mass: f64,
    /// Where the water is.
    pub ledger: WaterLedger,
    /// Counts of drops and events.
    pub events: WaterEvents,
    /// The impacts of the last step.
    pub last_impacts: Vec<ImpactEvent>,
    /// Things worth telling the user about the scene (the run goes on).
    pub warnings: Vec<String>,
    /// What the sag-free start changed (`None` with `simulation.start =
    /// "rest"`).
    pub sag_free: Option<SagFreeReport>,
    collider: Collider,
    /// The rings each collider bark vertex (bark, then file foliage)
    /// follows.
    bark_influences: Vec<[(RingId, f64); 2]>,
    bounds: (DVec3, DVec3),
    pokes_done: Vec<bool>,
}

impl World {
    /// Simulated time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.rods.time()
    }

    /// Length of a frame, s.
    #[must_use]
    pub fn frame_dt(&self) -> f64 {
        self.params.frame_dt
    }

    /// Number of frames the scene's duration asks for.
    #[must_use]
    pub fn frame_count(&self) -> u64 {
        self.params.frame_count
    }

    /// Counts for summaries.
    #[must_use]
    pub fn counts(&self) -> WorldCounts {
        let leaf_v: usize = self
            .leaves
            .iter()
            .map(|l| self.templates[l.template].mesh.vertex_count())
            .sum();
        let leaf_f: usize = self
            .leaves
            .iter()
            .map(|l| self.templates[l.template].mesh.triangle_count())
            .sum();
        WorldCounts {
            rods: self.rods.rods().len(),
            petioles: self.leaves.len(),
            rings: self.rods.ring_count(),
            nodes: self.rods.node_count(),
            springs: self.rods.springs().len(),
            back_springs: self.rods.back_spring_count(),
            leaves: self.leaves.len(),
            vertices: self.bark.vertex_count() + self.foliage.vertex_count() + leaf_v,
            facets: self.bark.triangle_count() + self.foliage.triangle_count() + leaf_f,
            grid_sizes: self.templates.iter().map(|t| t.params.resolution).collect(),
        }
    }

    /// The bark and file foliage, deformed to the current pose.
    pub fn deformed_bark(&self, bark: &mut Vec<DVec3>, foliage: &mut Vec<DVec3>) {
        let motions = ring_motions(&self.rods);
        self.bark_skin.deform(&motions, bark);
        self.foliage_skin.deform(&motions, foliage);
    }

    /// Kinetic energy of the rods (leaves included), J.
    #[must_use]
    pub fn kinetic_energy(&self) -> f64 {
        self.rods.energy().kinetic
    }

    /// Largest node speed, m/s.
    #[must_use]
    pub fn max_speed(&self) -> f64 {
        self.rods
            .velocities()
            .iter()
            .map(|v| v.length())
            .fold(0.0, f64::max)
    }

    /// The leaf tips (apices) now.
    #[must_use]
    pub fn leaf_apices(&self) -> Vec<DVec3> {
        self.leaves
            .iter()
            .map(|l| l.apex(&self.rods, &self.templates[l.template]))
            .collect()
    }

    /// The bark and file foliage in the rest pose, as one mesh: positions,
    /// the two rings (and weights) each vertex follows, and triangles.
    #[must_use]
    pub fn bark_influences_rest(&self) -> RestSkin {
        let mut positions = self.bark.positions.clone();
        positions.extend_from_slice(&self.foliage.positions);
        let offset = self.bark.positions.len() as u32;
        let mut triangles = self.bark.triangles.clone();
        triangles.extend(self.foliage.triangles.iter().map(|t| t.map(|i| i + offset)));
        (positions, self.bark_influences.clone(), triangles)
    }

    /// The bounds of the scene's geometry in its rest pose, m.
    #[must_use]
    pub fn rest_bounds(&self) -> (DVec3, DVec3) {
        self.bounds
    }

    /// Gravity, m/s^2.
    #[must_use]
    pub fn scene_gravity(&self) -> DVec3 {
        self.params.gravity
    }

    /// Where the scene's relative files are.
    #[must_use]
    pub fn base_dir(&self) -> &Path {
        &self.scene.base_dir
    }
}
