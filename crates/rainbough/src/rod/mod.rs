//! ETPSM rods: branches and petioles as chains of three-node rings joined
//! by springs (SPEC.md section 2).
//!
//! A rod is built from a skeleton polyline with a radius at every point
//! ([`RodSpec`]). Each skeleton point carries a [`ring`](RingId) of three
//! mass nodes, consecutive rings form prisms, and four kinds of springs
//! ([`SpringKind`]) plus a back spring per node hold them together. All rods
//! of a tree live in one [`RodSystem`]: a child rod's root ring *is* a ring
//! of its parent, so the whole branch steps as one system.
//!
//! What lives where:
//! - [`material`]: physical parameters and the derivation of spring
//!   constants from `EA`, `EI` and `GJ`;
//! - [`builder`]: skeleton to rings, nodes, masses and springs;
//! - [`springs`]: the spring set and its forces, energies and Jacobians;
//! - [`integrate`]: the time integrators and their stability bounds;
//! - [`sag_free`]: rest lengths that make the modelled shape the shape
//!   under gravity.
//!
//! Leaves, water and rain are not here: they talk to rods through forces,
//! impulses and ring frames.

pub mod builder;
pub mod integrate;
pub mod material;
pub mod sag_free;
mod solve;
pub mod springs;

use crate::param::ParamError;
use glam::{DAffine3, DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

pub use builder::{RawSprings, RodSpec};
pub use integrate::{Integrator, StepMatrix, StepStats};
pub use material::{DampingModel, RodMaterial, SectionStiffness, SegmentSprings};
pub use sag_free::SagFreeReport;
pub use solve::{BlockLdl, NotPositiveDefinite};
pub use springs::{SpringKind, SpringSet};

/// Index of a mass node in a [`RodSystem`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NodeId(pub u32);

/// Index of a ring (three nodes around one skeleton point).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RingId(pub u32);

/// Index of a rod.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RodId(pub u32);

/// Errors of rod construction and simulation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RodError {
    /// A parameter is out of its physical range.
    #[error("invalid {}: {} (expected {})", .0.field, .0.value, .0.expected)]
    InvalidParameter(ParamError),
    /// The skeleton polyline cannot make a rod.
    #[error("invalid skeleton: {0}")]
    Skeleton(String),
    /// A handle does not name an existing object.
    #[error("no {kind} {index} in this rod system")]
    NoSuch {
        /// What was looked up.
        kind: &'static str,
        /// Its index.
        index: u32,
    },
    /// The simulation left the range where it means anything.
    #[error("the rod system became unstable at t = {time:.6} s: {reason}")]
    Unstable {
        /// Simulated time of the failed step, s.
        time: f64,
        /// What was detected, and what to do about it.
        reason: String,
    },
}

/// What of a [`RodSystem`] changes as it steps.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct RodState {
    time: f64,
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    bounds: Option<(f64, f64)>,
    previous: Option<integrate::Previous>,
}

/// A rigid frame: the map `p -> origin + rotation * p` from local to world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Origin in world coordinates, m.
    pub origin: DVec3,
    /// Orientation: the local axes in world coordinates.
    pub rotation: DQuat,
}

impl Default for Frame {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Frame {
    /// The world frame.
    pub const IDENTITY: Self = Self {
        origin: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    /// Maps a local point to world coordinates.
    #[inline]
    #[must_use]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.origin + self.rotation * p
    }

    /// Maps a world point to local coordinates.
    #[inline]
    #[must_use]
    pub fn inverse_transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation.inverse() * (p - self.origin)
    }

    /// The rigid motion that takes a body from frame `rest` to frame `now`,
    /// as a map of world points: `now * rest^-1`. Skinning, back-spring
    /// anchors and leaves all carry rest positions this way.
    #[must_use]
    pub fn motion(rest: &Self, now: &Self) -> Self {
        let rotation = now.rotation * rest.rotation.inverse();
        Self {
            origin: now.origin - rotation * rest.origin,
            rotation,
        }
    }

