//! From a skeleton polyline with radii to rings, nodes, masses and springs.
//!
//! [`RodSystem::add_rod`] validates a [`RodSpec`], places a ring of three
//! nodes at every skeleton point in the plane normal to the local tangent
//! (the first node's direction carried along the rod by parallel
//! transport, so the prisms are not twisted), lumps the volume of each
//! frustum half onto each of its rings, and creates the springs with the
//! constants derived in [`super::material`].

use crate::param::ParamError;
use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::material::{self, FLEXION_SHARE, SectionStiffness, SegmentSprings};
use super::{
    BackAnchor, Frame, NodeId, RingId, Rod, RodError, RodId, RodMaterial, RodRoot, RodSystem,
    SpringKind,
};

/// Consecutive skeleton points closer than this share of the rod's mean
/// radius count as repeated: a prism that short has no meaningful springs.
const MIN_SEGMENT_PER_RADIUS: f64 = 1e-3;

/// A child's first skeleton point may lie at most this many node radii of
/// the parent ring from that ring's centre.
const ATTACH_REACH: f64 = 3.0;

/// A child's first segment that ends within this many of its parent's
/// radii from the parent's axis lies inside the parent's wood (a petiole
/// from the branch axis to the bark ends at 1.05).
const EMBEDDED_REACH: f64 = 1.1;

/// How much stiffer an embedded first segment is than the child's own
/// section. A real twig's wood is some hundreds of times stiffer than its
/// petiole. Going from 10 to 30 lowered the tip deflection of
/// tests/branching.rs's embedded child by 1.0 %, so by the 1/k scaling 30
/// leaves the segment about 0.5 % of the child's compliance. It is the
/// stiffest thing on the Table 1 scenes, and it shortens the explicit
/// integrators' stable step on `table1-2` from 5.6 to 2.0 us.
const EMBEDDED_STIFFENING: f64 = 30.0;

/// Raw spring constants: the expert override of the calibration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSprings {
    /// Ring edge stiffness, N/m.
    pub ring: f64,
    /// Longitudinal structural stiffness, N/m.
    pub longitudinal: f64,
    /// Shear (diagonal) stiffness, N/m.
    pub shear: f64,
    /// Flexion stiffness, N/m.
    pub flexion: f64,
    /// Distance of the nodes from the axis, m.
    pub node_radius: f64,
}

/// A rod to build.
#[derive(Clone, Debug, PartialEq)]
pub struct RodSpec {
    /// Skeleton points `c_0..c_n` from root to tip, m.
    pub skeleton: Vec<DVec3>,
    /// Radius `r_i` at each skeleton point, m.
    pub radii: Vec<f64>,
    /// Material.
    pub material: RodMaterial,
    /// What holds the root.
    pub root: RodRoot,
    /// Raw spring constants instead of the calibration (expert use).
    pub springs: Option<RawSprings>,
}

impl RodSpec {
    /// A clamped rod whose radius tapers linearly along its length from
    /// `root_radius` to `tip_radius`.
    #[must_use]
    pub fn tapered(
        skeleton: Vec<DVec3>,
        root_radius: f64,
        tip_radius: f64,
        material: RodMaterial,
    ) -> Self {
        let mut along = vec![0.0];
        for w in skeleton.windows(2) {
            along.push(along.last().copied().unwrap_or(0.0) + (w[1] - w[0]).length());
        }
        let total = along.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
        let radii = along
            .iter()
            .map(|s| root_radius + (tip_radius - root_radius) * s / total)
            .collect();
        Self {
            skeleton,
            radii,
            material,
            root: RodRoot::Clamped,
            springs: None,
        }
    }

    /// A straight clamped rod of `segments` equal prisms from `start` to
    /// `end` with uniform radius.
    #[must_use]
    pub fn straight(
        start: DVec3,
        end: DVec3,
        segments: usize,
        radius: f64,
        material: RodMaterial,
    ) -> Self {
        let skeleton = (0..=segments)
            .map(|i| start.lerp(end, i as f64 / segments.max(1) as f64))
            .collect();
        Self::tapered(skeleton, radius, radius, material)
    }

