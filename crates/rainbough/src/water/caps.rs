//! The water's shape on the leaf's grid: every drop and the sub-drops of
//! its tail as spherical caps, for the maps and the renderers.

use glam::{DVec2, DVec3};

use super::drop::{cap_height, footprint_radius, sphere_radius};
use super::{DropState, LeafDrop, LeafWater, WaterParams};
use crate::leaf::LeafTemplate;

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

impl LeafWater {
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
