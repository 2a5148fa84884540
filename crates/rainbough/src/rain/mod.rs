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

pub mod drag;

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Poisson};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// Most drops in the air at once a scene may ask for (about 100 bytes
/// each).
pub const MAX_DROPS_IN_AIR: f64 = 20e6;

/// Seconds per hour over metres per millimetre: R mm/h is R / 3.6e6 m/s.
const MM_PER_H: f64 = 3.6e6;

/// What the normal curve of the schedule shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Schedule {
    /// The rain rate R(t), mm/h (physical preset): the drop count follows
    /// from the water delivered.
    RainRate,
    /// The number of drops per second (paper preset).
    DropCount,
}

/// How drops fall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DragModel {
    /// Quadratic drag calibrated to the terminal velocities of Gunn and
    /// Kinzer (physical preset).
    Terminal,
    /// Gravity alone, as the paper's Newton and explicit Euler (paper
    /// preset).
    None,
}

/// Drop size distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DropSizes {
    /// Marshall-Palmer, flux-weighted, truncated to a range (default: 0.5
    /// to 5.8 mm, where Gunn and Kinzer measured and drops stay whole).
    MarshallPalmer {
        /// Smallest diameter, mm.
        #[serde(default = "default_min_mm")]
        min_mm: f64,
        /// Largest diameter, mm.
        #[serde(default = "default_max_mm")]
        max_mm: f64,
    },
    /// Every drop the same.
    Fixed {
        /// Diameter, mm.
        diameter_mm: f64,
    },
    /// Diameters uniform in a range.
    Uniform {
        /// Smallest diameter, mm.
        min_mm: f64,
        /// Largest diameter, mm.
        max_mm: f64,
    },
}

fn default_min_mm() -> f64 {
    0.5
}

fn default_max_mm() -> f64 {
    5.8
}

impl Default for DropSizes {
    fn default() -> Self {
        Self::MarshallPalmer {
            min_mm: default_min_mm(),
            max_mm: default_max_mm(),
        }
    }
}

/// The rectangle drops are born over, m (world x and y).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpawnArea {
    /// Lower corner, m.
    pub min: [f64; 2],
    /// Upper corner, m.
    pub max: [f64; 2],
}

/// A drop placed by hand: for experiments and tests.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptedDrop {
    /// When it appears, s.
    pub time: f64,
    /// Where, m.
    pub position: [f64; 3],
    /// Velocity, m/s (default: its terminal velocity, straight down, plus
    /// the wind).
    #[serde(default)]
    pub velocity: Option<[f64; 3]>,
    /// Diameter, mm.
    pub diameter_mm: f64,
}

/// Parameters of the rain (the scene's `[rain]` table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RainParams {
    /// Whether rain falls (default: true; scripted drops fall either way).
    pub enabled: bool,
    /// What the normal curve shapes (default: the preset's; physical:
    /// rain-rate, paper: drop-count).
    pub schedule: Option<Schedule>,
    /// Peak rain rate, mm/h (default: 40, a downpour). Also sets the
    /// Marshall-Palmer slope under the drop-count schedule.
    pub peak_rain_rate_mm_h: f64,
    /// Peak drops per second over the spawn area, for the drop-count
    /// schedule (default: 200).
    pub peak_drops_per_s: f64,
    /// Time of the peak, s (default: 5).
    pub peak_time: f64,
    /// Standard deviation of the normal curve, s (default: 5).
    pub spread: f64,
    /// Relative amplitude p of the random perturbation, in [0, 1]
    /// (default: 0.2).
    pub perturbation: f64,
    /// Time between knots of the perturbation and gust signals, s
    /// (default: 0.5).
    pub perturbation_period: f64,
    /// Drop sizes (default: Marshall-Palmer, 0.5 to 5.8 mm).
    pub sizes: DropSizes,
    /// Mean wind, m/s (default: none).
    pub wind: [f64; 3],
    /// Gust amplitude along x and y, m/s (default: 0).
    pub gust: f64,
    /// Height of the spawn plane above the top of the scene, m (default:
    /// 0.3).
    pub height: f64,
    /// Margin of the spawn area around the scene's footprint, m (default:
    /// 0.02).
    pub margin: f64,
    /// Spawn area (default: none, the footprint and margin, upwind).
    pub area: Option<SpawnArea>,
    /// Exposure for the streaks drawn for falling drops: a streak is
    /// speed x shutter long, s (default: 1/60).
    pub shutter: f64,
    /// Share eps of the impact energy lost to heat under the paper impact
    /// model, in [0, 1] (default: 0.1).
    pub impact_loss: f64,
    /// Drops placed by hand (default: none).
    pub drops: Vec<ScriptedDrop>,
}

