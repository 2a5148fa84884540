//! Rain benchmarks: the terminal velocity a drop reaches against Gunn and
//! Kinzer's measurements, and the cost of the rain stages as the number of
//! drops in the air grows.

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::rain::{DragModel, Rain, RainParams, Schedule, drag};
use crate::scene::Scene;
use crate::world::{World, WorldError};

/// What the terminal-velocity benchmark measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TerminalVelocityResult {
    /// Drop diameter, mm.
    pub diameter_mm: f64,
    /// Speed the simulated drop settled at, m/s.
    pub terminal_velocity_m_s: f64,
    /// Gunn and Kinzer (1949), interpolated in their table, m/s; none
    /// outside 0.1 to 5.8 mm.
    pub reference_m_s: Option<f64>,
    /// `terminal / reference - 1`; none without a reference.
    pub rel_error: Option<f64>,
    /// Simulated time until the speed settled, s.
    pub settle_time_s: f64,
    /// Time step, s.
    pub dt: f64,
}

/// Drops a drop of diameter `d` (m) from rest in still air under standard
/// gravity, stepping the rain's own update by `dt` (s), until its speed
/// changes by less than 1e-12 of itself in a step (or 600 s pass).
#[must_use]
pub fn terminal_velocity(d: f64, dt: f64) -> TerminalVelocityResult {
    let params = RainParams {
        enabled: false,
        ..RainParams::default()
    };
    let (mut rain, _) = Rain::new(
        &params,
        Schedule::DropCount,
        DragModel::Terminal,
        DVec3::ZERO,
        DVec3::ONE,
        0,
    );
    rain.drops
        .push(DVec3::ZERO, DVec3::ZERO, d, drag::drag_coefficient(d));
    let g = DVec3::new(0.0, 0.0, -drag::STANDARD_GRAVITY);
    let mut t = 0.0;
    let mut speed = 0.0;
    while t < 600.0 {
        rain.advance(t, dt, g);
        t += dt;
        let s = rain.drops.velocity[0].length();
        let settled = (s - speed).abs() <= 1e-12 * s;
        speed = s;
        if settled {
            break;
        }
    }
    let reference = drag::gunn_kinzer(d);
    TerminalVelocityResult {
        diameter_mm: d * 1e3,
        terminal_velocity_m_s: speed,
        reference_m_s: reference,
        rel_error: reference.map(|r| speed / r - 1.0),
        settle_time_s: t,
        dt,
    }
}

/// What the rain-scaling benchmark measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RainBenchResult {
    /// Scene.
    pub scene: String,
    /// Drops kept in the air.
    pub drops: usize,
    /// Leaves.
    pub leaves: usize,
    /// Triangles the drops are tested against (leaf meshes and bark).
    pub triangles: usize,
    /// Steps timed.
    pub steps: usize,
    /// Time step, s.
    pub dt: f64,
    /// Impacts per step, mean.
    pub impacts_per_step: f64,
    /// Wall time per step of the rain stage (advancing drops), s.
    pub rain_s: f64,
    /// Wall time per step of the collision stage, s.
    pub collide_s: f64,
    /// Wall time per step of the impact stage, s.
    pub impacts_s: f64,
    /// Wall time per step of rain, collision and impacts together, s.
    pub rain_stages_s: f64,
    /// Wall time per whole step (rods and refit included), s.
    pub step_s: f64,
    /// Collision time per drop, s.
    pub collide_per_drop_s: f64,
}

/// Keeps `drops` drops in the air over `scene` (its own rain off) for
/// `steps` steps of `dt` s after `warmup` untimed ones, topping the air up
/// at the spawn plane as drops land or fall, and times the stages.
pub fn rain_scaling(
    scene: &Scene,
    origin: &str,
    drops: usize,
    steps: usize,
    warmup: usize,
    dt: f64,
) -> Result<RainBenchResult, WorldError> {
    let mut scene = scene.clone();
    scene.rain.enabled = false;
    scene.rain.drops.clear();
    let mut world = World::build(&scene, origin)?;
    let mut rng = rand_pcg::Pcg64::new(
        0xcafe_f00d_d15e_a5e5,
        0xa02b_dbf7_bb3c_0a7a_c28f_a64a_5f2f_4ec5,
    );
    let sizes = [1.0e-3, 2.0e-3, 3.0e-3];
    let fill = |world: &mut World, rng: &mut rand_pcg::Pcg64, full_column: bool| {
        use rand::RngExt;
        let r = &mut world.rain;
        while r.drops.len() < drops {
            let d = sizes[r.drops.len() % sizes.len()];
            let vt = drag::terminal_velocity(d);
            let x = rng.random_range(r.spawn_min[0]..=r.spawn_max[0]);
            let y = rng.random_range(r.spawn_min[1]..=r.spawn_max[1]);
            let z = if full_column {
                rng.random_range(r.floor_z..=r.spawn_z)
            } else {
                r.spawn_z - rng.random_range(0.0..=1.0) * vt * dt
            };
            r.drops.push(
                DVec3::new(x, y, z),
                DVec3::new(0.0, 0.0, -vt),
                d,
                drag::drag_coefficient(d),
            );
        }
    };
    fill(&mut world, &mut rng, true);
    for _ in 0..warmup {
        world.step(dt)?;
        fill(&mut world, &mut rng, false);
    }
    let before = world.timings;
    let impacts_before = world.events.impacts;
    let start = Instant::now();
    let mut fill_time = 0.0;
    for _ in 0..steps {
        world.step(dt)?;
        let t = Instant::now();
        fill(&mut world, &mut rng, false);
        fill_time += t.elapsed().as_secs_f64();
    }
    let wall = start.elapsed().as_secs_f64() - fill_time;
    let after = world.timings;
    let n = steps.max(1) as f64;
    let triangles = world.counts().facets;
    Ok(RainBenchResult {
        scene: scene.name.clone(),
        drops,
        leaves: world.leaves.len(),
        triangles,
        steps,
        dt,
        impacts_per_step: (world.events.impacts - impacts_before) as f64 / n,
        rain_s: (after.rain - before.rain) / n,
        collide_s: (after.collide - before.collide) / n,
        impacts_s: (after.impacts - before.impacts) / n,
        rain_stages_s: (after.rain + after.collide + after.impacts
            - before.rain
            - before.collide
            - before.impacts)
            / n,
        step_s: wall / n,
        collide_per_drop_s: (after.collide - before.collide) / n / drops.max(1) as f64,
    })
}
