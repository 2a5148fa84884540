//! Leaves (SPEC.md section 3): rigid plates on the tips of petiole rods.
//!
//! A leaf lives in its own frame: x along the main vein from the base
//! (x = 0, at the petiole tip) to the apex (x = L), y across, z along the
//! normal of the blade. Its texture space is the rectangle
//! `[0, L] x [-W/2, W/2]`, covered by an N x N grid (N the texture
//! resolution) on which the water will live. The outline is the texture's
//! alpha channel: procedural shapes write it, or a PNG gives it. The mesh is
//! a grid over the same rectangle, folded along the vein and curled, and a
//! renderer or a collision test discards what the alpha cuts away.
//!
//! A [`LeafTemplate`] (shape, textures, mesh) is shared by every leaf of
//! one kind; a [`Leaf`] is one instance on one petiole.
//!
//! Mass and inertia: a leaf's inertia about its petiole tip is dominated
//! by `m d^2`, `d` the distance of its centre from the tip, a few
//! centimetres; three point masses on a ring of radius about 1 mm cannot
//! carry it. So the leaf gets three nodes of its own in the rod system,
//! carrying its mass, centre and second moments of area exactly, rigidly
//! joined to the petiole's last ring ([`RodSystem::add_rigid_attachment`]).
//! The leaf frame follows those nodes.

mod texture;

use crate::param::{ParamError, check, positive};
use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::mesh::TriMesh;
use crate::rod::{Frame, NodeId, RingId, RodError, RodId, RodSystem};

pub use texture::{LeafTextures, TextureError};

/// Largest leaf texture resolution (cells a side of the water grid).
pub const MAX_RESOLUTION: usize = 4096;

/// Smallest leaf texture resolution.
pub const MIN_RESOLUTION: usize = 8;

/// Least spread of a blade's mass along and across its vein, as a share of
/// its length and width (see `blade_mass`).
const MIN_SPREAD: f64 = 0.05;

/// The joint between a leaf and its petiole is this many times stiffer than
/// the petiole's stiffest spring, so the leaf moves as a rigid plate.
const JOINT_STIFFNESS_FACTOR: f64 = 10.0;

/// Most share of a blade's mass carried by the nodes of its petiole's tip
/// ring (less where the blade's spread along the vein is too small for
/// the blade nodes to keep its second moment).
const TIP_RING_SHARE: f64 = 0.1;

/// Procedural leaf outlines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LeafShape {
    /// Egg-shaped, widest below the middle (default).
    #[default]
    Ovate,
    /// Widest at the middle, symmetric.
    Elliptic,
    /// Long and narrow, widest in the lower third.
    Lanceolate,
    /// Heart-shaped: a broad base with a notch at the petiole.
    Cordate,
}

impl LeafShape {
    /// Half-width of the blade at `s = x / L` as a share of `W / 2`, and
    /// whether the point `(s, t)`, `t = y / (W/2)`, is inside the outline.
    #[must_use]
    pub fn contains(self, s: f64, t: f64) -> bool {
        if !(0.0..=1.0).contains(&s) {
            return false;
        }
        let (a, b): (f64, f64) = match self {
            Self::Ovate => (0.55, 1.0),
            Self::Elliptic => (0.5, 0.5),
            Self::Lanceolate => (0.7, 1.6),
            Self::Cordate => (0.25, 1.2),
        };
        // s^a (1 - s)^b, normalised to 1 at its maximum s* = a / (a + b).
        let peak = a / (a + b);
        let norm = peak.powf(a) * (1.0 - peak).powf(b);
        let half = s.powf(a) * (1.0 - s).powf(b) / norm;
        if t.abs() > half {
            return false;
        }
        // The cordate notch: a V cut into the base around the vein.
        !(self == Self::Cordate && s < 0.1 && t.abs() < 0.35 * (1.0 - s / 0.1))
    }
}

