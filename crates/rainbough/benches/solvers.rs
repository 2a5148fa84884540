//! The sparse solve of the implicit rod steps: rainbough's block LDL^T
//! (`rainbough::rod::BlockLdl`, the elimination order of the rods'
//! numbering, 3 x 3 blocks) against faer's sparse LDL^T (simplicial or
//! supernodal as faer chooses; with its approximate minimum degree
//! ordering, and with rainbough's order), each a factorisation and one
//! solve, on the matrices a ROS34 step of `table1-2` and of the tree at
//! 1000 and 10,000 leaves factors. The symbolic analyses are done once,
//! outside the timings, as the rods do them once per scene. Names give the
//! threads. `cargo bench -p rainbough --bench solvers` measures them;
//! `cargo test --benches` runs each once. Either first checks every
//! solver's solution: its componentwise backward error (each row's
//! residual over that row of `|A| |x|`) at most 1e-10.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use glam::DVec3;
use rainbough::bench::speed::{configure, tree_scene};
use rainbough::rod::integrate::ROS34_GAMMA;
use rainbough::rod::{BlockLdl, StepMatrix};
use rainbough::scene::builtin::builtin;
use rainbough::world::World;

/// The matrix of a ROS34 step of the scene after half a second of rain,
/// and a right-hand side.
fn step_matrix(name: &str, leaves: usize) -> (StepMatrix, Vec<DVec3>) {
    let mut scene = if name == "tree" {
        tree_scene(leaves).expect("the tree builds")
    } else {
        builtin(name).expect("a built-in scene")
    };
    configure(&mut scene, 128, 200.0);
    let mut world = World::build(&scene, name).expect("the scene builds");
    let frames = (0.5 / world.params.frame_dt).round() as usize;
    for _ in 0..frames {
        world.step_frame().expect("the scene runs");
    }
    let h = world.params.frame_dt / world.params.steps_per_frame as f64;
    let matrix = world.rods.step_matrix(ROS34_GAMMA * h);
    // A smooth right-hand side of order one, the same on every run.
    let rhs = (0..matrix.nodes.len())
        .map(|k| {
            let t = k as f64;
            DVec3::new((0.37 * t).sin(), (0.61 * t).cos(), (0.13 * t).sin())
        })
        .collect();
    (matrix, rhs)
}

/// The matrix's upper triangle in scalar compressed sparse columns.
fn scalar_upper(m: &StepMatrix) -> SparseColMat<usize, f64> {
    let n = m.nodes.len();
    let (mut col_ptr, mut rows, mut values) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for q in 0..3 {
            for p in m.col_ptr[j]..m.col_ptr[j + 1] {
                let i = m.row_index[p];
                let block = m.blocks[p];
                for r in 0..3 {
                    if i < j || r <= q {
                        rows.push(3 * i + r);
                        values.push(block.col(q)[r]);
                    }
                }
            }
            col_ptr.push(rows.len());
        }
    }
    let symbolic = SymbolicSparseColMat::new_checked(3 * n, 3 * n, col_ptr, None, rows);
    SparseColMat::new(symbolic, values)
}

/// `A x` for the symmetric block matrix given by its upper triangle,
/// each block taken through `map` first.
fn product(m: &StepMatrix, x: &[DVec3], map: impl Fn(glam::DMat3) -> glam::DMat3) -> Vec<DVec3> {
    let mut y = vec![DVec3::ZERO; x.len()];
    for j in 0..x.len() {
        for p in m.col_ptr[j]..m.col_ptr[j + 1] {
            let i = m.row_index[p];
            let block = map(m.blocks[p]);
            y[i] += block * x[j];
            if i != j {
                y[j] += block.transpose() * x[i];
            }
        }
    }
    y
}

/// Checks that `x` solves `A x = rhs` to working precision: every row's
/// residual below 1e-10 of `(|A| |x|)` in that row, the scale of the
/// terms it sums (a componentwise backward error; the matrix's entries
/// span many decades, from the nodes' masses to the stiff springs').
fn check(m: &StepMatrix, rhs: &[DVec3], x: &[DVec3], solver: &str) {
    let ax = product(m, x, |b| b);
    let abs: Vec<DVec3> = x.iter().map(|v| v.abs()).collect();
    let scale = product(m, &abs, |b| {
        glam::DMat3::from_cols(b.x_axis.abs(), b.y_axis.abs(), b.z_axis.abs())
    });
    let worst = ax
        .iter()
        .zip(rhs)
        .zip(&scale)
        .map(|((a, b), s)| ((*a - *b).abs() / s.max(DVec3::splat(f64::MIN_POSITIVE))).max_element())
        .fold(0.0, f64::max);
    eprintln!("{solver}: componentwise backward error {worst:.1e}");
    assert!(
        worst <= 1e-10,
        "{solver}: componentwise backward error {worst:e}"
    );
}

/// faer's factorisation of `a`, its values and its workspace.
struct Faer {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    buffer: MemBuffer,
    par: Par,
}

