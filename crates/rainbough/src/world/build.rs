//! Building a world from a scene, in four steps: the skeleton and its
//! rods, the bark over them, the leaves on the petioles, and the collision
//! trees over bark and leaves (with the rain over them).

use glam::DVec3;

use super::leaves::LeafSet;
use super::params::WorldParams;
use super::{StageTimings, World, WorldError};
use crate::collide::Collider;
use crate::leaf::{Leaf, LeafTemplate};
use crate::mesh::{TriMesh, load_obj};
use crate::rain::{MAX_DROPS_IN_AIR, Rain};
use crate::rod::{RingId, RodError, RodId, RodParams, RodSystem};
use crate::scene::{BranchSource, ResolvedModel, Scene, SceneError, StartState};
use crate::skeleton::procedural::tube_mesh;
use crate::skeleton::skin::{Skin, ring_motions};
use crate::skeleton::{Skeleton, SkeletonError, extract};
use crate::water::{WaterEvents, WaterLedger};

/// Vertices of a branch mesh closer than this share of its bounding box's
/// diagonal are welded before the skeleton is extracted: far below any
/// feature of a branch, far above the rounding of an exported file.
const WELD_TOLERANCE: f64 = 1e-6;

/// The rods grown or extracted from the scene's branch.
struct Branch {
    rods: RodSystem,
    skeleton: Skeleton,
    /// Every rod, in the skeleton's order: branches first, then petioles.
    ids: Vec<RodId>,
    /// How many of `ids` are branches.
    branch_count: usize,
    /// The petioles' indices in the skeleton, in leaf order.
    petiole_indices: Vec<usize>,
    /// The bark of a mesh file (none for a procedural branch).
    mesh_bark: Option<TriMesh>,
    /// Foliage faces of a mesh file.
    foliage: TriMesh,
    /// What loading the mesh file had to say (bark pieces dropped).
    warnings: Vec<String>,
}

/// The bark and the file's foliage, skinned to the rods.
struct Bark {
    mesh: TriMesh,
    skin: Skin,
    foliage: TriMesh,
    foliage_skin: Skin,
}

/// The collision trees, and what was measured on the way.
struct Collision {
    collider: Collider,
    /// The rings each collider bark vertex (bark, then file foliage)
    /// follows.
    bark_influences: Vec<[(RingId, f64); 2]>,
    /// Bounds of bark, foliage and leaves in the rest pose, m.
    bounds: (DVec3, DVec3),
}

impl World {
    /// Builds a scene; `origin` names it in errors.
    pub fn build(scene: &Scene, origin: &str) -> Result<Self, WorldError> {
        scene.validate(origin)?;
        let model = scene.resolved_model();
        let params = WorldParams::resolve(scene, &model);
        let branch = build_skeleton(scene, &model, origin)?;
        // A mesh read in the wrong unit is 100 or 1000 times too large or
        // too small: whatever fails next (its rest state, the rain over
        // it) says so.
        let hint = branch
            .mesh_bark
            .as_ref()
            .and_then(|bark| unit_hint(scene, &bark.positions));
        let mut world =
            Self::build_on(scene, origin, model, params, branch).map_err(|e| match &hint {
                Some(h) => WorldError::Hinted {
                    error: Box::new(e),
                    hint: h.clone(),
                },
                None => e,
            })?;
        world.warnings.extend(hint);
        Ok(world)
    }

