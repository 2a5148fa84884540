//! Parameters of water on leaves (the scene's `[water]` table) and the
//! model choices for it: what holds a drop at rest, and how water presses
//! on a leaf.

use crate::param::{ParamError, check, non_negative, positive};
use serde::{Deserialize, Serialize};

/// Pressure of water on a leaf (SPEC.md section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PressureModel {
    /// Reaction forces at the drop's point.
    Physical,
    /// `P = -G2` scaled by `phi = d / L`.
    Paper,
}

/// What holds a drop at rest on a leaf (SPEC.md section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RetentionModel {
    /// Furmidge's contact-angle-hysteresis force.
    Furmidge,
    /// The paper's constant hydrophilic force H.
    Constant,
}

/// Parameters of water on leaves (the scene's `[water]` table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterParams {
    /// Contact angle theta, degrees, in (0, 180) (default: 60, SPEC.md's
    /// pi/3).
    pub contact_angle_deg: f64,
    /// Advancing contact angle, degrees, >= theta (default: 70).
    pub advancing_angle_deg: f64,
    /// Receding contact angle, degrees, <= theta (default: 50).
    pub receding_angle_deg: f64,
    /// Surface tension of water, N/m (default: 0.072, at 20 C).
    pub surface_tension: f64,
    /// Kinetic friction coefficient mu against the normal force (default:
    /// 0.05; the paper gives none: contact-angle hysteresis and viscous
    /// dissipation hold real drops back, so a small mu).
    pub friction: f64,
    /// The paper's constant hydrophilic force H, N, used with
    /// `model.retention = "constant"` (default: 1e-4, about Furmidge's force
    /// on a 4 mm^3 raindrop).
    pub hydrophilic_force: f64,
    /// Strength of the paper's attraction between neighbouring drops,
    /// `H(d) = -ln(d / (R1 + R2))` for centre distances `d <= R1 + R2` (`R`
    /// the radii of the drops' spheres), as a multiple of the smaller
    /// drop's contact-line force `2 pi a gamma`; 0 turns it off. Drops run
    /// together when it beats their resistance to running (default: 1).
    pub attraction: f64,
    /// Viscous drag of a running drop per footprint radius and speed,
    /// N s / m^2 (default: 0.2, about 60 pi times water's viscosity: the
    /// dissipation at the moving contact line dominates).
    pub viscous_drag: f64,
    /// Rendered height scale omega (default: 0.5, a flattened drop).
    pub height_scale: f64,
    /// Use omega = lambda^kappa on slopes instead of the constant (default:
    /// false).
    pub slope_height: bool,
    /// lambda of omega = lambda^kappa (default: 1.05).
    pub height_base: f64,
    /// Cap phi_t of phi = d / L in the paper's pressure (default: 0.8).
    pub phi_cap: f64,
    /// zeta: wet traces fade as zeta^t, t in s since the water left
    /// (default: 0.5).
    pub trace_decay_time: f64,
    /// eta: and as eta^c, c the distance in cells from the drop's centre
    /// (default: 0.95).
    pub trace_decay_cell: f64,
    /// Tail radius ratio beta, in [0, 1] (default: 0.6).
    pub tail_ratio: f64,
    /// Most tail sub-drops N_tail (default: 5).
    pub tail_count: usize,
    /// Contact radius of a drop hanging at the leaf's edge, m (default:
    /// 1.5e-3, about a leaf tip's width): Tate's law lets go at
    /// `2 pi a gamma`.
    pub edge_contact_radius: f64,
    /// Time over which a drop feels the leaf's acceleration, s (default:
    /// 0.005, the capillary time `sqrt(rho r^3 / gamma)` of a drop of 1 mm
    /// radius: a drop cannot follow a jolt shorter than that, and an
    /// impact's kick reaches it spread over this time).
    pub response_time: f64,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self {
            contact_angle_deg: 60.0,
            advancing_angle_deg: 70.0,
            receding_angle_deg: 50.0,
            surface_tension: 0.072,
            friction: 0.05,
            hydrophilic_force: 1e-4,
            attraction: 1.0,
            viscous_drag: 0.2,
            height_scale: 0.5,
            slope_height: false,
            height_base: 1.05,
            phi_cap: 0.8,
            trace_decay_time: 0.5,
            trace_decay_cell: 0.95,
            tail_ratio: 0.6,
            tail_count: 5,
            edge_contact_radius: 1.5e-3,
            response_time: 0.005,
        }
    }
}

impl WaterParams {
    /// Checks every number; the error's field is below `water`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, v) in [
            ("contact_angle_deg", self.contact_angle_deg),
            ("advancing_angle_deg", self.advancing_angle_deg),
            ("receding_angle_deg", self.receding_angle_deg),
        ] {
            check(
                v.is_finite() && v > 0.0 && v < 180.0,
                field,
                v,
                "an angle in (0, 180) degrees",
            )?;
        }
        check(
            self.advancing_angle_deg >= self.contact_angle_deg,
            "advancing_angle_deg",
            self.advancing_angle_deg,
            format!("at least contact_angle_deg = {}", self.contact_angle_deg),
        )?;
        check(
            self.receding_angle_deg <= self.contact_angle_deg,
            "receding_angle_deg",
            self.receding_angle_deg,
            format!("at most contact_angle_deg = {}", self.contact_angle_deg),
        )?;
        for (field, v) in [
            ("friction", self.friction),
            ("hydrophilic_force", self.hydrophilic_force),
            ("attraction", self.attraction),
            ("viscous_drag", self.viscous_drag),
        ] {
            non_negative(field, v)?;
        }
        for (field, v) in [
            ("surface_tension", self.surface_tension),
            ("height_scale", self.height_scale),
            ("height_base", self.height_base),
            ("edge_contact_radius", self.edge_contact_radius),
            ("response_time", self.response_time),
        ] {
            positive(field, v)?;
        }
        for (field, v) in [
            ("phi_cap", self.phi_cap),
            ("trace_decay_time", self.trace_decay_time),
            ("trace_decay_cell", self.trace_decay_cell),
        ] {
            check(v > 0.0 && v <= 1.0, field, v, "a number in (0, 1]")?;
        }
        check(
            (0.0..=1.0).contains(&self.tail_ratio),
            "tail_ratio",
            self.tail_ratio,
            "a ratio in [0, 1]",
        )?;
        check(
            self.tail_count <= 64,
            "tail_count",
            self.tail_count,
            "0 to 64",
        )?;
        Ok(())
    }

    /// Contact angle, rad.
    #[must_use]
    pub fn theta(&self) -> f64 {
        self.contact_angle_deg.to_radians()
    }
}