/// Parameters of a kind of leaf.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeafParams {
    /// How many leaves of this kind a scene has (default: 6).
    pub count: usize,
    /// Outline (default: ovate). Ignored when `outline_png` is given.
    pub shape: LeafShape,
    /// Length L of the main vein, base to apex, m (default: 0.08).
    pub length: f64,
    /// Width W of the blade's texture space, m (default: 0.045).
    pub width: f64,
    /// Fold along the vein: each half is raised by this angle, degrees
    /// (default: 8).
    pub fold_deg: f64,
    /// Curl along the vein: the blade bends toward -z with this
    /// curvature, 1/m (default: 4).
    pub curl: f64,
    /// Mass per area of blade, kg/m^2 (default: 0.25, a thin fresh leaf).
    pub areal_density: f64,
    /// Texture resolution N: the N x N grid of the leaf's texture space and
    /// its water (default: 128).
    pub resolution: usize,
    /// Mesh cells along the vein (default: 12).
    pub mesh_rows: usize,
    /// Mesh cells across the blade (default: 6).
    pub mesh_cols: usize,
    /// Flat-shaded mesh: every cell has its own four vertices, as
    /// low-poly assets and exporters that split UV islands write them
    /// (default: false, shared vertices).
    pub faceted: bool,
    /// PNG whose alpha channel gives the outline (default: none).
    pub outline_png: Option<PathBuf>,
    /// PNG of the dry colour (default: none, procedural with veins).
    pub colour_png: Option<PathBuf>,
    /// PNG of the wet colour (default: none, the dry colour darkened).
    pub wet_png: Option<PathBuf>,
    /// PNG of the normal map (default: none, procedural veins).
    pub normal_png: Option<PathBuf>,
}

impl Default for LeafParams {
    fn default() -> Self {
        Self {
            count: 6,
            shape: LeafShape::Ovate,
            length: 0.08,
            width: 0.045,
            fold_deg: 8.0,
            curl: 4.0,
            areal_density: 0.25,
            resolution: 128,
            mesh_rows: 12,
            mesh_cols: 6,
            faceted: false,
            outline_png: None,
            colour_png: None,
            wet_png: None,
            normal_png: None,
        }
    }
}

/// Errors of leaf construction.
#[derive(Debug, thiserror::Error)]
pub enum LeafError {
    /// A parameter is out of range.
    #[error("invalid leaf.{}: {} (expected {})", .0.field, .0.value, .0.expected)]
    InvalidParameter(#[from] ParamError),
    /// A texture could not be used.
    #[error(transparent)]
    Texture(#[from] TextureError),
    /// The outline has no area.
    #[error("the leaf outline is empty (no texel of its alpha is above one half)")]
    EmptyOutline,
    /// Attaching to the rods failed.
    #[error(transparent)]
    Rod(#[from] RodError),
}

impl LeafParams {
    /// Checks the numbers (files are checked when loaded); the error's
    /// field is below the leaf kind.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, v) in [
            ("length", self.length),
            ("width", self.width),
            ("areal_density", self.areal_density),
        ] {
            positive(field, v)?;
        }
        check(
            self.fold_deg.is_finite() && self.fold_deg.abs() < 80.0,
            "fold_deg",
            self.fold_deg,
            "an angle in (-80, 80) degrees",
        )?;
        check(
            self.curl.is_finite() && self.curl.abs() * self.length < 3.0,
            "curl",
            self.curl,
            "a curvature with |curl| * length < 3",
        )?;
        check(
            (MIN_RESOLUTION..=MAX_RESOLUTION).contains(&self.resolution),
            "resolution",
            self.resolution,
            format!("{MIN_RESOLUTION} to {MAX_RESOLUTION} cells a side"),
        )?;
        for (field, v) in [("mesh_rows", self.mesh_rows), ("mesh_cols", self.mesh_cols)] {
            check((1..=1024).contains(&v), field, v, "1 to 1024")?;
        }
        Ok(())
    }
}

/// Mass properties of a blade in its own frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BladeMass {
    /// Area inside the outline, m^2.
    pub area: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass along the vein, m.
    pub centre_x: f64,
    /// Standard deviation of the mass along the vein, m.
    pub sigma_x: f64,
    /// Standard deviation of the mass across the vein, m.
    pub sigma_y: f64,
}

