//! The water on one leaf (SPEC.md section 6): drops that rest, run, leave
//! tails and wet traces, merge, hang at the edge and drip.
//!
//! Drops live in the leaf's texture plane: `x` along the vein from the
//! base, `y` across, both in metres; the surface point is
//! [`blade_point`], which follows the fold and the curl. A drop's weight,
//! with the leaf's own acceleration taken off (the leaf is not an inertial
//! frame), splits into `G2` along the local surface normal and `G1` in the
//! tangent plane. A drop at rest starts to run when `|G1|` beats the
//! largest static resistance, `R + mu |G2|` (`R` Furmidge's retention or
//! the paper's constant `H`); a running drop is held back by the same and
//! by a viscous drag `c a v` (`a` its footprint radius), and comes to rest
//! when that stops it. Its motion in the plane follows from
//! `m J^T J q'' = J^T F`, `J` the surface's tangent vectors at the drop.
//!
//! A running drop that reaches the outline hangs there (pinned at the
//! edge); drops that touch it merge into it; it lets go when its weight
//! beats Tate's adhesion `2 pi a_e gamma`, `a_e` the smaller of its
//! footprint radius and the edge's contact radius. A drop pulled off the
//! surface harder than that (a sharp flick) is shed.
//!
//! Wet traces live in tiles of 16 x 16 cells of the leaf's N x N grid,
//! allocated where water has been, so memory grows with the water, not with
//! N^2 times the leaves.

use std::collections::BTreeMap;

use glam::{DMat2, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::WATER_DENSITY;
use super::drop::{cap_height, footprint_radius, furmidge_retention, sphere_radius};
use crate::leaf::{LeafTemplate, blade_point};

/// Pressure of water on a leaf (SPEC.md section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PressureModel {
    /// Reaction forces at the drop's point.
    Physical,
    /// `P = -G2` scaled by `phi = d / L`.
    Paper,
}

/// What holds a drop at rest on a leaf (SPEC.md section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RetentionModel {
    /// Furmidge's contact-angle-hysteresis force.
    Furmidge,
    /// The paper's constant hydrophilic force H.
    Constant,
}

/// Parameters of water on leaves (the scene's `[water]` table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterParams {
    /// Contact angle theta, degrees, in (0, 180) (default: 60, SPEC.md's
    /// pi/3).
    pub contact_angle_deg: f64,
    /// Advancing contact angle, degrees, >= theta (default: 70).
    pub advancing_angle_deg: f64,
    /// Receding contact angle, degrees, <= theta (default: 50).
    pub receding_angle_deg: f64,
    /// Surface tension of water, N/m (default: 0.072, at 20 C).
    pub surface_tension: f64,
    /// Kinetic friction coefficient mu against the normal force (default:
    /// 0.05; the paper gives none: contact-angle hysteresis and viscous
    /// dissipation hold real drops back, so a small mu).
    pub friction: f64,
    /// The paper's constant hydrophilic force H, N, used with
    /// `model.retention = "constant"` (default: 1e-4, about Furmidge's force
    /// on a 4 mm^3 raindrop).
    pub hydrophilic_force: f64,
    /// Viscous drag of a running drop per footprint radius and speed,
    /// N s / m^2 (default: 0.2, about 60 pi times water's viscosity: the
    /// dissipation at the moving contact line dominates).
    pub viscous_drag: f64,
    /// Rendered height scale omega (default: 0.5, a flattened drop).
    pub height_scale: f64,
    /// Use omega = lambda^kappa on slopes instead of the constant (default:
    /// false).
    pub slope_height: bool,
    /// lambda of omega = lambda^kappa (default: 1.05).
    pub height_base: f64,
    /// Cap phi_t of phi = d / L in the paper's pressure (default: 0.8).
    pub phi_cap: f64,
    /// zeta: wet traces fade as zeta^t, t in s since the water left
    /// (default: 0.5).
    pub trace_decay_time: f64,
    /// eta: and as eta^c, c the distance in cells from the drop's centre
    /// (default: 0.95).
    pub trace_decay_cell: f64,
    /// Tail radius ratio beta, in [0, 1] (default: 0.6).
    pub tail_ratio: f64,
    /// Most tail sub-drops N_tail (default: 5).
    pub tail_count: usize,
    /// Contact radius of a drop hanging at the leaf's edge, m (default:
    /// 1.5e-3, about a leaf tip's width): Tate's law lets go at
    /// `2 pi a gamma`.
    pub edge_contact_radius: f64,
    /// Time over which a drop feels the leaf's acceleration, s (default:
    /// 0.005, the capillary time `sqrt(rho r^3 / gamma)` of a drop of 1 mm
    /// radius: a drop cannot follow a jolt shorter than that, and an
    /// impact's kick reaches it spread over this time).
    pub response_time: f64,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self {
            contact_angle_deg: 60.0,
            advancing_angle_deg: 70.0,
            receding_angle_deg: 50.0,
            surface_tension: 0.072,
            friction: 0.05,
            hydrophilic_force: 1e-4,
            viscous_drag: 0.2,
            height_scale: 0.5,
            slope_height: false,
            height_base: 1.05,
            phi_cap: 0.8,
            trace_decay_time: 0.5,
            trace_decay_cell: 0.95,
            tail_ratio: 0.6,
            tail_count: 5,
            edge_contact_radius: 1.5e-3,
            response_time: 0.005,
        }
    }
}