    /// The frame of a triangle of ring nodes: origin at the centroid, z
    /// along the normal of `(p1 - p0) x (p2 - p0)`, x toward `p0`.
    #[must_use]
    pub fn from_ring(p: [DVec3; 3]) -> Self {
        let (origin, axes) = Self::ring_axes(p);
        Self {
            origin,
            rotation: DQuat::from_mat3(&axes).normalize(),
        }
    }

    /// The rigid motion from this frame to the frame of the ring `p`
    /// ([`Self::from_ring`]) as a map of world points: [`Self::motion`],
    /// found with matrices rather than quaternions.
    #[must_use]
    pub fn motion_to_ring(&self, p: [DVec3; 3]) -> DAffine3 {
        self.motion_to_ring_by(DMat3::from_quat(self.rotation).transpose(), p)
    }

    /// [`Self::motion_to_ring`] given this frame's rotation matrix,
    /// transposed.
    #[inline]
    fn motion_to_ring_by(&self, inverse: DMat3, p: [DVec3; 3]) -> DAffine3 {
        let (origin, axes) = Self::ring_axes(p);
        let rotation = axes * inverse;
        DAffine3::from_mat3_translation(rotation, origin - rotation * self.origin)
    }

    /// [`Self::from_ring`]'s origin and axes (as the columns of a
    /// rotation matrix).
    #[must_use]
    pub fn ring_axes(p: [DVec3; 3]) -> (DVec3, DMat3) {
        let origin = (p[0] + p[1] + p[2]) / 3.0;
        let z = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let x0 = p[0] - origin;
        let x = (x0 - z * x0.dot(z)).normalize();
        let y = z.cross(x);
        (origin, DMat3::from_cols(x, y, z))
    }
}

/// What a rod's root is held by.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RodRoot {
    /// Clamped: the root ring's nodes stay where the skeleton put them.
    Clamped,
    /// Attached to a ring of another rod: that ring is this rod's root ring,
    /// and the rest pose moves with it.
    Ring(RingId),
}

/// Parameters of the rod dynamics shared by all rods of a system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RodParams {
    /// Gravitational acceleration, m/s^2 (default: (0, 0, -9.81), z up).
    pub gravity: DVec3,
    /// Time integrator (default: ROS34, L-stable and accurate at two
    /// steps of a 1/30 s frame).
    pub integrator: Integrator,
    /// Back springs `S_sb`: ratio of the frequency `sqrt(k_sb / m)` of each
    /// node's back spring to its rod's first bending frequency; 0 turns them
    /// off. They are the paper's addition, not a property of wood
    /// (default: 0).
    pub back_spring_ratio: f64,
    /// Explicit integrators substep at this share of the estimated stability
    /// limit, dimensionless (default: 0.9).
    pub explicit_safety: f64,
    /// Whether explicit integrators substep automatically below their
    /// stability limit. Off, they take each step as given, stable or not:
    /// for probing the limit, or for reproducing a fixed step (default: on).
    pub auto_substep: bool,
    /// Most substeps an explicit integrator may take for one step before the
    /// step is refused as too stiff for it: refusing fast beats running for
    /// hours, as Kelvin-Voigt damping under an explicit integrator would
    /// (default: 10_000).
    pub max_substeps: u32,
    /// A spring stretched or compressed by more than this strain means the
    /// simulation blew up: wood breaks near 0.01 (default: 0.5).
    pub max_strain: f64,
}

impl Default for RodParams {
    fn default() -> Self {
        Self {
            gravity: DVec3::new(0.0, 0.0, -9.81),
            integrator: Integrator::Ros34,
            back_spring_ratio: 0.0,
            explicit_safety: 0.9,
            auto_substep: true,
            max_substeps: 10_000,
            max_strain: 0.5,
        }
    }
}