/// A kind of leaf: outline, textures and mesh, shared by its instances.
#[derive(Clone, Debug)]
pub struct LeafTemplate {
    /// Parameters it was made from.
    pub params: LeafParams,
    /// The four texture layers.
    pub textures: LeafTextures,
    /// The blade mesh in the leaf frame (UVs are texture coordinates).
    pub mesh: TriMesh,
    /// Mass properties.
    pub mass: BladeMass,
}

impl LeafTemplate {
    /// Builds a template; `base_dir` resolves relative PNG paths.
    pub fn new(params: &LeafParams, base_dir: &Path) -> Result<Self, LeafError> {
        params.validate()?;
        let textures = LeafTextures::build(params, base_dir)?;
        let mass = blade_mass(params, &textures);
        if mass.area <= 0.0 {
            return Err(LeafError::EmptyOutline);
        }
        let mesh = blade_mesh(params);
        Ok(Self {
            params: params.clone(),
            textures,
            mesh,
            mass,
        })
    }
}

fn blade_mass(params: &LeafParams, textures: &LeafTextures) -> BladeMass {
    let n = textures.resolution();
    let (l, w) = (params.length, params.width);
    let cell = (l / n as f64) * (w / n as f64);
    let (mut area, mut sx, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            if textures.inside(i, j) {
                let x = (i as f64 + 0.5) / n as f64 * l;
                let y = ((j as f64 + 0.5) / n as f64 - 0.5) * w;
                area += cell;
                sx += cell * x;
                sxx += cell * x * x;
                syy += cell * y * y;
            }
        }
    }
    let cx = sx / area.max(f64::MIN_POSITIVE);
    // A sliver of an outline (one texel wide or long) would put the three
    // leaf nodes on a line or on each other; a twentieth of the blade's
    // length and width keeps them a triangle.
    BladeMass {
        area,
        mass: area * params.areal_density,
        centre_x: cx,
        sigma_x: (sxx / area.max(f64::MIN_POSITIVE) - cx * cx)
            .max(0.0)
            .sqrt()
            .max(MIN_SPREAD * l),
        sigma_y: (syy / area.max(f64::MIN_POSITIVE))
            .sqrt()
            .max(MIN_SPREAD * w),
    }
}

/// The blade surface at leaf-plane point (x, y): fold raises both halves,
/// curl bends the blade along the vein toward -z.
#[must_use]
pub fn blade_point(params: &LeafParams, x: f64, y: f64) -> DVec3 {
    let fold = params.fold_deg.to_radians();
    let z_fold = y.abs() * fold.tan();
    let k = params.curl;
    let (xc, zc) = if k.abs() < 1e-12 {
        (x, 0.0)
    } else {
        ((k * x).sin() / k, -(1.0 - (k * x).cos()) / k)
    };
    DVec3::new(xc, y, zc + z_fold)
}

fn blade_mesh(params: &LeafParams) -> TriMesh {
    let (rows, cols) = (params.mesh_rows, params.mesh_cols);
    let mut mesh = TriMesh::default();
    let vertex = |u: f64, v: f64| {
        let x = u * params.length;
        let y = (v - 0.5) * params.width;
        (blade_point(params, x, y), [u, v])
    };
    if params.faceted {
        for r in 0..rows {
            for c in 0..cols {
                let base = mesh.positions.len() as u32;
                for (dr, dc) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                    let (p, uv) =
                        vertex((r + dr) as f64 / rows as f64, (c + dc) as f64 / cols as f64);
                    mesh.positions.push(p);
                    mesh.uvs.push(uv);
                }
                mesh.triangles.push([base, base + 1, base + 2]);
                mesh.triangles.push([base, base + 2, base + 3]);
            }
        }
        return mesh;
    }
    for r in 0..=rows {
        for c in 0..=cols {
            let u = r as f64 / rows as f64;
            let v = c as f64 / cols as f64;
            let x = u * params.length;
            let y = (v - 0.5) * params.width;
            mesh.positions.push(blade_point(params, x, y));
            mesh.uvs.push([u, v]);
        }
    }
    let stride = (cols + 1) as u32;
    for r in 0..rows as u32 {
        for c in 0..cols as u32 {
            let a = r * stride + c;
            let b = a + 1;
            let d = a + stride;
            let e = d + 1;
            mesh.triangles.push([a, d, e]);
            mesh.triangles.push([a, e, b]);
        }
    }
    mesh
}