/// A field of [`WaterParams`] out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("water.{field} = {value}: expected {expected}")]
pub struct WaterParamError {
    /// Field below `water`.
    pub field: &'static str,
    /// The value.
    pub value: String,
    /// What is allowed.
    pub expected: String,
}

impl WaterParams {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), WaterParamError> {
        let bad = |field: &'static str, value: f64, expected: &str| WaterParamError {
            field,
            value: value.to_string(),
            expected: expected.to_string(),
        };
        for (field, v) in [
            ("contact_angle_deg", self.contact_angle_deg),
            ("advancing_angle_deg", self.advancing_angle_deg),
            ("receding_angle_deg", self.receding_angle_deg),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 180.0) {
                return Err(bad(field, v, "an angle in (0, 180) degrees"));
            }
        }
        if self.advancing_angle_deg < self.contact_angle_deg {
            return Err(bad(
                "advancing_angle_deg",
                self.advancing_angle_deg,
                &format!("at least contact_angle_deg = {}", self.contact_angle_deg),
            ));
        }
        if self.receding_angle_deg > self.contact_angle_deg {
            return Err(bad(
                "receding_angle_deg",
                self.receding_angle_deg,
                &format!("at most contact_angle_deg = {}", self.contact_angle_deg),
            ));
        }
        for (field, v) in [
            ("friction", self.friction),
            ("hydrophilic_force", self.hydrophilic_force),
            ("viscous_drag", self.viscous_drag),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, v, "a finite number >= 0"));
            }
        }
        for (field, v) in [
            ("surface_tension", self.surface_tension),
            ("height_scale", self.height_scale),
            ("height_base", self.height_base),
            ("edge_contact_radius", self.edge_contact_radius),
            ("response_time", self.response_time),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "a finite number > 0"));
            }
        }
        for (field, v) in [
            ("phi_cap", self.phi_cap),
            ("trace_decay_time", self.trace_decay_time),
            ("trace_decay_cell", self.trace_decay_cell),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(bad(field, v, "a number in (0, 1]"));
            }
        }
        if !(0.0..=1.0).contains(&self.tail_ratio) {
            return Err(bad("tail_ratio", self.tail_ratio, "a ratio in [0, 1]"));
        }
        if self.tail_count > 64 {
            return Err(bad("tail_count", self.tail_count as f64, "0 to 64"));
        }
        Ok(())
    }

    /// Contact angle, rad.
    #[must_use]
    pub fn theta(&self) -> f64 {
        self.contact_angle_deg.to_radians()
    }
}

/// What a drop on a leaf is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DropState {
    /// Held by retention.
    Resting,
    /// Running over the leaf.
    Moving,
    /// Hanging at the leaf's edge (alpha = 1).
    Hanging,
}

