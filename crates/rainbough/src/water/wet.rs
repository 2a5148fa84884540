//! Wet traces: they live in tiles of 16 x 16 cells of the leaf's N x N
//! grid, allocated where water has been, so memory grows with the water,
//! not with N^2 times the leaves.

use glam::DVec2;

use super::drop::footprint_radius;
use super::{LeafDrop, LeafWater, WaterParams};
use crate::leaf::LeafTemplate;

/// Side of a wet-trace tile, cells.
pub(crate) const TILE: usize = 16;

/// A wet trace cell: the time the water last covered it and its distance
/// then from the drop's centre, in cells.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct TraceCell {
    pub(crate) time: f32,
    pub(crate) cells: u8,
}

impl TraceCell {
    /// Wetness gamma = zeta^t eta^c at time `now`, in [0, 1]; 0 if dry.
    pub(crate) fn wetness(self, params: &WaterParams, now: f64) -> f64 {
        if self.time == f32::NEG_INFINITY {
            return 0.0;
        }
        let t = (now - f64::from(self.time)).max(0.0);
        params.trace_decay_time.powf(t) * params.trace_decay_cell.powi(i32::from(self.cells))
    }
}

const DRY: TraceCell = TraceCell {
    time: f32::NEG_INFINITY,
    cells: u8::MAX,
};

/// A tile of wet-trace cells and the last time water covered any of them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct TraceTile {
    #[serde(with = "crate::serde_array")]
    pub(crate) cells: [TraceCell; TILE * TILE],
    /// Passes of water over the tile so far (wrapping).
    pub(crate) stamps: u32,
}

impl LeafWater {
    /// The cell of plane point `q`, if on the grid.
    fn cell(template: &LeafTemplate, q: DVec2) -> Option<(usize, usize)> {
        let p = &template.params;
        let n = template.params.resolution;
        let (u, v) = (q.x / p.length, q.y / p.width + 0.5);
        if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
            return None;
        }
        Some(((u * n as f64) as usize, (v * n as f64) as usize))
    }

    /// Marks the cells under a drop's footprint as wet now.
    pub(super) fn stamp(
        &mut self,
        template: &LeafTemplate,
        params: &WaterParams,
        d: &LeafDrop,
        now: f64,
    ) {
        let p = &template.params;
        let n = p.resolution;
        let (cx, cy) = (p.length / n as f64, p.width / n as f64);
        let a = footprint_radius(d.volume, params.theta());
        let Some((ci, cj)) = Self::cell(template, d.position) else {
            return;
        };
        let ri = (a / cx).ceil() as isize;
        let rj = (a / cy).ceil() as isize;
        let tiles_per_row = n.div_ceil(TILE);
        for dj in -rj..=rj {
            for di in -ri..=ri {
                let (i, j) = (ci as isize + di, cj as isize + dj);
                if i < 0 || j < 0 || i >= n as isize || j >= n as isize {
                    continue;
                }
                let dist = DVec2::new(di as f64 * cx, dj as f64 * cy).length();
                if dist > a.max(0.5 * cx.min(cy)) {
                    continue;
                }
                let (i, j) = (i as usize, j as usize);
                let c = (di.abs().max(dj.abs())).min(254) as u8;
                let key = ((j / TILE) * tiles_per_row + i / TILE) as u32;
                let tile = self.traces.entry(key).or_insert_with(|| {
                    Box::new(TraceTile {
                        cells: [DRY; TILE * TILE],
                        stamps: 0,
                    })
                });
                tile.stamps = tile.stamps.wrapping_add(1);
                let cell = &mut tile.cells[(j % TILE) * TILE + i % TILE];
                // Keep whichever pass leaves it wetter: both fade alike.
                let new = TraceCell {
                    time: now as f32,
                    cells: c,
                };
                let wetter = |x: &TraceCell| {
                    f64::from(x.time) * (-params.trace_decay_time.ln())
                        - f64::from(x.cells) * (-params.trace_decay_cell.ln())
                };
                if cell.time == f32::NEG_INFINITY || wetter(&new) >= wetter(cell) {
                    *cell = new;
                }
            }
        }
    }

    /// Wetness gamma = zeta^t eta^c of cell (i, j) at time `now`, in [0, 1].
    #[must_use]
    pub fn wetness(
        &self,
        template: &LeafTemplate,
        params: &WaterParams,
        i: usize,
        j: usize,
        now: f64,
    ) -> f64 {
        let n = template.params.resolution;
        let tiles_per_row = n.div_ceil(TILE);
        let key = ((j / TILE) * tiles_per_row + i / TILE) as u32;
        let Some(tile) = self.traces.get(&key) else {
            return 0.0;
        };
        tile.cells[(j % TILE) * TILE + i % TILE].wetness(params, now)
    }

    /// Cells ever wetted.
    #[must_use]
    pub fn traced_cells(&self) -> usize {
        self.traces
            .values()
            .map(|t| {
                t.cells
                    .iter()
                    .filter(|c| c.time != f32::NEG_INFINITY)
                    .count()
            })
            .sum()
    }

    /// Bytes held by the wet traces.
    #[must_use]
    pub fn trace_bytes(&self) -> usize {
        self.traces.len() * (std::mem::size_of::<TraceTile>() + 32)
    }

    /// The wet-trace tiles: key `(j / 16) * ceil(N / 16) + i / 16`, cells
    /// row by row.
    pub(crate) fn trace_tiles(&self) -> impl Iterator<Item = (u32, &TraceTile)> {
        self.traces.iter().map(|(k, t)| (*k, &**t))
    }

    /// Whether tile `key` holds a wet trace.
    pub(crate) fn has_trace_tile(&self, key: u32) -> bool {
        self.traces.contains_key(&key)
    }

    /// Whether any wet trace exists.
    pub(crate) fn has_traces(&self) -> bool {
        !self.traces.is_empty()
    }

    /// Whether the leaf holds water or shows a trace of it (its texture
    /// then differs from the dry one).
    #[must_use]
    pub fn is_wet(&self) -> bool {
        !self.drops.is_empty() || self.has_traces()
    }
}