/// One leaf on one petiole.
#[derive(Clone, Debug)]
pub struct Leaf {
    /// Index of its template.
    pub template: usize,
    /// The petiole rod it hangs from.
    pub petiole: RodId,
    /// The petiole's last ring.
    pub ring: RingId,
    /// Its three nodes in the rod system (vein point, and the two sides).
    pub nodes: [NodeId; 3],
    /// The leaf frame in the rest pose (leaf coordinates to world).
    pub rest_frame: Frame,
    /// The frame of its three nodes in the rest pose.
    node_rest_frame: Frame,
}

impl Leaf {
    /// Hangs a leaf of `template` on the tip of `petiole`: the vein
    /// continues the petiole, the blade faces up as far as it can.
    pub fn attach(
        system: &mut RodSystem,
        petiole: RodId,
        template_index: usize,
        template: &LeafTemplate,
    ) -> Result<Self, LeafError> {
        let ring = *system.rod(petiole)?.rings.last().expect("rods have rings");
        let tip = system.ring_rest_frame(ring)?;
        let vein = tip.rotation * DVec3::Z;
        let mut normal = DVec3::Z - vein * vein.z;
        if normal.length() < 1e-6 {
            normal = tip.rotation * DVec3::X;
        }
        let normal = normal.normalize();
        let across = normal.cross(vein);
        let rest_frame = Frame {
            origin: tip.origin,
            rotation: DQuat::from_mat3(&DMat3::from_cols(vein, across, normal)).normalize(),
        };
        let m = template.mass;
        // A share of the blade's mass rides on the petiole's tip ring (part
        // of the same rigid plate): the ring's nodes are then not a few
        // milligrams tied to the blade by the joint's stiff links, which
        // would set the explicit integrators' step. The three blade nodes
        // carry the rest, placed so that mass, centre and second moments in
        // the blade's plane stay the blade's own.
        let ring_nodes = system.ring_nodes(ring)?;
        let ring_local: Vec<DVec3> = ring_nodes
            .iter()
            .map(|n| rest_frame.inverse_transform_point(system.positions()[n.0 as usize]))
            .collect();
        let (sx2, cx2) = (m.sigma_x * m.sigma_x, m.centre_x * m.centre_x);
        let share = TIP_RING_SHARE.min(0.5 * sx2 / (sx2 + cx2));
        let ring_mass = share * m.mass / 3.0;
        let blade = m.mass - 3.0 * ring_mass;
        let ring_x: f64 = ring_local.iter().map(|p| p.x).sum();
        let ring_xx: f64 = ring_local.iter().map(|p| p.x * p.x).sum();
        let ring_yy: f64 = ring_local.iter().map(|p| p.y * p.y).sum();
        let cx = (m.mass * m.centre_x - ring_mass * ring_x) / blade;
        let sx = ((m.mass * (cx2 + sx2) - ring_mass * ring_xx) / blade - cx * cx)
            .max(0.25 * sx2)
            .sqrt();
        let sy = ((m.mass * m.sigma_y * m.sigma_y - ring_mass * ring_yy) / blade)
            .max(0.25 * m.sigma_y * m.sigma_y)
            .sqrt();
        for n in ring_nodes {
            system.add_node_mass(n, ring_mass)?;
        }
        let local = [
            (DVec3::new(cx + sx, 0.0, 0.0), 0.5 * blade),
            (DVec3::new(cx - sx, 2f64.sqrt() * sy, 0.0), 0.25 * blade),
            (DVec3::new(cx - sx, -(2f64.sqrt()) * sy, 0.0), 0.25 * blade),
        ];
        let points: Vec<(DVec3, f64)> = local
            .iter()
            .map(|&(p, w)| (rest_frame.transform_point(p), w))
            .collect();
        let stiffest = {
            let rod = system.rod(petiole)?;
            // The petiole's own springs: not those of the segment inside
            // the branch, stiff as the wood around it.
            rod.segments
                .iter()
                .skip(usize::from(rod.embedded))
                .map(|s| s.shear.max(s.ring).max(s.axial_type))
                .fold(0.0, f64::max)
        };
        let ids = system.add_rigid_attachment(
            ring,
            petiole,
            &points,
            JOINT_STIFFNESS_FACTOR * stiffest,
        )?;
        let nodes = [ids[0], ids[1], ids[2]];
        let node_rest_frame = Frame::from_ring(
            points
                .iter()
                .map(|p| p.0)
                .collect::<Vec<_>>()
                .try_into()
                .expect("3"),
        );
        Ok(Self {
            template: template_index,
            petiole,
            ring,
            nodes,
            rest_frame,
            node_rest_frame,
        })
    }

