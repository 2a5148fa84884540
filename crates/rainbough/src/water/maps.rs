//! The per-leaf maps a renderer draws from, kept up to date frame by
//! frame: water height (m), the water surface's normal, and wetness.
//!
//! They hold the same values as [`LeafWater::height_map`] and
//! [`LeafWater::wetness`], which build them from scratch, but the update
//! costs what the water costs, not N x N per leaf:
//!
//! - maps live in tiles of 16 x 16 cells, allocated only where water is
//!   or has been (and one tile around water, whose border normals it
//!   tilts); a missing tile is dry and flat;
//! - heights and normals are redone only in the tiles water covers now or
//!   covered at the last update;
//! - wetness is redone only in trace tiles that are still fading: once a
//!   tile's newest trace has faded below [`WETNESS_FLOOR`] it is frozen.

use std::collections::{BTreeMap, BTreeSet};

use glam::DVec3;

use super::leaf::{LeafWater, TILE, WaterParams};
use crate::leaf::LeafTemplate;

/// Wetness below which a trace tile stops being updated: half a step of
/// an 8-bit texture.
pub const WETNESS_FLOOR: f64 = 0.5 / 255.0;

const CELLS: usize = TILE * TILE;

const FLAT: [f32; 3] = [0.0, 0.0, 1.0];

/// One tile of the maps.
#[derive(Clone, Debug, PartialEq)]
struct MapTile {
    height: [f32; CELLS],
    normal: [[f32; 3]; CELLS],
    wetness: [f32; CELLS],
    /// Whether wetness still fades here.
    fading: bool,
}

impl Default for MapTile {
    fn default() -> Self {
        Self {
            height: [0.0; CELLS],
            normal: [FLAT; CELLS],
            wetness: [0.0; CELLS],
            fading: false,
        }
    }
}

/// Height, normal and wetness maps of one leaf, N x N cells (cell `(i, j)`
/// is column `i` along the vein, row `j` across).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LeafMaps {
    n: usize,
    tiles: BTreeMap<u32, Box<MapTile>>,
    /// Tiles that held water at the last update.
    wet_now: BTreeSet<u32>,
    /// Scratch: tiles stamped in this update.
    stamped: BTreeSet<u32>,
}

impl LeafMaps {
    /// Empty (dry, flat) maps of an `n x n` grid.
    #[must_use]
    pub fn new(n: usize) -> Self {
        Self {
            n,
            ..Self::default()
        }
    }

    /// Cells a side.
    #[must_use]
    pub fn resolution(&self) -> usize {
        self.n
    }

    fn tiles_per_row(&self) -> usize {
        self.n.div_ceil(TILE)
    }

    fn key(&self, i: usize, j: usize) -> (u32, usize) {
        (
            ((j / TILE) * self.tiles_per_row() + i / TILE) as u32,
            (j % TILE) * TILE + i % TILE,
        )
    }

    /// Water height over cell `(i, j)`, m.
    #[must_use]
    pub fn height(&self, i: usize, j: usize) -> f32 {
        let (k, c) = self.key(i, j);
        self.tiles.get(&k).map_or(0.0, |t| t.height[c])
    }

    /// Unit normal of the water surface over cell `(i, j)`, leaf plane
    /// axes.
    #[must_use]
    pub fn normal(&self, i: usize, j: usize) -> [f32; 3] {
        let (k, c) = self.key(i, j);
        self.tiles.get(&k).map_or(FLAT, |t| t.normal[c])
    }

    /// Wetness of cell `(i, j)`, in [0, 1].
    #[must_use]
    pub fn wetness(&self, i: usize, j: usize) -> f32 {
        let (k, c) = self.key(i, j);
        self.tiles.get(&k).map_or(0.0, |t| t.wetness[c])
    }

    /// Tiles allocated.
    #[must_use]
    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Bytes the tiles take.
    #[must_use]
    pub fn bytes(&self) -> usize {
        self.tiles.len() * (std::mem::size_of::<MapTile>() + 48)
    }