    /// The same rod attached to a ring of another rod.
    #[must_use]
    pub fn attached_to(mut self, ring: RingId) -> Self {
        self.root = RodRoot::Ring(ring);
        self
    }

    fn validate(&self) -> Result<(), RodError> {
        self.material.validate()?;
        let n = self.skeleton.len();
        if n < 2 {
            return Err(RodError::Skeleton(format!(
                "a rod needs at least 2 skeleton points, got {n}"
            )));
        }
        if self.radii.len() != n {
            return Err(RodError::Skeleton(format!(
                "{} radii for {n} skeleton points (expected one radius per point)",
                self.radii.len()
            )));
        }
        for (i, p) in self.skeleton.iter().enumerate() {
            if !p.is_finite() {
                return Err(RodError::Skeleton(format!(
                    "skeleton point {i} is not finite: {p}"
                )));
            }
        }
        for (i, &r) in self.radii.iter().enumerate() {
            if !(r.is_finite() && r > 0.0) {
                return Err(RodError::Skeleton(format!(
                    "radius {i} is {r} m (expected a finite number > 0)"
                )));
            }
        }
        let mean_radius = self.radii.iter().sum::<f64>() / n as f64;
        for i in 0..n - 1 {
            let l = (self.skeleton[i + 1] - self.skeleton[i]).length();
            if l < MIN_SEGMENT_PER_RADIUS * mean_radius {
                return Err(RodError::Skeleton(format!(
                    "skeleton point {} repeats point {i} ({l:e} m apart, under a thousandth of the rod's mean \
                     radius {mean_radius:e} m; or the radius is far too large for the rod)",
                    i + 1
                )));
            }
        }
        for i in 1..n - 1 {
            let d0 = (self.skeleton[i] - self.skeleton[i - 1]).normalize();
            let d1 = (self.skeleton[i + 1] - self.skeleton[i]).normalize();
            if d0.dot(d1) < -0.5 {
                return Err(RodError::Skeleton(format!(
                    "the skeleton turns back on itself at point {i} (by {:.0} degrees; at most 120 expected)",
                    d0.dot(d1).acos().to_degrees()
                )));
            }
        }
        if let Some(raw) = self.springs {
            for (field, v) in [
                ("springs.ring", raw.ring),
                ("springs.longitudinal", raw.longitudinal),
                ("springs.shear", raw.shear),
                ("springs.flexion", raw.flexion),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(RodError::InvalidParameter(ParamError::new(
                        field,
                        v,
                        "a finite number >= 0",
                    )));
                }
            }
            material::positive("springs.node_radius", raw.node_radius)?;
        }
        Ok(())
    }
}

/// A unit vector normal to `t`, chosen deterministically.
fn any_normal(t: DVec3) -> DVec3 {
    let axis = if t.x.abs() <= t.y.abs() && t.x.abs() <= t.z.abs() {
        DVec3::X
    } else if t.y.abs() <= t.z.abs() {
        DVec3::Y
    } else {
        DVec3::Z
    };
    t.cross(axis).normalize()
}

