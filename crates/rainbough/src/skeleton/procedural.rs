//! Procedural branches (seeded): a main axis with taper and curvature,
//! child branches, and petioles placed by phyllotaxis; and the bark mesh of
//! any set of rods, as tubes skinned ring by ring.

use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::skin::Skin;
use super::{Skeleton, SkeletonError, SkeletonRod};
use crate::mesh::TriMesh;
use crate::rod::{RingId, RodError, RodId, RodSystem};

/// Shape of a procedural branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProceduralBranch {
    /// Length of the main axis, m (default: 0.45).
    pub length: f64,
    /// Radius at the base, m (default: 5e-3).
    pub base_radius: f64,
    /// Radius at the tip, m (default: 1.5e-3).
    pub tip_radius: f64,
    /// Skeleton points along the main axis (default: 16).
    pub points: usize,
    /// Angle of the main axis above the horizontal at its base, degrees
    /// (default: 25).
    pub inclination_deg: f64,
    /// Downward bend of the main axis, total over its length, degrees
    /// (default: 30).
    pub droop_deg: f64,
    /// Child branches off the main axis (default: 2).
    pub children: usize,
    /// Length of a child as a share of the main axis (default: 0.45).
    pub child_length_ratio: f64,
    /// Angle between a child and the main axis, degrees (default: 40).
    pub child_angle_deg: f64,
    /// Number of petioles, each carrying a leaf (default: 6).
    pub leaves: usize,
    /// Divergence angle between successive petioles around the axis,
    /// degrees (default: 137.5, the golden angle).
    pub phyllotaxis_deg: f64,
    /// Angle between a petiole and its branch, degrees (default: 55).
    pub petiole_angle_deg: f64,
    /// Petiole length, m (default: 0.035).
    pub petiole_length: f64,
    /// Petiole radius at its base, m (default: 0.9e-3).
    pub petiole_radius: f64,
    /// Skeleton points along a petiole (default: 6).
    pub petiole_points: usize,
    /// Random jitter of directions, radians (default: 0.08).
    pub jitter: f64,
}

impl Default for ProceduralBranch {
    fn default() -> Self {
        Self {
            length: 0.45,
            base_radius: 5e-3,
            tip_radius: 1.5e-3,
            points: 16,
            inclination_deg: 25.0,
            droop_deg: 30.0,
            children: 2,
            child_length_ratio: 0.45,
            child_angle_deg: 40.0,
            leaves: 6,
            phyllotaxis_deg: 137.5,
            petiole_angle_deg: 55.0,
            petiole_length: 0.035,
            petiole_radius: 0.9e-3,
            petiole_points: 6,
            jitter: 0.08,
        }
    }
}

/// A grown branch: the skeleton (branch rods first, then petioles) and
/// which rods are petioles.
#[derive(Clone, Debug, PartialEq)]
pub struct Grown {
    /// All rods.
    pub skeleton: Skeleton,
    /// Indices of the petiole rods, in leaf order.
    pub petioles: Vec<usize>,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), SkeletonError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SkeletonError::InvalidParameter {
            field,
            value,
            expected,
        })
    }
}

