//! Water that has reached the branch system (SPEC.md section 6), and the
//! ledger that accounts for every drop of it.
//!
//! A drop that hits a leaf lands on the leaf's grid at the hit point
//! ([`LeafWater`]); there it rests, runs, merges, hangs and drips, with the
//! shape of [`mod@drop`]. A drop that hits wood splashes off. The
//! [`WaterLedger`] keeps the volumes: spawned = in the air + on leaves +
//! hanging + splashed off wood + fallen below the scene, to rounding, at
//! every step.
//!
//! Drops live in the leaf's texture plane: `x` along the vein from the
//! base, `y` across, both in metres; the surface point is
//! [`blade_point`], which follows the fold and the curl ([`surface`]).
//!
//! Where things are: the parameters and model choices in `params.rs`, a
//! drop and its shape in [`mod@drop`], landing and merging in `merge.rs`,
//! running in `flow.rs`, hanging, dripping and shedding in `hang.rs`, wet
//! traces in `wet.rs`, caps and tails on the grid in `caps.rs`, the forces
//! on the leaf in `forces.rs`, what the drops feel of the leaf's motion
//! and where a released drop starts in `motion.rs`, and the maps kept up
//! to date for rendering in [`maps`].

mod caps;
pub mod drop;
mod flow;
mod forces;
mod hang;
pub mod maps;
mod merge;
mod motion;
mod params;
mod wet;

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

pub use drop::{DropState, LeafDrop};
pub use flow::StepCounts;
pub use forces::LeafMotion;
pub use hang::{Release, Released};
pub use motion::{LeafMotionFilter, RELEASE_CLEARANCE, release_point};
pub use params::{PressureModel, RetentionModel, WaterParams};
use wet::TraceTile;

use crate::leaf::{LeafTemplate, blade_point};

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

/// The water on one leaf.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LeafWater {
    /// Drops on the leaf and hanging from it.
    pub drops: Vec<LeafDrop>,
    traces: BTreeMap<u32, Box<TraceTile>>,
}

/// The surface at plane point `q`: the point, its tangent vectors along x
/// and y, and the unit normal, leaf frame.
#[must_use]
pub fn surface(template: &LeafTemplate, q: DVec2) -> (DVec3, DVec3, DVec3, DVec3) {
    let p = &template.params;
    let h = 1e-5 * p.length;
    let at = |x: f64, y: f64| blade_point(p, x, y);
    let point = at(q.x, q.y);
    let px = (at(q.x + h, q.y) - at(q.x - h, q.y)) / (2.0 * h);
    // Across the vein the fold has a kink: take the side the drop is on.
    let py = if q.y >= 0.0 {
        (at(q.x, q.y + h) - point) / h
    } else {
        (point - at(q.x, q.y - h)) / h
    };
    (point, px, py, px.cross(py).normalize())
}

impl LeafWater {
    /// Whether the plane point `q` is on the blade.
    #[must_use]
    pub fn on_blade(template: &LeafTemplate, q: DVec2) -> bool {
        let p = &template.params;
        template
            .textures
            .inside_uv(q.x / p.length, q.y / p.width + 0.5)
    }

    /// Volume on the leaf (not hanging), m^3.
    #[must_use]
    pub fn volume_on_leaf(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state != DropState::Hanging)
            .map(|d| d.volume)
            .sum()
    }
}
