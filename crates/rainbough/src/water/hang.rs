//! Drops at the edge: a running drop that reaches the outline hangs there
//! (pinned at the edge); drops that touch it merge into it; it lets go when
//! its weight beats Tate's adhesion `2 pi a_e gamma`, `a_e` the smaller of
//! its footprint radius and the edge's contact radius. A drop pulled off
//! the surface harder than that (a sharp flick) is shed.

use glam::{DVec2, DVec3};

use super::drop::footprint_radius;
use super::{DropState, LeafDrop, LeafWater, WaterParams};
use crate::leaf::LeafTemplate;

/// Why a drop left a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Release {
    /// A hanging drop grew past Tate's adhesion.
    Drip,
    /// The leaf pulled away from it harder than its adhesion.
    Shed,
}

/// A drop that left a leaf: it falls as rain again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Released {
    /// Where, leaf frame, m.
    pub local: DVec3,
    /// Volume, m^3.
    pub volume: f64,
    /// Why.
    pub why: Release,
}

impl LeafWater {
    /// Whether a footprint of radius `a` at `q` crosses the outline.
    pub(super) fn at_edge(template: &LeafTemplate, q: DVec2, a: f64) -> bool {
        [DVec2::X, -DVec2::X, DVec2::Y, -DVec2::Y]
            .iter()
            .any(|d| !Self::on_blade(template, q + *d * a))
    }

    /// Tate's adhesion of a drop hanging at the edge, `2 pi a gamma` with
    /// the contact radius the edge allows, N.
    #[must_use]
    pub fn edge_adhesion(params: &WaterParams, volume: f64) -> f64 {
        let a = footprint_radius(volume, params.theta()).min(params.edge_contact_radius);
        2.0 * std::f64::consts::PI * a * params.surface_tension
    }

    /// The most a drop resting on the surface can be pulled off it with,
    /// N: the normal part of surface tension along its contact line,
    /// `2 pi a gamma sin theta`.
    #[must_use]
    pub fn surface_adhesion(params: &WaterParams, volume: f64) -> f64 {
        let theta = params.theta();
        2.0 * std::f64::consts::PI
            * footprint_radius(volume, theta)
            * params.surface_tension
            * theta.sin()
    }

    /// Volume hanging from the edge, m^3.
    #[must_use]
    pub fn volume_hanging(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state == DropState::Hanging)
            .map(|d| d.volume)
            .sum()
    }

    /// The largest hanging mass, kg.
    #[must_use]
    pub fn largest_hanging_mass(&self) -> f64 {
        self.drops
            .iter()
            .filter(|d| d.state == DropState::Hanging)
            .map(LeafDrop::mass)
            .fold(0.0, f64::max)
    }
}
