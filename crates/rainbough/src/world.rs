//! The world: a scene built into rods, meshes and leaves, and the step that
//! advances it (SPEC.md section 1).

use std::path::Path;
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::collide::impact::{ImpactTransfer, RigidPatch, impact};
use crate::collide::{Collider, Target};
use crate::leaf::{Leaf, LeafError, LeafTemplate};
use crate::mesh::{MeshError, TriMesh, load_obj};
use crate::rain::{MAX_DROPS_IN_AIR, Rain};
use crate::rod::{NodeId, RingId, RodError, RodId, RodParams, RodSystem, SagFreeReport};
use crate::scene::{BranchSource, ResolvedModel, Scene, SceneError, StartState};
use crate::skeleton::procedural::tube_mesh;
use crate::skeleton::skin::{Skin, ring_motions};
use crate::skeleton::{Skeleton, SkeletonError, extract};
use crate::water::maps::LeafMaps;
use crate::water::{LeafMotion, LeafWater, Released};
use crate::water::{WATER_DENSITY, WaterEvents, WaterLedger};
use glam::DVec2;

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
    /// The sag-free rest state cannot be had.
    #[error("{origin}: simulation.start = \"sag-free\": {reason}")]
    RestState {
        /// Scene.
        origin: String,
        /// Cause.
        reason: String,
    },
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
    /// The rain and the drops in the air.
    pub rain: Rain,
    /// The water on each leaf.
    pub water: Vec<LeafWater>,
    /// Rod integration substeps taken since the world was built.
    pub rod_substeps: u64,
    /// Each leaf's height, normal and wetness maps, as of the last frame.
    pub maps: Vec<LeafMaps>,
    /// Drops each leaf has caught.
    pub caught: Vec<u64>,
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
    gravity: DVec3,
    bounds: (DVec3, DVec3),
    /// Each leaf's frame-origin velocity, angular velocity and their
    /// filtered rates at the last step it carried water, world axes.
    leaf_motion_prev: Vec<Option<(DVec3, DVec3, DVec3, DVec3)>>,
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
        let mut mesh_warnings = Vec::new();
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
                    mesh_warnings.extend(loaded.warnings.iter().cloned());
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
        let sag_free = match scene.simulation.start {
            StartState::SagFree => Some(rods.make_sag_free().map_err(|e| match e {
                RodError::Skeleton(reason) => WorldError::RestState {
                    origin: origin.to_string(),
                    reason,
                },
                other => WorldError::Rod(other),
            })?),
            StartState::Rest => None,
        };

        // The collision trees over leaves and bark (with the file's
        // foliage, which moves with the bark), and the rain over them.
        let mut bark_positions = bark.positions.clone();
        bark_positions.extend_from_slice(&foliage_mesh.positions);
        let offset = bark.positions.len() as u32;
        let mut bark_triangles = bark.triangles.clone();
        bark_triangles.extend(foliage_mesh.triangles.iter().map(|t| t.map(|i| i + offset)));
        let mut bark_influences = bark_skin.influences().to_vec();
        bark_influences.extend_from_slice(foliage_skin.influences());
        let leaf_frames: Vec<_> = leaves.iter().map(|l| l.frame(&rods)).collect();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in &bark_positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        for (leaf, frame) in leaves.iter().zip(&leaf_frames) {
            for p in &templates[leaf.template].mesh.positions {
                let w = frame.transform_point(*p);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        let size = (hi - lo).max_element();
        let collider = Collider::new(
            &templates,
            leaves.iter().map(|l| l.template).collect(),
            leaf_frames,
            bark_triangles,
            bark_positions,
            size,
        );
        let (rain, warnings) =
            Rain::new(&scene.rain, model.rain_schedule, model.drag, lo, hi, seed);
        let in_air = rain.peak_drops_in_air();
        if in_air > MAX_DROPS_IN_AIR {
            return Err(WorldError::Scene(SceneError::Invalid {
                path: origin.to_string(),
                field: "rain".into(),
                value: format!("about {in_air:.3e} drops in the air at the peak"),
                expected: format!(
                    "rain that fits in memory: at most {MAX_DROPS_IN_AIR:.0e} drops in the air (lower the peak rate, or the spawn height or area)"
                ),
            }));
        }
        Ok(Self {
            rain,
            water: vec![LeafWater::default(); leaves.len()],
            rod_substeps: 0,
            maps: leaves
                .iter()
                .map(|l| LeafMaps::new(templates[l.template].params.resolution))
                .collect(),
            caught: vec![0; leaves.len()],
            largest_hanging_mass: 0.0,
            leaf_motion_prev: vec![None; leaves.len()],
            ledger: WaterLedger::default(),
            events: WaterEvents::default(),
            last_impacts: Vec::new(),
            warnings: mesh_warnings.into_iter().chain(warnings).collect(),
            sag_free,
            collider,
            bark_influences,
            gravity: DVec3::from_array(scene.simulation.gravity),
            bounds: (lo, hi),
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
    /// section 1, each timed in [`World::timings`]:
    ///
    /// 1. rain: spawn the step's drops (the schedule's Poisson count and
    ///    scripted drops), advance every falling drop under gravity, drag
    ///    and wind;
    /// 2. collide each drop's sweep in the step with the leaves and bark
    ///    (two-level bounding volume hierarchy, [`crate::collide`]);
    /// 3. impacts: each hit hands the drop's momentum (physical) or energy
    ///    (paper) to the rod nodes under it ([`crate::collide::impact`]);
    ///    a drop on a leaf lands on its grid at the hit point (merging with
    ///    a drop it touches), one on wood splashes off; drops below the
    ///    scene have fallen; scripted pokes are applied;
    /// 4. leaf water ([`crate::water`]): drops rest, run, leave wet
    ///    traces, merge, hang at the edge and drip or are shed, in the
    ///    leaf's moving frame; drops that leave fall as rain again;
    /// 5. forces on rods: gravity (inside the integrator), and what the
    ///    water on each leaf puts on it (the pressure model's forces and
    ///    the hanging weight) as a force and moment on its nodes;
    /// 6. integrate the rods; move the leaf frames and re-skin the bark to
    ///    the new pose and refit the collision tree.
    pub fn step(&mut self, dt: f64) -> Result<(), WorldError> {
        let now = self.time();
        let t0 = Instant::now();
        // 1. Rain.
        let spawned = self.rain.spawn(now, dt);
        self.ledger.spawned += spawned.volume;
        self.events.spawned += spawned.count;
        self.rain.advance(now, dt, self.gravity);
        let t1 = Instant::now();
        // 2. Collide.
        let hits = self.collider.cast_all(
            &self.templates,
            &self.rain.drops.previous,
            &self.rain.drops.position,
        );
        let t2 = Instant::now();
        // 3. Impacts, in drop order.
        self.last_impacts.clear();
        let mut gone = vec![false; self.rain.drops.len()];
        for hit in &hits {
            let i = hit.drop;
            let drops = &self.rain.drops;
            let volume = drops.volume(i);
            let velocity = drops.velocity[i];
            let diameter = drops.diameter[i];
            let nodes = self.nodes_under(&hit.target)?;
            let transfer = match RigidPatch::new(&self.rods, &nodes)? {
                Some(patch) => impact(
                    &mut self.rods,
                    &patch,
                    hit.point,
                    WATER_DENSITY * volume,
                    velocity,
                    self.model.impact,
                    self.scene.rain.impact_loss,
                )?,
                None => ImpactTransfer::default(),
            };
            let leaf = match hit.target {
                Target::Leaf { leaf, uv, .. } => {
                    let template = &self.templates[self.leaves[leaf].template];
                    let p = &template.params;
                    let q = DVec2::new(uv[0] * p.length, (uv[1] - 0.5) * p.width);
                    self.events.merges +=
                        self.water[leaf].land(template, &self.scene.water, q, volume, now);
                    self.events.landed += 1;
                    self.caught[leaf] += 1;
                    Some(leaf)
                }
                Target::Bark { .. } => {
                    self.ledger.splashed += volume;
                    self.events.splashed += 1;
                    None
                }
            };
            self.events.impacts += 1;
            self.last_impacts.push(ImpactEvent {
                time: now,
                leaf,
                point: hit.point,
                diameter,
                velocity,
                transfer,
            });
            gone[i] = true;
        }
        let floor = self.rain.floor_z;
        for (i, p) in self.rain.drops.position.iter().enumerate() {
            if !gone[i] && p.z < floor {
                gone[i] = true;
                self.ledger.fallen += self.rain.drops.volume(i);
                self.events.fallen += 1;
            }
        }
        self.rain.drops.retain(|i| !gone[i]);
        let mut pokes_due = Vec::new();
        for (i, poke) in self.scene.simulation.pokes.iter().enumerate() {
            if !self.pokes_done[i] && poke.time <= now + 0.5 * dt {
                pokes_due.push((poke.leaf, DVec3::from_array(poke.impulse)));
                self.pokes_done[i] = true;
            }
        }
        for (leaf, impulse) in pokes_due {
            self.poke(leaf, impulse)?;
        }
        let t3 = Instant::now();
        // 4. Leaf water.
        let mut released = Vec::new();
        let mut motions = vec![LeafMotion::default(); self.leaves.len()];
        // Each wet leaf's frame and node patch, which stage 5 uses too (the
        // nodes do not move between the two).
        let mut plates: Vec<Option<(crate::rod::Frame, RigidPatch)>> =
            vec![None; self.leaves.len()];
        for k in 0..self.leaves.len() {
            if self.water[k].drops.is_empty() {
                self.leaf_motion_prev[k] = None;
                continue;
            }
            let frame = self.leaves[k].frame(&self.rods);
            let inverse = frame.rotation.inverse();
            let nodes = self.leaf_patch_nodes(k)?;
            let Some(patch) = RigidPatch::new(&self.rods, &nodes)? else {
                continue;
            };
            let (c, v, w) = patch.rigid_motion(&self.rods);
            let v_origin = v + w.cross(frame.origin - c);
            // Drops feel the leaf's acceleration averaged over their
            // response time: a first-order filter of the step's finite
            // difference, in world axes.
            let tau = self.scene.water.response_time;
            let (a, alpha) = match self.leaf_motion_prev[k] {
                Some((v0, w0, a0, al0)) => {
                    let s = dt / (tau + dt);
                    (
                        a0 + ((v_origin - v0) / dt - a0) * s,
                        al0 + ((w - w0) / dt - al0) * s,
                    )
                }
                None => (DVec3::ZERO, DVec3::ZERO),
            };
            let motion = LeafMotion {
                acceleration: inverse * a,
                angular_velocity: inverse * w,
                angular_acceleration: inverse * alpha,
            };
            self.leaf_motion_prev[k] = Some((v_origin, w, a, alpha));
            motions[k] = motion;
            let template = &self.templates[self.leaves[k].template];
            let mut out: Vec<Released> = Vec::new();
            let counts = self.water[k].step(
                template,
                &self.scene.water,
                self.model.retention,
                inverse * self.gravity,
                &motion,
                dt,
                now,
                &mut out,
            );
            self.events.merges += counts.merges;
            self.events.drips += counts.drips;
            self.events.shed += counts.shed;
            self.largest_hanging_mass = self
                .largest_hanging_mass
                .max(self.water[k].largest_hanging_mass());
            for r in out {
                let point = frame.transform_point(r.local);
                let velocity = patch.velocity_at(&self.rods, point);
                // Start just clear of the leaf, along the pull, so that the
                // first sweep does not find the leaf it left.
                let radius = 0.5 * (6.0 * r.volume / std::f64::consts::PI).cbrt();
                let pull = (self.gravity - frame.rotation * motion.acceleration_at(r.local))
                    .normalize_or(self.gravity.normalize_or(-DVec3::Z));
                released.push((point + pull * (radius + 1e-4), velocity, r.volume));
            }
            plates[k] = Some((frame, patch));
        }
        for (p, v, volume) in released {
            self.rain.release(p, v, volume);
        }
        self.ledger.in_air = (0..self.rain.drops.len())
            .map(|i| self.rain.drops.volume(i))
            .sum();
        self.ledger.on_leaves = self.water.iter().map(LeafWater::volume_on_leaf).sum();
        self.ledger.hanging = self.water.iter().map(LeafWater::volume_hanging).sum();
        let t4 = Instant::now();
        // 5. Forces: the water on each leaf pushes and pulls on it.
        for k in 0..self.leaves.len() {
            let Some((frame, patch)) = &plates[k] else {
                continue;
            };
            if self.water[k].drops.is_empty() {
                continue;
            }
            let inverse = frame.rotation.inverse();
            let template = &self.templates[self.leaves[k].template];
            let forces = self.water[k].forces(
                template,
                &self.scene.water,
                self.model.pressure,
                self.model.retention,
                inverse * self.gravity,
                &motions[k],
            );
            let (mut force, mut moment) = (DVec3::ZERO, DVec3::ZERO);
            for (p, f) in forces {
                let (p, f) = (frame.transform_point(p), frame.rotation * f);
                force += f;
                moment += p.cross(f);
            }
            for (n, f) in patch.wrench_shares(force, moment) {
                self.rods.apply_force(&[(n, 1.0)], f)?;
            }
        }
        let t5 = Instant::now();
        // 6. Integrate, then move the collision geometry.
        let stats = self.rods.step(dt)?;
        self.rod_substeps += u64::from(stats.substeps);
        let t6 = Instant::now();
        self.refit();
        let t7 = Instant::now();
        let tm = &mut self.timings;
        tm.rain += (t1 - t0).as_secs_f64();
        tm.collide += (t2 - t1).as_secs_f64();
        tm.impacts += (t3 - t2).as_secs_f64();
        tm.water += (t4 - t3).as_secs_f64();
        tm.forces += (t5 - t4).as_secs_f64();
        tm.integrate += (t6 - t5).as_secs_f64();
        tm.refit += (t7 - t6).as_secs_f64();
        Ok(())
    }

    /// The nodes of a leaf and of its petiole's tip ring, which move as
    /// one plate.
    fn leaf_patch_nodes(&self, leaf: usize) -> Result<Vec<NodeId>, RodError> {
        let l = &self.leaves[leaf];
        let mut nodes = l.nodes.to_vec();
        nodes.extend_from_slice(&self.rods.ring_nodes(l.ring)?);
        Ok(nodes)
    }

    /// The rod nodes under a hit: the leaf's plate, or the nodes of the
    /// rings the bark triangle's corners follow.
    fn nodes_under(&self, target: &Target) -> Result<Vec<NodeId>, RodError> {
        match *target {
            Target::Leaf { leaf, .. } => self.leaf_patch_nodes(leaf),
            Target::Bark { triangle, .. } => {
                let mut nodes = Vec::with_capacity(6);
                for v in self.collider.bark_triangle(triangle) {
                    for (ring, w) in self.bark_influences[v as usize] {
                        if w > 0.0 {
                            for n in self.rods.ring_nodes(ring)? {
                                if !nodes.contains(&n) {
                                    nodes.push(n);
                                }
                            }
                        }
                    }
                }
                Ok(nodes)
            }
        }
    }

    /// Moves the collision geometry to the rods' current pose.
    fn refit(&mut self) {
        let frames: Vec<_> = self.leaves.iter().map(|l| l.frame(&self.rods)).collect();
        let motions = ring_motions(&self.rods);
        let mut bark = Vec::new();
        let mut foliage = Vec::new();
        self.bark_skin.deform(&motions, &mut bark);
        self.foliage_skin.deform(&motions, &mut foliage);
        bark.extend_from_slice(&foliage);
        self.collider.update(&frames, &bark);
    }

    /// Advances one frame (`steps_per_frame` steps).
    pub fn step_frame(&mut self) -> Result<(), WorldError> {
        let n = self.scene.simulation.steps_per_frame;
        let dt = self.frame_dt() / n as f64;
        for _ in 0..n {
            self.step(dt)?;
        }
        self.update_maps();
        self.frame += 1;
        Ok(())
    }

    /// Brings every leaf's height, normal and wetness maps up to the water
    /// now on it (timed in [`StageTimings::maps`]). Costs what the water
    /// costs: dry leaves are skipped.
    pub fn update_maps(&mut self) {
        let t0 = Instant::now();
        let now = self.time();
        for (k, maps) in self.maps.iter_mut().enumerate() {
            let water = &self.water[k];
            if water.drops.is_empty() && !water.has_traces() && maps.tile_count() == 0 {
                continue;
            }
            let template = &self.templates[self.leaves[k].template];
            maps.update(water, template, &self.scene.water, now);
        }
        self.timings.maps += t0.elapsed().as_secs_f64();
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
        self.gravity
    }

    /// Where the scene's relative files are.
    #[must_use]
    pub fn base_dir(&self) -> &Path {
        &self.scene.base_dir
    }
}
