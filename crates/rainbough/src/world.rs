//! The world: a scene built into rods, meshes and leaves, and the step that
//! advances it (SPEC.md section 1).

use std::path::Path;
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::leaf::{Leaf, LeafError, LeafTemplate};
use crate::mesh::{MeshError, TriMesh, load_obj};
use crate::rod::{RodError, RodId, RodParams, RodSystem};
use crate::scene::{BranchSource, ResolvedModel, Scene, SceneError};
use crate::skeleton::procedural::tube_mesh;
use crate::skeleton::skin::{Skin, ring_motions};
use crate::skeleton::{Skeleton, SkeletonError, extract};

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
}

impl WorldError {
    /// Whether the error is bad input (exit code 2) rather than a failed
    /// simulation.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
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
    /// Stage 5: forces on rods (gravity is inside the integrator; here the
    /// scripted pokes).
    pub forces: f64,
    /// Stage 6: rod integration.
    pub integrate: f64,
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
    /// Estimated peak memory, bytes.
    pub memory_estimate_bytes: u64,
}

/// A scene ready to simulate.
pub struct World {
    /// The scene.
    pub scene: Scene,
    /// Its model choices after the preset.
    pub model: ResolvedModel,
    /// All rods.
    pub rods: RodSystem,
    /// The branch rods (not petioles).
    pub branch_rods: Vec<RodId>,
    /// The petiole rods, in leaf order.
    pub petiole_rods: Vec<RodId>,
    /// Bark mesh in the rest pose.
    pub bark: TriMesh,
    bark_skin: Skin,
    /// Foliage faces of a mesh file, carried rigidly with the branch.
    pub foliage: TriMesh,
    foliage_skin: Skin,
    /// Kinds of leaves.
    pub templates: Vec<LeafTemplate>,
    /// Leaves.
    pub leaves: Vec<Leaf>,
    /// Frames stepped.
    pub frame: u64,
    /// Stage timings.
    pub timings: StageTimings,
    pokes_done: Vec<bool>,
}

impl World {
    /// Builds a scene; `origin` names it in errors.
    pub fn build(scene: &Scene, origin: &str) -> Result<Self, WorldError> {
        scene.validate(origin)?;
        let model = scene.resolved_model();
        let g = scene.simulation.gravity;
        let params = RodParams {
            gravity: DVec3::new(g[0], g[1], g[2]),
            integrator: model.integrator,
            back_spring_ratio: model.back_spring_ratio,
            ..RodParams::default()
        };
        let mut rods = RodSystem::new(params)?;
        let seed = scene.simulation.seed;
        let skel_err = |o: &str| {
            let o = o.to_string();
            move |reason| WorldError::Skeleton {
                origin: o.clone(),
                reason,
            }
        };
        // The branch skeleton, and foliage from a mesh file.
        let (mut skeleton, foliage_mesh, mesh_bark): (Skeleton, TriMesh, Option<TriMesh>) =
            match &scene.branch.source {
                BranchSource::Procedural(p) => (
                    p.grow(DVec3::ZERO, seed).map_err(skel_err(origin))?,
                    TriMesh::default(),
                    None,
                ),
                BranchSource::Mesh(m) => {
                    let path = scene.base_dir.join(&m.file);
                    let loaded = load_obj(&path, &m.import)?;
                    crate::skeleton::check_elongation(&loaded.bark)
                        .map_err(skel_err(&loaded.path))?;
                    let (lo, hi) = loaded.bark.bounds();
                    let (welded, _) = loaded.bark.welded(1e-6 * (hi - lo).length());
                    let s = extract(&welded, &m.skeleton, seed).map_err(skel_err(&loaded.path))?;
                    (s, loaded.foliage, Some(loaded.bark))
                }
            };
        let branch_count = skeleton.rods.len();
        let petiole_indices = scene
            .branch
            .petioles
            .place(&mut skeleton, scene.leaf_count(), seed)
            .map_err(skel_err(origin))?;
        let mut wood = scene.wood.clone();
        let mut petiole = scene.petiole.clone();
        for m in [&mut wood, &mut petiole] {
            m.damping_model = Some(m.damping_model.unwrap_or(model.damping));
        }
        let ids = skeleton.build(&mut rods, |i, _| {
            if i < branch_count {
                wood.clone()
            } else {
                petiole.clone()
            }
        })?;
        let branch_rods = ids[..branch_count].to_vec();
        let petiole_rods: Vec<RodId> = petiole_indices.iter().map(|&i| ids[i]).collect();

        // Bark: the file's mesh skinned to the nearest segments, or tubes.
        let sides_of = |i: usize| {
            if i < branch_count {
                scene.branch.bark_sides
            } else {
                scene.branch.petiole_sides
            }
        };
        let (bark, bark_skin) = match mesh_bark {
            Some(mesh) => {
                // Petioles get tubes; the file's bark is skinned.
                let skin = Skin::bind_nearest(&rods, &branch_rods, &mesh.positions)?;
                let tubes: Vec<(RodId, Vec<f64>)> = petiole_indices
                    .iter()
                    .map(|&i| (ids[i], skeleton.rods[i].radii.clone()))
                    .collect();
                let (pmesh, pskin) = tube_mesh(&rods, &tubes, scene.branch.petiole_sides)?;
                let mut all = mesh;
                let mut rest = skin.rest().to_vec();
                let mut inf = skin.influences().to_vec();
                all.append(&pmesh);
                rest.extend_from_slice(pskin.rest());
                inf.extend_from_slice(pskin.influences());
                (all, Skin::from_influences(rest, inf))
            }
            None => {
                let mut mesh = TriMesh::default();
                let mut rest = Vec::new();
                let mut inf = Vec::new();
                for (i, rod) in ids.iter().enumerate() {
                    let (m, s) = tube_mesh(
                        &rods,
                        &[(*rod, skeleton.rods[i].radii.clone())],
                        sides_of(i),
                    )?;
                    mesh.append(&m);
                    rest.extend_from_slice(s.rest());
                    inf.extend_from_slice(s.influences());
                }
                (mesh, Skin::from_influences(rest, inf))
            }
        };
        let foliage_skin = if foliage_mesh.positions.is_empty() {
            Skin::default()
        } else {
            Skin::bind_nearest(&rods, &branch_rods, &foliage_mesh.positions)?
        };

        // Leaves.
        let mut templates = Vec::new();
        for kind in &scene.leaves {
            templates.push(LeafTemplate::new(kind, &scene.base_dir).map_err(|reason| {
                WorldError::Leaf {
                    origin: origin.to_string(),
                    reason,
                }
            })?);
        }
        let mut leaves = Vec::new();
        let mut next = 0;
        for (t, kind) in scene.leaves.iter().enumerate() {
            for _ in 0..kind.count {
                let leaf = Leaf::attach(&mut rods, petiole_rods[next], t, &templates[t]).map_err(
                    |reason| WorldError::Leaf {
                        origin: origin.to_string(),
                        reason,
                    },
                )?;
                leaves.push(leaf);
                next += 1;
            }
        }
        rods.update_derived();
        Ok(Self {
            pokes_done: vec![false; scene.simulation.pokes.len()],
            scene: scene.clone(),
            model,
            rods,
            branch_rods,
            petiole_rods,
            bark,
            bark_skin,
            foliage: foliage_mesh,
            foliage_skin,
            templates,
            leaves,
            frame: 0,
            timings: StageTimings::default(),
        })
    }

