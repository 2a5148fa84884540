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
//! - heights and normals are redone only in the tiles under caps (drops
//!   and tail sub-drops) that came, went or moved since the last update;
//! - wetness `zeta^(now - t) eta^c` fades everywhere at once, so each cell
//!   keeps the factor `zeta^(t_ref - t) eta^c`, redone only where water
//!   passed since the last update, and a read multiplies it by the leaf's
//!   `zeta^(now - t_ref)`.

use std::collections::{BTreeMap, BTreeSet};

use glam::{DVec2, DVec3};

use super::caps::{cap_cells, stamp_cap};
use super::wet::TILE;
use super::{LeafWater, WaterParams};
use crate::leaf::LeafTemplate;

/// The stored wetness factors are rebased when `zeta^(now - t_ref)` would
/// leave `[e^-20, e^20]`, well inside `f32`.
const REBASE_LOG: f64 = 20.0;

const CELLS: usize = TILE * TILE;

const FLAT: [f32; 3] = [0.0, 0.0, 1.0];

/// A drop's or tail sub-drop's cap: where, how much, which cells.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Cap {
    q: DVec2,
    volume: f64,
    cells: [isize; 4],
}

impl Cap {
    /// A total order on the exact values.
    fn order(a: &Self, b: &Self) -> std::cmp::Ordering {
        a.q.x
            .total_cmp(&b.q.x)
            .then(a.q.y.total_cmp(&b.q.y))
            .then(a.volume.total_cmp(&b.volume))
    }
}

/// One tile of the maps.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct MapTile {
    #[serde(with = "crate::serde_array")]
    height: [f32; CELLS],
    #[serde(with = "crate::serde_array")]
    normal: [[f32; 3]; CELLS],
    /// Wetness over `zeta^(now - t_ref)` (see [`LeafMaps::update`]).
    #[serde(with = "crate::serde_array")]
    wetness: [f32; CELLS],
    /// The trace tile's pass count `wetness` was filled at.
    stamps_seen: Option<u32>,
}

impl Default for MapTile {
    fn default() -> Self {
        Self {
            height: [0.0; CELLS],
            normal: [FLAT; CELLS],
            wetness: [0.0; CELLS],
            stamps_seen: None,
        }
    }
}

/// Height, normal and wetness maps of one leaf, N x N cells (cell `(i, j)`
/// is column `i` along the vein, row `j` across).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LeafMaps {
    n: usize,
    tiles: BTreeMap<u32, Box<MapTile>>,
    /// The caps at the last update, sorted.
    caps: Vec<Cap>,
    /// Reference time of the stored wetness factors, s.
    t_ref: f64,
    /// `zeta^(t - t_ref)` at the last update.
    scale: f32,
}

