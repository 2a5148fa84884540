//! The cantilever benchmark: a uniform rod clamped at one end, against
//! Euler-Bernoulli beam theory (SPEC.md section 2, "Validation").
//!
//! The rod lies along +x from the origin, gravity along -z. Modes:
//! - `sag`: settles under its own weight; tip deflection against
//!   `mu g L^4 / (8 E I)`;
//! - `tip-load`: settles under a tip force, no gravity; against
//!   `F L^3 / (3 E I)`;
//! - `freq`: released from the first Euler-Bernoulli mode shape, no
//!   gravity, no damping; the first natural frequency from upward zero
//!   crossings of the tip, against `1.8751^2 / (2 pi L^2) sqrt(E I / mu)`,
//!   and the damping ratio from the decay of the tip's amplitude
//!   `sqrt(w^2 + (w' / omega)^2)` over the run (least squares of its
//!   logarithm, the logarithmic decrement of every step rather than of
//!   sampled peaks): with no material damping, the integrator's own;
//! - `twist`: settles under a tip torque about the axis; tip rotation
//!   against `T L / (G J)`.
//!
//! Static modes settle with mass-proportional damping of ratio
//! [`STATIC_DAMPING_RATIO`] (it changes the way to rest, not the rest).
//! Only the integration loop is timed.

use crate::param::ParamError;
use std::f64::consts::PI;
use std::time::Instant;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::rod::{
    DampingModel, Integrator, RingId, RodError, RodMaterial, RodParams, RodSpec, RodSystem,
};

/// Damping ratio of the first mode used to settle the static modes.
pub const STATIC_DAMPING_RATIO: f64 = 0.5;

/// Most steps a benchmark may ask for (a typo in `--time` should not run
/// for a day).
const MAX_BENCH_STEPS: f64 = 1e8;

/// First root of `1 + cos(x) cosh(x) = 0`: `beta_1 L` of a cantilever.
pub const BETA1_L: f64 = 1.875_104_068_711_961;

/// What the benchmark measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CantileverMode {
    /// Static sag under its own weight.
    Sag,
    /// Static deflection under a tip force.
    TipLoad,
    /// First natural frequency.
    Freq,
    /// Static twist under a tip torque.
    Twist,
}

impl CantileverMode {
    /// The name used on the command line and in JSON.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Sag => "sag",
            Self::TipLoad => "tip-load",
            Self::Freq => "freq",
            Self::Twist => "twist",
        }
    }
}

/// The cantilever problem and how to run it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CantileverConfig {
    /// What to measure.
    pub mode: CantileverMode,
    /// Number of prisms (elements); rings = elements + 1.
    pub elements: usize,
    /// Length L, m (default: 0.30).
    pub length: f64,
    /// Radius r, m (default: 2.5e-3).
    pub radius: f64,
    /// Material (default: E = 1 GPa, Poisson ratio 0.5, 900 kg/m^3).
    pub material: RodMaterial,
    /// Gravity g, m/s^2, for `sag` (default: 9.81).
    pub gravity: f64,
    /// Tip force for `tip-load`, N (default: 0.01).
    pub tip_force: f64,
    /// Tip torque for `twist`, N m (default: 1e-3).
    pub tip_torque: f64,
    /// Tip amplitude of the initial mode shape for `freq`, m (default: 1e-3).
    pub amplitude: f64,
    /// Back spring ratio (default: 0, as in a real beam).
    pub back_spring_ratio: f64,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Time step, s (explicit integrators substep below their limit).
    pub dt: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Whether explicit integrators substep below their stability limit
    /// (default: true; off probes the limit).
    pub auto_substep: bool,
}

