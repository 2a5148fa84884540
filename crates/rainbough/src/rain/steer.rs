//! Changes to the rain while it falls, made between steps (the viewer's
//! controls): a steady rate from now on, the wind and its gusts, the drop
//! sizes. Each goes through the rain's own parameters ([`RainParams`]),
//! checked as a scene's are, so the step still reads one source. The
//! generator is untouched: a world rebuilt from its scene and seed rains
//! as before.

use glam::DVec3;

use super::{DropSizes, MM_PER_H, Rain, RainParams, Schedule, mean_volume};
use crate::param::ParamError;

/// The spread of a held rate, s: the normal curve `exp(-z^2 / 2)` with
/// `z = (t - now) / 1e12` stays within 1e-12 of its peak for the next
/// million seconds, longer than any interactive session.
const HELD_SPREAD: f64 = 1e12;

impl Rain {
    /// Holds the rain at `mm_h` mm/h from `now` on: the normal curve's peak
    /// moves to `now` and its spread to 1e12 s (the perturbation
    /// still wobbles it). Under the drop-count schedule the drops per
    /// second are the ones that bring `mm_h` over the spawn area.
    pub fn hold_rate(&mut self, now: f64, mm_h: f64) -> Result<(), ParamError> {
        let mut p = self.params.clone();
        p.peak_time = now;
        p.spread = HELD_SPREAD;
        match self.schedule {
            Schedule::RainRate => p.peak_rain_rate_mm_h = mm_h,
            Schedule::DropCount => {
                let volume_rate = self.spawn_area() * mm_h / MM_PER_H;
                p.peak_drops_per_s = if mm_h > 0.0 {
                    volume_rate / mean_volume(&p.sizes, mm_h)
                } else {
                    0.0
                };
                if mm_h > 0.0 {
                    p.peak_rain_rate_mm_h = mm_h;
                }
            }
        }
        self.replace_params(p)
    }

    /// The rate the schedule asks for at `t` before the perturbation,
    /// mm/h (under the drop-count schedule, the peak rate that sets the
    /// drop sizes).
    #[must_use]
    pub fn nominal_rate_mm_h(&self, t: f64) -> f64 {
        if !self.params.enabled {
            return 0.0;
        }
        match self.schedule {
            Schedule::RainRate => self.params.peak_rain_rate_mm_h * self.params.curve(t),
            Schedule::DropCount => self.params.peak_rain_rate_mm_h,
        }
    }

    /// Sets the mean wind (m/s) and the gust amplitude (m/s), and moves the
    /// spawn area upwind so the new wind still carries the drops over the
    /// scene. Drops in the air take up the new wind through their drag.
    pub fn set_wind(&mut self, wind: DVec3, gust: f64) -> Result<(), ParamError> {
        let mut p = self.params.clone();
        p.wind = wind.to_array();
        p.gust = gust;
        self.replace_params(p)?;
        self.place_spawn_area();
        Ok(())
    }

    /// Sets the drop sizes of the drops spawned from now on.
    pub fn set_sizes(&mut self, sizes: DropSizes) -> Result<(), ParamError> {
        let mut p = self.params.clone();
        p.sizes = sizes;
        self.replace_params(p)?;
        self.place_spawn_area();
        Ok(())
    }

    /// Checks `p` as a scene's `[rain]` and puts it in force.
    fn replace_params(&mut self, p: RainParams) -> Result<(), ParamError> {
        p.validate().map_err(|e| e.under("rain"))?;
        self.params = p;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rain::DragModel;

    fn rain(schedule: Schedule) -> Rain {
        Rain::new(
            &RainParams::default(),
            schedule,
            DragModel::Terminal,
            DVec3::ZERO,
            DVec3::ONE,
            7,
        )
        .0
    }

    #[test]
    fn a_held_rate_stays_at_its_value() {
        let mut r = rain(Schedule::RainRate);
        r.hold_rate(2.0, 12.0).unwrap();
        for t in [2.0, 10.0, 1000.0] {
            assert!((r.nominal_rate_mm_h(t) - 12.0).abs() < 1e-9);
        }
        r.hold_rate(3.0, 0.0).unwrap();
        r.params.perturbation = 0.0;
        assert_eq!(r.rate_at(5.0), 0.0);
    }

    #[test]
    fn a_drop_count_rate_delivers_the_water_asked_for() {
        let (mut a, mut b) = (rain(Schedule::RainRate), rain(Schedule::DropCount));
        a.params.perturbation = 0.0;
        b.params.perturbation = 0.0;
        a.hold_rate(0.0, 20.0).unwrap();
        b.hold_rate(0.0, 20.0).unwrap();
        let (ra, rb) = (a.rate_at(1.0), b.rate_at(1.0));
        assert!((ra - rb).abs() < 1e-9 * ra, "{ra} vs {rb}");
    }

    #[test]
    fn the_wind_moves_the_spawn_area_upwind_and_bad_values_are_refused() {
        let mut r = rain(Schedule::RainRate);
        let x0 = r.spawn_min[0];
        r.set_wind(DVec3::new(2.0, 0.0, 0.0), 0.5).unwrap();
        assert!(r.spawn_min[0] < x0);
        let err = r.set_wind(DVec3::new(500.0, 0.0, 0.0), 0.0).unwrap_err();
        assert_eq!(err.field, "rain.wind");
        assert_eq!(r.params.wind, [2.0, 0.0, 0.0]);
        assert!(r.hold_rate(0.0, -1.0).is_err());
    }
}