impl Default for RainParams {
    fn default() -> Self {
        Self {
            enabled: true,
            schedule: None,
            peak_rain_rate_mm_h: 40.0,
            peak_drops_per_s: 200.0,
            peak_time: 5.0,
            spread: 5.0,
            perturbation: 0.2,
            perturbation_period: 0.5,
            sizes: DropSizes::default(),
            wind: [0.0; 3],
            gust: 0.0,
            height: 0.3,
            margin: 0.02,
            area: None,
            shutter: 1.0 / 60.0,
            impact_loss: 0.1,
            drops: Vec::new(),
        }
    }
}

/// A field of [`RainParams`] out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("rain.{field} = {value}: expected {expected}")]
pub struct RainParamError {
    /// Field, dotted below `rain`.
    pub field: String,
    /// The value.
    pub value: String,
    /// What is allowed.
    pub expected: String,
}

impl RainParams {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), RainParamError> {
        let bad = |field: &str, value: String, expected: &str| RainParamError {
            field: field.to_string(),
            value,
            expected: expected.to_string(),
        };
        let nonneg = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(field, v.to_string(), "a finite number >= 0"))
            }
        };
        nonneg("peak_rain_rate_mm_h", self.peak_rain_rate_mm_h)?;
        if self.peak_rain_rate_mm_h > 1000.0 {
            return Err(bad(
                "peak_rain_rate_mm_h",
                self.peak_rain_rate_mm_h.to_string(),
                "at most 1000 mm/h (the heaviest rain measured is about 300)",
            ));
        }
        nonneg("peak_drops_per_s", self.peak_drops_per_s)?;
        if !self.peak_time.is_finite() {
            return Err(bad(
                "peak_time",
                self.peak_time.to_string(),
                "a finite time",
            ));
        }
        if !(self.spread.is_finite() && self.spread > 0.0) {
            return Err(bad(
                "spread",
                self.spread.to_string(),
                "a finite time > 0 s (the width of the normal curve)",
            ));
        }
        if !(0.0..=1.0).contains(&self.perturbation) {
            return Err(bad(
                "perturbation",
                self.perturbation.to_string(),
                "a share in [0, 1]",
            ));
        }
        if !(self.perturbation_period.is_finite() && self.perturbation_period >= 1e-3) {
            return Err(bad(
                "perturbation_period",
                self.perturbation_period.to_string(),
                "a time >= 0.001 s",
            ));
        }
        let mm_range = format!(
            "a diameter in [{}, {}] mm",
            drag::MIN_DIAMETER * 1e3,
            drag::MAX_DIAMETER * 1e3
        );
        let in_range = |v: f64| {
            v.is_finite() && (drag::MIN_DIAMETER..=drag::MAX_DIAMETER).contains(&(v * 1e-3))
        };
        match self.sizes {
            DropSizes::Fixed { diameter_mm } => {
                if !in_range(diameter_mm) {
                    return Err(bad("sizes.diameter_mm", diameter_mm.to_string(), &mm_range));
                }
            }
            DropSizes::MarshallPalmer { min_mm, max_mm }
            | DropSizes::Uniform { min_mm, max_mm } => {
                if !in_range(min_mm) {
                    return Err(bad("sizes.min_mm", min_mm.to_string(), &mm_range));
                }
                if !in_range(max_mm) {
                    return Err(bad("sizes.max_mm", max_mm.to_string(), &mm_range));
                }
                if max_mm <= min_mm {
                    return Err(bad(
                        "sizes.max_mm",
                        max_mm.to_string(),
                        &format!("more than sizes.min_mm = {min_mm}"),
                    ));
                }
            }
        }
        if self.wind.iter().any(|w| !w.is_finite()) {
            return Err(bad(
                "wind",
                format!("{:?}", self.wind),
                "three finite speeds, m/s",
            ));
        }
        if self.wind.iter().any(|w| w.abs() > 100.0) {
            return Err(bad(
                "wind",
                format!("{:?}", self.wind),
                "speeds of at most 100 m/s",
            ));
        }
        nonneg("gust", self.gust)?;
        if !(self.height.is_finite() && self.height > 0.0 && self.height <= 1000.0) {
            return Err(bad(
                "height",
                self.height.to_string(),
                "a height in (0, 1000] m",
            ));
        }
        nonneg("margin", self.margin)?;
        if let Some(a) = &self.area {
            let ok = a.min.iter().chain(&a.max).all(|x| x.is_finite())
                && a.max[0] > a.min[0]
                && a.max[1] > a.min[1];
            if !ok {
                return Err(bad(
                    "area",
                    format!("min {:?}, max {:?}", a.min, a.max),
                    "finite corners with max above min in x and y",
                ));
            }
        }
        if !(self.shutter.is_finite() && self.shutter >= 0.0 && self.shutter <= 1.0) {
            return Err(bad(
                "shutter",
                self.shutter.to_string(),
                "a time in [0, 1] s",
            ));
        }
        if !(0.0..=1.0).contains(&self.impact_loss) {
            return Err(bad(
                "impact_loss",
                self.impact_loss.to_string(),
                "a share in [0, 1]",
            ));
        }
        for (i, d) in self.drops.iter().enumerate() {
            if !(d.time.is_finite() && d.time >= 0.0) {
                return Err(bad(
                    &format!("drops[{i}].time"),
                    d.time.to_string(),
                    "a time >= 0 s",
                ));
            }
            if d.position.iter().any(|x| !x.is_finite()) {
                return Err(bad(
                    &format!("drops[{i}].position"),
                    format!("{:?}", d.position),
                    "three finite numbers, m",
                ));
            }
            if let Some(v) = d.velocity
                && v.iter().any(|x| !x.is_finite())
            {
                return Err(bad(
                    &format!("drops[{i}].velocity"),
                    format!("{v:?}"),
                    "three finite numbers, m/s",
                ));
            }
            if !in_range(d.diameter_mm) {
                return Err(bad(
                    &format!("drops[{i}].diameter_mm"),
                    d.diameter_mm.to_string(),
                    &mm_range,
                ));
            }
        }
        Ok(())
    }

    /// The normal curve of the schedule at time `t`, 1 at the peak.
    #[must_use]
    pub fn curve(&self, t: f64) -> f64 {
        let z = (t - self.peak_time) / self.spread;
        (-0.5 * z * z).exp()
    }
}

