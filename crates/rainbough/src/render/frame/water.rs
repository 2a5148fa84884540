//! The water on a leaf as triangles: a spherical cap of each drop and tail
//! sub-drop (sunk a hair into the blade, so light refracted through it
//! meets the leaf), or the water body the leaf's maps describe; and a
//! sphere of each hanging drop.

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use crate::water::drop::sphere_radius;
use crate::water::{DropState, surface};
use crate::world::{LeafId, World};

/// The water on leaf `k` as triangles in world coordinates: a cap of each
/// drop and tail sub-drop, a sphere of each hanging drop.
#[must_use]
pub fn leaf_water_mesh(world: &World, k: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let id = LeafId::new(k);
    let leaf = &world.leaves[id];
    let template = &world.templates[leaf.template];
    let lw = world.leaves.water(id);
    let water = &world.scene.water;
    let theta = water.theta();
    let f = leaf.frame(&world.rods);
    let mut tris = (Vec::new(), Vec::new());
    for d in &lw.drops {
        let (point, px, _, normal) = surface(template, d.position);
        if d.state == DropState::Hanging {
            hanging(world, point, d.volume, &f, &mut tris);
            continue;
        }
        for (q, v) in lw.with_tail(water, d) {
            let (p, tx, _, n) = if q == d.position {
                (point, px, DVec3::ZERO, normal)
            } else {
                surface(template, DVec2::new(q.x, q.y))
            };
            cap(p, tx, n, v, theta, water.height_scale, &mut tris);
        }
    }
    let world_pts: Vec<DVec3> = tris.0.iter().map(|p| f.transform_point(*p)).collect();
    (world_pts, tris.1)
}

/// A hanging drop of `volume` from `point` (leaf frame) as a sphere below
/// it, along gravity.
fn hanging(
    world: &World,
    point: DVec3,
    volume: f64,
    f: &crate::rod::Frame,
    out: &mut (Vec<DVec3>, Vec<[u32; 3]>),
) {
    let r = (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt();
    let down = f.rotation.inverse() * world.scene_gravity().normalize_or(-DVec3::Z);
    sphere(point + down * r * 0.8, r, out);
}

/// The water on leaf `k` as its maps describe it (the paper's route,
/// SPEC.md section 6), as triangles in world coordinates, and a sphere of
/// each hanging drop.
///
/// The surface covers the grid cells whose water height is above zero: it
/// is the blade at each cell centre lifted by the height map (caps and
/// tails, scaled by omega or lambda^kappa) along the blade's normal, down
/// to a hair below the blade at the ring of dry cells around the water.
/// With `closed`, a bottom (the blade sunk a hair below itself, as under a
/// cap) meets it at that ring, so that the body is closed and POV-Ray can
/// refract through it.
#[must_use]
pub fn leaf_water_from_maps(world: &World, k: usize, closed: bool) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let id = LeafId::new(k);
    let leaf = &world.leaves[id];
    let template = &world.templates[leaf.template];
    let maps = world.leaves.maps(id);
    let n = maps.resolution();
    let p = &template.params;
    let f = leaf.frame(&world.rods);
    // Cells on the grid's border count as dry, so that the body closes
    // inside the grid.
    let inner = |i: usize, j: usize| i > 0 && j > 0 && i + 1 < n && j + 1 < n;
    let mut wet_cells = Vec::new();
    maps.for_each_cell(|i, j, h, _| {
        if h > 0.0 && inner(i, j) {
            wet_cells.push((j, i));
        }
    });
    // Every wet cell and its eight neighbours, numbered row by row.
    let mut index: BTreeMap<(usize, usize), [u32; 2]> = BTreeMap::new();
    for &(j, i) in &wet_cells {
        for dj in 0..3 {
            for di in 0..3 {
                let (jj, ii) = ((j + dj).wrapping_sub(1), (i + di).wrapping_sub(1));
                if jj < n && ii < n {
                    index.insert((jj, ii), [0, 0]);
                }
            }
        }
    }
    let mut out = (Vec::new(), Vec::new());
    for (&(j, i), slot) in &mut index {
        let q = DVec2::new(
            (i as f64 + 0.5) / n as f64 * p.length,
            ((j as f64 + 0.5) / n as f64 - 0.5) * p.width,
        );
        let (point, _, _, normal) = surface(template, q);
        let bottom = out.0.len() as u32;
        out.0.push(point - normal * CAP_SINK);
        let h = f64::from(maps.height(i, j));
        *slot = if h > 0.0 && inner(i, j) {
            out.0.push(point + normal * h);
            [bottom + 1, bottom]
        } else {
            [bottom, bottom]
        };
    }
    for &(j, i) in &wet_cells {
        // The four quads that have the wet cell's centre as a corner; a
        // quad is made once, by its first wet corner in row order.
        for (dj, di) in [(1, 1), (1, 0), (0, 1), (0, 0)] {
            // Wet cells are inside the grid's border: no wrap-around.
            let (qj, qi) = (j - dj, i - di);
            let corners = [(qj, qi), (qj, qi + 1), (qj + 1, qi + 1), (qj + 1, qi)];
            let [Some(a), Some(b), Some(c), Some(d)] = corners.map(|c| index.get(&c).copied())
            else {
                continue;
            };
            let c = [a, b, c, d];
            let first_wet = corners
                .iter()
                .zip(&c)
                .filter(|(_, v)| v[0] != v[1])
                .map(|(corner, _)| *corner)
                .min();
            if first_wet != Some((j, i)) {
                continue;
            }
            let (top, bot) = (c.map(|v| v[0]), c.map(|v| v[1]));
            let dry = c.map(|v| v[0] == v[1]);
            // A triangle of three dry corners is its own bottom: top and
            // bottom would coincide, a sheet of no thickness, so neither
            // is made (each edge loses two uses, and the body stays closed).
            for [a, b, d] in [[0, 1, 2], [0, 2, 3]] {
                if dry[a] && dry[b] && dry[d] {
                    continue;
                }
                out.1.push([top[a], top[b], top[d]]);
                if closed {
                    out.1.push([bot[a], bot[d], bot[b]]);
                }
            }
        }
    }
    for d in world.leaves.water(id).drops.iter() {
        if d.state == DropState::Hanging {
            let (point, _, _, _) = surface(template, d.position);
            hanging(world, point, d.volume, &f, &mut out);
        }
    }
    let world_pts: Vec<DVec3> = out.0.iter().map(|p| f.transform_point(*p)).collect();
    (world_pts, out.1)
}