impl Faer {
    fn new(a: &SparseColMat<usize, f64>, ordering: SymmetricOrdering<'_, usize>, par: Par) -> Self {
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Upper,
            ordering,
            CholeskySymbolicParams::default(),
        )
        .expect("faer's symbolic analysis");
        let values = vec![0.0; symbolic.len_val()];
        let buffer = MemBuffer::new(StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]));
        Self {
            symbolic,
            values,
            buffer,
            par,
        }
    }

    /// Factors `a` and solves for `rhs` in place.
    fn factor_solve(&mut self, a: &SparseColMat<usize, f64>, rhs: &mut Mat<f64>) {
        self.factor(a);
        self.solve(rhs);
    }

    fn factor(&mut self, a: &SparseColMat<usize, f64>) {
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.values,
                a.as_ref(),
                Side::Upper,
                Default::default(),
                self.par,
                MemStack::new(&mut self.buffer),
                Default::default(),
            )
            .expect("faer's factorisation");
    }

    /// Solves for `rhs` in place with the last factorisation.
    fn solve(&mut self, rhs: &mut Mat<f64>) {
        let ldlt = LdltRef::new(&self.symbolic, &self.values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            rhs.as_mut(),
            self.par,
            MemStack::new(&mut self.buffer),
        );
    }
}

fn solvers(c: &mut Criterion) {
    let mut g = c.benchmark_group("solvers");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .expect("a thread pool");
            (t, pool)
        })
        .collect();
    for (name, leaves) in [("table1-2", 0), ("tree", 1000), ("tree", 10_000)] {
        let label = if leaves > 0 {
            format!("tree_{leaves}_leaves")
        } else {
            name.to_string()
        };
        let (m, rhs) = step_matrix(name, leaves);
        let n = m.nodes.len();
        let a = scalar_upper(&m);
        let rhs_mat = Mat::from_fn(3 * n, 1, |i, _| rhs[i / 3][i % 3]);
        let unknowns = 3 * n;
        for (threads, pool) in &pools {
            let mut ldl = BlockLdl::symbolic(n, &m.col_ptr, &m.row_index);
            let mut x = rhs.clone();
            pool.install(|| {
                ldl.factor(&m.col_ptr, &m.row_index, &m.blocks)
                    .expect("positive definite");
                ldl.solve(&mut x);
            });
            check(
                &m,
                &rhs,
                &x,
                &format!("block LDL^T, {label}, {threads} threads"),
            );
            g.bench_function(
                format!("block_ldl/{label}/{unknowns}_unknowns/{threads}_threads"),
                |b| {
                    pool.install(|| {
                        b.iter(|| {
                            ldl.factor(&m.col_ptr, &m.row_index, &m.blocks)
                                .expect("positive definite");
                            let mut x = rhs.clone();
                            ldl.solve(&mut x);
                            black_box(x)
                        });
                    });
                },
            );
            g.bench_function(
                format!("block_ldl_solve/{label}/{unknowns}_unknowns/{threads}_threads"),
                |b| {
                    pool.install(|| {
                        b.iter(|| {
                            let mut x = rhs.clone();
                            ldl.solve(&mut x);
                            black_box(x)
                        });
                    });
                },
            );
            let par = if *threads == 1 {
                Par::Seq
            } else {
                Par::rayon(*threads)
            };
            for (ordering_name, ordering) in [
                ("amd", SymmetricOrdering::Amd),
                ("rods_order", SymmetricOrdering::Identity),
            ] {
                let mut solver = Faer::new(&a, ordering, par);
                let mut x = rhs_mat.clone();
                pool.install(|| solver.factor_solve(&a, &mut x));
                let x_blocks: Vec<DVec3> = (0..n)
                    .map(|k| DVec3::new(x[(3 * k, 0)], x[(3 * k + 1, 0)], x[(3 * k + 2, 0)]))
                    .collect();
                let nnz = solver.symbolic.len_val();
                check(
                    &m,
                    &rhs,
                    &x_blocks,
                    &format!("faer {ordering_name} ({nnz} values in L)"),
                );
                g.bench_function(
                    format!(
                        "faer_ldlt_{ordering_name}/{label}/{unknowns}_unknowns/{threads}_threads"
                    ),
                    |b| {
                        pool.install(|| {
                            b.iter(|| {
                                let mut x = rhs_mat.clone();
                                solver.factor_solve(&a, &mut x);
                                black_box(x)
                            });
                        });
                    },
                );
                let solve_name = format!(
                    "faer_ldlt_{ordering_name}_solve/{label}/{unknowns}_unknowns/{threads}_threads"
                );
                g.bench_function(solve_name, |b| {
                    pool.install(|| {
                        b.iter(|| {
                            let mut x = rhs_mat.clone();
                            solver.solve(&mut x);
                            black_box(x)
                        });
                    });
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, solvers);
criterion_main!(benches);