impl LeafMaps {
    /// Empty (dry, flat) maps of an `n x n` grid.
    #[must_use]
    pub fn new(n: usize) -> Self {
        Self {
            n,
            scale: 1.0,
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
        self.tiles
            .get(&k)
            .map_or(0.0, |t| t.wetness[c] * self.scale)
    }

    /// Calls `f(i, j, height, wetness)` for every cell of the allocated
    /// tiles, as [`LeafMaps::height`] and [`LeafMaps::wetness`] give them;
    /// every other cell is dry and flat (height and wetness 0).
    pub fn for_each_cell(&self, mut f: impl FnMut(usize, usize, f32, f32)) {
        let per_row = self.tiles_per_row();
        for (&k, tile) in &self.tiles {
            let (i0, j0) = ((k as usize % per_row) * TILE, (k as usize / per_row) * TILE);
            for c in 0..CELLS {
                let (i, j) = (i0 + c % TILE, j0 + c / TILE);
                if i < self.n && j < self.n {
                    f(i, j, tile.height[c], tile.wetness[c] * self.scale);
                }
            }
        }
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
        // The caps now (drops and tail sub-drops), sorted, against those of
        // the last update: only tiles under caps that came, went or moved
        // get their heights redone.
        let per_row = self.tiles_per_row();
        let mut caps: Vec<Cap> = Vec::with_capacity(self.caps.len() + 4);
        for d in &water.drops {
            for (q, volume) in water.with_tail(params, d) {
                caps.push(Cap {
                    q,
                    volume,
                    cells: cap_cells(template, params, q, volume),
                });
            }
        }
        caps.sort_by(Cap::order);
        let mut dirty: BTreeSet<u32> = BTreeSet::new();
        let mut mark = |cells: [isize; 4]| {
            if cells[0] > cells[1] || cells[2] > cells[3] {
                return;
            }
            for tj in cells[2] as usize / TILE..=cells[3] as usize / TILE {
                for ti in cells[0] as usize / TILE..=cells[1] as usize / TILE {
                    dirty.insert((tj * per_row + ti) as u32);
                }
            }
        };
        let (mut i, mut j) = (0, 0);
        while i < self.caps.len() || j < caps.len() {
            match (self.caps.get(i), caps.get(j)) {
                (Some(old), Some(new)) if Cap::order(old, new).is_eq() => {
                    i += 1;
                    j += 1;
                }
                (Some(old), Some(new)) if Cap::order(old, new).is_lt() => {
                    mark(old.cells);
                    i += 1;
                }
                (Some(old), None) => {
                    mark(old.cells);
                    i += 1;
                }
                (_, Some(new)) => {
                    mark(new.cells);
                    j += 1;
                }
                (None, None) => unreachable!(),
            }
        }
        // Which caps reach into each dirty tile.
        let mut reach: BTreeMap<u32, Vec<usize>> = dirty.iter().map(|&k| (k, Vec::new())).collect();
        for (c, cap) in caps.iter().enumerate() {
            let cells = cap.cells;
            if cells[0] > cells[1] || cells[2] > cells[3] {
                continue;
            }
            for tj in cells[2] as usize / TILE..=cells[3] as usize / TILE {
                for ti in cells[0] as usize / TILE..=cells[1] as usize / TILE {
                    if let Some(list) = reach.get_mut(&((tj * per_row + ti) as u32)) {
                        list.push(c);
                    }
                }
            }
        }
        let mut changed = Vec::new();
        for (&k, reaching) in &reach {
            let (ti, tj) = (
                (k as usize % per_row) as isize,
                (k as usize / per_row) as isize,
            );
            let tile_cells = [
                ti * TILE as isize,
                ti * TILE as isize + TILE as isize - 1,
                tj * TILE as isize,
                tj * TILE as isize + TILE as isize - 1,
            ];
            let mut h = [0.0f32; CELLS];
            for &c in reaching {
                let cap = &caps[c];
                let c = cap.cells;
                let clip = [
                    c[0].max(tile_cells[0]),
                    c[1].min(tile_cells[1]),
                    c[2].max(tile_cells[2]),
                    c[3].min(tile_cells[3]),
                ];
                if clip[0] > clip[1] || clip[2] > clip[3] {
                    continue;
                }
                stamp_cap(template, params, cap.q, cap.volume, clip, |i, j, v| {
                    let c = (j % TILE) * TILE + i % TILE;
                    h[c] = h[c].max(v);
                });
            }
            let wet = h.iter().any(|v| *v != 0.0);
            match self.tiles.get_mut(&k) {
                Some(tile) if tile.height != h => {
                    tile.height = h;
                    changed.push(k);
                }
                None if wet => {
                    self.tiles.entry(k).or_default().height = h;
                    changed.push(k);
                }
                _ => {}
            }
        }
        self.caps = caps;
        // Normals: in every changed tile, and on the border of its
        // neighbours (their inner cells see only their own heights).
        let mut redo: BTreeMap<u32, bool> = BTreeMap::new();
        let rows = self.n.div_ceil(TILE) as i64;
        for &k in &changed {
            let (ti, tj) = ((k as usize % per_row) as i64, (k as usize / per_row) as i64);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (a, b) = (ti + di, tj + dj);
                    if a >= 0 && b >= 0 && a < per_row as i64 && b < rows {
                        let whole = redo
                            .entry((b as usize * per_row + a as usize) as u32)
                            .or_insert(false);
                        *whole |= di == 0 && dj == 0;
                    }
                }
            }
        }
        let p = &template.params;
        let (cx, cy) = (p.length / self.n as f64, p.width / self.n as f64);
        let mut flat_tiles = Vec::new();
        for (&k, &whole) in &redo {
            let (normal, flat) = self.tile_normals(k, cx, cy, !whole);
            if flat {
                flat_tiles.push(k);
                if !self.tiles.contains_key(&k) {
                    continue;
                }
            }
            self.tiles.entry(k).or_default().normal = normal;
        }
        // Wetness gamma = zeta^(now - t) eta^c is kept as the factor
        // s = zeta^(t_ref - t) eta^c, which changes only where water passed
        // since the last update; reading multiplies by zeta^(now - t_ref).
        let ln_time = params.trace_decay_time.ln();
        let ln_cell = params.trace_decay_cell.ln();
        let rebase = ((now - self.t_ref) * ln_time).abs() > REBASE_LOG;
        if rebase {
            self.t_ref = now;
        }
        let t_ref = self.t_ref;
        for (k, trace) in water.trace_tiles() {
            let tile = self.tiles.entry(k).or_default();
            if rebase || tile.stamps_seen != Some(trace.stamps) {
                for (w, cell) in tile.wetness.iter_mut().zip(trace.cells.iter()) {
                    *w = if cell.time == f32::NEG_INFINITY {
                        0.0
                    } else {
                        ((t_ref - f64::from(cell.time)) * ln_time + f64::from(cell.cells) * ln_cell)
                            .exp() as f32
                    };
                }
                tile.stamps_seen = Some(trace.stamps);
            }
        }
        self.scale = ((now - t_ref) * ln_time).exp() as f32;
        // Drop tiles whose normals came out flat, that hold no water now
        // and no trace.
        for k in flat_tiles {
            let dry = self
                .tiles
                .get(&k)
                .is_some_and(|t| t.height.iter().all(|v| *v == 0.0));
            if dry && !water.has_trace_tile(k) {
                self.tiles.remove(&k);
            }
        }
    }

    /// The normals of tile `k` from central differences of the heights
    /// (grid edges clamped), exactly as [`LeafWater::height_map`] computes
    /// them, and whether all are flat.
    fn tile_normals(
        &self,
        k: u32,
        cx: f64,
        cy: f64,
        border_only: bool,
    ) -> ([[f32; 3]; CELLS], bool) {
        let per_row = self.tiles_per_row();
        let (ti, tj) = (k as usize % per_row, k as usize / per_row);
        let n = self.n as isize;
        // The tile's heights with a border of one cell, edges clamped.
        const W: usize = TILE + 2;
        let mut patch = [0.0f64; W * W];
        let (i0, j0) = ((ti * TILE) as isize - 1, (tj * TILE) as isize - 1);
        // The tile and its eight neighbours, looked up once.
        let tiles_per_col = self.n.div_ceil(TILE);
        let around: [[Option<&MapTile>; 3]; 3] = std::array::from_fn(|dj| {
            std::array::from_fn(|di| {
                let (a, b) = (ti as isize + di as isize - 1, tj as isize + dj as isize - 1);
                if a < 0 || b < 0 || a as usize >= per_row || b as usize >= tiles_per_col {
                    return None;
                }
                self.tiles
                    .get(&((b as usize * per_row + a as usize) as u32))
                    .map(|t| &**t)
            })
        });
        for pj in 0..W {
            for pi in 0..W {
                let i = (i0 + pi as isize).clamp(0, n - 1) as usize;
                let j = (j0 + pj as isize).clamp(0, n - 1) as usize;
                let (di, dj) = (
                    (i / TILE) as isize - ti as isize + 1,
                    (j / TILE) as isize - tj as isize + 1,
                );
                patch[pj * W + pi] = around[dj as usize][di as usize]
                    .map_or(0.0, |t| f64::from(t.height[(j % TILE) * TILE + i % TILE]));
            }
        }
        let mut out = around[1][1].map_or([FLAT; CELLS], |t| t.normal);
        for c in 0..CELLS {
            let (li, lj) = (c % TILE, c / TILE);
            if ti * TILE + li >= self.n || tj * TILE + lj >= self.n {
                continue;
            }
            let border = li == 0 || lj == 0 || li == TILE - 1 || lj == TILE - 1;
            if border_only && !border {
                continue;
            }
            let at = |di: isize, dj: isize| {
                patch[(lj as isize + 1 + dj) as usize * W + (li as isize + 1 + di) as usize]
            };
            let dx = (at(1, 0) - at(-1, 0)) / (2.0 * cx);
            let dy = (at(0, 1) - at(0, -1)) / (2.0 * cy);
            out[c] = if dx == 0.0 && dy == 0.0 {
                FLAT
            } else {
                let v = DVec3::new(-dx, -dy, 1.0).normalize();
                [v.x as f32, v.y as f32, v.z as f32]
            };
        }
        let flat = out.iter().all(|v| *v == FLAT);
        (out, flat)
    }
}
