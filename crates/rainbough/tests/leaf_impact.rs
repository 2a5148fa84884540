//! A raindrop hitting a leaf, against the theory of the leaf-raindrop
//! experiments.
//!
//! Gart et al. 2015 ("Droplet impacting a cantilever: a leaf-raindrop
//! system", Phys. Rev. Applied 3, 044019) model the leaf as a one-degree
//! oscillator: the drop's momentum sets the leaf moving at `V = m v / (m +
//! M_eff)`, `M_eff` the leaf's effective mass at the impact point, and the
//! leaf rings at its own frequency `omega` with amplitude `V / omega`. Here
//! `M_eff = k / omega^2` with `k` the static stiffness at the point (a
//! separate static solve) and `omega` the measured ringing, so the check is
//! that the impact hands over the momentum and that the first mode carries
//! the response: the first peak within 10 % of `V / omega`.
//!
//! Bhosale et al. 2020 ("Bending, twisting and flapping leaf upon raindrop
//! impact", Bioinspir. Biomim. 15, 036007): an impact off the midrib
//! twists the leaf about its petiole, more the farther from the midrib.

use glam::{DMat3, DVec3};
use rainbough::collide::impact::RigidPatch;
use rainbough::leaf::blade_point;
use rainbough::rod::{Integrator, NodeId};
use rainbough::scene::builtin::builtin;
use rainbough::water::WATER_DENSITY;
use rainbough::world::{LeafId, World};

/// A 2 mm raindrop at its terminal velocity, 6.5 m/s.
const DIAMETER: f64 = 2e-3;
const SPEED: f64 = 6.5;

fn world() -> World {
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    World::build(&scene, "single-leaf").unwrap()
}

fn patch_nodes(world: &World) -> Vec<NodeId> {
    let leaf = &world.leaves[LeafId(0)];
    let mut nodes = leaf.nodes.to_vec();
    nodes.extend_from_slice(&world.rods.ring_nodes(leaf.ring).unwrap());
    nodes
}

/// The blade point at `s` of the vein and `y` across (m), in world space.
fn impact_point(world: &World, s: f64, y: f64) -> DVec3 {
    let leaf = &world.leaves[LeafId(0)];
    let p = &world.templates[0].params;
    leaf.rest_frame
        .transform_point(blade_point(p, s * p.length, y))
}

/// Where the leaf carries a rest point now.
fn carried(world: &World, rest_point: DVec3) -> DVec3 {
    let leaf = &world.leaves[LeafId(0)];
    let now = leaf.frame(&world.rods);
    now.transform_point(leaf.rest_frame.inverse_transform_point(rest_point))
}

#[test]
fn a_central_impact_rings_the_leaf_with_the_momentum_it_hands_over() {
    let s = 0.7;
    // Static stiffness at the point: 0.1 mN down, settled by backward
    // Euler at 5 ms steps (its damping settles it; the rest is the same).
    let mut w = world();
    let mut params = w.rods.params().clone();
    params.integrator = Integrator::BackwardEuler;
    w.rods.set_params(params).unwrap();
    let p = impact_point(&w, s, 0.0);
    let f = 1e-4;
    for _ in 0..2000 {
        let patch = RigidPatch::new(&w.rods, &patch_nodes(&w)).unwrap().unwrap();
        for (n, share) in patch.shares(carried(&w, p), DVec3::new(0.0, 0.0, -f)) {
            w.rods.apply_force(&[(n, 1.0)], share).unwrap();
        }
        w.rods.step(5e-3).unwrap();
    }
    let deflection = p.z - carried(&w, p).z;
    let k = f / deflection;

    // The impact, then the free ringing at 0.2 ms steps.
    let mut w = world();
    let m = WATER_DENSITY * std::f64::consts::PI / 6.0 * DIAMETER.powi(3);
    let patch = RigidPatch::new(&w.rods, &patch_nodes(&w)).unwrap().unwrap();
    patch
        .apply_impulse(&mut w.rods, p, DVec3::new(0.0, 0.0, -m * SPEED))
        .unwrap();
    let dt = 2e-4;
    let (mut t, mut prev, mut peak) = (0.0, 0.0f64, 0.0f64);
    let mut crossings = Vec::new();
    while t < 1.5 {
        w.rods.step(dt).unwrap();
        t += dt;
        let z = carried(&w, p).z - p.z;
        if crossings.is_empty() {
            peak = peak.max(-z);
        }
        if prev < 0.0 && z >= 0.0 {
            crossings.push(t - dt * z / (z - prev));
        }
        prev = z;
    }
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let omega = 2.0 * std::f64::consts::PI / period;
    let m_eff = k / (omega * omega);
    let v = m * SPEED / (m + m_eff);
    let expected = v / omega;
    eprintln!(
        "k = {k:.4} N/m, f = {:.2} Hz, M_eff = {:.3} g, V = {:.2} mm/s: amplitude {:.4} mm, V / omega {:.4} mm",
        omega / (2.0 * std::f64::consts::PI),
        m_eff * 1e3,
        v * 1e3,
        peak * 1e3,
        expected * 1e3
    );
    assert!((peak / expected - 1.0).abs() < 0.1, "{peak} vs {expected}");
}