impl CantileverConfig {
    /// The benchmark cantilever with the defaults of each mode.
    #[must_use]
    pub fn new(mode: CantileverMode, elements: usize, integrator: Integrator) -> Self {
        let static_mode = !matches!(mode, CantileverMode::Freq);
        Self {
            mode,
            elements,
            length: 0.30,
            radius: 2.5e-3,
            material: RodMaterial {
                youngs_modulus: 1.0e9,
                poisson_ratio: 0.5,
                shear_modulus: None,
                density: 900.0,
                damping_ratio: if static_mode {
                    STATIC_DAMPING_RATIO
                } else {
                    0.0
                },
                damping_model: Some(DampingModel::Mass),
            },
            gravity: 9.81,
            tip_force: 0.01,
            tip_torque: 1e-3,
            amplitude: 1e-3,
            back_spring_ratio: 0.0,
            sim_time: if static_mode { 2.0 } else { 1.0 },
            dt: match integrator {
                Integrator::BackwardEuler
                | Integrator::Bdf2
                | Integrator::Ros2
                | Integrator::Ros34
                    if static_mode =>
                {
                    5e-3
                }
                Integrator::BackwardEuler
                | Integrator::Bdf2
                | Integrator::Ros2
                | Integrator::Ros34 => 2e-4,
                _ => 1e-3,
            },
            integrator,
            auto_substep: true,
        }
    }

    /// Bending stiffness `E I`, N m^2.
    #[must_use]
    pub fn bending_stiffness(&self) -> f64 {
        self.material.youngs_modulus * PI * self.radius.powi(4) / 4.0
    }

    /// Mass per length `mu`, kg/m.
    #[must_use]
    pub fn mass_per_length(&self) -> f64 {
        self.material.density * PI * self.radius * self.radius
    }

    /// The Euler-Bernoulli answer of the mode (m, Hz or rad).
    #[must_use]
    pub fn reference(&self) -> f64 {
        let (l, ei, mu) = (
            self.length,
            self.bending_stiffness(),
            self.mass_per_length(),
        );
        match self.mode {
            CantileverMode::Sag => mu * self.gravity * l.powi(4) / (8.0 * ei),
            CantileverMode::TipLoad => self.tip_force * l.powi(3) / (3.0 * ei),
            CantileverMode::Freq => BETA1_L * BETA1_L / (2.0 * PI * l * l) * (ei / mu).sqrt(),
            CantileverMode::Twist => {
                let gj = self.material.shear_modulus() * PI * self.radius.powi(4) / 2.0;
                self.tip_torque * l / gj
            }
        }
    }
}

/// What a cantilever run measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CantileverResult {
    /// Mode name.
    pub mode: String,
    /// Integrator name.
    pub integrator: String,
    /// Number of prisms.
    pub elements: usize,
    /// Requested time step, s.
    pub dt: f64,
    /// Substep actually integrated, s.
    pub substep_dt: f64,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Wall time of the integration loop, s.
    pub wall_s: f64,
    /// Wall seconds per simulated second.
    pub wall_per_sim_s: f64,
    /// Measured value (m, Hz or rad).
    pub value: f64,
    /// Euler-Bernoulli reference (same unit).
    pub reference: f64,
    /// `(value - reference) / reference`.
    pub rel_error: f64,
    /// Tip speed at the end, m/s (how well a static mode settled).
    pub final_tip_speed: f64,
    /// `freq` only: damping ratio of the free vibration
    /// ([`damping_ratio_from_motion`] of the tip's motion at every step);
    /// with no material damping, the integrator's numerical damping.
    pub damping_ratio: Option<f64>,
}