impl RodSystem {
    /// Builds a rod into the system and returns its handle.
    pub fn add_rod(&mut self, spec: RodSpec) -> Result<RodId, RodError> {
        self.check_unstepped()?;
        spec.validate()?;
        let rod_id = RodId(self.rods.len() as u32);
        let n = spec.skeleton.len();
        let c = &spec.skeleton;
        let r = &spec.radii;
        let seg_len: Vec<f64> = c.windows(2).map(|w| (w[1] - w[0]).length()).collect();
        let seg_dir: Vec<DVec3> = c.windows(2).map(|w| (w[1] - w[0]).normalize()).collect();
        // Each ring is square to the skeleton curve's tangent at its point,
        // to second order: between two chords their bisector, and at an end
        // of three points or more the slope there of the parabola through
        // the last three. The end chord's own direction would be off by
        // half a segment's turn: a leaf on a drooping petiole of 4 points
        // would hang 4.5 degrees off its petiole's tip and ring 6 % off in
        // its sideways modes (docs/rod-model.md, "Petiole resolution").
        let end_tangent = |end: usize, next: usize| {
            let (d, h) = (seg_dir[end], seg_len[end]);
            (d + (h / (h + seg_len[next])) * (d - seg_dir[next])).normalize()
        };
        let tangent: Vec<DVec3> = (0..n)
            .map(|i| match i {
                0 if n >= 3 => end_tangent(0, 1),
                _ if i == n - 1 && n >= 3 => end_tangent(n - 2, n - 3),
                _ => {
                    let prev = seg_dir[i.saturating_sub(1)];
                    let next = seg_dir[i.min(n - 2)];
                    (prev + next).normalize()
                }
            })
            .collect();

        // Per-segment section and node radius.
        let section: Vec<SectionStiffness> = (0..n - 1)
            .map(|j| SectionStiffness::round(&spec.material, 0.5 * (r[j] + r[j + 1])))
            .collect();
        let seg_q: Vec<f64> = (0..n - 1)
            .map(|j| match spec.springs {
                Some(raw) => raw.node_radius * raw.node_radius,
                None => material::node_radius_squared(section[j], seg_len[j]),
            })
            .collect();
        // A child whose first segment ends inside its parent's bark (a
        // petiole's first segment, from the branch axis out) is embedded
        // there: that segment is the parent's wood, far stiffer than the
        // child, and is made EMBEDDED_STIFFENING times stiffer. The ring
        // at the bark then takes the node radius of the segment outside,
        // so the first free prism joins equal rings: a short segment
        // beside long ones, between rings of different radii, makes a rod
        // too soft.
        let embedded = match spec.root {
            RodRoot::Ring(parent) if n >= 3 => {
                let radius = self.ring_radius(parent)?;
                seg_len[0] <= EMBEDDED_REACH * radius
            }
            _ => false,
        };
        let ring_q: Vec<f64> = (0..n)
            .map(|i| {
                let lo = seg_q[i.saturating_sub(1)];
                let hi = seg_q[i.min(n - 2)];
                if embedded && i == 1 {
                    hi
                } else {
                    0.5 * (lo + hi)
                }
            })
            .collect();

        // The root ring, and the first direction for parallel transport.
        let (root_ring, first_own, mut u) = match spec.root {
            RodRoot::Clamped => (None, 0, any_normal(tangent[0])),
            RodRoot::Ring(parent) => {
                let frame = self.ring_frame(parent)?;
                let nodes = self.ring_nodes(parent)?;
                let reach = ATTACH_REACH
                    * (self.positions[nodes[0].0 as usize] - frame.origin).length()
                    + 0.5 * seg_len[0];
                let off = (c[0] - frame.origin).length();
                if off > reach {
                    return Err(RodError::Skeleton(format!(
                        "the first skeleton point lies {off:.4} m from the centre of ring {} it attaches to \
                         (at most {reach:.4} m expected)",
                        parent.0
                    )));
                }
                let t = tangent[1];
                let e1 = frame.rotation * DVec3::X;
                let e2 = frame.rotation * DVec3::Y;
                let mut u = e1 - t * e1.dot(t);
                if u.length() < 0.1 {
                    u = e2 - t * e2.dot(t);
                }
                (Some(parent), 1, u.normalize())
            }
        };

        if let Some(j) = (0..n - 1).find(|&j| !(seg_q[j].is_finite() && seg_q[j] > 0.0)) {
            return Err(RodError::Skeleton(format!(
                "segment {j} (radius {:e} m, length {:e} m) gives no finite spring constants",
                0.5 * (r[j] + r[j + 1]),
                seg_len[j]
            )));
        }

        // Rings and nodes.
        let mut rings = Vec::with_capacity(n);
        if let Some(parent) = root_ring {
            rings.push(parent);
        }
        let phis = [
            0.0,
            2.0 * std::f64::consts::PI / 3.0,
            4.0 * std::f64::consts::PI / 3.0,
        ];
        for i in first_own..n {
            if i > first_own {
                u = DQuat::from_rotation_arc(tangent[i - 1], tangent[i]) * u;
                u = (u - tangent[i] * u.dot(tangent[i])).normalize();
            }
            let t = tangent[i];
            let v = t.cross(u);
            let rho = ring_q[i].sqrt();
            let mut ids = [NodeId(0); 3];
            for (k, phi) in phis.iter().enumerate() {
                let p = c[i] + rho * (phi.cos() * u + phi.sin() * v);
                ids[k] = NodeId(self.positions.len() as u32);
                let fixed = i == 0 && matches!(spec.root, RodRoot::Clamped);
                self.positions.push(p);
                self.velocities.push(DVec3::ZERO);
                self.masses.push(0.0);
                self.inv_masses.push(if fixed { 0.0 } else { 1.0 });
                self.rest_positions.push(p);
                self.external.push(DVec3::ZERO);
                self.anchors.push((!fixed).then_some(BackAnchor {
                    rod: rod_id,
                    local: p,
                }));
                self.back_stiffness.push(0.0);
                self.back_damping.push(0.0);
                self.mass_damping.push(0.0);
                self.node_rod.push(rod_id);
                self.carried_mass.push(0.0);
            }
            let ring = RingId(self.ring_nodes.len() as u32);
            self.ring_nodes.push(ids);
            let rest = Frame::from_ring(ids.map(|id| self.positions[id.0 as usize]));
            self.ring_rest_frames.push(rest);
            self.ring_rest_inverse
                .push(DMat3::from_quat(rest.rotation).transpose());
            self.ring_rod.push(rod_id);
            rings.push(ring);
        }

        // Masses: each frustum's volume, half to each of its rings.
        let density = spec.material.density;
        for j in 0..n - 1 {
            let vol = std::f64::consts::PI
                * seg_len[j]
                * (r[j] * r[j] + r[j] * r[j + 1] + r[j + 1] * r[j + 1])
                / 3.0;
            for ring in [rings[j], rings[j + 1]] {
                for node in self.ring_nodes[ring.0 as usize] {
                    self.masses[node.0 as usize] += density * vol / 6.0;
                }
            }
        }
        for ring in &rings {
            for node in self.ring_nodes[ring.0 as usize] {
                let i = node.0 as usize;
                if self.inv_masses[i] != 0.0 {
                    self.inv_masses[i] = 1.0 / self.masses[i];
                }
            }
        }

        // Spring constants per segment.
        let segments: Vec<SegmentSprings> = (0..n - 1)
            .map(|j| {
                let q = (ring_q[j] * ring_q[j + 1]).sqrt();
                let rigid = u8::from(j == 0 && matches!(spec.root, RodRoot::Clamped));
                let target = if embedded && j == 0 {
                    section[0].scaled(EMBEDDED_STIFFENING)
                } else {
                    section[j]
                };
                material::segment_springs(target, seg_len[j], q, rigid)
            })
            .collect();
        // No flexion springs from an embedded child's root ring: they
        // would reach from the parent's wide ring across the embedded
        // segment and stiffen the first free prism as the calibration does
        // not know.
        let flexion: Vec<f64> = (0..n.saturating_sub(2))
            .map(|i| match spec.springs {
                Some(raw) => raw.flexion,
                None if embedded && i == 0 => 0.0,
                None => {
                    FLEXION_SHARE * segments[i].axial_type.min(segments[i + 1].axial_type) / 4.0
                }
            })
            .collect();
        let both_fixed = |s: &Self, a: NodeId, b: NodeId| s.is_fixed(a) && s.is_fixed(b);
        let nodes_of = |s: &Self, i: usize| s.ring_nodes[rings[i].0 as usize];

        // Ring edges of the rod's own rings.
        for i in first_own..n {
            let k_ring = match spec.springs {
                Some(raw) => raw.ring,
                None => 0.5 * (segments[i.saturating_sub(1)].ring + segments[i.min(n - 2)].ring),
            };
            let nd = nodes_of(self, i);
            for k in 0..3 {
                let (a, b) = (nd[k], nd[(k + 1) % 3]);
                if !both_fixed(self, a, b) {
                    self.push_spring(a, b, k_ring, SpringKind::RingEdge);
                }
            }
        }
        // Longitudinal and shear springs of each prism.
        for j in 0..n - 1 {
            let (lo, hi) = (nodes_of(self, j), nodes_of(self, j + 1));
            let k_long = match spec.springs {
                Some(raw) => raw.longitudinal,
                None => {
                    let covering = flexion.get(j.wrapping_sub(1)).copied().unwrap_or(0.0)
                        + flexion.get(j).copied().unwrap_or(0.0);
                    (segments[j].axial_type - 2.0 * covering).max(0.0)
                }
            };
            let k_shear = spec.springs.map_or(segments[j].shear, |raw| raw.shear);
            for k in 0..3 {
                let k1 = (k + 1) % 3;
                self.push_spring(lo[k], hi[k], k_long, SpringKind::Longitudinal);
                self.push_spring(lo[k], hi[k1], k_shear, SpringKind::Shear);
                self.push_spring(lo[k1], hi[k], k_shear, SpringKind::Shear);
            }
        }
        // Flexion springs, two rings ahead.
        for (i, &k_flex) in flexion.iter().enumerate() {
            let (lo, hi) = (nodes_of(self, i), nodes_of(self, i + 2));
            for k in 0..3 {
                if k_flex > 0.0 {
                    self.push_spring(lo[k], hi[k], k_flex, SpringKind::Flexion);
                }
            }
        }

        // Reference frequency for damping: a uniform cantilever of the mean
        // radius.
        let length: f64 = seg_len.iter().sum();
        let mean_r = r.iter().sum::<f64>() / n as f64;
        let mean_section = SectionStiffness::round(&spec.material, mean_r);
        let mu = density * std::f64::consts::PI * mean_r * mean_r;
        let omega1 = material::cantilever_omega1(mean_section.bending, mu, length);

        self.rods.push(Rod {
            rings,
            root: spec.root,
            material: spec.material,
            skeleton: spec.skeleton,
            radii: spec.radii,
            segments,
            omega1,
            reference_omega: omega1,
            mean_bending: mean_section.bending,
            length,
            embedded,
        });
        self.damping_dirty = true;
        self.cache = super::integrate::Cache::default();
        Ok(rod_id)
    }