/// Kinetic energy of the leaf plate in twist about its vein and in the
/// rest of its motion, just after an impact `y` across the midrib.
fn twist_and_bend(y: f64) -> (f64, f64) {
    let mut w = world();
    let p = impact_point(&w, 0.7, y);
    let m = WATER_DENSITY * std::f64::consts::PI / 6.0 * DIAMETER.powi(3);
    let nodes = patch_nodes(&w);
    let patch = RigidPatch::new(&w.rods, &nodes).unwrap().unwrap();
    patch
        .apply_impulse(&mut w.rods, p, DVec3::new(0.0, 0.0, -m * SPEED))
        .unwrap();
    // The plate's rigid motion right after: linear and angular velocity.
    let (c, v, omega) = patch.rigid_motion(&w.rods);
    let vein = w.leaves[LeafId(0)].rest_frame.rotation * DVec3::X;
    let mut inertia = DMat3::ZERO;
    let mut mass = 0.0;
    for n in &nodes {
        let i = n.0 as usize;
        let (mi, r) = (w.rods.masses()[i], w.rods.positions()[i] - c);
        mass += mi;
        inertia += mi
            * (DMat3::from_diagonal(DVec3::splat(r.length_squared()))
                - DMat3::from_cols(r * r.x, r * r.y, r * r.z));
    }
    let twist_rate = omega.dot(vein);
    let twist = 0.5 * twist_rate * twist_rate * vein.dot(inertia * vein);
    let total = 0.5 * mass * v.length_squared() + 0.5 * omega.dot(inertia * omega);
    (twist, total - twist)
}

#[test]
fn an_off_axis_impact_twists_the_leaf_more_the_farther_from_the_midrib() {
    let half_width = 0.5 * world().templates[0].params.width;
    let mut last = -1.0;
    for share in [0.0, 0.2, 0.4, 0.6] {
        let (twist, bend) = twist_and_bend(share * half_width);
        let ratio = twist / bend;
        eprintln!("impact at {share} of the half width: twist / bending energy {ratio:.4}");
        if share == 0.0 {
            assert!(ratio < 1e-9, "a central impact does not twist: {ratio}");
        } else {
            assert!(ratio > last, "{share}: {ratio} after {last}");
        }
        last = ratio;
    }
}

/// The frequency of a leaf's flapping after a downward poke at its centre,
/// on a petiole of `points` skeleton points, from the upward zero
/// crossings of its centre's height over 1 s at 0.2 ms steps (ROS34, the
/// default: its own error there is below 0.01 %).
fn flapping_hz(points: usize) -> f64 {
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    scene.branch.petioles.points = points;
    let mut w = World::build(&scene, "single-leaf").unwrap();
    let rest = w.leaves[LeafId(0)].frame(&w.rods).origin;
    w.poke(0, DVec3::new(0.0, 0.0, -1e-5)).unwrap();
    let dt = 2e-4;
    let (mut t, mut prev) = (0.0, 0.0f64);
    let mut crossings = Vec::new();
    while t < 1.0 {
        w.rods.step(dt).unwrap();
        t += dt;
        let z = w.leaves[LeafId(0)].frame(&w.rods).origin.z - rest.z;
        if prev < 0.0 && z >= 0.0 {
            crossings.push(t - dt * z / (z - prev));
        }
        prev = z;
    }
    (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0])
}

