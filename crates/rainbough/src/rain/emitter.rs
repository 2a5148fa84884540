//! Setting up the rain over a scene, spawning drops (scheduled and
//! scripted) and advancing them through the air.

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Poisson};
use rand_pcg::Pcg64;

use super::{
    DragModel, Drops, Rain, RainParams, Schedule, Signal, Spawned, drag, drop_volume,
    typical_diameter,
};

impl Rain {
    /// Sets up the rain over a scene whose rest geometry spans `lo..hi`;
    /// `seed` seeds its generator. Returns warnings worth telling the user
    /// (a spawn area that misses the scene).
    pub fn new(
        params: &RainParams,
        schedule: Schedule,
        drag_model: DragModel,
        lo: DVec3,
        hi: DVec3,
        seed: u64,
    ) -> (Self, Vec<String>) {
        let mut warnings = Vec::new();
        let spawn_z = hi.z + params.height;
        let size = (hi - lo).max_element().max(1e-3);
        // Leaves sag and drops that miss fall well below: the floor is a
        // tenth of the scene's size under its lowest rest point.
        let floor_z = lo.z - 0.1 * size;
        let (spawn_min, spawn_max, missed) = spawn_rect(params, lo, hi, spawn_z);
        warnings.extend(missed);
        (
            Self {
                params: params.clone(),
                schedule,
                drag_model,
                drops: Drops::default(),
                spawn_min,
                spawn_max,
                spawn_z,
                floor_z,
                rng: Pcg64::seed_from_u64(seed ^ 0x7261_696e), // "rain"
                signal: Signal::default(),
                scripted_done: vec![false; params.drops.len()],
                air: None,
                gravity: DVec3::NEG_Z,
                bounds: (lo, hi),
            },
            warnings,
        )
    }

    /// Puts the spawn rectangle where the wind of the parameters in force
    /// carries the drops over the scene (after a change of the wind).
    pub(super) fn place_spawn_area(&mut self) {
        let (lo, hi) = self.bounds;
        let (min, max, _) = spawn_rect(&self.params, lo, hi, self.spawn_z);
        (self.spawn_min, self.spawn_max) = (min, max);
    }

    /// Area of the spawn rectangle, m^2.
    #[must_use]
    pub fn spawn_area(&self) -> f64 {
        (self.spawn_max[0] - self.spawn_min[0]) * (self.spawn_max[1] - self.spawn_min[1])
    }

    /// Adds a falling drop of volume `volume` (a drop leaving a leaf).
    pub fn release(&mut self, position: DVec3, velocity: DVec3, volume: f64) {
        let d = (6.0 * volume / std::f64::consts::PI).cbrt();
        let k = self.drag_of(d);
        // Without a drag law nothing would ever give a released drop the
        // wind: it leaves with the air's motion across gravity.
        let velocity = match self.drag_model {
            DragModel::Terminal => velocity,
            DragModel::None => {
                let air = self.air.unwrap_or(DVec3::from_array(self.params.wind));
                velocity + drag::across(air, self.gravity)
            }
        };
        self.drops.push(position, velocity, d, k);
    }

    fn drag_of(&self, d: f64) -> f64 {
        match self.drag_model {
            DragModel::Terminal => drag::drag_coefficient(d),
            DragModel::None => 0.0,
        }
    }