    /// Adds free nodes rigidly joined to a ring: each new node is linked to
    /// every node of the ring and to every other new node by a spring of
    /// `stiffness` (N/m). With three new nodes that is 12 links for the 12
    /// internal degrees of freedom of six nodes, so the assembly is rigid.
    /// The links belong to `rod` (for damping); back springs anchor the
    /// new nodes like that rod's own. `points` are rest positions (m) and
    /// masses (kg).
    pub fn add_rigid_attachment(
        &mut self,
        ring: RingId,
        rod: RodId,
        points: &[(DVec3, f64)],
        stiffness: f64,
    ) -> Result<Vec<NodeId>, RodError> {
        self.check_unstepped()?;
        let ring_nodes = self.ring_nodes(ring)?;
        self.rod(rod)?;
        material::positive("attachment stiffness", stiffness)?;
        // Every link needs a length: coinciding points make no structure.
        let ring_points = ring_nodes.map(|n| self.positions[n.0 as usize]);
        for (i, &(p, _)) in points.iter().enumerate() {
            let others = points[..i].iter().map(|q| q.0).chain(ring_points);
            if others.into_iter().any(|q| q.distance(p) < 1e-9) {
                return Err(RodError::InvalidParameter(ParamError::new(
                    "attachment point",
                    i as f64,
                    "points apart from each other and from the ring's nodes",
                )));
            }
        }
        let mut ids = Vec::with_capacity(points.len());
        for &(p, m) in points {
            if !p.is_finite() {
                return Err(RodError::InvalidParameter(ParamError::new(
                    "attachment point",
                    f64::NAN,
                    "finite coordinates",
                )));
            }
            material::positive("attachment mass", m)?;
            let id = NodeId(self.positions.len() as u32);
            self.positions.push(p);
            self.velocities.push(DVec3::ZERO);
            self.masses.push(m);
            self.inv_masses.push(1.0 / m);
            self.rest_positions.push(p);
            self.external.push(DVec3::ZERO);
            self.anchors.push(Some(BackAnchor { rod, local: p }));
            self.back_stiffness.push(0.0);
            self.back_damping.push(0.0);
            self.mass_damping.push(0.0);
            self.node_rod.push(rod);
            // An attachment is carried by its rod, not part of its wood.
            self.carried_mass.push(m);
            ids.push(id);
        }
        for (i, &a) in ids.iter().enumerate() {
            for &b in ring_nodes.iter().chain(&ids[i + 1..]) {
                let l0 = (self.positions[b.0 as usize] - self.positions[a.0 as usize]).length();
                self.springs
                    .push(a.0, b.0, l0, stiffness, SpringKind::Attachment);
                self.spring_rod.push(rod);
            }
        }
        self.damping_dirty = true;
        self.cache = super::integrate::Cache::default();
        Ok(ids)
    }