/// A drop on a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeafDrop {
    /// Position in the leaf plane (x along the vein, y across), m.
    pub position: DVec2,
    /// Velocity in the leaf plane, m/s.
    pub velocity: DVec2,
    /// Volume, m^3.
    pub volume: f64,
    /// State.
    pub state: DropState,
    /// Path run since it last rested, m (sets the tail's length).
    pub travelled: f64,
}

impl LeafDrop {
    /// Mass, kg.
    #[must_use]
    pub fn mass(&self) -> f64 {
        WATER_DENSITY * self.volume
    }
}

/// The rigid motion of a leaf, in its own frame: what makes it a
/// non-inertial frame for the drops on it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LeafMotion {
    /// Acceleration of the frame's origin, m/s^2.
    pub acceleration: DVec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration: DVec3,
}

impl LeafMotion {
    /// Acceleration of the leaf point `p` (leaf frame), m/s^2.
    #[must_use]
    pub fn acceleration_at(&self, p: DVec3) -> DVec3 {
        let w = self.angular_velocity;
        self.acceleration + self.angular_acceleration.cross(p) + w.cross(w.cross(p))
    }
}

/// Why a drop left a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Release {
    /// A hanging drop grew past Tate's adhesion.
    Drip,
    /// The leaf pulled away from it harder than its adhesion.
    Shed,
}

/// A drop that left a leaf: it falls as rain again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Released {
    /// Where, leaf frame, m.
    pub local: DVec3,
    /// Volume, m^3.
    pub volume: f64,
    /// Why.
    pub why: Release,
}

/// Counts of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCounts {
    /// Merges.
    pub merges: u64,
    /// Drips.
    pub drips: u64,
    /// Drops shed.
    pub shed: u64,
}

/// Side of a wet-trace tile, cells.
pub(crate) const TILE: usize = 16;

/// A wet trace cell: the time the water last covered it and its distance
/// then from the drop's centre, in cells.
#[derive(Clone, Copy, Debug, PartialEq)]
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
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TraceTile {
    pub(crate) cells: [TraceCell; TILE * TILE],
    /// Passes of water over the tile so far (wrapping).
    pub(crate) stamps: u32,
}

/// The water on one leaf.
#[derive(Clone, Debug, Default, PartialEq)]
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

/// The cells a cap of `volume` at plane point `q` may cover, as
/// `[i_lo, i_hi] x [j_lo, j_hi]`, inclusive and clipped to the grid (empty
/// when `lo > hi`).
pub(crate) fn cap_cells(
    template: &LeafTemplate,
    params: &WaterParams,
    q: DVec2,
    volume: f64,
) -> [isize; 4] {
    let p = &template.params;
    let n = p.resolution as isize;
    let (cx, cy) = (p.length / n as f64, p.width / n as f64);
    let a = footprint_radius(volume, params.theta());
    let (ci, cj) = (
        (q.x / cx).floor() as isize,
        ((q.y + 0.5 * p.width) / cy).floor() as isize,
    );
    let (ri, rj) = ((a / cx).ceil() as isize + 1, (a / cy).ceil() as isize + 1);
    [
        (ci - ri).max(0),
        (ci + ri).min(n - 1),
        (cj - rj).max(0),
        (cj + rj).min(n - 1),
    ]
}

/// Calls `f(i, j, height)` for the cells in `cells` (`[i_lo, i_hi, j_lo,
/// j_hi]`) under the cap of `volume` at `q`: omega times the spherical
/// cap's height, m.
pub(crate) fn stamp_cap(
    template: &LeafTemplate,
    params: &WaterParams,
    q: DVec2,
    volume: f64,
    cells: [isize; 4],
    mut f: impl FnMut(usize, usize, f32),
) {
    let p = &template.params;
    let n = p.resolution;
    let (cx, cy) = (p.length / n as f64, p.width / n as f64);
    let theta = params.theta();
    let r = sphere_radius(volume, theta);
    for j in cells[2]..=cells[3] {
        for i in cells[0]..=cells[1] {
            let centre = DVec2::new((i as f64 + 0.5) * cx, (j as f64 + 0.5) * cy - 0.5 * p.width);
            let r1 = centre.distance(q);
            let hp = cap_height(volume, theta, r1);
            if hp <= 0.0 {
                continue;
            }
            let omega = if params.slope_height {
                let kappa = (r * r - r1 * r1).max(0.0).sqrt() / r;
                params.height_base.powf(kappa)
            } else {
                params.height_scale
            };
            f(i as usize, j as usize, (omega * hp) as f32);
        }
    }
}