/// A spherical cap of a drop on a leaf as triangles in the leaf frame:
/// base at `point`, axis `normal`, tangent `t1`, contact angle `theta`,
/// height scaled by `omega`.
fn cap(
    point: DVec3,
    t1: DVec3,
    normal: DVec3,
    volume: f64,
    theta: f64,
    omega: f64,
    out: &mut (Vec<DVec3>, Vec<[u32; 3]>),
) {
    let r = sphere_radius(volume, theta);
    let t1 = (t1 - normal * t1.dot(normal)).normalize_or(DVec3::X);
    let t2 = normal.cross(t1);
    let (rings, segments) = (6, 16);
    let base = out.0.len() as u32;
    out.0.push(point + normal * omega * r * (1.0 - theta.cos()));
    for k in 1..=rings {
        let phi = theta * k as f64 / rings as f64;
        for s in 0..segments {
            let psi = std::f64::consts::TAU * s as f64 / segments as f64;
            let radial = r * phi.sin();
            let h = r * (phi.cos() - theta.cos());
            out.0
                .push(point + (t1 * psi.cos() + t2 * psi.sin()) * radial + normal * omega * h);
        }
    }
    let at = |k: u32, s: u32| base + 1 + (k - 1) * segments + s % segments;
    for s in 0..segments {
        out.1.push([base, at(1, s), at(1, s + 1)]);
    }
    for k in 1..rings {
        for s in 0..segments {
            let (a, b, c, d) = (at(k, s), at(k, s + 1), at(k + 1, s), at(k + 1, s + 1));
            out.1.push([a, c, d]);
            out.1.push([a, d, b]);
        }
    }
    // A closed drop whose base sits a hair below the blade: light
    // refracted through the cap meets the leaf inside the water, as on a
    // real leaf (a base of water over air would reflect it back up,
    // totally, past 49 degrees, and the drop would look silver).
    let sunk = point - normal * CAP_SINK;
    let first_rim = out.0.len() as u32;
    for s in 0..segments {
        let p = out.0[at(rings, s) as usize];
        out.0.push(p - normal * CAP_SINK);
    }
    let rim = |s: u32| first_rim + s % segments;
    for s in 0..segments {
        let (a, b) = (at(rings, s), at(rings, s + 1));
        out.1.push([a, rim(s), rim(s + 1)]);
        out.1.push([a, rim(s + 1), b]);
    }
    let centre = out.0.len() as u32;
    out.0.push(sunk);
    for s in 0..segments {
        out.1.push([centre, rim(s + 1), rim(s)]);
    }
}

/// How far below the blade a drop's base sits, m.
const CAP_SINK: f64 = 3e-5;