    /// The skeleton radius of the rod at `ring`, m.
    fn ring_radius(&self, ring: RingId) -> Result<f64, RodError> {
        let rod = self
            .ring_rod
            .get(ring.0 as usize)
            .map(|r| &self.rods[r.0 as usize])
            .ok_or(RodError::NoSuch {
                kind: "ring",
                index: ring.0,
            })?;
        let at = rod
            .rings
            .iter()
            .position(|&r| r == ring)
            .expect("a ring is one of its rod's rings");
        Ok(rod.radii[at])
    }

    fn push_spring(&mut self, a: NodeId, b: NodeId, stiffness: f64, kind: SpringKind) {
        let l0 = (self.positions[b.0 as usize] - self.positions[a.0 as usize]).length();
        self.springs.push(a.0, b.0, l0, stiffness, kind);
        self.spring_rod.push(RodId(self.rods.len() as u32));
    }

    /// Recomputes, if the structure or masses changed, each rod's reference
    /// frequency and from it the dashpots, mass damping and back springs.
    pub(crate) fn ensure_damping(&mut self) {
        if self.damping_dirty {
            self.update_reference_frequencies();
            self.update_damping_and_back_springs();
            self.damping_dirty = false;
        }
    }

    fn update_reference_frequencies(&mut self) {
        let n = self.rods.len();
        let mut own = vec![0.0f64; n];
        let mut extra = vec![0.0f64; n];
        for i in 0..self.positions.len() {
            if self.inv_masses[i] != 0.0 {
                let r = self.node_rod[i].0 as usize;
                own[r] += self.masses[i] - self.carried_mass[i];
                extra[r] += self.carried_mass[i];
            }
        }
        // Children are added after their parents: sum subtrees backwards.
        let mut subtree: Vec<f64> = own.iter().zip(&extra).map(|(a, b)| a + b).collect();
        for r in (0..n).rev() {
            if let RodRoot::Ring(ring) = self.rods[r].root {
                let parent = self.ring_rod[ring.0 as usize].0 as usize;
                subtree[parent] += subtree[r];
            }
        }
        for r in 0..n {
            let rod = &mut self.rods[r];
            let carried = subtree[r] - own[r];
            let l = rod.length;
            let m_eff = 33.0 / 140.0 * own[r] + carried;
            rod.reference_omega = if m_eff > 0.0 {
                (3.0 * rod.mean_bending / (l * l * l * m_eff)).sqrt()
            } else {
                rod.omega1
            };
        }
    }