    /// The current leaf frame (leaf coordinates to world).
    #[must_use]
    pub fn frame(&self, system: &RodSystem) -> Frame {
        let now = Frame::from_ring(self.nodes.map(|n| system.positions()[n.0 as usize]));
        let motion = Frame::motion(&self.node_rest_frame, &now);
        Frame {
            origin: motion.transform_point(self.rest_frame.origin),
            rotation: motion.rotation * self.rest_frame.rotation,
        }
    }

    /// The leaf's mesh in world coordinates now.
    pub fn world_mesh(&self, system: &RodSystem, template: &LeafTemplate, out: &mut Vec<DVec3>) {
        let f = self.frame(system);
        out.clear();
        out.extend(
            template
                .mesh
                .positions
                .iter()
                .map(|p| f.transform_point(*p)),
        );
    }

    /// The apex (tip of the vein) in world coordinates now.
    #[must_use]
    pub fn apex(&self, system: &RodSystem, template: &LeafTemplate) -> DVec3 {
        self.frame(system).transform_point(blade_point(
            &template.params,
            template.params.length,
            0.0,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_the_expected_widest_point() {
        // Widest where s^a (1-s)^b peaks: ovate below the middle, elliptic
        // at it, lanceolate in the lower third.
        for (shape, lo, hi) in [
            (LeafShape::Ovate, 0.3, 0.4),
            (LeafShape::Elliptic, 0.45, 0.55),
            (LeafShape::Lanceolate, 0.25, 0.35),
        ] {
            let widest = (1..100)
                .map(|i| i as f64 / 100.0)
                .max_by(|a, b| {
                    let w = |s: f64| {
                        (0..=1000)
                            .filter(|&j| shape.contains(s, j as f64 / 1000.0))
                            .count()
                    };
                    w(*a).cmp(&w(*b))
                })
                .unwrap();
            assert!((lo..=hi).contains(&widest), "{shape:?} widest at {widest}");
        }
        assert!(!LeafShape::Cordate.contains(0.02, 0.0), "cordate notch");
        assert!(LeafShape::Cordate.contains(0.02, 0.6), "cordate lobe");
    }

    #[test]
    fn an_elliptic_leaf_has_the_area_of_an_ellipse() {
        // s^0.5 (1-s)^0.5 normalised is sqrt(1 - (2s-1)^2): an ellipse of
        // axes L and W, area pi L W / 4.
        let params = LeafParams {
            shape: LeafShape::Elliptic,
            resolution: 512,
            ..LeafParams::default()
        };
        let t = LeafTemplate::new(&params, Path::new(".")).unwrap();
        let exact = std::f64::consts::PI * params.length * params.width / 4.0;
        assert!(
            (t.mass.area / exact - 1.0).abs() < 0.01,
            "{} vs {exact}",
            t.mass.area
        );
        assert!((t.mass.centre_x / (params.length / 2.0) - 1.0).abs() < 0.01);
    }
}
