//! Falling rain (SPEC.md section 4): when drops appear, how large they are,
//! and how they fall through the wind.
//!
//! - **Schedule.** The intensity follows a normal curve in time (peak,
//!   peak time, spread) times `1 + p n(t)`, `p` the perturbation and `n(t)`
//!   a seeded random signal in [-1, 1], linear between knots one
//!   `perturbation_period` apart. Under the physical preset the curve
//!   shapes the rain rate R(t) in mm/h and the number of drops follows from
//!   the water it must deliver; under the paper preset it shapes the
//!   number of drops per second directly. The count spawned in a step is
//!   Poisson with the scheduled mean.
//! - **Sizes.** Marshall and Palmer (1948) by default: drops per volume of
//!   air `N(D) = N0 exp(-Lambda D)`, `Lambda = 4.1 R^-0.21` per mm. The
//!   drops crossing a horizontal area go as `N(D) v(D)`, and that flux is
//!   what the emitter samples (by rejection from the exponential, accepted
//!   with probability `v(D) / v(D_max)`). A fixed diameter or a uniform
//!   range can be chosen instead.
//! - **Falling.** Gravity and the drag of [`drag`] relative to the wind (a
//!   constant vector plus seeded gusts, the same kind of signal as the
//!   perturbation), or, under the paper's "Newton and explicit Euler",
//!   gravity alone. Drops are born at the terminal velocity of their size
//!   (they have fallen from a cloud), carried by the wind.
//! - **Where.** Over the scene's footprint and a margin, at a height above
//!   its top, shifted upwind by the drift the wind gives them on their way
//!   down, so that the wind carries them over the scene.
//!
//! Every random number comes from one PCG generator seeded by the scene's
//! seed and drawn in a fixed order, so the same scene and seed give the
//! same rain, bit for bit, whatever the number of threads.

//!
//! Where things are: the parameters and model choices in `params.rs`, the
//! schedule and wind in `schedule.rs`, drop sizes in `sizes.rs`, the drops
//! in the air in `drops.rs`, setting up, spawning and advancing in
//! `emitter.rs`, changes while the rain falls (the viewer's controls) in
//! `steer.rs`, the drag law in [`drag`].

pub mod drag;
mod drops;
mod emitter;
mod params;
mod schedule;
mod sizes;
mod steer;

use rand_pcg::Pcg64;

pub use drops::Drops;
pub use params::{DragModel, DropSizes, RainParams, Schedule, ScriptedDrop, SpawnArea};
use schedule::Signal;
pub use sizes::{drop_volume, marshall_palmer_lambda, mean_volume};
use sizes::{smallest_diameter, typical_diameter};

/// Most drops in the air at once a scene may ask for (about 100 bytes
/// each).
pub const MAX_DROPS_IN_AIR: f64 = 20e6;

/// Seconds per hour over metres per millimetre: R mm/h is R / 3.6e6 m/s.
const MM_PER_H: f64 = 3.6e6;

/// The rain: its schedule, generator, and the drops in the air.
#[derive(Clone, Debug)]
pub struct Rain {
    /// Parameters.
    pub params: RainParams,
    /// The schedule in force (preset applied).
    pub schedule: Schedule,
    /// The drag in force (preset applied).
    pub drag_model: DragModel,
    /// Falling drops.
    pub drops: Drops,
    /// Spawn rectangle (x, y) and height z, m.
    pub spawn_min: [f64; 2],
    /// Spawn rectangle upper corner, m.
    pub spawn_max: [f64; 2],
    /// Height of the spawn plane, m.
    pub spawn_z: f64,
    /// Drops below this height have fallen past the scene, m.
    pub floor_z: f64,
    rng: Pcg64,
    signal: Signal,
    scripted_done: Vec<bool>,
    /// The wind at the last advance (drops without drag take up its
    /// changes).
    air: Option<glam::DVec3>,
    /// The gravity of the last advance, whose direction is the vertical.
    gravity: glam::DVec3,
    /// The scene's rest bounds the spawn area is placed over, m.
    bounds: (glam::DVec3, glam::DVec3),
}

/// What of a [`Rain`] changes as it falls: the drops in the air, the
/// generator, the random signals drawn so far.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct RainState {
    drops: Drops,
    rng: Pcg64,
    signal: Signal,
    scripted_done: Vec<bool>,
    air: Option<glam::DVec3>,
    gravity: glam::DVec3,
}

impl Rain {
    /// The state, for a checkpoint.
    pub(crate) fn dynamic_state(&self) -> RainState {
        RainState {
            drops: self.drops.clone(),
            rng: self.rng.clone(),
            signal: self.signal.clone(),
            scripted_done: self.scripted_done.clone(),
            air: self.air,
            gravity: self.gravity,
        }
    }

