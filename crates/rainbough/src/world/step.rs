//! The stages of [`World::step`], one method each, in the order of SPEC.md
//! section 1, and the clock that times them.

use std::time::Instant;

use glam::{DVec2, DVec3};

use super::leaves::LeafId;
use super::{ImpactEvent, World, WorldError};
use crate::collide::Target;
use crate::collide::impact::{ImpactTransfer, RigidPatch, impact};
use crate::collide::{Hit, PAR_MIN};
use crate::leaf::Leaf;
use crate::rod::{Frame, NodeId, RodError, RodSystem};
use crate::water::{LeafMotion, LeafWater, Released, WATER_DENSITY, release_point};

/// Times consecutive stages: each [`StageClock::lap`] adds the wall time
/// since the last lap to a stage's total (rapier's pipeline counters).
struct StageClock(Instant);

impl StageClock {
    fn start() -> Self {
        Self(Instant::now())
    }

    /// Adds the time since the last lap (or the start) to `total`, s.
    fn lap(&mut self, total: &mut f64) {
        let now = Instant::now();
        *total += (now - self.0).as_secs_f64();
        self.0 = now;
    }
}

/// What one leaf's water step hands back to the world.
struct LeafWaterStep {
    merges: u64,
    drips: u64,
    shed: u64,
    /// The leaf's largest hanging mass after the step, kg.
    hanging: f64,
    /// The drops that left it: where, how fast, how much (m^3).
    released: Vec<(DVec3, DVec3, f64)>,
    plate: WetPlate,
}

/// A wet leaf as the water stage saw it, which the forces stage uses too
/// (the nodes do not move between the two).
struct WetPlate {
    leaf: LeafId,
    frame: Frame,
    patch: RigidPatch,
    motion: LeafMotion,
}

impl World {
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
    ///
    /// Once a frame, [`World::step_frame`] brings the leaves' maps up to
    /// date ([`World::update_maps`]).
    pub fn step(&mut self, dt: f64) -> Result<(), WorldError> {
        let now = self.time();
        let mut clock = StageClock::start();
        self.step_rain(now, dt);
        clock.lap(&mut self.timings.rain);
        let hits = self.step_collide();
        clock.lap(&mut self.timings.collide);
        self.step_impacts(&hits, now, dt)?;
        clock.lap(&mut self.timings.impacts);
        let plates = self.step_water(now, dt)?;
        clock.lap(&mut self.timings.water);
        self.step_forces(&plates)?;
        clock.lap(&mut self.timings.forces);
        self.step_integrate(dt)?;
        clock.lap(&mut self.timings.integrate);
        self.step_refit();
        clock.lap(&mut self.timings.refit);
        Ok(())
    }

    /// Advances one frame (`steps_per_frame` steps), then the maps.
    pub fn step_frame(&mut self) -> Result<(), WorldError> {
        let n = self.params.steps_per_frame;
        let dt = self.params.frame_dt / n as f64;
        for _ in 0..n {
            self.step(dt)?;
        }
        self.update_maps();
        self.frame += 1;
        Ok(())
    }

    /// Stage 1: spawn the step's drops and advance the falling ones.
    fn step_rain(&mut self, now: f64, dt: f64) {
        let spawned = self.rain.spawn(now, dt);
        self.ledger.spawned += spawned.volume;
        self.events.spawned += spawned.count;
        self.rain.advance(now, dt, self.params.gravity);
    }

    /// Stage 2: the falling drops' sweeps in the step against leaves and
    /// bark, in drop order.
    fn step_collide(&self) -> Vec<Hit> {
        self.collider.cast_all(
            &self.templates,
            &self.rain.drops.previous,
            &self.rain.drops.position,
        )
    }