/// The damping ratio of a free vibration of angular frequency `omega`
/// (rad/s) from its samples `(t, w, w')`: the amplitude `A = sqrt(w^2 +
/// (w' / omega)^2)`, constant for an undamped harmonic motion whatever its
/// phase, decays as `exp(-sigma t)`; `sigma` is the least-squares slope of
/// `-ln A` over `t`, and the ratio `s / sqrt(1 + s^2)` with `s = sigma /
/// omega` (the logarithmic decrement `delta = 2 pi s` of every step, where
/// peaks sampled a few times a period would miss their tops by up to `1 -
/// cos(pi / samples)`, 29 % at four samples). `None` with fewer than two
/// samples or a zero amplitude.
#[must_use]
pub fn damping_ratio_from_motion(samples: &[(f64, f64, f64)], omega: f64) -> Option<f64> {
    if samples.len() < 2 || omega.is_nan() || omega <= 0.0 {
        return None;
    }
    let n = samples.len() as f64;
    let mut points = Vec::with_capacity(samples.len());
    for &(t, w, rate) in samples {
        let a = w.hypot(rate / omega);
        if a.is_nan() || a <= 0.0 {
            return None;
        }
        points.push((t, a.ln()));
    }
    let t_mean = points.iter().map(|p| p.0).sum::<f64>() / n;
    let y_mean = points.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut sty, mut stt) = (0.0, 0.0);
    for &(t, y) in &points {
        sty += (t - t_mean) * (y - y_mean);
        stt += (t - t_mean) * (t - t_mean);
    }
    if stt <= 0.0 {
        return None;
    }
    let s = -(sty / stt) / omega;
    Some(s / (1.0 + s * s).sqrt())
}

/// Builds the cantilever rod system of a configuration.
pub fn build_cantilever(cfg: &CantileverConfig) -> Result<(RodSystem, RingId), RodError> {
    if !(2..=100_000).contains(&cfg.elements) {
        return Err(RodError::InvalidParameter(ParamError::new(
            "elements",
            cfg.elements as f64,
            "2 to 100000",
        )));
    }
    for (field, v) in [
        ("sim_time", cfg.sim_time),
        ("dt", cfg.dt),
        ("length", cfg.length),
        ("radius", cfg.radius),
    ] {
        crate::rod::material::positive(field, v)?;
    }
    if cfg.sim_time / cfg.dt > MAX_BENCH_STEPS {
        return Err(RodError::InvalidParameter(ParamError::new(
            "sim_time",
            cfg.sim_time,
            "at most 1e8 steps of dt",
        )));
    }
    let gravity = match cfg.mode {
        CantileverMode::Sag => DVec3::new(0.0, 0.0, -cfg.gravity),
        _ => DVec3::ZERO,
    };
    let params = RodParams {
        gravity,
        integrator: cfg.integrator,
        back_spring_ratio: cfg.back_spring_ratio,
        auto_substep: cfg.auto_substep,
        ..RodParams::default()
    };
    let mut sys = RodSystem::new(params)?;
    let spec = RodSpec::straight(
        DVec3::ZERO,
        DVec3::X * cfg.length,
        cfg.elements,
        cfg.radius,
        cfg.material.clone(),
    );
    let rod = sys.add_rod(spec)?;
    let tip = *sys.rod(rod)?.rings.last().expect("a rod has rings");
    Ok((sys, tip))
}

/// Places the cantilever of `cfg` in the first Euler-Bernoulli mode shape
/// `A phi(x) / phi(L)` (deflection along +z, rings rotated with the
/// slope), at rest.
pub fn set_first_mode_shape(sys: &mut RodSystem, cfg: &CantileverConfig) -> Result<(), RodError> {
    let l = cfg.length;
    let beta = BETA1_L / l;
    let sigma = (BETA1_L.cosh() + BETA1_L.cos()) / (BETA1_L.sinh() + BETA1_L.sin());
    let phi = |x: f64| {
        (beta * x).cosh() - (beta * x).cos() - sigma * ((beta * x).sinh() - (beta * x).sin())
    };
    let dphi = |x: f64| {
        beta * ((beta * x).sinh() + (beta * x).sin()
            - sigma * ((beta * x).cosh() - (beta * x).cos()))
    };
    let scale = cfg.amplitude / phi(l);
    let rest = sys.rest_positions().to_vec();
    let mut x = sys.positions().to_vec();
    let rod = sys.rod(crate::rod::RodId(0))?.clone();
    for (i, ring) in rod.rings.iter().enumerate() {
        let s = rod.skeleton[i].x;
        let centre = rod.skeleton[i];
        let w = scale * phi(s);
        let theta = scale * dphi(s);
        let q = DQuat::from_rotation_y(-theta);
        for node in sys.ring_nodes(*ring)? {
            let j = node.0 as usize;
            x[j] = centre + DVec3::Z * w + q * (rest[j] - centre);
        }
    }
    let v = vec![DVec3::ZERO; x.len()];
    sys.set_state(&x, &v)
}