impl RodParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), RodError> {
        if !self.gravity.is_finite() {
            return Err(RodError::InvalidParameter(ParamError::new(
                "gravity",
                f64::NAN,
                "a finite vector",
            )));
        }
        if !(self.back_spring_ratio.is_finite() && self.back_spring_ratio >= 0.0) {
            return Err(RodError::InvalidParameter(ParamError::new(
                "back_spring_ratio",
                self.back_spring_ratio,
                "a finite number >= 0",
            )));
        }
        if !(self.explicit_safety > 0.0 && self.explicit_safety <= 1.0) {
            return Err(RodError::InvalidParameter(ParamError::new(
                "explicit_safety",
                self.explicit_safety,
                "a number in (0, 1]",
            )));
        }
        material::positive("max_strain", self.max_strain)?;
        if self.max_substeps == 0 {
            return Err(RodError::InvalidParameter(ParamError::new(
                "max_substeps",
                0.0,
                "at least 1",
            )));
        }
        Ok(())
    }
}

/// One rod of a system: its rings, root and calibration.
#[derive(Clone, Debug)]
pub struct Rod {
    /// Rings from root to tip; for an attached rod the first is the
    /// parent's ring.
    pub rings: Vec<RingId>,
    /// What holds the root.
    pub root: RodRoot,
    /// Material.
    pub material: RodMaterial,
    /// Skeleton points, m.
    pub skeleton: Vec<DVec3>,
    /// Radius at each skeleton point, m.
    pub radii: Vec<f64>,
    /// Spring constants of each segment.
    pub segments: Vec<SegmentSprings>,
    /// First bending frequency of the bare rod as a uniform cantilever of
    /// its mean radius, rad/s.
    pub omega1: f64,
    /// Reference frequency of its damping and back springs, rad/s: the
    /// first mode of the rod with everything it carries, by Rayleigh's
    /// estimate for a cantilever with a tip mass,
    /// `sqrt(3 EI / (L^3 (33/140 m + M)))`, `m` its own mass and `M` the
    /// mass of its subtree (child rods, leaves). For a bare rod it is
    /// within 0.02 % of `omega1`.
    pub reference_omega: f64,
    /// Mean bending stiffness, N m^2.
    pub mean_bending: f64,
    /// Rod length along the skeleton, m.
    pub length: f64,
    /// Whether its first segment lies inside its parent's wood (a
    /// petiole's, from the branch axis to the bark) and is modelled as
    /// stiff as that wood.
    pub embedded: bool,
}

/// Energies of a rod system, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Elastic energy of all springs, back springs included.
    pub elastic: f64,
    /// Gravitational potential energy relative to the rest pose.
    pub gravitational: f64,
}

impl Energy {
    /// Sum of the three.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic + self.gravitational
    }
}

/// Where a node's back spring pulls: a rest position carried by a frame.
#[derive(Clone, Copy, Debug)]
struct BackAnchor {
    /// The rod whose root's motion carries the rest position.
    rod: RodId,
    /// Rest position in world space, m.
    local: DVec3,
}

