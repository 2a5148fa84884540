//! The numbers the step reads, resolved once from the scene and its
//! preset when the world is built ([`WorldParams`]), so that the step
//! never goes back to the raw configuration.

use glam::DVec3;

use crate::collide::impact::ImpactModel;
use crate::scene::{Poke, ResolvedModel, Scene};
use crate::water::{PressureModel, RetentionModel, WaterParams};

/// What [`crate::world::World::step`] needs of the scene, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldParams {
    /// Gravity, m/s^2 (`simulation.gravity`).
    pub gravity: DVec3,
    /// Length of a frame, s (one over `simulation.frame_rate`).
    pub frame_dt: f64,
    /// Steps a frame ([`Scene::steps_per_frame`]).
    pub steps_per_frame: usize,
    /// Frames the scene's duration asks for (at least one).
    pub frame_count: u64,
    /// How impacts hand the drop's momentum or energy to the rods.
    pub impact: ImpactModel,
    /// Share of the drop's kinetic energy lost in an impact
    /// (`rain.impact_loss`).
    pub impact_loss: f64,
    /// The water on leaves (`water`).
    pub water: WaterParams,
    /// How the water presses on the leaf.
    pub pressure: PressureModel,
    /// What holds a drop on the leaf.
    pub retention: RetentionModel,
    /// Scripted pokes (`simulation.pokes`), in the scene's order.
    pub pokes: Vec<Poke>,
}

impl WorldParams {
    /// The step's numbers for `scene` with the model choices `model`.
    #[must_use]
    pub fn resolve(scene: &Scene, model: &ResolvedModel) -> Self {
        let sim = &scene.simulation;
        Self {
            gravity: DVec3::from_array(sim.gravity),
            frame_dt: 1.0 / sim.frame_rate,
            steps_per_frame: sim
                .steps_per_frame
                .unwrap_or_else(|| model.integrator.steps_per_frame()),
            frame_count: (sim.duration * sim.frame_rate).round().max(1.0) as u64,
            impact: model.impact,
            impact_loss: scene.rain.impact_loss,
            water: scene.water.clone(),
            pressure: model.pressure,
            retention: model.retention,
            pokes: sim.pokes.clone(),
        }
    }
}
