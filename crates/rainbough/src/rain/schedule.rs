//! When drops appear: the schedule's rate at a time, with its seeded
//! perturbation, and the wind with its gusts (the same kind of signal).

use glam::DVec3;
use rand::RngExt;

use super::{MM_PER_H, Rain, Schedule, drag, mean_volume, smallest_diameter};

/// A seeded random signal in [-1, 1], linear between knots; knots are drawn
/// as time reaches them, so the signal depends only on the generator's
/// sequence.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Signal {
    knots: Vec<[f64; 3]>,
}

impl Rain {
    /// Knot `k` of the random signals: perturbation, gust x, gust y.
    fn knot(&mut self, k: usize) -> [f64; 3] {
        while self.signal.knots.len() <= k {
            let a = self.rng.random_range(-1.0..=1.0);
            let b = self.rng.random_range(-1.0..=1.0);
            let c = self.rng.random_range(-1.0..=1.0);
            self.signal.knots.push([a, b, c]);
        }
        self.signal.knots[k]
    }

    /// The three random signals at time `t`.
    fn signals(&mut self, t: f64) -> [f64; 3] {
        let s = t.max(0.0) / self.params.perturbation_period;
        let k = s.floor() as usize;
        let f = s - k as f64;
        let (a, b) = (self.knot(k), self.knot(k + 1));
        [0, 1, 2].map(|i| a[i] + f * (b[i] - a[i]))
    }

    /// The wind at time `t`, m/s.
    pub fn wind_at(&mut self, t: f64) -> DVec3 {
        let base = DVec3::from_array(self.params.wind);
        if self.params.gust == 0.0 {
            return base;
        }
        let s = self.signals(t);
        base + self.params.gust * DVec3::new(s[1], s[2], 0.0)
    }

    /// Mean drops per second at time `t`, perturbation included.
    pub fn rate_at(&mut self, t: f64) -> f64 {
        if !self.params.enabled {
            return 0.0;
        }
        let p = self.params.perturbation;
        let wobble = if p > 0.0 {
            (1.0 + p * self.signals(t)[0]).max(0.0)
        } else {
            1.0
        };
        let curve = self.params.curve(t) * wobble;
        match self.schedule {
            Schedule::DropCount => self.params.peak_drops_per_s * curve,
            Schedule::RainRate => {
                let r = self.params.peak_rain_rate_mm_h * curve;
                let volume_rate = self.spawn_area() * r / MM_PER_H;
                volume_rate / mean_volume(&self.params.sizes, r)
            }
        }
    }

    /// Expected drops in the air at the peak: the peak rate times the time
    /// the slowest drops take to fall from the spawn plane to the floor.
    #[must_use]
    pub fn peak_drops_in_air(&self) -> f64 {
        let peak = match self.schedule {
            Schedule::DropCount => self.params.peak_drops_per_s,
            Schedule::RainRate => {
                let r = self.params.peak_rain_rate_mm_h;
                self.spawn_area() * r / MM_PER_H / mean_volume(&self.params.sizes, r)
            }
        } * (1.0 + self.params.perturbation);
        let slowest = drag::terminal_velocity(smallest_diameter(&self.params.sizes));
        peak * (self.spawn_z - self.floor_z) / slowest
    }
}