    fn build_on(
        scene: &Scene,
        origin: &str,
        model: crate::scene::ResolvedModel,
        params: WorldParams,
        mut branch: Branch,
    ) -> Result<Self, WorldError> {
        let mut warnings = std::mem::take(&mut branch.warnings);
        let bark = build_bark(scene, &mut branch)?;
        let petiole_rods: Vec<RodId> = branch
            .petiole_indices
            .iter()
            .map(|&i| branch.ids[i])
            .collect();
        let mut rods = branch.rods;
        let (templates, leaves) = build_leaves(scene, origin, &mut rods, &petiole_rods)?;
        rods.update_derived();
        let sag_free = match scene.simulation.start {
            StartState::SagFree => Some(rods.make_sag_free().map_err(|e| match e {
                RodError::Skeleton(reason) => WorldError::RestState {
                    origin: origin.to_string(),
                    start: "sag-free",
                    reason,
                },
                other => WorldError::Rod(other),
            })?),
            StartState::Rest => {
                rods.check_rest_start().map_err(|e| match e {
                    RodError::Skeleton(reason) => WorldError::RestState {
                        origin: origin.to_string(),
                        start: "rest",
                        reason,
                    },
                    other => WorldError::Rod(other),
                })?;
                None
            }
        };
        refuse_explicit_overload(&mut rods, &params, origin)?;
        let collision = build_collider(&rods, &bark, &templates, &leaves);
        let (lo, hi) = collision.bounds;
        let seed = scene.simulation.seed;
        let (rain, rain_warnings) =
            Rain::new(&scene.rain, model.rain_schedule, model.drag, lo, hi, seed);
        warnings.extend(rain_warnings);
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
            rod_substeps: 0,
            leaves: LeafSet::new(leaves, &templates),
            largest_hanging_mass: 0.0,
            ledger: WaterLedger::default(),
            events: WaterEvents::default(),
            last_impacts: Vec::new(),
            warnings,
            sag_free,
            collider: collision.collider,
            bark_influences: collision.bark_influences,
            bounds: collision.bounds,
            pokes_done: vec![false; params.pokes.len()],
            params,
            scene: scene.clone(),
            model,
            rods,
            branch_rods: branch.ids[..branch.branch_count].to_vec(),
            bark: bark.mesh,
            bark_skin: bark.skin,
            foliage: bark.foliage,
            foliage_skin: bark.foliage_skin,
            templates,
            frame: 0,
            timings: StageTimings::default(),
        })
    }
}

/// Sizes outside which a branch read from a mesh is probably in the wrong
/// unit, m: a twig is a few centimetres, a whole tree tens of metres.
const PLAUSIBLE_SIZE: (f64, f64) = (0.03, 60.0);

