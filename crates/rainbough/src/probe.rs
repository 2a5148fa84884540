//! What a script reads from a world and does to it between frames: a poke
//! of a leaf now, and the water on the leaves in world coordinates. The
//! Python package is built on these; `World::step` applies the scene's
//! scripted pokes through [`World::poke`] too, so both push a leaf the same
//! way.

use glam::DVec3;

use crate::rod::RodError;
use crate::water::{DropState, surface};
use crate::world::{LeafId, World, WorldError};

/// A drop on a leaf, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafDropView {
    /// The leaf it is on.
    pub leaf: usize,
    /// Where it sits on the leaf's surface (a hanging drop: where it hangs
    /// from the edge), m.
    pub position: DVec3,
    /// Volume, m^3.
    pub volume: f64,
    /// Resting, moving or hanging.
    pub state: DropState,
}

impl World {
    /// Hands `impulse` (N s, world axes) to leaf `leaf` now, at its centre:
    /// its three nodes carry its mass as 1/2, 1/4, 1/4 and take the impulse
    /// in those shares, so the leaf's momentum changes by exactly
    /// `impulse`.
    pub fn poke(&mut self, leaf: usize, impulse: DVec3) -> Result<(), WorldError> {
        let Some(l) = u32::try_from(leaf)
            .ok()
            .and_then(|id| self.leaves.get(LeafId(id)))
        else {
            return Err(WorldError::Rod(RodError::NoSuch {
                kind: "leaf",
                index: u32::try_from(leaf).unwrap_or(u32::MAX),
            }));
        };
        let n = l.nodes;
        self.rods
            .apply_impulse(&[(n[0], 0.5), (n[1], 0.25), (n[2], 0.25)], impulse)?;
        Ok(())
    }

    /// Every drop on every leaf, leaf by leaf, in world coordinates.
    #[must_use]
    pub fn leaf_drops(&self) -> Vec<LeafDropView> {
        let mut out = Vec::new();
        for id in self.leaves.ids() {
            let water = self.leaves.water(id);
            if water.drops.is_empty() {
                continue;
            }
            let leaf = &self.leaves[id];
            let template = &self.templates[leaf.template];
            let frame = leaf.frame(&self.rods);
            for d in &water.drops {
                let (point, ..) = surface(template, d.position);
                out.push(LeafDropView {
                    leaf: id.index(),
                    position: frame.transform_point(point),
                    volume: d.volume,
                    state: d.state,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::builtin;

    #[test]
    fn a_poke_hands_over_the_impulse_and_a_bad_leaf_is_an_error() {
        let scene = builtin("single-leaf").unwrap();
        let mut world = World::build(&scene, "single-leaf").unwrap();
        let momentum = |w: &World| -> DVec3 {
            let n = w.leaves[LeafId(0)].nodes;
            n.iter()
                .map(|id| {
                    let i = id.0 as usize;
                    w.rods.velocities()[i] * w.rods.masses()[i]
                })
                .sum()
        };
        let before = momentum(&world);
        let j = DVec3::new(0.0, 0.0, 1e-4);
        world.poke(0, j).unwrap();
        let change = momentum(&world) - before;
        assert!(
            (change - j).length() < 1e-12 * j.length().max(1.0),
            "{change}"
        );
        assert!(world.poke(world.leaves.len(), j).is_err());
    }
}
