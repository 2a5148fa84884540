//! Procedural branches (seeded): a main axis with taper and curvature,
//! child branches, and petioles placed by phyllotaxis; and the bark mesh of
//! any set of rods, as tubes skinned ring by ring.

use crate::param::ParamError;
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
    /// Skeleton points along each child (default: 8).
    pub child_points: usize,
    /// Grandchildren: branches off each child (default: 0).
    pub grandchildren: usize,
    /// Length of a child as a share of the main axis (default: 0.45).
    pub child_length_ratio: f64,
    /// Angle between a child and the main axis, degrees (default: 40).
    pub child_angle_deg: f64,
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
            child_points: 8,
            grandchildren: 0,
            child_length_ratio: 0.45,
            child_angle_deg: 40.0,
            jitter: 0.08,
        }
    }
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
        Err(SkeletonError::InvalidParameter(ParamError::new(
            field, value, expected,
        )))
    }
}

impl ProceduralBranch {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        check("length", self.length, self.length > 0.0, "a length > 0 m")?;
        // A branch is a rod: thinner than it is long.
        check(
            "base_radius",
            self.base_radius,
            self.base_radius > 0.0 && self.base_radius < self.length,
            "a radius > 0 m and below the branch's length",
        )?;
        check(
            "tip_radius",
            self.tip_radius,
            self.tip_radius > 0.0 && self.tip_radius < self.length,
            "a radius > 0 m and below the branch's length",
        )?;
        check("points", self.points as f64, self.points >= 3, "at least 3")?;
        check(
            "child_points",
            self.child_points as f64,
            self.child_points >= 3,
            "at least 3",
        )?;
        check(
            "children",
            self.children as f64,
            self.children <= 64,
            "at most 64",
        )?;
        check(
            "grandchildren",
            self.grandchildren as f64,
            self.grandchildren <= 64,
            "at most 64",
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
            ("jitter", self.jitter),
        ] {
            check(field, v, v.abs() <= 360.0, "an angle within +-360")?;
        }
        Ok(())
    }

    /// Grows the branch from `base` (pointing along +x in plan view).
    pub fn grow(&self, base: DVec3, seed: u64) -> Result<Skeleton, SkeletonError> {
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
            points: main,
            radii,
            parent: None,
        });
        // Children along the middle of the main axis, alternating sides, and
        // their own children.
        let mut stack: Vec<(usize, usize, f64)> = (0..self.children).map(|c| (0, c, 1.0)).collect();
        let mut grand: Vec<usize> = Vec::new();
        while let Some((parent, c, scale)) = stack.pop() {
            let count = if parent == 0 {
                self.children
            } else {
                self.grandchildren
            };
            let ppts = rods[parent].points.clone();
            let pradii = rods[parent].radii.clone();
            let n = ppts.len();
            let at = (((c + 1) * (n - 1)) / (count + 1)).clamp(1, n - 2);
            let t = (ppts[at + 1] - ppts[at - 1]).normalize();
            let side = if c % 2 == 0 { 1.0 } else { -1.0 };
            let spin = DQuat::from_axis_angle(t, side * std::f64::consts::FRAC_PI_2 + jitter(0.3));
            let normal = spin * any_perp(t);
            let angle = self.child_angle_deg.to_radians() + jitter(self.jitter);
            let d = (t * angle.cos() + normal * angle.sin()).normalize();
            let len = self.length * self.child_length_ratio * scale;
            let pts = axis(
                ppts[at],
                d,
                len,
                self.droop_deg.to_radians() * 0.7,
                self.child_points,
                &mut jitter,
            );
            let r0 = pradii[at] * 0.7;
            let index = rods.len();
            rods.push(SkeletonRod {
                radii: taper(&pts, r0, self.tip_radius.min(r0)),
                points: pts,
                parent: Some((parent, at)),
            });
            if parent == 0 {
                grand.push(index);
            }
        }
        for child in grand {
            for g in 0..self.grandchildren {
                let _ = g;
                let ppts = rods[child].points.clone();
                let pradii = rods[child].radii.clone();
                let n = ppts.len();
                let at = (((g + 1) * (n - 1)) / (self.grandchildren + 1)).clamp(1, n - 2);
                let t = (ppts[at + 1] - ppts[at - 1]).normalize();
                let spin = DQuat::from_axis_angle(t, g as f64 * 2.4 + jitter(0.3));
                let normal = spin * any_perp(t);
                let angle = self.child_angle_deg.to_radians() + jitter(self.jitter);
                let d = (t * angle.cos() + normal * angle.sin()).normalize();
                let len = self.length * self.child_length_ratio * self.child_length_ratio;
                let pts = axis(
                    ppts[at],
                    d,
                    len,
                    self.droop_deg.to_radians() * 0.5,
                    self.child_points.div_ceil(2).max(3),
                    &mut jitter,
                );
                let r0 = pradii[at] * 0.7;
                rods.push(SkeletonRod {
                    radii: taper(&pts, r0, self.tip_radius.min(r0) * 0.8),
                    points: pts,
                    parent: Some((child, at)),
                });
            }
        }
        Ok(Skeleton { rods })
    }
}