    /// Spawns the drops of the step from `t` to `t + dt`: the scheduled
    /// ones (Poisson count) and the scripted ones due.
    pub fn spawn(&mut self, t: f64, dt: f64) -> Spawned {
        let mut out = Spawned::default();
        let wind = self.wind_at(t);
        for i in 0..self.params.drops.len() {
            let s = &self.params.drops[i];
            if self.scripted_done[i] || s.time >= t + dt {
                continue;
            }
            let d = s.diameter_mm * 1e-3;
            let v = s.velocity.map_or(
                wind - DVec3::Z * drag::terminal_velocity(d),
                DVec3::from_array,
            );
            let k = self.drag_of(d);
            self.drops.push(DVec3::from_array(s.position), v, d, k);
            self.scripted_done[i] = true;
            out.count += 1;
            out.volume += drop_volume(d);
        }
        let rate = self.rate_at(t + 0.5 * dt);
        let mean = rate * dt;
        if !(mean > 0.0 && mean.is_finite()) {
            return out;
        }
        let n = Poisson::new(mean).map_or(0.0, |p| p.sample(&mut self.rng)) as u64;
        let r = match self.schedule {
            Schedule::RainRate => self.params.peak_rain_rate_mm_h * self.params.curve(t),
            Schedule::DropCount => self.params.peak_rain_rate_mm_h,
        };
        for _ in 0..n {
            let x = self.rng.random_range(self.spawn_min[0]..=self.spawn_max[0]);
            let y = self.rng.random_range(self.spawn_min[1]..=self.spawn_max[1]);
            // Born anywhere in the layer a drop crosses in one step, so
            // that drops do not fall in sheets one step apart.
            let d = self.sample_diameter(r);
            let vt = drag::terminal_velocity(d);
            let lag: f64 = self.rng.random();
            let z = self.spawn_z - lag * vt * dt;
            let k = self.drag_of(d);
            self.drops
                .push(DVec3::new(x, y, z), wind - DVec3::Z * vt, d, k);
            out.count += 1;
            out.volume += drop_volume(d);
        }
        out
    }

    /// Advances every drop by `dt` under gravity `g` and the wind at `t`;
    /// the start of the step is kept in [`Drops::previous`].
    pub fn advance(&mut self, t: f64, dt: f64, g: DVec3) {
        let wind = self.wind_at(t);
        let change = wind - self.air.unwrap_or(wind);
        self.air = Some(wind);
        self.gravity = g;
        let d = &mut self.drops;
        for i in 0..d.position.len() {
            d.previous[i] = d.position[i];
            let v = if d.drag[i] > 0.0 {
                drag::advance_velocity(d.velocity[i], wind, g, d.drag[i], dt)
            } else {
                drag::advance_without_drag(d.velocity[i], change, g, dt)
            };
            d.velocity[i] = v;
            d.position[i] += v * dt;
        }
    }
}

/// The spawn rectangle (lower and upper corner, m) over a scene spanning
/// `lo..hi` with the spawn plane at `spawn_z`: the scene's footprint and
/// margin, or the scene's `area`, shifted upwind by the drift the wind
/// gives a typical drop on its way down; and a warning when the area
/// misses the scene.
fn spawn_rect(
    params: &RainParams,
    lo: DVec3,
    hi: DVec3,
    spawn_z: f64,
) -> ([f64; 2], [f64; 2], Option<String>) {
    let wind = DVec3::from_array(params.wind);
    // Drift on the way down to mid-height at a typical speed.
    let typical = drag::terminal_velocity(typical_diameter(&params.sizes));
    let fall = (spawn_z - 0.5 * (lo.z + hi.z)) / typical;
    let drift = [wind.x * fall, wind.y * fall];
    match &params.area {
        Some(a) => {
            // Where the drops of that area cross the scene's middle.
            let (x0, x1) = (a.min[0] + drift[0], a.max[0] + drift[0]);
            let (y0, y1) = (a.min[1] + drift[1], a.max[1] + drift[1]);
            let missed = (x1 < lo.x || x0 > hi.x || y1 < lo.y || y0 > hi.y).then(|| {
                format!(
                    "rain.area x {:.3}..{:.3} m, y {:.3}..{:.3} m misses the scene (x {:.3}..{:.3} m, y {:.3}..{:.3} m){}: no drop will reach it",
                    a.min[0],
                    a.max[0],
                    a.min[1],
                    a.max[1],
                    lo.x,
                    hi.x,
                    lo.y,
                    hi.y,
                    if wind.x != 0.0 || wind.y != 0.0 {
                        format!(
                            " once the wind has carried the drops {:.3} m, {:.3} m",
                            drift[0], drift[1]
                        )
                    } else {
                        String::new()
                    }
                )
            });
            (a.min, a.max, missed)
        }
        None => (
            [
                lo.x - params.margin - drift[0],
                lo.y - params.margin - drift[1],
            ],
            [
                hi.x + params.margin - drift[0],
                hi.y + params.margin - drift[1],
            ],
            None,
        ),
    }
}