    /// Brings the maps up to the water on the leaf at time `now`.
    pub fn update(
        &mut self,
        water: &LeafWater,
        template: &LeafTemplate,
        params: &WaterParams,
        now: f64,
    ) {
        debug_assert_eq!(self.n, template.params.resolution);
        // Heights: clear where water was, stamp where it is.
        for k in &self.wet_now {
            if let Some(t) = self.tiles.get_mut(k) {
                t.height = [0.0; CELLS];
            }
        }
        let mut stamped = std::mem::take(&mut self.stamped);
        stamped.clear();
        let per_row = self.tiles_per_row();
        water.for_each_cap_cell(template, params, |i, j, v| {
            let k = ((j / TILE) * per_row + i / TILE) as u32;
            let c = (j % TILE) * TILE + i % TILE;
            let tile = self.tiles.entry(k).or_default();
            tile.height[c] = tile.height[c].max(v);
            stamped.insert(k);
        });
        // Normals: in every tile whose heights changed and its neighbours.
        let mut redo: BTreeSet<u32> = BTreeSet::new();
        let rows = self.n.div_ceil(TILE) as i64;
        for &k in self.wet_now.iter().chain(&stamped) {
            let (ti, tj) = ((k as usize % per_row) as i64, (k as usize / per_row) as i64);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (a, b) = (ti + di, tj + dj);
                    if a >= 0 && b >= 0 && a < per_row as i64 && b < rows {
                        redo.insert((b as usize * per_row + a as usize) as u32);
                    }
                }
            }
        }
        let p = &template.params;
        let (cx, cy) = (p.length / self.n as f64, p.width / self.n as f64);
        for &k in &redo {
            let (ti, tj) = (k as usize % per_row, k as usize / per_row);
            let mut normal = [FLAT; CELLS];
            let mut flat = true;
            for c in 0..CELLS {
                let (i, j) = (ti * TILE + c % TILE, tj * TILE + c / TILE);
                if i >= self.n || j >= self.n {
                    continue;
                }
                normal[c] = self.normal_at(i, j, cx, cy);
                flat &= normal[c] == FLAT;
            }
            if flat && !self.tiles.contains_key(&k) {
                continue;
            }
            self.tiles.entry(k).or_default().normal = normal;
        }
        // Wetness: the trace tiles still fading (and new ones).
        for (k, cells) in water.trace_tiles() {
            let newest = cells
                .iter()
                .map(|c| c.time())
                .fold(f64::NEG_INFINITY, f64::max);
            let tile = self.tiles.entry(k).or_default();
            let fresh = params.trace_decay_time.powf((now - newest).max(0.0)) >= WETNESS_FLOOR;
            if fresh || tile.fading {
                for (w, cell) in tile.wetness.iter_mut().zip(cells.iter()) {
                    *w = cell.wetness(params, now) as f32;
                }
            }
            tile.fading = fresh;
        }
        // Drop tiles that are dry, flat and hold no trace.
        let wet_tiles: BTreeSet<u32> = water.trace_tiles().map(|(k, _)| k).collect();
        self.tiles.retain(|k, t| {
            stamped.contains(k) || wet_tiles.contains(k) || t.normal.iter().any(|v| *v != FLAT)
        });
        std::mem::swap(&mut self.wet_now, &mut stamped);
        self.stamped = stamped;
    }

    /// The normal at cell `(i, j)` from central differences of the heights
    /// (edges clamped), exactly as [`LeafWater::height_map`] computes it.
    fn normal_at(&self, i: usize, j: usize, cx: f64, cy: f64) -> [f32; 3] {
        let n = self.n as isize;
        let at = |i: isize, j: isize| -> f64 {
            let i = i.clamp(0, n - 1) as usize;
            let j = j.clamp(0, n - 1) as usize;
            f64::from(self.height(i, j))
        };
        let (i, j) = (i as isize, j as isize);
        let dx = (at(i + 1, j) - at(i - 1, j)) / (2.0 * cx);
        let dy = (at(i, j + 1) - at(i, j - 1)) / (2.0 * cy);
        let v = DVec3::new(-dx, -dy, 1.0).normalize();
        [v.x as f32, v.y as f32, v.z as f32]
    }
}
