//! A world's state between two frames: everything that changes as it
//! steps (rods, rain and its generator, water, maps, collision poses,
//! ledger and counts), and nothing that building the scene again gives
//! back. A world built from the same scene and given this state steps on
//! exactly as the world it was taken from (`tests/checkpoint.rs`).

use serde::{Deserialize, Serialize};

use super::World;
use crate::collide::ColliderState;
use crate::rain::RainState;
use crate::rod::RodState;
use crate::water::{WaterEvents, WaterLedger};
use crate::world::leaves::LeafState;

/// The state of a [`World`] at a frame boundary ([`World::state`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorldState {
    frame: u64,
    rod_substeps: u64,
    largest_hanging_mass: f64,
    ledger: WaterLedger,
    events: WaterEvents,
    pokes_done: Vec<bool>,
    rods: RodState,
    rain: RainState,
    leaves: LeafState,
    collider: ColliderState,
}

impl WorldState {
    /// The frame the state was taken after.
    #[must_use]
    pub fn frame(&self) -> u64 {
        self.frame
    }
}

impl World {
    /// The state now, to go on from later ([`World::restore`]).
    #[must_use]
    pub fn state(&self) -> WorldState {
        WorldState {
            frame: self.frame,
            rod_substeps: self.rod_substeps,
            largest_hanging_mass: self.largest_hanging_mass,
            ledger: self.ledger,
            events: self.events,
            pokes_done: self.pokes_done.clone(),
            rods: self.rods.dynamic_state(),
            rain: self.rain.dynamic_state(),
            leaves: self.leaves.dynamic_state(),
            collider: self.collider.dynamic_state(),
        }
    }

    /// Puts back a state taken from a world built from the same scene;
    /// the error says what does not match (then the world is unchanged
    /// only if the first part checked fails, so build it again).
    pub fn restore(&mut self, state: WorldState) -> Result<(), String> {
        if state.pokes_done.len() != self.pokes_done.len() {
            return Err(format!(
                "{} pokes saved, the scene has {}",
                state.pokes_done.len(),
                self.pokes_done.len()
            ));
        }
        self.rods.restore_dynamic_state(state.rods)?;
        self.rain.restore_dynamic_state(state.rain)?;
        self.leaves.restore_dynamic_state(state.leaves)?;
        self.collider.restore_dynamic_state(state.collider)?;
        self.frame = state.frame;
        self.rod_substeps = state.rod_substeps;
        self.largest_hanging_mass = state.largest_hanging_mass;
        self.ledger = state.ledger;
        self.events = state.events;
        self.pokes_done = state.pokes_done;
        self.last_impacts.clear();
        Ok(())
    }
}