/// All rods of a scene, stepping together.
///
/// Node data are stored as structures of arrays; rods, rings and nodes are
/// addressed by [`RodId`], [`RingId`] and [`NodeId`].
#[derive(Clone, Debug)]
pub struct RodSystem {
    params: RodParams,
    time: f64,
    // Nodes.
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    masses: Vec<f64>,
    inv_masses: Vec<f64>,
    rest_positions: Vec<DVec3>,
    external: Vec<DVec3>,
    anchors: Vec<Option<BackAnchor>>,
    back_stiffness: Vec<f64>,
    back_damping: Vec<f64>,
    mass_damping: Vec<f64>,
    node_rod: Vec<RodId>,
    /// Mass a node carries beyond its rod's own wood (leaves, added
    /// masses), kg: counted as carried for reference frequencies.
    carried_mass: Vec<f64>,
    damping_dirty: bool,
    // Rings.
    ring_nodes: Vec<[NodeId; 3]>,
    ring_rest_frames: Vec<Frame>,
    /// Each rest frame's rotation as a matrix, transposed (the rest half
    /// of [`Frame::motion_to_ring`], found once).
    ring_rest_inverse: Vec<DMat3>,
    ring_rod: Vec<RodId>,
    // Rods and springs.
    rods: Vec<Rod>,
    springs: SpringSet,
    spring_rod: Vec<RodId>,
    // Scratch of the pipeline.
    scratch_forces: Vec<DVec3>,
    scratch_frames: Vec<DAffine3>,
    scratch_lengths: Vec<[f64; 2]>,
    /// Whether `scratch_lengths` holds the springs' lengths at the
    /// current positions (found by the last implicit substep's strain
    /// check, for the next linearisation).
    lengths_current: bool,
    scratch_positions: Vec<DVec3>,
    /// Positions and velocities at the start of an implicit substep, for
    /// taking it again in halves.
    scratch_rollback: (Vec<DVec3>, Vec<DVec3>),
    // Derived data, rebuilt when the structure or the masses change.
    cache: integrate::Cache,
}