impl ProceduralBranch {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        check("length", self.length, self.length > 0.0, "a length > 0 m")?;
        check(
            "base_radius",
            self.base_radius,
            self.base_radius > 0.0,
            "a radius > 0 m",
        )?;
        check(
            "tip_radius",
            self.tip_radius,
            self.tip_radius > 0.0,
            "a radius > 0 m",
        )?;
        check("points", self.points as f64, self.points >= 3, "at least 3")?;
        check(
            "petiole_points",
            self.petiole_points as f64,
            self.petiole_points >= 2,
            "at least 2",
        )?;
        check(
            "petiole_length",
            self.petiole_length,
            self.petiole_length > 0.0,
            "a length > 0 m",
        )?;
        check(
            "petiole_radius",
            self.petiole_radius,
            self.petiole_radius > 0.0,
            "a radius > 0 m",
        )?;
        check(
            "child_length_ratio",
            self.child_length_ratio,
            self.child_length_ratio > 0.0 && self.child_length_ratio <= 1.0,
            "a share in (0, 1]",
        )?;
        for (field, v) in [
            ("inclination_deg", self.inclination_deg),
            ("droop_deg", self.droop_deg),
            ("child_angle_deg", self.child_angle_deg),
            ("phyllotaxis_deg", self.phyllotaxis_deg),
            ("petiole_angle_deg", self.petiole_angle_deg),
            ("jitter", self.jitter),
        ] {
            check(field, v, v.abs() <= 360.0, "an angle within +-360")?;
        }
        Ok(())
    }

    /// Grows the branch from `base` (pointing along +x in plan view).
    pub fn grow(&self, base: DVec3, seed: u64) -> Result<Grown, SkeletonError> {
        self.validate()?;
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut jitter = |amount: f64| -> f64 { (rng.random::<f64>() * 2.0 - 1.0) * amount };
        let mut rods = Vec::new();
        let incl = self.inclination_deg.to_radians();
        let dir0 = DVec3::new(incl.cos(), 0.0, incl.sin());
        let main = axis(
            base,
            dir0,
            self.length,
            self.droop_deg.to_radians(),
            self.points,
            &mut jitter,
        );
        let radii = taper(&main, self.base_radius, self.tip_radius);
        rods.push(SkeletonRod {
            points: main.clone(),
            radii: radii.clone(),
            parent: None,
        });
        // Children along the middle of the main axis, alternating sides.
        for c in 0..self.children {
            let at = ((c + 1) * (self.points - 1)) / (self.children + 1);
            let at = at.clamp(1, self.points - 2);
            let t = (main[at + 1] - main[at - 1]).normalize();
            let side = if c % 2 == 0 { 1.0 } else { -1.0 };
            let spin = DQuat::from_axis_angle(t, side * std::f64::consts::FRAC_PI_2 + jitter(0.3));
            let normal = spin * any_perp(t);
            let angle = self.child_angle_deg.to_radians() + jitter(self.jitter);
            let d = (t * angle.cos() + normal * angle.sin()).normalize();
            let len = self.length * self.child_length_ratio;
            let n = (self.points / 2).max(3);
            let pts = axis(
                main[at],
                d,
                len,
                self.droop_deg.to_radians() * 0.7,
                n,
                &mut jitter,
            );
            let r0 = radii[at] * 0.7;
            rods.push(SkeletonRod {
                radii: taper(&pts, r0, self.tip_radius.min(r0)),
                points: pts,
                parent: Some((0, at)),
            });
        }
        // Petioles on the outer part of every branch rod, by phyllotaxis.
        let branch_rods = rods.len();
        let mut sites: Vec<(usize, usize)> = Vec::new();
        for r in 0..branch_rods {
            let n = rods[r].points.len();
            let first = if r == 0 { n / 3 } else { 1 };
            for k in first.max(1)..n {
                sites.push((r, k));
            }
        }
        let mut petioles = Vec::new();
        if self.leaves > 0 && !sites.is_empty() {
            for leaf in 0..self.leaves {
                // Spread evenly over the sites, main axis and children alike.
                let (r, k) =
                    sites[(leaf * sites.len()) / self.leaves + (sites.len() / self.leaves) / 2];
                let k = k.min(rods[r].points.len() - 1);
                let pts = &rods[r].points;
                let t = (pts[(k + 1).min(pts.len() - 1)] - pts[k - 1]).normalize();
                let around =
                    DQuat::from_axis_angle(t, (leaf as f64) * self.phyllotaxis_deg.to_radians());
                let out = around * any_perp(t);
                let angle = self.petiole_angle_deg.to_radians() + jitter(self.jitter);
                let d = (t * angle.cos() + out * angle.sin()).normalize();
                let petiole = axis(
                    pts[k],
                    d,
                    self.petiole_length,
                    0.5,
                    self.petiole_points,
                    &mut jitter,
                );
                petioles.push(rods.len());
                rods.push(SkeletonRod {
                    radii: taper(&petiole, self.petiole_radius, self.petiole_radius * 0.7),
                    points: petiole,
                    parent: Some((r, k)),
                });
            }
        }
        Ok(Grown {
            skeleton: Skeleton { rods },
            petioles,
        })
    }
}

