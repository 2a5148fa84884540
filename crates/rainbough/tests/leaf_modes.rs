//! The modes of one leaf on its petiole, against the petiole's resolution,
//! and how well a leaf of six unknowns would keep them
//! (docs/rod-model.md, "Petiole resolution").
//!
//! The `single-leaf` scene with the tree's leaf (6 x 3.5 cm), at rest
//! under gravity, linearised as a step does (`RodSystem::step_matrix` at
//! two step sizes gives the stiffness `K` apart from the mass and the
//! dashpots). Its generalized eigenproblem `K x = w^2 M x` is solved three
//! ways, at 3 to 48 petiole points:
//!
//! - **full**: every free node of the twig, the petiole and the leaf;
//! - **rigid leaf**: the leaf's plate (its three nodes and the petiole's
//!   tip ring, joined by stiff links in the model) held rigid, six
//!   unknowns in place of its 18;
//! - **condensed**: the rigid leaf, with the petiole's own nodes condensed
//!   out statically (Guyan reduction; their mass carried by the static
//!   shapes): the leaf is then one rigid body of six unknowns on a joint
//!   whose stiffness is the petiole's.
//!
//! The lowest three modes are the leaf's (the twig's start near 90 Hz).
//! The leaf frame's axes name them: the plate turns about the vein
//! (roll), across the blade (pitch: flapping) or about the blade's normal
//! (yaw). `cargo test --release -p rainbough --test leaf_modes --
//! --nocapture` prints the table.

use std::sync::OnceLock;

use faer::linalg::solvers::Solve;
use faer::{Mat, Par, Side};
use glam::{DMat3, DVec3};
use rainbough::rod::StepMatrix;
use rainbough::scene::builtin::builtin;
use rainbough::world::{LeafId, World};

/// The symmetric matrix of a step matrix's upper block triangle.
fn dense(a: &StepMatrix) -> Mat<f64> {
    let n = a.nodes.len();
    let mut out = Mat::<f64>::zeros(3 * n, 3 * n);
    for j in 0..n {
        for p in a.col_ptr[j]..a.col_ptr[j + 1] {
            let (i, b): (usize, DMat3) = (a.row_index[p], a.blocks[p]);
            for r in 0..3 {
                for c in 0..3 {
                    out[(3 * i + r, 3 * j + c)] = b.col(c)[r];
                    out[(3 * j + c, 3 * i + r)] = b.col(c)[r];
                }
            }
        }
    }
    out
}

