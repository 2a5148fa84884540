//! The rain's parameters (the scene's `[rain]` table) and its model
//! choices: schedule, drag, drop sizes, spawn area, scripted drops.

use crate::param::{ParamError, check, non_negative, share};
use serde::{Deserialize, Serialize};

use super::drag;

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

impl RainParams {
    /// Checks every number; the error's field is below `rain`.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("peak_rain_rate_mm_h", self.peak_rain_rate_mm_h)?;
        check(
            self.peak_rain_rate_mm_h <= 1000.0,
            "peak_rain_rate_mm_h",
            self.peak_rain_rate_mm_h,
            "at most 1000 mm/h (the heaviest rain measured is about 300)",
        )?;
        non_negative("peak_drops_per_s", self.peak_drops_per_s)?;
        check(
            self.peak_time.is_finite(),
            "peak_time",
            self.peak_time,
            "a finite time",
        )?;
        check(
            self.spread.is_finite() && self.spread > 0.0,
            "spread",
            self.spread,
            "a finite time > 0 s (the width of the normal curve)",
        )?;
        share("perturbation", self.perturbation)?;
        check(
            self.perturbation_period.is_finite() && self.perturbation_period >= 1e-3,
            "perturbation_period",
            self.perturbation_period,
            "a time >= 0.001 s",
        )?;
        let mm_range = format!(
            "a diameter in [{}, {}] mm",
            drag::MIN_DIAMETER * 1e3,
            drag::MAX_DIAMETER * 1e3
        );
        let diameter = |field: &str, v: f64| {
            let ok =
                v.is_finite() && (drag::MIN_DIAMETER..=drag::MAX_DIAMETER).contains(&(v * 1e-3));
            check(ok, field, v, mm_range.as_str())
        };
        match self.sizes {
            DropSizes::Fixed { diameter_mm } => diameter("sizes.diameter_mm", diameter_mm)?,
            DropSizes::MarshallPalmer { min_mm, max_mm }
            | DropSizes::Uniform { min_mm, max_mm } => {
                diameter("sizes.min_mm", min_mm)?;
                diameter("sizes.max_mm", max_mm)?;
                check(
                    max_mm > min_mm,
                    "sizes.max_mm",
                    max_mm,
                    format!("more than sizes.min_mm = {min_mm}"),
                )?;
            }
        }
        let wind = format!("{:?}", self.wind);
        check(
            self.wind.iter().all(|w| w.is_finite()),
            "wind",
            &wind,
            "three finite speeds, m/s",
        )?;
        check(
            self.wind.iter().all(|w| w.abs() <= 100.0),
            "wind",
            &wind,
            "speeds of at most 100 m/s",
        )?;
        non_negative("gust", self.gust)?;
        check(
            self.height.is_finite() && self.height > 0.0 && self.height <= 1000.0,
            "height",
            self.height,
            "a height in (0, 1000] m",
        )?;
        non_negative("margin", self.margin)?;
        if let Some(a) = &self.area {
            let ok = a.min.iter().chain(&a.max).all(|x| x.is_finite())
                && a.max[0] > a.min[0]
                && a.max[1] > a.min[1];
            check(
                ok,
                "area",
                format!("min {:?}, max {:?}", a.min, a.max),
                "finite corners with max above min in x and y",
            )?;
        }
        check(
            self.shutter.is_finite() && self.shutter >= 0.0 && self.shutter <= 1.0,
            "shutter",
            self.shutter,
            "a time in [0, 1] s",
        )?;
        share("impact_loss", self.impact_loss)?;
        for (i, d) in self.drops.iter().enumerate() {
            check(
                d.time.is_finite() && d.time >= 0.0,
                &format!("drops[{i}].time"),
                d.time,
                "a time >= 0 s",
            )?;
            check(
                d.position.iter().all(|x| x.is_finite()),
                &format!("drops[{i}].position"),
                format!("{:?}", d.position),
                "three finite numbers, m",
            )?;
            if let Some(v) = d.velocity {
                check(
                    v.iter().all(|x| x.is_finite()),
                    &format!("drops[{i}].velocity"),
                    format!("{v:?}"),
                    "three finite numbers, m/s",
                )?;
            }
            diameter(&format!("drops[{i}].diameter_mm"), d.diameter_mm)?;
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