    /// Puts back a state of the same scene's rain.
    pub(crate) fn restore_dynamic_state(&mut self, state: RainState) -> Result<(), String> {
        if state.scripted_done.len() != self.scripted_done.len() {
            return Err(format!(
                "{} scripted drops saved, the scene has {}",
                state.scripted_done.len(),
                self.scripted_done.len()
            ));
        }
        self.drops = state.drops;
        self.rng = state.rng;
        self.signal = state.signal;
        self.scripted_done = state.scripted_done;
        self.air = state.air;
        self.gravity = state.gravity;
        Ok(())
    }
}

/// What [`Rain::spawn`] added.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spawned {
    /// Drops.
    pub count: u64,
    /// Their volume, m^3.
    pub volume: f64,
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    #[test]
    fn without_drag_a_released_drop_leaves_with_the_wind() {
        // A drop let go at rest by a leaf in a steady 3 m/s wind, under
        // drag "none": it leaves at the wind's speed across gravity, and
        // keeps it while it falls freely.
        let params = RainParams {
            enabled: false,
            wind: [3.0, 0.0, 0.0],
            ..RainParams::default()
        };
        let (mut rain, _) = Rain::new(
            &params,
            Schedule::DropCount,
            DragModel::None,
            DVec3::ZERO,
            DVec3::ONE,
            1,
        );
        let g = DVec3::new(0.0, 0.0, -9.81);
        rain.advance(0.0, 0.01, g);
        rain.release(DVec3::new(0.5, 0.5, 0.5), DVec3::ZERO, 4e-9);
        for k in 1..=10 {
            rain.advance(k as f64 * 0.01, 0.01, g);
        }
        let v = rain.drops.velocity[0];
        assert_eq!((v.x, v.y), (3.0, 0.0));
        assert!((v.z + 9.81 * 0.1).abs() < 1e-12, "{v}");
    }

    #[test]
    fn the_rain_rate_schedule_delivers_its_rain_rate() {
        // Steady rain (a very wide curve, no perturbation) of 20 mm/h over
        // 1 m^2 for 20 s: the water spawned is R A t within the Poisson
        // noise of a few thousand drops (3 sigma).
        let params = RainParams {
            peak_rain_rate_mm_h: 20.0,
            spread: 1e6,
            perturbation: 0.0,
            ..RainParams::default()
        };
        let (mut rain, w) = Rain::new(
            &params,
            Schedule::RainRate,
            DragModel::Terminal,
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.1),
            7,
        );
        assert!(w.is_empty());
        rain.spawn_min = [0.0, 0.0];
        rain.spawn_max = [1.0, 1.0];
        let (mut volume, mut count) = (0.0, 0u64);
        let dt = 0.01;
        for k in 0..2000 {
            let s = rain.spawn(k as f64 * dt, dt);
            volume += s.volume;
            count += s.count;
        }
        let expected = 20.0 / MM_PER_H * 20.0;
        let rel = volume / expected - 1.0;
        // The volume of N drops of varied size has a relative spread of
        // about sqrt(E[V^2]) / (E[V] sqrt(N)); 3 / sqrt(N) bounds it here.
        let bound = 3.0 * 2.0 / (count as f64).sqrt();
        eprintln!("{count} drops, water {rel:+.4} of R A t (bound {bound:.4})");
        assert!(rel.abs() < bound, "{rel} vs {bound}");
    }

    #[test]
    fn marshall_palmer_sizes_follow_the_flux_distribution() {
        // Mean diameter of the sampled drops against the flux-weighted
        // mean of N0 exp(-Lambda D) v(D) by quadrature.
        let sizes = DropSizes::default();
        let params = RainParams {
            sizes: sizes.clone(),
            ..RainParams::default()
        };
        let (mut rain, _) = Rain::new(
            &params,
            Schedule::DropCount,
            DragModel::Terminal,
            DVec3::ZERO,
            DVec3::ONE,
            3,
        );
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| rain.sample_diameter(20.0)).sum::<f64>() / n as f64;
        let lambda = marshall_palmer_lambda(20.0);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..=20_000 {
            let d = 0.5 + 5.3 * i as f64 / 20_000.0;
            let f = (-lambda * d).exp() * drag::terminal_velocity(d * 1e-3);
            num += f * d;
            den += f;
        }
        let expected = num / den * 1e-3;
        eprintln!(
            "mean diameter {:.5} mm, expected {:.5} mm",
            mean * 1e3,
            expected * 1e3
        );
        assert!((mean / expected - 1.0).abs() < 0.005);
    }
}