/// Rotation angle of a ring about +x since its rest pose, rad.
fn twist_angle(sys: &RodSystem, ring: RingId) -> Result<f64, RodError> {
    let now = sys.ring_frame(ring)?;
    let rest = sys.ring_rest_frame(ring)?;
    // Swing-twist decomposition: the twist part of `rel` about x.
    let rel = now.rotation * rest.rotation.inverse();
    Ok(2.0 * rel.x.atan2(rel.w))
}

/// Runs the cantilever benchmark.
pub fn run_cantilever(cfg: &CantileverConfig) -> Result<CantileverResult, RodError> {
    let (mut sys, tip) = build_cantilever(cfg)?;
    if cfg.mode == CantileverMode::Freq {
        set_first_mode_shape(&mut sys, cfg)?;
    }
    let tip_rest = sys.ring_rest_frame(tip)?.origin;
    let steps = (cfg.sim_time / cfg.dt).round().max(1.0) as usize;
    let mut crossings: Vec<f64> = Vec::new();
    let mut prev_w = sys.ring_frame(tip)?.origin.z - tip_rest.z;
    // The tip's motion at every step: (t, w, w').
    let tip_nodes = sys.ring_nodes(tip)?;
    let tip_rate = |sys: &RodSystem| {
        tip_nodes
            .iter()
            .map(|n| sys.velocities()[n.0 as usize].z)
            .sum::<f64>()
            / tip_nodes.len() as f64
    };
    let mut motion: Vec<(f64, f64, f64)> = vec![(sys.time(), prev_w, tip_rate(&sys))];
    let mut substep_dt = cfg.dt;
    let start = Instant::now();
    for _ in 0..steps {
        match cfg.mode {
            CantileverMode::TipLoad => {
                sys.apply_ring_force(tip, DVec3::new(0.0, 0.0, -cfg.tip_force))?
            }
            CantileverMode::Twist => sys.apply_ring_torque(tip, DVec3::X * cfg.tip_torque)?,
            CantileverMode::Sag | CantileverMode::Freq => {}
        }
        let t0 = sys.time();
        let stats = sys.step(cfg.dt)?;
        substep_dt = stats.substep_dt;
        if cfg.mode == CantileverMode::Freq {
            let w = sys.ring_frame(tip)?.origin.z - tip_rest.z;
            if prev_w < 0.0 && w >= 0.0 {
                crossings.push(t0 + cfg.dt * (-prev_w) / (w - prev_w));
            }
            motion.push((sys.time(), w, tip_rate(&sys)));
            prev_w = w;
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let reference = cfg.reference();
    let value = match cfg.mode {
        CantileverMode::Sag | CantileverMode::TipLoad => {
            -(sys.ring_frame(tip)?.origin.z - tip_rest.z)
        }
        CantileverMode::Twist => twist_angle(&sys, tip)?,
        CantileverMode::Freq => {
            if crossings.len() < 2 {
                return Err(RodError::InvalidParameter(ParamError::new(
                    "sim_time",
                    cfg.sim_time,
                    "long enough for two periods of the first mode",
                )));
            }
            (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0])
        }
    };
    let final_tip_speed = tip_nodes
        .iter()
        .map(|n| sys.velocities()[n.0 as usize])
        .sum::<DVec3>()
        .length()
        / 3.0;
    let sim_time = sys.time();
    Ok(CantileverResult {
        mode: cfg.mode.name().to_string(),
        integrator: cfg.integrator.name().to_string(),
        elements: cfg.elements,
        dt: cfg.dt,
        substep_dt,
        sim_time,
        wall_s,
        wall_per_sim_s: wall_s / sim_time,
        value,
        reference,
        rel_error: (value - reference) / reference,
        final_tip_speed,
        damping_ratio: match cfg.mode {
            CantileverMode::Freq => damping_ratio_from_motion(&motion, 2.0 * PI * value),
            _ => None,
        },
    })
}
