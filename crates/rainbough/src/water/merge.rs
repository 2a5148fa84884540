//! Drops arriving on a leaf, attracting and merging: neighbours within the
//! reach of their spheres pull on each other (the paper's `H(d)`), and
//! touching footprints become one drop, with mass and momentum conserved.

use glam::DVec2;

use super::drop::{footprint_radius, sphere_radius};
use super::{DropState, LeafDrop, LeafWater, WaterParams};
use crate::leaf::LeafTemplate;

impl LeafWater {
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

    /// The paper's attraction on each drop from its neighbours (SPEC.md,
    /// "Merging"), N, as a vector in the plane coordinates: for a pair at
    /// centre distance `d <= R1 + R2`, `R` the radii of the drops' spheres,
    /// `H(d) = -ln(d / (R1 + R2))` times `attraction * 2 pi a gamma`, `a`
    /// the smaller footprint radius (the contact-line force of Tate's law),
    /// along the line between the centres. Equal and opposite on the two,
    /// so it moves their centre of mass only through the resistances.
    ///
    /// The reach is the spheres', not the footprints': footprints that
    /// meet merge at once, so a reach of `a1 + a2` would leave the
    /// attraction nothing to do. With the default scale it beats the
    /// resistance of a 70/50 degree leaf only at contact (a drop's
    /// Furmidge force is `0.94 gamma a` there against `6.3 gamma a H`); on
    /// a leaf of small hysteresis, neighbours run together from afar.
    #[must_use]
    pub fn attraction(&self, params: &WaterParams) -> Vec<DVec2> {
        let n = self.drops.len();
        let mut pull = vec![DVec2::ZERO; n];
        if params.attraction == 0.0 || n < 2 {
            return pull;
        }
        let theta = params.theta();
        let sphere: Vec<f64> = self
            .drops
            .iter()
            .map(|d| sphere_radius(d.volume, theta))
            .collect();
        let reach = sphere.iter().copied().fold(0.0, f64::max) * 2.0;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| {
            self.drops[i]
                .position
                .x
                .total_cmp(&self.drops[j].position.x)
        });
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                let (pi, pj) = (self.drops[i].position, self.drops[j].position);
                if pj.x - pi.x > reach {
                    break;
                }
                let range = sphere[i] + sphere[j];
                let d = pi.distance(pj);
                if d >= range || d == 0.0 {
                    continue;
                }
                let a = sphere[i].min(sphere[j]) * theta.sin();
                let force = params.attraction
                    * 2.0
                    * std::f64::consts::PI
                    * a
                    * params.surface_tension
                    * -(d / range).ln();
                let u = (pj - pi) / d;
                pull[i] += u * force;
                pull[j] -= u * force;
            }
        }
        pull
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
}

#[cfg(test)]
mod tests {
    //! Merging on its own: what is conserved, where the drop goes, and
    //! which drops touch.

    use glam::DVec2;

    use super::super::drop::footprint_radius;
    use super::super::{DropState, LeafDrop, LeafWater, WaterParams};

    fn drop(x: f64, y: f64, volume: f64, vx: f64) -> LeafDrop {
        LeafDrop {
            position: DVec2::new(x, y),
            velocity: DVec2::new(vx, 0.0),
            volume,
            state: DropState::Moving,
            travelled: 0.0,
        }
    }

    #[test]
    fn touching_drops_merge_keeping_volume_momentum_and_centre_of_mass() {
        let params = WaterParams::default();
        let (v1, v2) = (10e-9, 4e-9);
        let a = footprint_radius(v1, params.theta()) + footprint_radius(v2, params.theta());
        let mut w = LeafWater {
            drops: vec![
                drop(0.02, 0.0, v1, 0.01),
                drop(0.02 + 0.9 * a, 0.0, v2, -0.02),
                // Far from both: stays.
                drop(0.05, 0.01, 3e-9, 0.0),
            ],
            ..LeafWater::default()
        };
        let momentum =
            |w: &LeafWater| -> DVec2 { w.drops.iter().map(|d| d.volume * d.velocity).sum() };
        let volume = |w: &LeafWater| -> f64 { w.drops.iter().map(|d| d.volume).sum() };
        let centre = |w: &LeafWater| -> DVec2 {
            w.drops.iter().map(|d| d.volume * d.position).sum::<DVec2>() / volume(w)
        };
        let (p0, vol0, c0) = (momentum(&w), volume(&w), centre(&w));
        assert_eq!(w.merge_all(&params), 1);
        assert_eq!(w.drops.len(), 2);
        assert!((volume(&w) - vol0).abs() < 1e-24, "volume kept");
        assert!((momentum(&w) - p0).length() < 1e-24, "momentum kept");
        assert!((centre(&w) - c0).length() < 1e-15, "centre of mass kept");
        let merged = w.drops.iter().find(|d| d.volume > 5e-9).unwrap();
        let expect = (v1 * 0.02 + v2 * (0.02 + 0.9 * a)) / (v1 + v2);
        assert!((merged.position.x - expect).abs() < 1e-15);
    }

    #[test]
    fn drops_just_apart_do_not_merge() {
        let params = WaterParams::default();
        let (v1, v2) = (10e-9, 4e-9);
        let a = footprint_radius(v1, params.theta()) + footprint_radius(v2, params.theta());
        let mut w = LeafWater {
            drops: vec![
                drop(0.02, 0.0, v1, 0.0),
                drop(0.02 + 1.01 * a, 0.0, v2, 0.0),
            ],
            ..LeafWater::default()
        };
        assert_eq!(w.merge_all(&params), 0);
        assert_eq!(w.drops.len(), 2);
    }

    #[test]
    fn a_hanging_drop_stays_where_it_hangs_when_another_joins_it() {
        let params = WaterParams::default();
        let (v1, v2) = (20e-9, 5e-9);
        let a = footprint_radius(v1, params.theta()) + footprint_radius(v2, params.theta());
        let mut w = LeafWater::default();
        let mut hanging = drop(0.07, 0.0, v1, 0.0);
        hanging.state = DropState::Hanging;
        w.drops = vec![drop(0.07 - 0.5 * a, 0.0, v2, 0.03), hanging];
        assert_eq!(w.merge_all(&params), 1);
        let d = w.drops[0];
        assert_eq!(d.state, DropState::Hanging);
        assert_eq!(d.position, DVec2::new(0.07, 0.0));
        assert!((d.volume - (v1 + v2)).abs() < 1e-24);
    }
}