/// Plane accelerations from a 3D force on the surface: `(J^T J)^-1 J^T f /
/// m`.
fn plane_acceleration(px: DVec3, py: DVec3, f: DVec3, m: f64) -> DVec2 {
    let g = DMat2::from_cols(
        DVec2::new(px.dot(px), px.dot(py)),
        DVec2::new(px.dot(py), py.dot(py)),
    );
    g.inverse() * DVec2::new(px.dot(f), py.dot(f)) / m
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
    fn stamp(&mut self, template: &LeafTemplate, params: &WaterParams, d: &LeafDrop, now: f64) {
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

    /// Volume on the leaf (not hanging), m^3.
    #[must_use]
    pub fn volume_on_leaf(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state != DropState::Hanging)
            .map(|d| d.volume)
            .sum()
    }

    /// Volume hanging from the edge, m^3.
    #[must_use]
    pub fn volume_hanging(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state == DropState::Hanging)
            .map(|d| d.volume)
            .sum()
    }

    /// The largest hanging mass, kg.
    #[must_use]
    pub fn largest_hanging_mass(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state == DropState::Hanging)
            .map(LeafDrop::mass)
            .fold(0.0, f64::max)
    }

    /// Whether a footprint of radius `a` at `q` crosses the outline.
    fn at_edge(template: &LeafTemplate, q: DVec2, a: f64) -> bool {
        [DVec2::X, -DVec2::X, DVec2::Y, -DVec2::Y]
            .iter()
            .any(|d| !Self::on_blade(template, q + *d * a))
    }

    /// A drop of `volume` m^3 lands at plane point `q` at time `now`.
    /// Returns the number of merges it caused.
    pub fn land(
        &mut self,
        template: &LeafTemplate,
        params: &WaterParams,
        q: DVec2,
        volume: f64,
        now: f64,
    ) -> u64 {
        let theta = params.theta();
        let a = footprint_radius(volume, theta);
        let state = if Self::at_edge(template, q, a) {
            DropState::Hanging
        } else {
            DropState::Resting
        };
        let drop = LeafDrop {
            position: q,
            velocity: DVec2::ZERO,
            volume,
            state,
            travelled: 0.0,
        };
        self.stamp(template, params, &drop, now);
        self.drops.push(drop);
        // Only the new drop can touch another: merge it, and what it
        // becomes, until it touches none.
        let mut at = self.drops.len() - 1;
        let mut merges = 0;
        while let Some((i, j)) = self.touching_pair(params, Some(at)) {
            self.merge(i, j);
            at = i;
            merges += 1;
        }
        merges
    }

    /// Merges touching drops (footprints that meet: the attraction
    /// `H(d) = -log(d / (R1 + R2))` is positive for every `d < R1 + R2`
    /// and surface tension pulls them together within a step). Mass and
    /// momentum are conserved; the centre goes to the centre of mass, or
    /// stays pinned at the edge if one of them hangs. Returns the number
    /// of merges.
    pub fn merge_all(&mut self, params: &WaterParams) -> u64 {
        let mut merges = 0;
        while let Some((i, j)) = self.touching_pair(params, None) {
            self.merge(i, j);
            merges += 1;
        }
        merges
    }

    /// The first pair of touching drops (by a sweep along x), or with
    /// `only` the first drop touching that one.
    fn touching_pair(&self, params: &WaterParams, only: Option<usize>) -> Option<(usize, usize)> {
        let theta = params.theta();
        let radius: Vec<f64> = self
            .drops
            .iter()
            .map(|d| footprint_radius(d.volume, theta))
            .collect();
        let touch = |i: usize, j: usize| {
            self.drops[i].position.distance(self.drops[j].position) <= radius[i] + radius[j]
        };
        if let Some(i) = only {
            return (0..self.drops.len())
                .find(|&j| j != i && touch(i, j))
                .map(|j| (i.min(j), i.max(j)));
        }
        let largest = radius.iter().fold(0.0f64, |m, r| m.max(*r));
        let mut order: Vec<usize> = (0..self.drops.len()).collect();
        order.sort_by(|&a, &b| {
            self.drops[a]
                .position
                .x
                .total_cmp(&self.drops[b].position.x)
                .then(a.cmp(&b))
        });
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if self.drops[j].position.x - self.drops[i].position.x > radius[i] + largest {
                    break;
                }
                if touch(i, j) {
                    return Some((i.min(j), i.max(j)));
                }
            }
        }
        None
    }

    /// Merges drop `j` into drop `i` (`i < j`).
    fn merge(&mut self, i: usize, j: usize) {
        let (a, b) = (self.drops[i], self.drops[j]);
        let (ma, mb) = (a.mass(), b.mass());
        let m = ma + mb;
        let hanging = a.state == DropState::Hanging || b.state == DropState::Hanging;
        let position = if a.state == DropState::Hanging {
            a.position
        } else if b.state == DropState::Hanging {
            b.position
        } else {
            (a.position * ma + b.position * mb) / m
        };
        let velocity = (a.velocity * ma + b.velocity * mb) / m;
        let state = if hanging {
            DropState::Hanging
        } else if velocity != DVec2::ZERO {
            DropState::Moving
        } else {
            DropState::Resting
        };
        self.drops[i] = LeafDrop {
            position,
            velocity: if hanging { DVec2::ZERO } else { velocity },
            volume: a.volume + b.volume,
            state,
            travelled: a.travelled.max(b.travelled),
        };
        self.drops.remove(j);
    }

    /// The resistance R of a drop: Furmidge's retention or the constant H.
    fn retention(params: &WaterParams, model: RetentionModel, volume: f64) -> f64 {
        match model {
            RetentionModel::Furmidge => furmidge_retention(
                volume,
                params.theta(),
                params.advancing_angle_deg.to_radians(),
                params.receding_angle_deg.to_radians(),
                params.surface_tension,
            ),
            RetentionModel::Constant => params.hydrophilic_force,
        }
    }

    /// The largest resistance to running, `R + mu |G2|`, N, for a drop
    /// pressed on the surface with `pressing` N.
    fn resistance(params: &WaterParams, model: RetentionModel, volume: f64, pressing: f64) -> f64 {
        Self::retention(params, model, volume) + params.friction * pressing
    }

    /// Tate's adhesion of a drop hanging at the edge, `2 pi a gamma` with
    /// the contact radius the edge allows, N.
    #[must_use]
    pub fn edge_adhesion(params: &WaterParams, volume: f64) -> f64 {
        let a = footprint_radius(volume, params.theta()).min(params.edge_contact_radius);
        2.0 * std::f64::consts::PI * a * params.surface_tension
    }

    /// The most a drop resting on the surface can be pulled off it with,
    /// N: the normal part of surface tension along its contact line,
    /// `2 pi a gamma sin theta`.
    #[must_use]
    pub fn surface_adhesion(params: &WaterParams, volume: f64) -> f64 {
        let theta = params.theta();
        2.0 * std::f64::consts::PI
            * footprint_radius(volume, theta)
            * params.surface_tension
            * theta.sin()
    }

    /// Advances the water by `dt` at time `now`: `gravity` in the leaf
    /// frame, `motion` the leaf's. Drops that leave are appended to
    /// `released`.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        template: &LeafTemplate,
        params: &WaterParams,
        retention: RetentionModel,
        gravity: DVec3,
        motion: &LeafMotion,
        dt: f64,
        now: f64,
        released: &mut Vec<Released>,
    ) -> StepCounts {
        let mut counts = StepCounts::default();
        let theta = params.theta();
        let mut k = 0;
        while k < self.drops.len() {
            let mut d = self.drops[k];
            let m = d.mass();
            let (point, px, py, normal) = surface(template, d.position);
            let g_eff = gravity - motion.acceleration_at(point);
            let weight = m * g_eff;
            if d.state == DropState::Hanging {
                if weight.length() > Self::edge_adhesion(params, d.volume) {
                    released.push(Released {
                        local: point,
                        volume: d.volume,
                        why: Release::Drip,
                    });
                    counts.drips += 1;
                    self.drops.remove(k);
                    continue;
                }
                k += 1;
                continue;
            }
            let gn = weight.dot(normal);
            if gn > Self::surface_adhesion(params, d.volume) {
                released.push(Released {
                    local: point,
                    volume: d.volume,
                    why: Release::Shed,
                });
                counts.shed += 1;
                self.drops.remove(k);
                continue;
            }
            let g1 = weight - normal * gn;
            let pressing = (-gn).max(0.0);
            let hold = Self::resistance(params, retention, d.volume, pressing);
            if d.state == DropState::Resting {
                if g1.length() <= hold {
                    k += 1;
                    continue;
                }
                d.state = DropState::Moving;
                d.travelled = 0.0;
            }
            // Running: driving force less the resistances, which oppose the
            // surface velocity (or, from rest, the driving force).
            let v3 = px * d.velocity.x + py * d.velocity.y;
            let dir = if v3.length() > 1e-12 {
                v3.normalize()
            } else {
                g1.normalize_or_zero()
            };
            let a_drive = plane_acceleration(px, py, g1 - dir * hold, m);
            let a_foot = footprint_radius(d.volume, theta);
            let visc = params.viscous_drag * a_foot / m;
            let v_new = (d.velocity + a_drive * dt) / (1.0 + visc * dt);
            let v3_new = px * v_new.x + py * v_new.y;
            if v3_new.dot(dir) <= 0.0 {
                // The resistances stopped it within the step.
                d.velocity = DVec2::ZERO;
                d.state = if g1.length() > hold {
                    DropState::Moving
                } else {
                    DropState::Resting
                };
                self.drops[k] = d;
                k += 1;
                continue;
            }
            let old = d.position;
            let mut new = old + v_new * dt;
            d.velocity = v_new;
            if !Self::on_blade(template, new) {
                // The edge: find it along the step, and hang there.
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    if Self::on_blade(template, old + (new - old) * mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                new = old + (new - old) * lo;
                d.state = DropState::Hanging;
                d.velocity = DVec2::ZERO;
            }
            d.travelled += (blade_point(&template.params, new.x, new.y) - point).length();
            d.position = new;
            self.drops[k] = d;
            self.stamp(template, params, &d, now + dt);
            k += 1;
        }
        counts.merges += self.merge_all(params);
        counts
    }

    /// The forces the water puts on the leaf, as (point, force) in the
    /// leaf frame: `gravity` is real gravity there, `motion` the leaf's.
    #[must_use]
    pub fn forces(
        &self,
        template: &LeafTemplate,
        params: &WaterParams,
        pressure: PressureModel,
        retention: RetentionModel,
        gravity: DVec3,
        motion: &LeafMotion,
    ) -> Vec<(DVec3, DVec3)> {
        let length = template.params.length;
        self.drops
            .iter()
            .map(|d| {
                let m = d.mass();
                let (point, px, py, normal) = surface(template, d.position);
                let force = match (d.state, pressure) {
                    // Hanging: the whole weight pulls at the edge.
                    (DropState::Hanging, _) => m * gravity,
                    // The paper: P = -G2 pressed on the leaf, scaled by
                    // phi = d / L capped at phi_t.
                    (_, PressureModel::Paper) => {
                        let phi = (d.position.x / length).clamp(0.0, params.phi_cap);
                        let gn = (m * gravity).dot(normal);
                        phi * normal * gn
                    }
                    // Physical, at rest: the leaf holds the whole weight.
                    (DropState::Resting, PressureModel::Physical) => m * gravity,
                    // Physical, running: the normal push and the
                    // resistances' reaction along the motion.
                    (DropState::Moving, PressureModel::Physical) => {
                        let weight = m * (gravity - motion.acceleration_at(point));
                        let gn = weight.dot(normal);
                        let pressing = (-gn).max(0.0);
                        let hold = Self::resistance(params, retention, d.volume, pressing);
                        let v3 = px * d.velocity.x + py * d.velocity.y;
                        let a = footprint_radius(d.volume, params.theta());
                        normal * gn.min(0.0)
                            + v3.normalize_or_zero() * hold
                            + v3 * params.viscous_drag * a
                    }
                };
                (point, force)
            })
            .collect()
    }

    /// The water's height map over the leaf's N x N grid (row `j` across,
    /// column `i` along the vein), m, and its normal map (unit normals in
    /// the leaf plane's axes, from central differences): every drop and
    /// tail sub-drop as a spherical cap of the contact angle, its height
    /// scaled by omega (the constant `height_scale`, or `height_base^kappa`
    /// with kappa the cosine between the leaf's normal and the cap's own
    /// normal at that point). Built on demand, for rendering.
    #[must_use]
    pub fn height_map(
        &self,
        template: &LeafTemplate,
        params: &WaterParams,
    ) -> (Vec<f32>, Vec<[f32; 3]>) {
        let p = &template.params;
        let n = p.resolution;
        let (cx, cy) = (p.length / n as f64, p.width / n as f64);
        let mut h = vec![0.0f32; n * n];
        self.for_each_cap_cell(template, params, |i, j, v| {
            let k = j * n + i;
            h[k] = h[k].max(v);
        });
        let at = |i: isize, j: isize| -> f64 {
            let i = i.clamp(0, n as isize - 1) as usize;
            let j = j.clamp(0, n as isize - 1) as usize;
            f64::from(h[j * n + i])
        };
        let mut normals = Vec::with_capacity(n * n);
        for j in 0..n as isize {
            for i in 0..n as isize {
                let dx = (at(i + 1, j) - at(i - 1, j)) / (2.0 * cx);
                let dy = (at(i, j + 1) - at(i, j - 1)) / (2.0 * cy);
                let v = DVec3::new(-dx, -dy, 1.0).normalize();
                normals.push([v.x as f32, v.y as f32, v.z as f32]);
            }
        }
        (h, normals)
    }

    /// Calls `f(i, j, height)` for every grid cell under every drop's and
    /// tail sub-drop's cap (cells may come more than once: the map keeps
    /// the highest), height in m as stored in the maps (omega times the
    /// cap height, as `f32`).
    pub(crate) fn for_each_cap_cell(
        &self,
        template: &LeafTemplate,
        params: &WaterParams,
        mut f: impl FnMut(usize, usize, f32),
    ) {
        for d in &self.drops {
            for (q, volume) in self.with_tail(params, d) {
                let cells = cap_cells(template, params, q, volume);
                stamp_cap(template, params, q, volume, cells, &mut f);
            }
        }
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

    /// A drop and its tail, as (plane position, volume): sub-drops of
    /// radius `r_i = beta r_(i-1)` strung behind a running drop along its
    /// path, at most `N_tail`, as many as its path since it last rested has
    /// room for; drop and tail together hold the drop's volume.
    #[must_use]
    pub fn with_tail(&self, params: &WaterParams, drop: &LeafDrop) -> Vec<(DVec2, f64)> {
        let theta = params.theta();
        let a = footprint_radius(drop.volume, theta);
        let dir = drop.velocity.normalize_or_zero();
        let room = if drop.state == DropState::Moving && dir != DVec2::ZERO {
            (drop.travelled / (2.0 * a)).floor() as usize
        } else {
            0
        };
        let count = room.min(params.tail_count);
        let beta3 = params.tail_ratio.powi(3);
        let shares: Vec<f64> = (0..=count).map(|i| beta3.powi(i as i32)).collect();
        let total: f64 = shares.iter().sum();
        let mut out = Vec::with_capacity(count + 1);
        let mut back = 0.0;
        let mut prev_r = a;
        for (i, s) in shares.iter().enumerate() {
            let r = a * params.tail_ratio.powi(i as i32);
            if i > 0 {
                back += prev_r + r;
            }
            prev_r = r;
            out.push((drop.position - dir * back, drop.volume * s / total));
        }
        out
    }
}