/// A unit vector perpendicular to `t`, upward where possible.
fn any_perp(t: DVec3) -> DVec3 {
    let up = DVec3::Z - t * t.z;
    if up.length() > 1e-6 {
        up.normalize()
    } else {
        t.any_orthonormal_vector()
    }
}

/// Points of a gently bending axis: starts at `start` along `dir`, its
/// direction rotating downward by `droop` in total, with jitter.
fn axis(
    start: DVec3,
    dir: DVec3,
    length: f64,
    droop: f64,
    n: usize,
    jitter: &mut impl FnMut(f64) -> f64,
) -> Vec<DVec3> {
    let mut pts = vec![start];
    let step = length / (n - 1) as f64;
    let mut d = dir.normalize();
    for _ in 1..n {
        let side = d.cross(DVec3::Z);
        let bend_axis = if side.length() > 1e-9 {
            side.normalize()
        } else {
            DVec3::X
        };
        d = (DQuat::from_axis_angle(bend_axis, -droop / (n - 1) as f64 + jitter(0.02)) * d)
            .normalize();
        let p = *pts.last().expect("non-empty") + d * step;
        pts.push(p);
    }
    pts
}

fn taper(points: &[DVec3], r0: f64, r1: f64) -> Vec<f64> {
    let n = points.len();
    (0..n)
        .map(|i| r0 + (r1 - r0) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Tube meshes around rods, one loop of `sides` vertices (plus a seam
/// copy) per ring, oriented by the ring's rest frame, with a fan closing
/// each tip; skinned loop by loop to the rings. UVs: u around, v along
/// (in units of the circumference, so the bark texture is not stretched).
pub fn tube_mesh(
    system: &RodSystem,
    rods: &[(RodId, Vec<f64>)],
    sides: usize,
) -> Result<(TriMesh, Skin), RodError> {
    let sides = sides.max(3);
    let mut mesh = TriMesh::default();
    let mut influence: Vec<[(RingId, f64); 2]> = Vec::new();
    for (rod, radii) in rods {
        let rings = system.rod(*rod)?.rings.clone();
        let base = mesh.positions.len() as u32;
        let mean_r = radii.iter().sum::<f64>() / radii.len() as f64;
        let mut along = 0.0;
        let mut prev: Option<DVec3> = None;
        for (i, ring) in rings.iter().enumerate() {
            let f = system.ring_rest_frame(*ring)?;
            if let Some(p) = prev {
                along += (f.origin - p).length();
            }
            prev = Some(f.origin);
            for s in 0..=sides {
                let a = std::f64::consts::TAU * s as f64 / sides as f64;
                let local = DVec3::new(a.cos(), a.sin(), 0.0) * radii[i];
                mesh.positions.push(f.transform_point(local));
                mesh.uvs.push([
                    s as f64 / sides as f64,
                    along / (std::f64::consts::TAU * mean_r),
                ]);
                influence.push([(*ring, 1.0), (*ring, 0.0)]);
            }
        }
        let loop_len = (sides + 1) as u32;
        for i in 0..rings.len() as u32 - 1 {
            for s in 0..sides as u32 {
                let a = base + i * loop_len + s;
                let b = a + 1;
                let c = a + loop_len;
                let d = c + 1;
                mesh.triangles.push([a, b, d]);
                mesh.triangles.push([a, d, c]);
            }
        }
        // Tip cap.
        let last = *rings.last().expect("rings");
        let f = system.ring_rest_frame(last)?;
        let tip = mesh.positions.len() as u32;
        mesh.positions.push(f.origin);
        mesh.uvs
            .push([0.5, along / (std::f64::consts::TAU * mean_r)]);
        influence.push([(last, 1.0), (last, 0.0)]);
        let start = base + (rings.len() as u32 - 1) * loop_len;
        for s in 0..sides as u32 {
            mesh.triangles.push([start + s, start + s + 1, tip]);
        }
    }
    let skin = Skin::from_influences(mesh.positions.clone(), influence);
    Ok((mesh, skin))
}
