//! Terminal velocity of raindrops and the drag law that reproduces it.
//!
//! Real drops fall at a terminal velocity that depends on their size. Gunn
//! and Kinzer (1949) measured it for drops of 0.1 to 5.8 mm in still air at
//! sea level ([`GUNN_KINZER`]). The drag law here is calibrated on a smooth
//! fit rather than on those points, so that comparing the two is a test:
//!
//! - above 0.55 mm, the fit of Atlas, Srivastava and Sekhon (1973, Rev.
//!   Geophys. Space Phys. 11, 1-35), `v = 9.65 - 10.3 exp(-0.6 D)`, m/s
//!   with D in mm;
//! - below, where that fit falls short (-10 % at 0.3 mm), a straight line
//!   `v = 4.5 (D - 0.04)` through the small drops of the same table (0.1
//!   to 0.5 mm, the regime between Stokes's law and the flattened large
//!   drops where speed grows about linearly with size).
//!
//! The two are blended smoothly between 0.45 and 0.65 mm (a smoothstep in
//! D). Against the table the law is within 2 % from 0.1 to 5.8 mm
//! (`rainbough bench terminal-velocity` prints the comparison).
//!
//! The drag itself is quadratic in the speed relative to the air,
//! `a = -k |u| u` with `k = g0 / v_t(D)^2`, `g0` standard gravity: at
//! terminal velocity it balances gravity exactly.