/// Volume of a sphere of diameter `d`, m^3.
#[must_use]
pub fn drop_volume(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

/// Marshall-Palmer slope Lambda for rain rate `r` mm/h, 1/mm.
#[must_use]
pub fn marshall_palmer_lambda(r: f64) -> f64 {
    4.1 * r.max(1e-3).powf(-0.21)
}

/// Falling drops, as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drops {
    /// Positions now, m.
    pub position: Vec<DVec3>,
    /// Positions at the start of the last step, m: the swept segment of
    /// the collision test runs from here to `position`.
    pub previous: Vec<DVec3>,
    /// Velocities, m/s.
    pub velocity: Vec<DVec3>,
    /// Diameters, m.
    pub diameter: Vec<f64>,
    /// Drag coefficients `k`, 1/m (0 without drag).
    pub drag: Vec<f64>,
}

impl Drops {
    /// Number of drops.
    #[must_use]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a drop.
    pub fn push(&mut self, position: DVec3, velocity: DVec3, diameter: f64, drag: f64) {
        self.position.push(position);
        self.previous.push(position);
        self.velocity.push(velocity);
        self.diameter.push(diameter);
        self.drag.push(drag);
    }

    /// Volume of drop `i`, m^3.
    #[must_use]
    pub fn volume(&self, i: usize) -> f64 {
        drop_volume(self.diameter[i])
    }

    /// Keeps the drops for which `keep(i)` is true, in order.
    pub fn retain(&mut self, mut keep: impl FnMut(usize) -> bool) {
        let mut j = 0;
        for i in 0..self.len() {
            if keep(i) {
                self.position[j] = self.position[i];
                self.previous[j] = self.previous[i];
                self.velocity[j] = self.velocity[i];
                self.diameter[j] = self.diameter[i];
                self.drag[j] = self.drag[i];
                j += 1;
            }
        }
        self.position.truncate(j);
        self.previous.truncate(j);
        self.velocity.truncate(j);
        self.diameter.truncate(j);
        self.drag.truncate(j);
    }

    /// The streak a renderer draws for drop `i`: a cylinder from its
    /// position back along its velocity, speed x shutter long.
    #[must_use]
    pub fn streak(&self, i: usize, shutter: f64) -> (DVec3, DVec3, f64) {
        let p = self.position[i];
        (p - self.velocity[i] * shutter, p, 0.5 * self.diameter[i])
    }
}

/// A seeded random signal in [-1, 1], linear between knots; knots are drawn
/// as time reaches them, so the signal depends only on the generator's
/// sequence.
#[derive(Clone, Debug, Default)]
struct Signal {
    knots: Vec<[f64; 3]>,
}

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
}