/// A sphere of `radius` at `centre` as triangles.
fn sphere(centre: DVec3, radius: f64, out: &mut (Vec<DVec3>, Vec<[u32; 3]>)) {
    let (rings, segments) = (8u32, 16u32);
    let base = out.0.len() as u32;
    for k in 0..=rings {
        let phi = std::f64::consts::PI * f64::from(k) / f64::from(rings);
        for s in 0..segments {
            let psi = std::f64::consts::TAU * f64::from(s) / f64::from(segments);
            out.0.push(
                centre
                    + radius * DVec3::new(phi.sin() * psi.cos(), phi.sin() * psi.sin(), phi.cos()),
            );
        }
    }
    let at = |k: u32, s: u32| base + k * segments + s % segments;
    for k in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (at(k, s), at(k, s + 1), at(k + 1, s), at(k + 1, s + 1));
            out.1.push([a, c, d]);
            out.1.push([a, d, b]);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::scene::builtin::builtin;

    /// The closeup after `frames` frames of rain.
    fn closeup(frames: usize) -> World {
        let scene = builtin("closeup").unwrap();
        let mut world = World::build(&scene, "closeup").unwrap();
        for _ in 0..frames {
            world.step_frame().unwrap();
        }
        world
    }

    #[test]
    fn the_water_body_of_the_maps_is_closed_and_holds_the_water_on_the_leaf() {
        // Closed: every edge of the body is shared by two of its triangles,
        // or by four where two wet patches touch along a line of dry cell
        // centres (the body pinches to nothing there), never by an odd
        // number (hanging drops, spheres with poles, left out). Its
        // volume (divergence theorem) is the height map's plus the hair of
        // water the body sinks below the blade; the height map's is omega
        // (`water.height_scale`) times the water on the leaf (SPEC.md
        // section 6), less where caps overlap (the map keeps the higher).
        let world = closeup(60);
        let k = 0;
        let lw = world.leaves.water(LeafId::new(k));
        let (points, all) = leaf_water_from_maps(&world, k, true);
        // The hanging drops' spheres come last, 9 x 16 vertices each.
        let hanging = lw
            .drops
            .iter()
            .filter(|d| d.state == DropState::Hanging)
            .count();
        let body = (points.len() - 144 * hanging) as u32;
        let triangles: Vec<[u32; 3]> = all
            .into_iter()
            .filter(|t| t.iter().all(|&i| i < body))
            .collect();
        assert!(!triangles.is_empty(), "no water on the leaf");
        let mut edges: BTreeMap<(u32, u32), usize> = BTreeMap::new();
        for t in &triangles {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let open = edges.values().filter(|&&n| n % 2 == 1).count();
        let pinched = edges.values().filter(|&&n| n == 4).count();
        eprintln!(
            "{} edges, {pinched} where two wet patches touch along a dry line",
            edges.len()
        );
        assert_eq!(open, 0, "{open} of {} edges on a boundary", edges.len());
        let volume: f64 = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum::<f64>()
            .abs();
        let template = &world.templates[world.leaves[LeafId::new(k)].template];
        let maps = world.leaves.maps(LeafId::new(k));
        let n = maps.resolution() as f64;
        let cell = template.params.length * template.params.width / (n * n);
        let (mut map_volume, mut wet_area) = (0.0, 0.0);
        maps.for_each_cell(|_, _, h, _| {
            if h > 0.0 {
                map_volume += f64::from(h) * cell;
                wet_area += cell;
            }
        });
        let expected = world.scene.water.height_scale * lw.volume_on_leaf();
        let sink = CAP_SINK * wet_area;
        eprintln!(
            "water body {volume:.3e} m^3; the map's heights {map_volume:.3e} m^3 (x{:.3} omega x the \
             {expected:.3e} m^3 on the leaf); the hair below the blade {sink:.3e} m^3",
            map_volume / expected
        );
        // The map holds the water: caps sampled at cell centres, over by
        // more for smaller drops, less where they overlap. The snapshot's
        // mix of drop sizes decides: measured at frame 60 x1.36, x1.15
        // and x1.04 with ROS34 at 2, 4 and 8 steps a frame, x1.29 with
        // ROS2 at 4 (x1.06 to x1.10 under earlier rod models).
        assert!((0.8..=1.45).contains(&(map_volume / expected)));
        // The mesh holds the map: measured +0.95 % to +1.02 % over 30 to
        // 90 frames (the body's triangles bulge a little between cell
        // centres), stable as the water moves.
        assert!((volume / (map_volume + sink) - 1.0).abs() < 0.02);
    }
}