/// A petiole's `points` set its resolution, not its shape, so the leaf's
/// flapping converges as they grow: a convergence study against the
/// finest petiole here (32 points). Measured since the rods' end rings
/// follow the curve's tangent: 5.377, 5.426, 5.442, 5.449 and 5.460 Hz
/// at 4, 6, 8, 16 and 32 points (5.374, 5.417, 5.433, 5.443 and 5.456
/// before).
/// Before petiole shapes stopped depending on their points (each point
/// turned the petiole down a further 0.08 rad) and their first segment,
/// inside the branch, was made the stiff wood it is, 4 points were 12 %
/// slow and 24 hung straight down.
#[test]
fn a_leaf_rings_at_a_frequency_that_converges_with_its_petioles_points() {
    let f: Vec<f64> = [4, 6, 8, 16, 32].iter().map(|&p| flapping_hz(p)).collect();
    eprintln!("flapping at 4, 6, 8, 16, 32 points: {f:.3?} Hz");
    let error = |i: usize| f[i] / f[4] - 1.0;
    assert!(error(0).abs() < 0.03, "4 points: {:+.4}", error(0));
    for (i, points) in [(1, 6), (2, 8), (3, 16)] {
        assert!(error(i).abs() < 0.01, "{points} points: {:+.4}", error(i));
    }
    // Converging: each refinement closer than the one before.
    for i in 0..3 {
        assert!(error(i + 1).abs() < error(i).abs(), "{f:?}");
    }
}

/// The default leaf's flapping after a downward poke at its centre, under
/// the scene's own damping (Kelvin-Voigt dashpots on every spring), with
/// `integrator` at steps of `dt`: the frequency from the upward zero
/// crossings of its centre's height over 2 s, and the damping ratio from
/// the decay of the peaks of each cycle after the first.
fn flapping_and_damping(integrator: Integrator, dt: f64) -> (f64, f64) {
    let mut scene = builtin("single-leaf").unwrap();
    scene.rain.enabled = false;
    scene.model.integrator = Some(integrator);
    let mut w = World::build(&scene, "single-leaf").unwrap();
    let rest = w.leaves[LeafId(0)].frame(&w.rods).origin;
    w.poke(0, DVec3::new(0.0, 0.0, -1e-5)).unwrap();
    let (mut t, mut prev, mut top) = (0.0, 0.0f64, 0.0f64);
    let (mut crossings, mut peaks) = (Vec::new(), Vec::new());
    while t < 2.0 {
        w.rods.step(dt).unwrap();
        t += dt;
        let z = w.leaves[LeafId(0)].frame(&w.rods).origin.z - rest.z;
        top = top.max(z.abs());
        if prev < 0.0 && z >= 0.0 {
            crossings.push(t - dt * z / (z - prev));
            peaks.push(top);
            top = 0.0;
        }
        prev = z;
    }
    let n = crossings.len();
    let f = (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
    let delta = (peaks[1] / peaks[n - 1]).ln() / (n - 2) as f64;
    (f, delta / (2.0 * std::f64::consts::PI))
}

/// At the step the scenes take (ROS34, 2 steps of a 1/30 s frame) a
/// leaf flaps as it does at 0.2 ms steps: measured 5.489 against 5.426 Hz
/// (+1.2 %) and a damping ratio of 0.036 against 0.030. The implicit
/// systems used to drop the geometric stiffness of every compressed
/// spring, and the petiole's springs hold the leaf up compressed by up to
/// 0.34 % (2.1 % on the tree's): that error of the Jacobian damped this
/// flapping with a ratio of 0.34 at 1/120 s steps (ROS2's 4 steps a
/// frame) and 0.94 at 1/60 s, where the leaf barely rang at all.
#[test]
fn a_leaf_flaps_at_the_scenes_step_as_at_a_fine_one() {
    let (f0, z0) = flapping_and_damping(Integrator::Ros34, 2e-4);
    let (f, z) = flapping_and_damping(Integrator::Ros34, 1.0 / 60.0);
    let (f2, z2) = flapping_and_damping(Integrator::Ros2, 1.0 / 120.0);
    eprintln!(
        "0.2 ms: {f0:.3} Hz, damping {z0:.4}; ros34 at 1/60 s: {f:.3} Hz, {z:.4}; ros2 at 1/120 s: \
         {f2:.3} Hz, {z2:.4}"
    );
    assert!((f / f0 - 1.0).abs() < 0.025, "{f} against {f0}");
    assert!((z - z0).abs() < 0.015, "{z} against {z0}");
    assert!((f2 / f0 - 1.0).abs() < 0.025, "{f2} against {f0}");
    assert!((z2 - z0).abs() < 0.015, "{z2} against {z0}");
}