/// For a branch from a mesh file whose size is implausible, what its size
/// is under the unit given and what to check.
fn unit_hint(scene: &Scene, points: &[glam::DVec3]) -> Option<String> {
    let crate::scene::BranchSource::Mesh(mesh) = &scene.branch.source else {
        return None;
    };
    let (lo, hi) = points.iter().fold(
        (
            glam::DVec3::splat(f64::INFINITY),
            glam::DVec3::splat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let size = (hi - lo).max_element();
    if !size.is_finite() || (PLAUSIBLE_SIZE.0..=PLAUSIBLE_SIZE.1).contains(&size) {
        return None;
    }
    let unit = mesh.import.unit.name();
    Some(format!(
        "the branch of {} is {size:.3e} m across read in {unit} (branch.source.mesh.import.unit, \
         or --unit); if the file is in another unit (m, cm, mm), give that one",
        mesh.file.display()
    ))
}

/// The branch skeleton (grown, or extracted from the mesh file), its
/// petioles placed, built into rods.
fn build_skeleton(
    scene: &Scene,
    model: &ResolvedModel,
    origin: &str,
) -> Result<Branch, WorldError> {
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
        move |reason: SkeletonError| WorldError::Skeleton {
            origin: o.clone(),
            reason,
        }
    };
    let mut warnings = Vec::new();
    let (mut skeleton, foliage, mesh_bark) = match &scene.branch.source {
        BranchSource::Procedural(p) => (
            p.grow(DVec3::ZERO, seed).map_err(skel_err(origin))?,
            TriMesh::default(),
            None,
        ),
        BranchSource::Mesh(m) => {
            let path = scene.base_dir.join(&m.file);
            let loaded = load_obj(&path, &m.import)?;
            warnings.extend(loaded.warnings.iter().cloned());
            crate::skeleton::check_elongation(&loaded.bark).map_err(skel_err(&loaded.path))?;
            let (lo, hi) = loaded.bark.bounds();
            let (welded, _) = loaded.bark.welded(WELD_TOLERANCE * (hi - lo).length());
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
    Ok(Branch {
        rods,
        skeleton,
        ids,
        branch_count,
        petiole_indices,
        mesh_bark,
        foliage,
        warnings,
    })
}

/// The bark: the file's mesh skinned to the nearest segments (petioles
/// get tubes), or tubes round every rod; and the file's foliage, skinned
/// to the branch.
fn build_bark(scene: &Scene, branch: &mut Branch) -> Result<Bark, WorldError> {
    let rods = &branch.rods;
    let ids = &branch.ids;
    let branch_rods = &ids[..branch.branch_count];
    let sides_of = |i: usize| {
        if i < branch.branch_count {
            scene.branch.bark_sides
        } else {
            scene.branch.petiole_sides
        }
    };
    let (mesh, skin) = match branch.mesh_bark.take() {
        Some(mesh) => {
            let skin = Skin::bind_nearest(rods, branch_rods, &mesh.positions)?;
            let tubes: Vec<(RodId, Vec<f64>)> = branch
                .petiole_indices
                .iter()
                .map(|&i| (ids[i], branch.skeleton.rods[i].radii.clone()))
                .collect();
            let (pmesh, pskin) = tube_mesh(rods, &tubes, scene.branch.petiole_sides)?;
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
                    rods,
                    &[(*rod, branch.skeleton.rods[i].radii.clone())],
                    sides_of(i),
                )?;
                mesh.append(&m);
                rest.extend_from_slice(s.rest());
                inf.extend_from_slice(s.influences());
            }
            (mesh, Skin::from_influences(rest, inf))
        }
    };
    let foliage = std::mem::take(&mut branch.foliage);
    let foliage_skin = if foliage.positions.is_empty() {
        Skin::default()
    } else {
        Skin::bind_nearest(rods, branch_rods, &foliage.positions)?
    };
    Ok(Bark {
        mesh,
        skin,
        foliage,
        foliage_skin,
    })
}

/// The leaf kinds' templates, and a leaf of its kind on each petiole, in
/// the scene's leaf order.
fn build_leaves(
    scene: &Scene,
    origin: &str,
    rods: &mut RodSystem,
    petiole_rods: &[RodId],
) -> Result<(Vec<LeafTemplate>, Vec<Leaf>), WorldError> {
    let leaf_err = |reason| WorldError::Leaf {
        origin: origin.to_string(),
        reason,
    };
    let mut templates = Vec::new();
    for kind in &scene.leaves {
        templates.push(LeafTemplate::new(kind, &scene.base_dir).map_err(leaf_err)?);
    }
    let mut leaves = Vec::new();
    let mut next = 0;
    for (t, kind) in scene.leaves.iter().enumerate() {
        for _ in 0..kind.count {
            leaves
                .push(Leaf::attach(rods, petiole_rods[next], t, &templates[t]).map_err(leaf_err)?);
            next += 1;
        }
    }
    Ok((templates, leaves))
}

/// The collision trees over the leaves and the bark (with the file's
/// foliage, which moves with the bark), sized by the scene's bounds.
fn build_collider(
    rods: &RodSystem,
    bark: &Bark,
    templates: &[LeafTemplate],
    leaves: &[Leaf],
) -> Collision {
    let mut bark_positions = bark.mesh.positions.clone();
    bark_positions.extend_from_slice(&bark.foliage.positions);
    let offset = bark.mesh.positions.len() as u32;
    let mut bark_triangles = bark.mesh.triangles.clone();
    bark_triangles.extend(bark.foliage.triangles.iter().map(|t| t.map(|i| i + offset)));
    let mut bark_influences = bark.skin.influences().to_vec();
    bark_influences.extend_from_slice(bark.foliage_skin.influences());
    let leaf_frames: Vec<_> = leaves.iter().map(|l| l.frame(rods)).collect();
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
        templates,
        leaves.iter().map(|l| l.template).collect(),
        leaf_frames,
        bark_triangles,
        Skin::from_influences(bark_positions, bark_influences.clone()),
        ring_motions(rods),
        size,
    );
    Collision {
        collider,
        bark_influences,
        bounds: (lo, hi),
    }
}

/// Refuses before the run an explicit integrator that would need more
/// substeps than allowed at the scene's rod step (Kelvin-Voigt dashpots
/// under explicit Euler need nanosecond steps): found at build time, with
/// the advice, instead of at the first step as a failed run.
fn refuse_explicit_overload(
    rods: &mut RodSystem,
    params: &WorldParams,
    origin: &str,
) -> Result<(), WorldError> {
    let rod_params = rods.params().clone();
    if !(rod_params.integrator.is_explicit() && rod_params.auto_substep) {
        return Ok(());
    }
    let dt = params.frame_dt / params.steps_per_frame as f64;
    let limit = rods.explicit_stability_limit() * rod_params.explicit_safety;
    let needed = (dt / limit).ceil();
    if needed > f64::from(rod_params.max_substeps) {
        return Err(WorldError::Integrator {
            origin: origin.to_string(),
            integrator: rod_params.integrator.name(),
            reason: format!(
                "it would need {needed:.0} substeps of {limit:.3e} s for each rod step of {dt:.3e} s \
                 (limit {}): the rods are too stiff or too damped for an explicit integrator; use \
                 model.integrator = \"ros34\", or mass damping (model.damping = \"mass\")",
                rod_params.max_substeps
            ),
        });
    }
    Ok(())
}
