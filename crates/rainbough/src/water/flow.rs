//! Drops running over a leaf. A drop's weight, with the leaf's own
//! acceleration taken off, splits into `G2` along the local surface normal
//! and `G1` in the tangent plane. A drop at rest starts to run when `|G1|`
//! beats the largest static resistance, `R + mu |G2|` (`R` Furmidge's
//! retention or the paper's constant `H`); a running drop is held back by
//! the same and by a viscous drag `c a v` (`a` its footprint radius), and
//! comes to rest when that stops it. Its motion in the plane follows from
//! `m J^T J q'' = J^T F`, `J` the surface's tangent vectors at the drop.

use glam::{DMat2, DVec2, DVec3};

use super::drop::{footprint_radius, furmidge_retention};
use super::{
    DropState, LeafMotion, LeafWater, Release, Released, RetentionModel, WaterParams, surface,
};
use crate::leaf::{LeafTemplate, blade_point};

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
    /// The resistance R of a drop: Furmidge's retention or the constant H.
    pub(super) fn retention(params: &WaterParams, model: RetentionModel, volume: f64) -> f64 {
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
    pub(super) fn resistance(
        params: &WaterParams,
        model: RetentionModel,
        volume: f64,
        pressing: f64,
    ) -> f64 {
        Self::retention(params, model, volume) + params.friction * pressing
    }

    /// Drop `k` leaves the leaf at `local` (leaf frame): into `released`,
    /// and out of the drops and their pulls.
    fn let_go(
        &mut self,
        k: usize,
        pull: &mut Vec<DVec2>,
        released: &mut Vec<Released>,
        local: DVec3,
        why: Release,
    ) {
        released.push(Released {
            local,
            volume: self.drops[k].volume,
            why,
        });
        self.drops.remove(k);
        pull.remove(k);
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
        // Neighbours' attraction, taken at the start of the step; it stays
        // aligned with the drops as they leave.
        let mut pull = self.attraction(params);
        let mut k = 0;
        while k < self.drops.len() {
            let mut d = self.drops[k];
            let m = d.mass();
            let (point, px, py, normal) = surface(template, d.position);
            let g_eff = gravity - motion.acceleration_at(point);
            let weight = m * g_eff;
            if d.state == DropState::Hanging {
                if weight.length() > Self::edge_adhesion(params, d.volume) {
                    self.let_go(k, &mut pull, released, point, Release::Drip);
                    counts.drips += 1;
                    continue;
                }
                k += 1;
                continue;
            }
            let gn = weight.dot(normal);
            if gn > Self::surface_adhesion(params, d.volume) {
                self.let_go(k, &mut pull, released, point, Release::Shed);
                counts.shed += 1;
                continue;
            }
            // The in-plane driving force: the weight's tangent part and the
            // neighbours' pull, carried onto the surface.
            let attract = px * pull[k].x + py * pull[k].y;
            let attract = attract.normalize_or_zero() * pull[k].length();
            let g1 = weight - normal * gn + attract;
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
}