    /// Recomputes dashpots, mass damping and back springs from each rod's
    /// material, reference frequency and the system's parameters.
    fn update_damping_and_back_springs(&mut self) {
        for s in 0..self.springs.len() {
            let rod = &self.rods[self.spring_rod[s].0 as usize];
            let m = &rod.material;
            self.springs.damping[s] = match m.damping_model.unwrap_or_default() {
                material::DampingModel::AlongSprings => {
                    2.0 * m.damping_ratio / rod.reference_omega * self.springs.stiffness[s]
                }
                material::DampingModel::Mass => 0.0,
            };
        }
        for i in 0..self.positions.len() {
            let Some(anchor) = self.anchors[i] else {
                continue;
            };
            let rod = &self.rods[anchor.rod.0 as usize];
            let m = &rod.material;
            let omega_b = self.params.back_spring_ratio * rod.reference_omega;
            self.back_stiffness[i] = self.masses[i] * omega_b * omega_b;
            let (along, mass) = match m.damping_model.unwrap_or_default() {
                material::DampingModel::AlongSprings => {
                    (2.0 * m.damping_ratio / rod.reference_omega, 0.0)
                }
                material::DampingModel::Mass => (0.0, 2.0 * m.damping_ratio * rod.reference_omega),
            };
            self.back_damping[i] = along * self.back_stiffness[i];
            self.mass_damping[i] = mass;
        }
    }
}