fn symmetric(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

fn rows_cols(a: &Mat<f64>, rows: &[usize], cols: &[usize]) -> Mat<f64> {
    Mat::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// The lowest modes of `K x = w^2 M x`: frequencies (Hz) and shapes, from
/// the largest eigenvalues of `L^T K^-1 L` (`M = L L^T`), so that the
/// stiff modes (the plate's links, the rings) do not round the low ones:
/// from `L^-1 K L^-T`, faer's shapes of the low modes came out wrong at 24
/// and 48 points while its eigenvalues alone agreed.
fn modes(k: &Mat<f64>, m: &Mat<f64>, count: usize) -> Vec<(f64, Vec<f64>)> {
    let l = m.llt(Side::Lower).expect("a positive mass matrix");
    let l = l.L().to_owned();
    let x = k
        .llt(Side::Lower)
        .expect("a positive stiffness: the twig is clamped")
        .solve(&l);
    let c = symmetric(&(l.transpose() * &x));
    let eig = c
        .self_adjoint_eigen(Side::Lower)
        .expect("an eigendecomposition");
    let n = c.nrows();
    // Nondecreasing: the lowest frequencies are last.
    let mut shapes = eig.U().to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        shapes.as_mut(),
        Par::Seq,
    );
    (0..count)
        .map(|q| {
            let col = n - 1 - q;
            let f = (1.0 / eig.S()[col]).sqrt() / (2.0 * std::f64::consts::PI);
            (f, (0..n).map(|i| shapes[(i, col)]).collect())
        })
        .collect()
}

/// One petiole resolution's modes, lowest first: the leaf's three, then
/// the twig's first.
struct Study {
    blocks: usize,
    full: Vec<f64>,
    rigid: Vec<f64>,
    condensed: Vec<f64>,
    /// Per mode: the plate's turn in the leaf frame (roll, pitch, yaw),
    /// unit length.
    turns: Vec<DVec3>,
}

fn study(points: usize) -> Study {
    let mut scene = builtin("single-leaf").expect("a built-in scene");
    scene.rain.enabled = false;
    scene.branch.petioles.points = points;
    scene.leaves[0].length = 0.06;
    scene.leaves[0].width = 0.035;
    let world = World::build(&scene, "single-leaf").expect("the scene builds");
    let mut rods = world.rods.clone();
    // A = M + c D + c^2 K at two c: K from the difference.
    let (c1, c2) = (1e-3, 2e-3);
    let (a1, a2) = (rods.step_matrix(c1), rods.step_matrix(c2));
    let nodes = a1.nodes.clone();
    let n = nodes.len();
    let masses = rods.masses().to_vec();
    let m = Mat::from_fn(3 * n, 3 * n, |i, j| {
        if i == j { masses[nodes[i / 3]] } else { 0.0 }
    });
    let (d1, d2) = (dense(&a1), dense(&a2));
    let k = symmetric(&Mat::from_fn(3 * n, 3 * n, |i, j| {
        ((d1[(i, j)] - m[(i, j)]) / c1 - (d2[(i, j)] - m[(i, j)]) / c2) / (c1 - c2)
    }));
    // Four modes: the leaf's three and the first of the twig's.
    let full: Vec<f64> = modes(&k, &m, 4).into_iter().map(|(f, _)| f).collect();

    // The plate: the leaf's nodes and its petiole's tip ring.
    let leaf = &world.leaves[LeafId::new(0)];
    let mut plate: Vec<usize> = leaf.nodes.iter().map(|n| n.0 as usize).collect();
    plate.extend(
        rods.ring_nodes(leaf.ring)
            .expect("the leaf's ring")
            .iter()
            .map(|n| n.0 as usize),
    );
    let x = rods.positions();
    let plate_mass: f64 = plate.iter().map(|&i| masses[i]).sum();
    let centre = plate.iter().map(|&i| x[i] * masses[i]).sum::<DVec3>() / plate_mass;
    // Reduced unknowns: every other block's three, then the plate's
    // translation and turn: a node at p moves by u + theta x p.
    let others: Vec<usize> = (0..n).filter(|&b| !plate.contains(&nodes[b])).collect();
    let o = 3 * others.len();
    let mut t = Mat::<f64>::zeros(3 * n, o + 6);
    for (q, &b) in others.iter().enumerate() {
        for d in 0..3 {
            t[(3 * b + d, 3 * q + d)] = 1.0;
        }
    }
    for (b, &node) in nodes.iter().enumerate() {
        if !plate.contains(&node) {
            continue;
        }
        let p = x[node] - centre;
        for d in 0..3 {
            t[(3 * b + d, o + d)] = 1.0;
        }
        for (e, axis) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
            let v = axis.cross(p);
            for d in 0..3 {
                t[(3 * b + d, o + 3 + e)] = v[d];
            }
        }
    }
    let kr = symmetric(&(t.transpose() * &k * &t));
    let mr = symmetric(&(t.transpose() * &m * &t));
    let rigid_modes = modes(&kr, &mr, 4);
    let rotation = leaf.rest_frame.rotation.inverse();
    let turns = rigid_modes
        .iter()
        .map(|(_, v)| {
            let turn = DVec3::new(v[o + 3], v[o + 4], v[o + 5]);
            (rotation * turn).normalize()
        })
        .collect();
    let rigid = rigid_modes.into_iter().map(|(f, _)| f).collect();

    // Guyan: the petiole's own nodes (its rings after the twig's) follow
    // the rest statically, x_i = -K_ii^-1 K_ib x_b.
    let petiole = world.leaves.petiole(LeafId::new(0));
    let own: Vec<usize> = rods.rod(petiole).expect("the petiole").rings[1..]
        .iter()
        .flat_map(|r| rods.ring_nodes(*r).expect("a petiole ring"))
        .map(|n| n.0 as usize)
        .filter(|i| !plate.contains(i))
        .collect();
    let inner: Vec<usize> = others
        .iter()
        .enumerate()
        .filter(|(_, b)| own.contains(&nodes[**b]))
        .flat_map(|(q, _)| (0..3).map(move |d| 3 * q + d))
        .collect();
    let keep: Vec<usize> = (0..o + 6).filter(|i| !inner.contains(i)).collect();
    let kii = rows_cols(&kr, &inner, &inner);
    let kib = rows_cols(&kr, &inner, &keep);
    let s = kii.partial_piv_lu().solve(&kib);
    let kc = symmetric(&(rows_cols(&kr, &keep, &keep) - kib.transpose() * &s));
    let mib = rows_cols(&mr, &inner, &keep);
    let mc = symmetric(
        &(rows_cols(&mr, &keep, &keep) - s.transpose() * &mib - mib.transpose() * &s
            + s.transpose() * rows_cols(&mr, &inner, &inner) * &s),
    );
    let condensed = modes(&kc, &mc, 4).into_iter().map(|(f, _)| f).collect();
    let petiole_blocks = own.len() + plate.len();
    Study {
        blocks: petiole_blocks,
        full,
        rigid,
        condensed,
        turns,
    }
}