    /// Simulated time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.rods.time()
    }

    /// Length of a frame, s.
    #[must_use]
    pub fn frame_dt(&self) -> f64 {
        1.0 / self.scene.simulation.frame_rate
    }

    /// Number of frames the scene's duration asks for.
    #[must_use]
    pub fn frame_count(&self) -> u64 {
        (self.scene.simulation.duration * self.scene.simulation.frame_rate)
            .round()
            .max(1.0) as u64
    }

    /// Advances by `dt` seconds. The stages, in the order of SPEC.md
    /// section 1:
    ///
    /// 1. rain: spawn and advance falling drops (not built yet);
    /// 2. collide falling drops with branch and leaf triangles (not built
    ///    yet);
    /// 3. impacts: scripted pokes stand in for them for now, as impulses at
    ///    leaf centres;
    /// 4. leaf water (not built yet);
    /// 5. forces on rods: gravity (inside the integrator), drop pressure
    ///    and hanging weight (with the water stage);
    /// 6. integrate the rods; leaf frames follow their nodes, and meshes
    ///    are re-skinned on demand ([`World::deformed_bark`]).
    pub fn step(&mut self, dt: f64) -> Result<(), WorldError> {
        let t0 = Instant::now();
        let now = self.time();
        for (i, poke) in self.scene.simulation.pokes.iter().enumerate() {
            if !self.pokes_done[i] && poke.time <= now + 0.5 * dt {
                let leaf = &self.leaves[poke.leaf];
                let nodes = leaf.nodes;
                let j = DVec3::from_array(poke.impulse);
                // The leaf's three nodes carry its mass as 1/2, 1/4, 1/4.
                self.rods
                    .apply_impulse(&[(nodes[0], 0.5), (nodes[1], 0.25), (nodes[2], 0.25)], j)?;
                self.pokes_done[i] = true;
            }
        }
        let t1 = Instant::now();
        self.rods.step(dt)?;
        let t2 = Instant::now();
        self.timings.forces += (t1 - t0).as_secs_f64();
        self.timings.integrate += (t2 - t1).as_secs_f64();
        Ok(())
    }

    /// Advances one frame (`steps_per_frame` steps).
    pub fn step_frame(&mut self) -> Result<(), WorldError> {
        let n = self.scene.simulation.steps_per_frame;
        let dt = self.frame_dt() / n as f64;
        for _ in 0..n {
            self.step(dt)?;
        }
        self.frame += 1;
        Ok(())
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
            petioles: self.petiole_rods.len(),
            rings: self.rods.ring_count(),
            nodes: self.rods.node_count(),
            springs: self.rods.springs().len(),
            back_springs: self.rods.back_spring_count(),
            leaves: self.leaves.len(),
            vertices: self.bark.vertex_count() + self.foliage.vertex_count() + leaf_v,
            facets: self.bark.triangle_count() + self.foliage.triangle_count() + leaf_f,
            grid_sizes: self.templates.iter().map(|t| t.params.resolution).collect(),
            memory_estimate_bytes: self.scene.memory_estimate(),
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

    /// Where the scene's relative files are.
    #[must_use]
    pub fn base_dir(&self) -> &Path {
        &self.scene.base_dir
    }
}