/// How petioles are placed on a skeleton, procedural or extracted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PetiolePlacement {
    /// Petiole length from the bark surface, m (default: 0.035).
    pub length: f64,
    /// Petiole radius at its base, m (default: 0.9e-3); it tapers to 70 %.
    pub radius: f64,
    /// Angle between a petiole and its branch, degrees (default: 55).
    pub angle_deg: f64,
    /// Divergence angle between successive petioles around the branch,
    /// degrees (default: 137.5, the golden angle).
    pub phyllotaxis_deg: f64,
    /// Skeleton points along a petiole, the one on the branch axis
    /// included (default: 6). They sample the same curve at any count, so
    /// the count sets only the resolution.
    pub points: usize,
    /// How far a petiole's direction turns downward from its base to its
    /// tip, degrees (default: 18): it bends at a constant rate along its
    /// length.
    pub droop_deg: f64,
    /// Share of the root rod, from its base, that carries no petioles
    /// (default: 0.33).
    pub bare_base: f64,
}

impl Default for PetiolePlacement {
    fn default() -> Self {
        Self {
            length: 0.035,
            radius: 0.9e-3,
            angle_deg: 55.0,
            phyllotaxis_deg: 137.5,
            points: 6,
            droop_deg: 18.0,
            bare_base: 0.33,
        }
    }
}