impl RodSystem {
    /// An empty system.
    pub fn new(params: RodParams) -> Result<Self, RodError> {
        params.validate()?;
        Ok(Self {
            params,
            time: 0.0,
            positions: Vec::new(),
            velocities: Vec::new(),
            masses: Vec::new(),
            inv_masses: Vec::new(),
            rest_positions: Vec::new(),
            external: Vec::new(),
            anchors: Vec::new(),
            back_stiffness: Vec::new(),
            back_damping: Vec::new(),
            mass_damping: Vec::new(),
            node_rod: Vec::new(),
            carried_mass: Vec::new(),
            damping_dirty: false,
            ring_nodes: Vec::new(),
            ring_rest_frames: Vec::new(),
            ring_rest_inverse: Vec::new(),
            ring_rod: Vec::new(),
            rods: Vec::new(),
            springs: SpringSet::default(),
            spring_rod: Vec::new(),
            scratch_forces: Vec::new(),
            scratch_positions: Vec::new(),
            scratch_rollback: (Vec::new(), Vec::new()),
            scratch_frames: Vec::new(),
            scratch_lengths: Vec::new(),
            lengths_current: false,
            cache: integrate::Cache::default(),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &RodParams {
        &self.params
    }

    /// Replaces the parameters (integrator, gravity, ...).
    pub fn set_params(&mut self, params: RodParams) -> Result<(), RodError> {
        params.validate()?;
        let rebuild = params.back_spring_ratio != self.params.back_spring_ratio;
        self.params = params;
        if rebuild {
            self.damping_dirty = true;
        }
        self.cache = integrate::Cache::default();
        Ok(())
    }

    /// Simulated time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Node positions, m.
    #[must_use]
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Node velocities, m/s.
    #[must_use]
    pub fn velocities(&self) -> &[DVec3] {
        &self.velocities
    }

    /// Node masses, kg (fixed nodes keep their mass but never move).
    #[must_use]
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Rest positions of the nodes as built, m.
    #[must_use]
    pub fn rest_positions(&self) -> &[DVec3] {
        &self.rest_positions
    }

    /// Whether a node is fixed (clamped root ring).
    #[must_use]
    pub fn is_fixed(&self, node: NodeId) -> bool {
        self.inv_masses[node.0 as usize] == 0.0
    }

    /// Number of nodes.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of rings (a child's shared root ring counted once).
    #[must_use]
    pub fn ring_count(&self) -> usize {
        self.ring_nodes.len()
    }

    /// The springs.
    #[must_use]
    pub fn springs(&self) -> &SpringSet {
        &self.springs
    }

    /// Brings the derived damping and back-spring constants up to date
    /// (done before every step; call it to read them before stepping).
    pub fn update_derived(&mut self) {
        self.ensure_damping();
    }

    /// Number of back springs (nodes with a back spring).
    #[must_use]
    pub fn back_spring_count(&self) -> usize {
        self.back_stiffness.iter().filter(|&&k| k > 0.0).count()
    }

    /// The rods.
    #[must_use]
    pub fn rods(&self) -> &[Rod] {
        &self.rods
    }

    /// One rod.
    pub fn rod(&self, id: RodId) -> Result<&Rod, RodError> {
        self.rods.get(id.0 as usize).ok_or(RodError::NoSuch {
            kind: "rod",
            index: id.0,
        })
    }

    /// The three nodes of a ring.
    pub fn ring_nodes(&self, ring: RingId) -> Result<[NodeId; 3], RodError> {
        self.ring_nodes
            .get(ring.0 as usize)
            .copied()
            .ok_or(RodError::NoSuch {
                kind: "ring",
                index: ring.0,
            })
    }

    /// The current frame of a ring (origin at its centroid, z along the
    /// rod), for attaching leaves and skinning meshes.
    pub fn ring_frame(&self, ring: RingId) -> Result<Frame, RodError> {
        let n = self.ring_nodes(ring)?;
        Ok(Frame::from_ring(n.map(|i| self.positions[i.0 as usize])))
    }

    /// The frame of a ring in the rest pose.
    pub fn ring_rest_frame(&self, ring: RingId) -> Result<Frame, RodError> {
        self.ring_rest_frames
            .get(ring.0 as usize)
            .copied()
            .ok_or(RodError::NoSuch {
                kind: "ring",
                index: ring.0,
            })
    }

    /// Moves a point given in the rest pose with a ring, rigidly: rest
    /// frame to current frame (linear blend skinning uses this per ring).
    pub fn carry_with_ring(&self, ring: RingId, rest_point: DVec3) -> Result<DVec3, RodError> {
        let motion = Frame::motion(&self.ring_rest_frame(ring)?, &self.ring_frame(ring)?);
        Ok(motion.transform_point(rest_point))
    }

    /// Adds mass (a leaf, a hanging drop) to a node, kg.
    pub fn add_node_mass(&mut self, node: NodeId, mass: f64) -> Result<(), RodError> {
        material::positive("added mass", mass)?;
        let i = self.check_node(node)?;
        self.masses[i] += mass;
        self.carried_mass[i] += mass;
        if self.inv_masses[i] != 0.0 {
            self.inv_masses[i] = 1.0 / self.masses[i];
        }
        self.damping_dirty = true;
        self.cache = integrate::Cache::default();
        Ok(())
    }

    /// Structure can only grow before the first step: rest poses are taken
    /// from the positions as built.
    fn check_unstepped(&self) -> Result<(), RodError> {
        if self.time > 0.0 {
            return Err(RodError::InvalidParameter(ParamError::new(
                "time",
                self.time,
                "rods and attachments to be added before the first step",
            )));
        }
        Ok(())
    }

    fn check_node(&self, node: NodeId) -> Result<usize, RodError> {
        let i = node.0 as usize;
        if i < self.positions.len() {
            Ok(i)
        } else {
            Err(RodError::NoSuch {
                kind: "node",
                index: node.0,
            })
        }
    }

    /// Adds a force to the next step, spread over nodes with weights that
    /// sum to one (barycentric or bilinear weights of a point). N.
    pub fn apply_force(&mut self, weights: &[(NodeId, f64)], force: DVec3) -> Result<(), RodError> {
        for &(n, _) in weights {
            self.check_node(n)?;
        }
        for &(n, w) in weights {
            let i = self.check_node(n)?;
            self.external[i] += w * force;
        }
        Ok(())
    }

    /// Applies an impulse now, spread with weights that sum to one: each
    /// free node gets `w J`. The share of fixed nodes goes to the ground.
    /// Returns the kinetic energy it added, J.
    pub fn apply_impulse(
        &mut self,
        weights: &[(NodeId, f64)],
        impulse: DVec3,
    ) -> Result<f64, RodError> {
        let mut gained = 0.0;
        for &(n, w) in weights {
            let i = self.check_node(n)?;
            if self.inv_masses[i] == 0.0 {
                continue;
            }
            let v0 = self.velocities[i];
            let v1 = v0 + w * impulse * self.inv_masses[i];
            gained += 0.5 * self.masses[i] * (v1.length_squared() - v0.length_squared());
            self.velocities[i] = v1;
            self.cache.shift_previous_velocity(i, v1 - v0);
        }
        Ok(gained)
    }

    /// Adds to the next step a force at the centroid of a ring, split
    /// equally over its nodes. N.
    pub fn apply_ring_force(&mut self, ring: RingId, force: DVec3) -> Result<(), RodError> {
        let n = self.ring_nodes(ring)?;
        self.apply_force(&n.map(|i| (i, 1.0 / 3.0)), force)
    }

    /// Adds to the next step a pure torque on a ring (no net force): node
    /// forces `omega x r_k` with `omega = I^-1 torque`, `I` the ring's
    /// second moment `sum(|r|^2 1 - r r^T)`. N m.
    pub fn apply_ring_torque(&mut self, ring: RingId, torque: DVec3) -> Result<(), RodError> {
        let n = self.ring_nodes(ring)?;
        let p = n.map(|i| self.positions[i.0 as usize]);
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let r = p.map(|x| x - c);
        let mut inertia = DMat3::ZERO;
        for rk in r {
            inertia += DMat3::from_diagonal(DVec3::splat(rk.length_squared()))
                - DMat3::from_cols(rk * rk.x, rk * rk.y, rk * rk.z);
        }
        let omega = inertia.inverse() * torque;
        for (node, rk) in n.iter().zip(r) {
            self.external[node.0 as usize] += omega.cross(rk);
        }
        Ok(())
    }

    /// Bilinear weights of a point on a side face of a prism: `segment`
    /// counts from the rod's root, `face` in 0..3 joins nodes `face` and
    /// `face + 1` of both rings, `u` runs along the ring edge and `v` from
    /// the lower ring to the upper one, both in [0, 1].
    pub fn prism_point_weights(
        &self,
        rod: RodId,
        segment: usize,
        face: usize,
        u: f64,
        v: f64,
    ) -> Result<[(NodeId, f64); 4], RodError> {
        let r = self.rod(rod)?;
        if segment + 1 >= r.rings.len() {
            return Err(RodError::NoSuch {
                kind: "segment",
                index: segment as u32,
            });
        }
        if face >= 3 {
            return Err(RodError::NoSuch {
                kind: "prism face",
                index: face as u32,
            });
        }
        for (field, x) in [("u", u), ("v", v)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(RodError::InvalidParameter(ParamError::new(
                    field,
                    x,
                    "a number in [0, 1]",
                )));
            }
        }
        let a = self.ring_nodes[r.rings[segment].0 as usize];
        let b = self.ring_nodes[r.rings[segment + 1].0 as usize];
        let (k, k1) = (face, (face + 1) % 3);
        Ok([
            (a[k], (1.0 - u) * (1.0 - v)),
            (a[k1], u * (1.0 - v)),
            (b[k], (1.0 - u) * v),
            (b[k1], u * v),
        ])
    }

    /// Kinetic, elastic and gravitational energy.
    #[must_use]
    pub fn energy(&self) -> Energy {
        let mut e = Energy::default();
        for i in 0..self.positions.len() {
            if self.inv_masses[i] == 0.0 {
                continue;
            }
            e.kinetic += 0.5 * self.masses[i] * self.velocities[i].length_squared();
            e.gravitational -= self.masses[i]
                * self
                    .params
                    .gravity
                    .dot(self.positions[i] - self.rest_positions[i]);
        }
        e.elastic = self.springs.elastic_energy(&self.positions);
        let mut frames = Vec::new();
        self.anchor_frames_into(&mut frames);
        for i in 0..self.positions.len() {
            if let Some(a) = self.anchors[i] {
                let rest = frames[a.rod.0 as usize].transform_point3(a.local);
                e.elastic +=
                    0.5 * self.back_stiffness[i] * (self.positions[i] - rest).length_squared();
            }
        }
        e
    }

    /// The dynamic state (time, positions, velocities, and what the
    /// integrators carry from step to step), for a checkpoint.
    pub(crate) fn dynamic_state(&self) -> RodState {
        RodState {
            time: self.time,
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            bounds: self.cache.bounds,
            previous: self.cache.previous.clone(),
        }
    }

    /// Puts back a state from [`dynamic_state`](Self::dynamic_state) of a
    /// system built the same way.
    pub(crate) fn restore_dynamic_state(&mut self, state: RodState) -> Result<(), String> {
        let n = self.positions.len();
        if state.positions.len() != n || state.velocities.len() != n {
            return Err(format!(
                "{} rod nodes saved, the scene builds {n}",
                state.positions.len()
            ));
        }
        self.time = state.time;
        self.positions = state.positions;
        self.lengths_current = false;
        self.velocities = state.velocities;
        self.cache.bounds = state.bounds;
        self.cache.previous = state.previous;
        Ok(())
    }

    /// Sets node positions and velocities (initial conditions).
    pub fn set_state(&mut self, positions: &[DVec3], velocities: &[DVec3]) -> Result<(), RodError> {
        if positions.len() != self.positions.len() || velocities.len() != self.velocities.len() {
            return Err(RodError::InvalidParameter(ParamError::new(
                "state length",
                positions.len() as f64,
                "one position and one velocity per node",
            )));
        }
        if positions.iter().chain(velocities).any(|p| !p.is_finite()) {
            return Err(RodError::InvalidParameter(ParamError::new(
                "state",
                f64::NAN,
                "finite positions and velocities",
            )));
        }
        for i in 0..positions.len() {
            if self.inv_masses[i] != 0.0 {
                self.positions[i] = positions[i];
                self.velocities[i] = velocities[i];
            }
        }
        // The stability bound depends on the springs' directions.
        self.cache = integrate::Cache::default();
        self.lengths_current = false;
        Ok(())
    }

    /// The rigid motion of each rod's root since the rest pose, which
    /// carries its back-spring anchors, into `out` (reused: this runs on
    /// every force evaluation with back springs on).
    fn anchor_frames_into(&self, out: &mut Vec<DAffine3>) {
        out.clear();
        out.extend(self.rods.iter().map(|r| match r.root {
            RodRoot::Clamped => DAffine3::IDENTITY,
            RodRoot::Ring(ring) => self.ring_motion(ring.0 as usize),
        }));
    }

    /// The rigid motion of ring `i` from its rest frame to its current
    /// frame ([`Frame::motion_to_ring`]).
    #[inline]
    fn ring_motion(&self, i: usize) -> DAffine3 {
        self.ring_rest_frames[i].motion_to_ring_by(
            self.ring_rest_inverse[i],
            self.ring_nodes[i].map(|n| self.positions[n.0 as usize]),
        )
    }

    /// The rigid motion of every ring from its rest frame to its current
    /// frame, by ring ([`Frame::motion_to_ring`]), into `out`.
    pub fn ring_motions_into(&self, out: &mut Vec<DAffine3>) {
        use rayon::prelude::*;
        out.clear();
        let rings = self.ring_nodes.len();
        // A few hundred rings cost less than handing them to the pool.
        if rings < 1024 {
            out.extend((0..rings).map(|i| self.ring_motion(i)));
        } else {
            (0..rings)
                .into_par_iter()
                .with_min_len(512)
                .map(|i| self.ring_motion(i))
                .collect_into_vec(out);
        }
    }
}