/// What [`Rain::spawn`] added.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spawned {
    /// Drops.
    pub count: u64,
    /// Their volume, m^3.
    pub volume: f64,
}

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
        let wind = DVec3::from_array(params.wind);
        // Drift on the way down to mid-height at a typical speed.
        let typical = drag::terminal_velocity(typical_diameter(&params.sizes));
        let fall = (spawn_z - 0.5 * (lo.z + hi.z)) / typical;
        let drift = [wind.x * fall, wind.y * fall];
        let (spawn_min, spawn_max) = match &params.area {
            Some(a) => {
                // Where the drops of that area cross the scene's middle.
                let (x0, x1) = (a.min[0] + drift[0], a.max[0] + drift[0]);
                let (y0, y1) = (a.min[1] + drift[1], a.max[1] + drift[1]);
                if x1 < lo.x || x0 > hi.x || y1 < lo.y || y0 > hi.y {
                    warnings.push(format!(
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
                    ));
                }
                (a.min, a.max)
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
            ),
        };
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
            },
            warnings,
        )
    }

    /// Area of the spawn rectangle, m^2.
    #[must_use]
    pub fn spawn_area(&self) -> f64 {
        (self.spawn_max[0] - self.spawn_min[0]) * (self.spawn_max[1] - self.spawn_min[1])
    }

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

    fn sample_diameter(&mut self, r: f64) -> f64 {
        match self.params.sizes {
            DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
            DropSizes::Uniform { min_mm, max_mm } => self.rng.random_range(min_mm..=max_mm) * 1e-3,
            DropSizes::MarshallPalmer { min_mm, max_mm } => {
                let lambda = marshall_palmer_lambda(r);
                let vmax = drag::terminal_velocity(max_mm * 1e-3);
                let span = 1.0 - (-lambda * (max_mm - min_mm)).exp();
                loop {
                    // Truncated exponential by inversion, then accept with
                    // v(D) / v(D_max): the flux N(D) v(D).
                    let u: f64 = self.rng.random();
                    let d = min_mm - (1.0 - u * span).ln() / lambda;
                    let a: f64 = self.rng.random();
                    if a * vmax <= drag::terminal_velocity(d * 1e-3) {
                        return d.clamp(min_mm, max_mm) * 1e-3;
                    }
                }
            }
        }
    }

    /// Adds a falling drop of volume `volume` (a drop leaving a leaf).
    pub fn release(&mut self, position: DVec3, velocity: DVec3, volume: f64) {
        let d = (6.0 * volume / std::f64::consts::PI).cbrt();
        let k = self.drag_of(d);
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
        let d = &mut self.drops;
        for i in 0..d.position.len() {
            d.previous[i] = d.position[i];
            let v = if d.drag[i] > 0.0 {
                drag::advance_velocity(d.velocity[i], wind, g, d.drag[i], dt)
            } else {
                d.velocity[i] + g * dt
            };
            d.velocity[i] = v;
            d.position[i] += v * dt;
        }
    }
}

/// A diameter to estimate drifts with, m.
fn typical_diameter(sizes: &DropSizes) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
        DropSizes::Uniform { min_mm, max_mm } | DropSizes::MarshallPalmer { min_mm, max_mm } => {
            (0.5 * (min_mm + max_mm)).min(2.0).max(min_mm) * 1e-3
        }
    }
}

fn smallest_diameter(sizes: &DropSizes) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => diameter_mm * 1e-3,
        DropSizes::Uniform { min_mm, .. } | DropSizes::MarshallPalmer { min_mm, .. } => {
            min_mm * 1e-3
        }
    }
}

/// Mean volume of a spawned drop, m^3, at rain rate `r` mm/h (which sets
/// the Marshall-Palmer slope).
#[must_use]
pub fn mean_volume(sizes: &DropSizes, r: f64) -> f64 {
    match *sizes {
        DropSizes::Fixed { diameter_mm } => drop_volume(diameter_mm * 1e-3),
        DropSizes::Uniform { min_mm, max_mm } => {
            // Mean of pi D^3 / 6 over a uniform D.
            let (a, b) = (min_mm * 1e-3, max_mm * 1e-3);
            std::f64::consts::PI / 24.0 * (b.powi(4) - a.powi(4)) / (b - a)
        }
        DropSizes::MarshallPalmer { min_mm, max_mm } => {
            // Flux-weighted: integral V N v dD / integral N v dD, Simpson.
            let lambda = marshall_palmer_lambda(r);
            let n = 400;
            let h = (max_mm - min_mm) / n as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..=n {
                let d = min_mm + i as f64 * h;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let f = (-lambda * d).exp() * drag::terminal_velocity(d * 1e-3);
                num += w * f * drop_volume(d * 1e-3);
                den += w * f;
            }
            num / den
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
