//! Linear blend skinning of meshes to rod rings: each vertex follows the
//! rigid motions of (at most) two rings, blended by weights.

use glam::{DAffine3, DVec3};

use crate::rod::{RingId, RodError, RodId, RodSystem};

/// The rigid motion of every ring since the rest pose: the map from rest
/// world coordinates to current world coordinates, indexed by ring. The
/// same map as [`Frame::motion`](crate::rod::Frame::motion) of the ring's rest and current frames,
/// found with matrices rather than quaternions.
#[must_use]
pub fn ring_motions(system: &RodSystem) -> Vec<DAffine3> {
    let mut out = Vec::new();
    system.ring_motions_into(&mut out);
    out
}

/// Vertices bound to rings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skin {
    rest: Vec<DVec3>,
    influence: Vec<[(RingId, f64); 2]>,
}

impl Skin {
    /// Binds vertices to given rings and weights (procedural meshes know
    /// their rings).
    #[must_use]
    pub fn from_influences(rest: Vec<DVec3>, influence: Vec<[(RingId, f64); 2]>) -> Self {
        Self { rest, influence }
    }

    /// Binds each vertex to the nearest skeleton segment of `rods` (by the
    /// rest centres of their rings), with weights from its position along
    /// the segment.
    pub fn bind_nearest(
        system: &RodSystem,
        rods: &[RodId],
        rest: &[DVec3],
    ) -> Result<Self, RodError> {
        let mut segments: Vec<(DVec3, DVec3, RingId, RingId)> = Vec::new();
        for &rod in rods {
            let rings = &system.rod(rod)?.rings;
            for w in rings.windows(2) {
                let a = system.ring_rest_frame(w[0])?.origin;
                let b = system.ring_rest_frame(w[1])?.origin;
                segments.push((a, b, w[0], w[1]));
            }
        }
        let influence = rest
            .iter()
            .map(|&p| {
                let mut best = (f64::INFINITY, 0usize, 0.0f64);
                for (k, &(a, b, _, _)) in segments.iter().enumerate() {
                    let ab = b - a;
                    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    let d = p.distance_squared(a + ab * t);
                    if d < best.0 {
                        best = (d, k, t);
                    }
                }
                let (_, _, ra, rb) = segments[best.1];
                [(ra, 1.0 - best.2), (rb, best.2)]
            })
            .collect();
        Ok(Self {
            rest: rest.to_vec(),
            influence,
        })
    }

    /// Number of vertices.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Rest positions.
    #[must_use]
    pub fn rest(&self) -> &[DVec3] {
        &self.rest
    }

    /// The rings and weights of each vertex.
    #[must_use]
    pub fn influences(&self) -> &[[(RingId, f64); 2]] {
        &self.influence
    }

    /// Deformed positions for the given ring motions ([`ring_motions`]).
    pub fn deform(&self, motions: &[DAffine3], out: &mut Vec<DVec3>) {
        out.clear();
        out.extend((0..self.rest.len()).map(|v| self.vertex(v, motions)));
    }

    /// Vertex `v` deformed by the ring motions ([`ring_motions`]): the
    /// blend of the points its rings' motions carry it to.
    #[inline]
    #[must_use]
    pub fn vertex(&self, v: usize, motions: &[DAffine3]) -> DVec3 {
        let p = self.rest[v];
        self.influence[v]
            .iter()
            .map(|&(ring, w)| w * motions[ring.0 as usize].transform_point3(p))
            .sum()
    }
}