/// Petiole resolutions studied; the last is the reference.
const RESOLUTIONS: [usize; 7] = [3, 4, 6, 8, 12, 24, 48];

fn studies() -> &'static [Study] {
    static STUDIES: OnceLock<Vec<Study>> = OnceLock::new();
    STUDIES.get_or_init(|| {
        let studies: Vec<Study> = RESOLUTIONS.iter().map(|&p| study(p)).collect();
        print_table(&studies);
        studies
    })
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}

fn print_table(studies: &[Study]) {
    let finest = &studies[studies.len() - 1];
    let last = RESOLUTIONS[RESOLUTIONS.len() - 1];
    println!("The tree's leaf (6 x 3.5 cm) on the single-leaf twig; modes in Hz.");
    for (q, turn) in finest.turns.iter().enumerate() {
        println!(
            "mode {}: the plate turns about (roll {:+.2}, pitch {:+.2}, yaw {:+.2}) at {last} points",
            q + 1,
            turn.x,
            turn.y,
            turn.z,
        );
    }
    println!(
        "| petiole points | blocks a leaf | full: modes 1, 2, 3 | against {last} points | rigid leaf | condensed (6 unknowns) | condensed against full |"
    );
    println!("|---|---|---|---|---|---|---|");
    let list = |v: &[f64]| {
        v[..3]
            .iter()
            .map(|f| format!("{f:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let against = |v: &[f64], w: &[f64]| {
        v[..3]
            .iter()
            .zip(w)
            .map(|(a, b)| format!("{:+.2} %", pct(*a, *b)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (p, s) in RESOLUTIONS.iter().zip(studies) {
        println!(
            "| {p} | {} | {} | {} | {} | {} | {} |",
            s.blocks,
            list(&s.full),
            against(&s.full, &finest.full),
            list(&s.rigid),
            list(&s.condensed),
            against(&s.condensed, &s.full)
        );
    }
}

/// How far the leaf's modes on the tree's 4-point petiole may be from
/// the 48-point reference, %: the 6.5 % of end rings square to their last
/// chord is outside it, the measured 1.8 % inside.
const FOUR_POINTS_TOLERANCE: f64 = 2.0;

/// The reference's own error, % (an estimate: 24 points are within 0.13 %
/// of 48), which the convergence must reach.
const REFERENCE_ERROR: f64 = 0.2;

/// How far one rigid body on the condensed petiole may be from the same
/// petiole in full, %, from 4 points up (0.35 % measured at 4, 0.16 %
/// from 6 up).
const CONDENSED_TOLERANCE: f64 = 0.5;

/// How far the condensation may move the rigid leaf's modes, %: the
/// petiole's inertia along its static shapes is nearly all of its inertia
/// (under 0.0001 % measured).
const CONDENSATION_TOLERANCE: f64 = 0.01;

#[test]
fn the_three_lowest_modes_are_the_leaf_s_and_pair_across_resolutions() {
    let studies = studies();
    let finest = &studies[studies.len() - 1];
    for (p, s) in RESOLUTIONS.iter().zip(studies) {
        // The twig's first mode, near 90 Hz, is far above the leaf's.
        assert!(
            s.full[3] > 3.0 * s.full[2],
            "{p} points: a fourth mode at {:.1} Hz, the third at {:.1}",
            s.full[3],
            s.full[2]
        );
        // Each mode turns the plate as the reference's mode of the same
        // rank does, so comparing by rank compares like with like.
        if *p >= 4 {
            for q in 0..3 {
                let cos = s.turns[q].dot(finest.turns[q]).abs();
                assert!(
                    cos >= 0.9,
                    "{p} points, mode {}: the plate turns about {:?}, at 48 points about {:?}",
                    q + 1,
                    s.turns[q],
                    finest.turns[q]
                );
            }
        }
    }
}

#[test]
fn a_four_point_petiole_keeps_the_tree_leaf_s_three_modes_within_2_percent() {
    // The reference is the same leaf on a 48-point petiole. Before the
    // rods' end rings followed the curve's tangent, the sideways swing was
    // 6.5 % high and the roll 5.8 % low at 4 points (the leaf hung along
    // its last chord).
    let studies = studies();
    let finest = &studies[studies.len() - 1];
    let at = |p: usize| &studies[RESOLUTIONS.iter().position(|&r| r == p).unwrap()];
    for q in 0..3 {
        let (f, reference) = (at(4).full[q], finest.full[q]);
        let error = pct(f, reference);
        assert!(
            error.abs() <= FOUR_POINTS_TOLERANCE,
            "mode {}: {f:.3} Hz at 4 points against {reference:.3} at 48 ({error:+.2} %)",
            q + 1
        );
    }
    // And every mode's error shrinks as the petiole is refined, past 3
    // points, down to the reference's own.
    for q in 0..3 {
        let errors: Vec<f64> = studies[1..studies.len() - 1]
            .iter()
            .map(|s| pct(s.full[q], finest.full[q]).abs())
            .collect();
        assert!(
            errors.windows(2).all(|w| w[1] < w[0]) && errors[errors.len() - 1] <= REFERENCE_ERROR,
            "mode {}: errors {errors:?} % at {:?} points",
            q + 1,
            &RESOLUTIONS[1..RESOLUTIONS.len() - 1]
        );
    }
}

#[test]
fn one_rigid_body_on_the_condensed_petiole_rings_as_the_full_petiole() {
    // The premise of a leaf of six unknowns: held rigid and on its
    // petiole condensed statically, the leaf keeps the three modes of the
    // same petiole in full, from 4 points up.
    for (p, s) in RESOLUTIONS.iter().zip(studies()).skip(1) {
        for q in 0..3 {
            let error = pct(s.condensed[q], s.full[q]);
            assert!(
                error.abs() <= CONDENSED_TOLERANCE,
                "{p} points, mode {}: condensed {:.3} Hz against {:.3} in full ({error:+.2} %)",
                q + 1,
                s.condensed[q],
                s.full[q]
            );
            let moved = pct(s.condensed[q], s.rigid[q]);
            assert!(
                moved.abs() <= CONDENSATION_TOLERANCE,
                "{p} points, mode {}: condensed {:.5} Hz against {:.5} rigid ({moved:+.4} %)",
                q + 1,
                s.condensed[q],
                s.rigid[q]
            );
        }
    }
}