/// Standard gravity, m/s^2: the drag law is calibrated under it.
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Smallest drop diameter the drag law covers, m (0.1 mm: below this is
/// mist).
pub const MIN_DIAMETER: f64 = 0.1e-3;

/// Largest drop diameter the drag law covers, m (8 mm: larger drops break
/// up as they fall).
pub const MAX_DIAMETER: f64 = 8.0e-3;

/// Gunn and Kinzer (1949, J. Meteorol. 6, 243-248), table 2: terminal
/// velocity of water drops in still air at 1013 hPa and 20 C, as
/// (diameter mm, velocity m/s).
pub const GUNN_KINZER: [(f64, f64); 34] = [
    (0.1, 0.27),
    (0.2, 0.72),
    (0.3, 1.17),
    (0.4, 1.62),
    (0.5, 2.06),
    (0.6, 2.47),
    (0.7, 2.87),
    (0.8, 3.27),
    (0.9, 3.67),
    (1.0, 4.03),
    (1.2, 4.64),
    (1.4, 5.17),
    (1.6, 5.65),
    (1.8, 6.09),
    (2.0, 6.49),
    (2.2, 6.90),
    (2.4, 7.27),
    (2.6, 7.57),
    (2.8, 7.82),
    (3.0, 8.06),
    (3.2, 8.26),
    (3.4, 8.44),
    (3.6, 8.60),
    (3.8, 8.72),
    (4.0, 8.83),
    (4.2, 8.92),
    (4.4, 8.98),
    (4.6, 9.03),
    (4.8, 9.07),
    (5.0, 9.09),
    (5.2, 9.12),
    (5.4, 9.14),
    (5.6, 9.16),
    (5.8, 9.17),
];

/// Terminal velocity of a drop of diameter `d` (m) in still air, m/s, from
/// the fit the drag law is calibrated on (module docs). Diameters outside
/// [`MIN_DIAMETER`, `MAX_DIAMETER`] are clamped into it.
#[must_use]
pub fn terminal_velocity(d: f64) -> f64 {
    let mm = d.clamp(MIN_DIAMETER, MAX_DIAMETER) * 1e3;
    let large = 9.65 - 10.3 * (-0.6 * mm).exp();
    let small = 4.5 * (mm - 0.04);
    let s = ((mm - 0.45) / 0.2).clamp(0.0, 1.0);
    let s = s * s * (3.0 - 2.0 * s);
    (1.0 - s) * small + s * large
}

/// Gunn and Kinzer's terminal velocity at diameter `d` (m), linearly
/// interpolated in their table; none outside 0.1 to 5.8 mm.
#[must_use]
pub fn gunn_kinzer(d: f64) -> Option<f64> {
    let mm = d * 1e3;
    let (first, last) = (GUNN_KINZER[0], GUNN_KINZER[GUNN_KINZER.len() - 1]);
    if !(first.0 - 1e-9..=last.0 + 1e-9).contains(&mm) {
        return None;
    }
    for w in GUNN_KINZER.windows(2) {
        let ((d0, v0), (d1, v1)) = (w[0], w[1]);
        if mm <= d1 + 1e-9 {
            let t = ((mm - d0) / (d1 - d0)).clamp(0.0, 1.0);
            return Some(v0 + t * (v1 - v0));
        }
    }
    Some(last.1)
}

/// The coefficient `k` of the drag acceleration `-k |u| u`, 1/m, for a
/// drop of diameter `d` (m).
#[must_use]
pub fn drag_coefficient(d: f64) -> f64 {
    let v = terminal_velocity(d);
    STANDARD_GRAVITY / (v * v)
}

/// Advances a drop's velocity `v` (m/s) by `dt` under gravity `g` and drag
/// `k` (see [`drag_coefficient`]) relative to the wind `w`.
///
/// The drag is taken implicitly in the relative velocity `u = v - w` with
/// its magnitude from the start of the step, `u' = (u + g dt) / (1 + k |u|
/// dt)`: stable at any step, and its fixed point is the exact terminal
/// velocity, so a 0.1 mm drop (relaxation time 30 ms) is as safe at a frame
/// step of 1/30 s as a 5 mm one.
#[must_use]
pub fn advance_velocity(
    v: glam::DVec3,
    w: glam::DVec3,
    g: glam::DVec3,
    k: f64,
    dt: f64,
) -> glam::DVec3 {
    let u = v - w;
    w + (u + g * dt) / (1.0 + k * u.length() * dt)
}

/// Advances a drop's velocity `v` by `dt` under drag model "none" (the
/// paper's): gravity `g` alone along the vertical; across it the drop goes
/// with the air, taking up `wind_change`, the change of the wind over the
/// step, so that its fall direction follows the gusts. With no drag law
/// there is no relaxation toward the wind: a drop keeps the sideways speed
/// it had, the wind's at its birth (spawned or let go by a leaf, see
/// [`Rain::release`](super::Rain::release)) or the one it was given.
#[must_use]
pub fn advance_without_drag(
    v: glam::DVec3,
    wind_change: glam::DVec3,
    g: glam::DVec3,
    dt: f64,
) -> glam::DVec3 {
    v + g * dt + across(wind_change, g)
}

/// The part of `w` across gravity `g` (all of it without gravity).
#[must_use]
pub fn across(w: glam::DVec3, g: glam::DVec3) -> glam::DVec3 {
    let down = g.normalize_or_zero();
    w - w.dot(down) * down
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_matches_gunn_kinzer_within_two_percent() {
        // Gunn and Kinzer (1949) table 2 against the calibration fit.
        let mut worst: f64 = 0.0;
        for (mm, v) in GUNN_KINZER {
            let err = terminal_velocity(mm * 1e-3) / v - 1.0;
            worst = worst.max(err.abs());
        }
        eprintln!("largest deviation from Gunn-Kinzer: {:.2} %", worst * 100.0);
        assert!(worst < 0.02, "{worst}");
    }

    #[test]
    fn without_drag_a_drop_falls_freely_and_follows_a_gust() {
        // Falling across a gust that turns the wind from (3, -1) to (5, 1)
        // m/s: the drop's sideways velocity changes by the wind's change,
        // exactly, and its fall is free (g t after 1 s at 1/30 s steps).
        let g = glam::DVec3::new(0.0, 0.0, -9.81);
        let mut v = glam::DVec3::new(3.0, -1.0, 0.0);
        for k in 0..30 {
            let change = if k == 10 {
                glam::DVec3::new(2.0, 2.0, 0.7)
            } else {
                glam::DVec3::ZERO
            };
            v = advance_without_drag(v, change, g, 1.0 / 30.0);
        }
        assert_eq!((v.x, v.y), (5.0, 1.0));
        assert!((v.z + 9.81).abs() < 1e-12, "{v}");
    }

    #[test]
    fn with_drag_a_falling_drop_takes_up_the_wind() {
        // A 2 mm drop at its terminal fall meets a 3 m/s wind: its sideways
        // speed relative to the air decays as exp(-t / tau), tau = 1 / (k
        // v_t) = v_t / g = 0.66 s (the drag law linearised about the
        // fall), so after 3 s it lags the wind by e^-4.5 = 1.1 % (1.2 %
        // after the implicit update's 90 steps, 1 / (1 + dt / tau)^90).
        let g = glam::DVec3::new(0.0, 0.0, -9.81);
        let w = glam::DVec3::new(3.0, 0.0, 0.0);
        let k = drag_coefficient(2e-3);
        let mut v = glam::DVec3::new(0.0, 0.0, -terminal_velocity(2e-3));
        for _ in 0..90 {
            v = advance_velocity(v, w, g, k, 1.0 / 30.0);
        }
        eprintln!("after 3 s: {v}");
        let lag = 1.0 - v.x / 3.0;
        let expected = (1.0f64 + 1.0 / 30.0 / (terminal_velocity(2e-3) / 9.81)).powi(-90);
        assert!(
            (lag - expected).abs() < 0.1 * expected,
            "{lag} vs {expected}"
        );
        assert!((-v.z / terminal_velocity(2e-3) - 1.0).abs() < 0.02, "{v}");
    }

    #[test]
    fn the_implicit_update_settles_on_the_terminal_velocity() {
        let g = glam::DVec3::new(0.0, 0.0, -9.81);
        for d in [0.1e-3, 1e-3, 5e-3] {
            let k = drag_coefficient(d);
            let mut v = glam::DVec3::ZERO;
            for _ in 0..3000 {
                v = advance_velocity(v, glam::DVec3::ZERO, g, k, 1.0 / 30.0);
            }
            let expected = (9.81 / k).sqrt();
            assert!((v.length() / expected - 1.0).abs() < 1e-12, "{d}");
        }
    }
}