    /// Stage 3: the hits, in drop order; then the drops that fell below the
    /// scene, and the scripted pokes that are due.
    fn step_impacts(&mut self, hits: &[Hit], now: f64, dt: f64) -> Result<(), WorldError> {
        self.last_impacts.clear();
        let mut gone = vec![false; self.rain.drops.len()];
        for hit in hits {
            self.land(hit, now)?;
            gone[hit.drop] = true;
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
        for (i, poke) in self.params.pokes.iter().enumerate() {
            if !self.pokes_done[i] && poke.time <= now + 0.5 * dt {
                pokes_due.push((poke.leaf, DVec3::from_array(poke.impulse)));
                self.pokes_done[i] = true;
            }
        }
        for (leaf, impulse) in pokes_due {
            self.poke(leaf, impulse)?;
        }
        Ok(())
    }

    /// One drop's impact: its momentum or energy to the nodes under the
    /// hit; on a leaf it lands on the grid, on wood it splashes off.
    fn land(&mut self, hit: &Hit, now: f64) -> Result<(), WorldError> {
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
                self.params.impact,
                self.params.impact_loss,
            )?,
            None => ImpactTransfer::default(),
        };
        let leaf = match hit.target {
            Target::Leaf { leaf, uv, .. } => {
                let id = LeafId::new(leaf);
                let template = &self.templates[self.leaves[id].template];
                let p = &template.params;
                let q = DVec2::new(uv[0] * p.length, (uv[1] - 0.5) * p.width);
                self.events.merges +=
                    self.leaves
                        .water_mut(id)
                        .land(template, &self.params.water, q, volume, now);
                self.events.landed += 1;
                self.leaves.count_caught(id);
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
        Ok(())
    }

    /// Stage 4: the water on every wet leaf, in its moving frame; drops
    /// that leave fall as rain again. Returns the wet leaves' plates for
    /// stage 5.
    fn step_water(&mut self, now: f64, dt: f64) -> Result<Vec<WetPlate>, WorldError> {
        use rayon::prelude::*;
        let gravity = self.params.gravity;
        let (rods, templates, params) = (&self.rods, &self.templates, &self.params);
        let (leaves, waters, motions) = self.leaves.with_water_mut();
        // Each leaf's water in its own frame, in parallel (a leaf's step
        // reads only its own water and the rods), then the results in
        // leaf order: the same on any number of threads. On an error
        // (the first in leaf order is returned) the leaves after the
        // failing one have stepped too; the world stops there.
        let steps: Vec<Result<Option<LeafWaterStep>, WorldError>> = leaves
            .par_iter()
            .zip(waters)
            .zip(motions)
            .enumerate()
            .map(|(k, ((leaf, water), motion))| {
                if water.drops.is_empty() {
                    motion.reset();
                    return Ok(None);
                }
                let frame = leaf.frame(rods);
                let inverse = frame.rotation.inverse();
                let nodes = patch_nodes(rods, leaf)?;
                let Some(patch) = RigidPatch::new(rods, &nodes)? else {
                    return Ok(None);
                };
                let (c, v, w) = patch.rigid_motion(rods);
                let v_origin = v + w.cross(frame.origin - c);
                let motion = motion.update(v_origin, w, inverse, dt, params.water.response_time);
                let mut out: Vec<Released> = Vec::new();
                let counts = water.step(
                    &templates[leaf.template],
                    &params.water,
                    params.retention,
                    inverse * gravity,
                    &motion,
                    dt,
                    now,
                    &mut out,
                );
                let released = out
                    .into_iter()
                    .map(|r| {
                        let point = frame.transform_point(r.local);
                        let velocity = patch.velocity_at(rods, point);
                        (
                            release_point(&r, &frame, gravity, &motion),
                            velocity,
                            r.volume,
                        )
                    })
                    .collect();
                Ok(Some(LeafWaterStep {
                    merges: counts.merges,
                    drips: counts.drips,
                    shed: counts.shed,
                    hanging: water.largest_hanging_mass(),
                    released,
                    plate: WetPlate {
                        leaf: LeafId::new(k),
                        frame,
                        patch,
                        motion,
                    },
                }))
            })
            .collect();
        let mut released = Vec::new();
        let mut plates = Vec::new();
        for step in steps {
            let Some(step) = step? else { continue };
            self.events.merges += step.merges;
            self.events.drips += step.drips;
            self.events.shed += step.shed;
            self.largest_hanging_mass = self.largest_hanging_mass.max(step.hanging);
            released.extend(step.released);
            plates.push(step.plate);
        }
        for (p, v, volume) in released {
            self.rain.release(p, v, volume);
        }
        self.ledger.in_air = (0..self.rain.drops.len())
            .map(|i| self.rain.drops.volume(i))
            .sum();
        let waters = self.leaves.waters();
        self.ledger.on_leaves = waters.iter().map(LeafWater::volume_on_leaf).sum();
        self.ledger.hanging = waters.iter().map(LeafWater::volume_hanging).sum();
        Ok(plates)
    }

    /// Stage 5: the water on each wet leaf pushes and pulls on it, as one
    /// force and moment shared over its plate's nodes.
    fn step_forces(&mut self, plates: &[WetPlate]) -> Result<(), WorldError> {
        for plate in plates {
            let water = self.leaves.water(plate.leaf);
            if water.drops.is_empty() {
                continue;
            }
            let frame = &plate.frame;
            let inverse = frame.rotation.inverse();
            let template = &self.templates[self.leaves[plate.leaf].template];
            let forces = water.forces(
                template,
                &self.params.water,
                self.params.pressure,
                self.params.retention,
                inverse * self.params.gravity,
                &plate.motion,
            );
            let (mut force, mut moment) = (DVec3::ZERO, DVec3::ZERO);
            for (p, f) in forces {
                let (p, f) = (frame.transform_point(p), frame.rotation * f);
                force += f;
                moment += p.cross(f);
            }
            for (n, f) in plate.patch.wrench_shares(force, moment) {
                self.rods.apply_force(&[(n, 1.0)], f)?;
            }
        }
        Ok(())
    }

    /// Stage 6: the rods' step.
    fn step_integrate(&mut self, dt: f64) -> Result<(), WorldError> {
        let stats = self.rods.step(dt)?;
        self.rod_substeps += u64::from(stats.substeps);
        Ok(())
    }

    /// Stage 6, after the rods: the collision geometry moved to their new
    /// pose.
    fn step_refit(&mut self) {
        use rayon::prelude::*;
        let (leaves, rods) = (self.leaves.iter().as_slice(), &self.rods);
        self.collider.update_with(|frames, motions| {
            // Each leaf's frame is its own arithmetic: the same bits on
            // any number of threads.
            if leaves.len() < 2 * PAR_MIN {
                frames.extend(leaves.iter().map(|l| l.frame(rods)));
            } else {
                leaves
                    .par_iter()
                    .with_min_len(PAR_MIN)
                    .map(|l| l.frame(rods))
                    .collect_into_vec(frames);
            }
            rods.ring_motions_into(motions);
        });
    }

    /// Brings every leaf's height, normal and wetness maps up to the water
    /// now on it (timed in [`super::StageTimings::maps`]). Costs what the
    /// water costs: dry leaves are skipped.
    pub fn update_maps(&mut self) {
        let mut clock = StageClock::start();
        use rayon::prelude::*;
        let now = self.time();
        // Each leaf's maps from its own water alone: in parallel, with the
        // same result on any number of threads.
        let (templates, params) = (&self.templates, &self.params.water);
        let (leaves, waters, maps) = self.leaves.with_maps_mut();
        leaves
            .par_iter()
            .zip(waters)
            .zip(maps)
            .for_each(|((leaf, water), maps)| {
                if water.drops.is_empty() && !water.has_traces() && maps.tile_count() == 0 {
                    return;
                }
                maps.update(water, &templates[leaf.template], params, now);
            });
        clock.lap(&mut self.timings.maps);
    }

    /// The nodes of a leaf and of its petiole's tip ring, which move as
    /// one plate.
    fn leaf_patch_nodes(&self, leaf: LeafId) -> Result<Vec<NodeId>, RodError> {
        patch_nodes(&self.rods, &self.leaves[leaf])
    }

    /// The rod nodes under a hit: the leaf's plate, or the nodes of the
    /// rings the bark triangle's corners follow.
    fn nodes_under(&self, target: &Target) -> Result<Vec<NodeId>, RodError> {
        match *target {
            Target::Leaf { leaf, .. } => self.leaf_patch_nodes(LeafId::new(leaf)),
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
}

/// The nodes of `leaf` and of its petiole's tip ring, which move as one
/// plate.
fn patch_nodes(rods: &RodSystem, leaf: &Leaf) -> Result<Vec<NodeId>, RodError> {
    let mut nodes = leaf.nodes.to_vec();
    nodes.extend_from_slice(&rods.ring_nodes(leaf.ring)?);
    Ok(nodes)
}
