//! Water that has reached the branch system (SPEC.md section 6), and the
//! ledger that accounts for every drop of it.
//!
//! A drop that hits a leaf lands on the leaf's grid at the hit point
//! ([`leaf::LeafWater`]); there it rests, runs, merges, hangs and drips
//! ([`leaf`]), with the shape of [`mod@drop`]. A drop that hits wood splashes
//! off. The [`WaterLedger`] keeps the volumes: spawned = in the air + on
//! leaves + hanging + splashed off wood + fallen below the scene, to
//! rounding, at every step.

pub mod drop;
pub mod leaf;
pub mod maps;

pub use leaf::{PressureModel, RetentionModel};

use serde::{Deserialize, Serialize};

/// Density of water at 20 C, kg/m^3.
pub const WATER_DENSITY: f64 = 998.2;

/// Where the water is, by volume, m^3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WaterLedger {
    /// Spawned by the rain (scripted drops included).
    pub spawned: f64,
    /// Falling now.
    pub in_air: f64,
    /// On leaves.
    pub on_leaves: f64,
    /// Hanging from leaf edges.
    pub hanging: f64,
    /// Splashed off wood.
    pub splashed: f64,
    /// Fallen below the scene.
    pub fallen: f64,
}

impl WaterLedger {
    /// `spawned - (in_air + on_leaves + hanging + splashed + fallen)`,
    /// relative to `spawned` (0 when nothing was spawned).
    #[must_use]
    pub fn relative_residual(&self) -> f64 {
        let held = self.in_air + self.on_leaves + self.hanging + self.splashed + self.fallen;
        if self.spawned == 0.0 {
            held
        } else {
            (self.spawned - held) / self.spawned
        }
    }
}

/// Counts of drops and events.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WaterEvents {
    /// Drops spawned.
    pub spawned: u64,
    /// Drops that hit a leaf or wood.
    pub impacts: u64,
    /// Drops that landed on a leaf.
    pub landed: u64,
    /// Drops that splashed off wood.
    pub splashed: u64,
    /// Drops that fell below the scene.
    pub fallen: u64,
    /// Drops on leaves that merged.
    pub merges: u64,
    /// Hanging drops that let go.
    pub drips: u64,
    /// Drops the leaf's motion pulled off.
    pub shed: u64,
}