impl PetiolePlacement {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        check("length", self.length, self.length > 0.0, "a length > 0 m")?;
        check("radius", self.radius, self.radius > 0.0, "a radius > 0 m")?;
        check("points", self.points as f64, self.points >= 3, "at least 3")?;
        check(
            "bare_base",
            self.bare_base,
            (0.0..1.0).contains(&self.bare_base),
            "a share in [0, 1)",
        )?;
        for (field, v) in [
            ("angle_deg", self.angle_deg),
            ("phyllotaxis_deg", self.phyllotaxis_deg),
            ("droop_deg", self.droop_deg),
        ] {
            check(field, v, v.abs() <= 360.0, "an angle within +-360")?;
        }
        Ok(())
    }

    /// Adds `count` petiole rods to `skeleton`, spread evenly over its
    /// points (all rods but the bare base of the root), turning by the
    /// phyllotaxis angle. Each starts on the branch axis; its first segment
    /// reaches the bark surface, and the rest are `points - 2` equal chords
    /// of an arc of [`Self::length`] that turns down by
    /// [`Self::droop_deg`], so the shape is the same at any `points`.
    /// Returns their rod indices.
    pub fn place(
        &self,
        skeleton: &mut Skeleton,
        count: usize,
        seed: u64,
    ) -> Result<Vec<usize>, SkeletonError> {
        self.validate()?;
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
        let mut sites: Vec<(usize, usize)> = Vec::new();
        for (r, rod) in skeleton.rods.iter().enumerate() {
            let n = rod.points.len();
            let first = if r == 0 {
                ((n as f64) * self.bare_base) as usize
            } else {
                1
            };
            for k in first.max(1)..n {
                sites.push((r, k));
            }
        }
        if count > 0 && sites.is_empty() {
            return Err(SkeletonError::Unusable(
                "the skeleton has no point to carry a petiole".into(),
            ));
        }
        let mut out = Vec::with_capacity(count);
        for leaf in 0..count {
            // The middle of each of `count` equal shares of the sites.
            let (r, k) = sites[((2 * leaf + 1) * sites.len()) / (2 * count)];
            let pts = &skeleton.rods[r].points;
            let t = (pts[(k + 1).min(pts.len() - 1)] - pts[k - 1]).normalize();
            let around = DQuat::from_axis_angle(t, leaf as f64 * self.phyllotaxis_deg.to_radians());
            let outward = around * any_perp(t);
            let angle = self.angle_deg.to_radians() + (rng.random::<f64>() - 0.5) * 0.1;
            let d = (t * angle.cos() + outward * angle.sin()).normalize();
            let base = pts[k];
            // Just outside the bark (never shorter than the petiole is
            // thick), then `points - 2` equal chords of an arc of `length`
            // turning down by `droop_deg`: chord `j` points along the arc at
            // its middle and is as long as the chord of its piece.
            let surface = (skeleton.rods[r].radii[k] * 1.05).max(2.0 * self.radius);
            let mut points = vec![base, base + d * surface];
            let m = self.points - 2;
            let piece = self.length / m as f64;
            let turn = self.droop_deg.to_radians() / m as f64;
            let chord = if turn.abs() > 1e-12 {
                piece * (0.5 * turn).sin() / (0.5 * turn)
            } else {
                piece
            };
            // A vertical petiole has no down to turn to.
            let side = d.cross(DVec3::Z);
            let axis = (side.length() > 1e-9).then(|| side.normalize());
            for j in 0..m {
                let dir = axis.map_or(d, |a| {
                    DQuat::from_axis_angle(a, -turn * (j as f64 + 0.5)) * d
                });
                let p = *points.last().expect("non-empty") + dir * chord;
                points.push(p);
            }
            let radii = taper(&points, self.radius, self.radius * 0.7);
            out.push(skeleton.rods.len());
            skeleton.rods.push(SkeletonRod {
                points,
                radii,
                parent: Some((r, k)),
            });
        }
        Ok(out)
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
    let mut along = vec![0.0];
    for w in points.windows(2) {
        along.push(along[along.len() - 1] + w[0].distance(w[1]));
    }
    let total = along[along.len() - 1];
    along.iter().map(|s| r0 + (r1 - r0) * s / total).collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The petioles of `points` points on the default branch.
    fn petioles(points: usize) -> Vec<SkeletonRod> {
        let mut skeleton = ProceduralBranch::default().grow(DVec3::ZERO, 3).unwrap();
        let placement = PetiolePlacement {
            points,
            ..PetiolePlacement::default()
        };
        let ids = placement.place(&mut skeleton, 5, 3).unwrap();
        ids.iter().map(|&i| skeleton.rods[i].clone()).collect()
    }

    #[test]
    fn a_petioles_shape_does_not_depend_on_its_points() {
        let (coarse, fine) = (petioles(4), petioles(24));
        let p = PetiolePlacement::default();
        for (c, f) in coarse.iter().zip(&fine) {
            // Same base, same bark point and the same tip: the chords end on
            // the same arc, so the tip agrees to rounding.
            assert_eq!(c.points[0], f.points[0]);
            assert!(c.points[1].distance(f.points[1]) < 1e-12);
            let (ct, ft) = (c.points[3], f.points[23]);
            assert!(ct.distance(ft) < 1e-12 * p.length.max(1.0), "{ct} vs {ft}");
            // Its turn is the droop: the arc's end tangent is `droop_deg`
            // below its start (the chords' directions fall short of it by
            // half a chord's turn).
            let start = (f.points[2] - f.points[1]).normalize();
            let end = (f.points[23] - f.points[22]).normalize();
            let turned = start.angle_between(end).to_degrees();
            let expected = p.droop_deg * 21.0 / 22.0;
            assert!((turned - expected).abs() < 1e-9, "{turned} vs {expected}");
            assert!(end.z < start.z, "the arc turns down");
            // Its arc length is the petiole's length, to the chords'
            // shortfall (second order in the turn per chord).
            let arc: f64 = f.points[1..].windows(2).map(|w| w[0].distance(w[1])).sum();
            assert!((arc / p.length - 1.0).abs() < 1e-3, "{arc}");
        }
    }
}
