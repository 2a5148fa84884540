//! The leaves of a world and everything that is kept per leaf: the leaf
//! on its petiole, the water on it, its rendering maps, the drops it has
//! caught and the filter through which its drops feel its motion. One
//! [`LeafSet`] owns them all, addressed by a [`LeafId`], so that the
//! per-leaf arrays cannot drift apart.

use std::ops::Index;

use crate::leaf::{Leaf, LeafTemplate};
use crate::rod::RodId;
use crate::water::maps::LeafMaps;
use crate::water::{LeafMotionFilter, LeafWater};

/// A leaf of a world: its place in the scene's leaf order (leaf kinds in
/// the scene's order, `count` of each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LeafId(pub u32);

impl LeafId {
    /// The leaf's index in the scene's leaf order.
    #[inline]
    #[must_use]
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The leaf at `index` in the scene's leaf order.
    ///
    /// # Panics
    ///
    /// If `index` does not fit in a `u32` (the scene's leaf limit keeps
    /// every count far below).
    #[inline]
    #[must_use]
    pub fn new(index: usize) -> Self {
        Self(u32::try_from(index).expect("leaf index fits in u32"))
    }
}

/// The leaves of a world and their per-leaf state, structure of arrays:
/// entry `k` of every array belongs to leaf `LeafId(k)`.
#[derive(Clone, Debug, Default)]
pub struct LeafSet {
    leaves: Vec<Leaf>,
    water: Vec<LeafWater>,
    maps: Vec<LeafMaps>,
    caught: Vec<u64>,
    motion: Vec<LeafMotionFilter>,
}

/// What of a [`LeafSet`] changes as it rains: the water, the maps, the
/// counts and the motion filters.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct LeafState {
    water: Vec<LeafWater>,
    maps: Vec<LeafMaps>,
    caught: Vec<u64>,
    motion: Vec<LeafMotionFilter>,
}

impl LeafSet {
    /// The set of `leaves`, dry, with flat maps at their templates'
    /// resolutions.
    #[must_use]
    pub fn new(leaves: Vec<Leaf>, templates: &[LeafTemplate]) -> Self {
        let n = leaves.len();
        Self {
            maps: leaves
                .iter()
                .map(|l| LeafMaps::new(templates[l.template].params.resolution))
                .collect(),
            water: vec![LeafWater::default(); n],
            caught: vec![0; n],
            motion: vec![LeafMotionFilter::default(); n],
            leaves,
        }
    }

    /// The state, for a checkpoint.
    pub(crate) fn dynamic_state(&self) -> LeafState {
        LeafState {
            water: self.water.clone(),
            maps: self.maps.clone(),
            caught: self.caught.clone(),
            motion: self.motion.clone(),
        }
    }

    /// Puts back a state of the same scene's leaves.
    pub(crate) fn restore_dynamic_state(&mut self, state: LeafState) -> Result<(), String> {
        let n = self.leaves.len();
        if [
            state.water.len(),
            state.maps.len(),
            state.caught.len(),
            state.motion.len(),
        ]
        .iter()
        .any(|&m| m != n)
        {
            return Err(format!(
                "{} leaves saved, the scene builds {n}",
                state.water.len()
            ));
        }
        if let Some(k) = (0..n).find(|&k| state.maps[k].resolution() != self.maps[k].resolution()) {
            return Err(format!("leaf {k}'s maps have another resolution"));
        }
        self.water = state.water;
        self.maps = state.maps;
        self.caught = state.caught;
        self.motion = state.motion;
        Ok(())
    }

    /// Number of leaves.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.leaves.len()
    }

    /// Whether there are no leaves.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }

    /// Every leaf's id, in order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = LeafId> + use<> {
        (0..self.len()).map(LeafId::new)
    }

    /// The leaves, in id order.
    pub fn iter(&self) -> std::slice::Iter<'_, Leaf> {
        self.leaves.iter()
    }

    /// The leaf `id`, or none if there is no such leaf.
    #[must_use]
    pub fn get(&self, id: LeafId) -> Option<&Leaf> {
        self.leaves.get(id.index())
    }

    /// The petiole rod leaf `id` hangs from.
    #[inline]
    #[must_use]
    pub fn petiole(&self, id: LeafId) -> RodId {
        self.leaves[id.index()].petiole
    }

    /// The water on leaf `id`.
    #[inline]
    #[must_use]
    pub fn water(&self, id: LeafId) -> &LeafWater {
        &self.water[id.index()]
    }

    /// The water on leaf `id`, to change.
    #[inline]
    pub fn water_mut(&mut self, id: LeafId) -> &mut LeafWater {
        &mut self.water[id.index()]
    }

    /// The water on every leaf, in id order.
    #[must_use]
    pub fn waters(&self) -> &[LeafWater] {
        &self.water
    }

    /// Drops on all leaves and hanging from them.
    #[must_use]
    pub fn drop_count(&self) -> usize {
        self.water.iter().map(|w| w.drops.len()).sum()
    }

    /// Leaf `id`'s height, normal and wetness maps, as of the last frame.
    #[inline]
    #[must_use]
    pub fn maps(&self, id: LeafId) -> &LeafMaps {
        &self.maps[id.index()]
    }

    /// Every leaf's maps, in id order.
    #[must_use]
    pub fn all_maps(&self) -> &[LeafMaps] {
        &self.maps
    }

    /// Drops leaf `id` has caught.
    #[inline]
    #[must_use]
    pub fn caught(&self, id: LeafId) -> u64 {
        self.caught[id.index()]
    }

    /// Drops each leaf has caught, in id order.
    #[must_use]
    pub fn caught_counts(&self) -> &[u64] {
        &self.caught
    }

    /// Counts a drop caught by leaf `id`.
    pub(crate) fn count_caught(&mut self, id: LeafId) {
        self.caught[id.index()] += 1;
    }

    /// Every leaf, its water and its motion filter, the last two to
    /// change, in id order.
    pub(crate) fn with_water_mut(
        &mut self,
    ) -> (&[Leaf], &mut [LeafWater], &mut [LeafMotionFilter]) {
        (&self.leaves, &mut self.water, &mut self.motion)
    }

    /// Every leaf, its water and its maps, the maps to change, in id
    /// order.
    pub(crate) fn with_maps_mut(&mut self) -> (&[Leaf], &[LeafWater], &mut [LeafMaps]) {
        (&self.leaves, &self.water, &mut self.maps)
    }
}

impl Index<LeafId> for LeafSet {
    type Output = Leaf;

    #[inline]
    fn index(&self, id: LeafId) -> &Leaf {
        &self.leaves[id.index()]
    }
}

impl<'a> IntoIterator for &'a LeafSet {
    type Item = &'a Leaf;
    type IntoIter = std::slice::Iter<'a, Leaf>;

    fn into_iter(self) -> Self::IntoIter {
        self.leaves.iter()
    }
}
