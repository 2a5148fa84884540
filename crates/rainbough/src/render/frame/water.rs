//! The water on a leaf as triangles: a spherical cap of each drop and tail
//! sub-drop (sunk a hair into the blade, so light refracted through it
//! meets the leaf), a sphere of each hanging drop.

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
            let r = (3.0 * d.volume / (4.0 * std::f64::consts::PI)).cbrt();
            let down = f.rotation.inverse() * world.scene_gravity().normalize_or(-DVec3::Z);
            sphere(point + down * r * 0.8, r, &mut tris);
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
