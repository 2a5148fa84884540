//! The block LDL^T against a dense solve, across builds and thread
//! counts, and on a matrix that is not positive definite.

use super::*;

/// Upper block triangle, block CSC, of a dense symmetric matrix of
/// `3 n` rows.
fn csc_upper(a: &[Vec<f64>]) -> (Vec<usize>, Vec<usize>, Vec<DMat3>) {
    let n = a.len() / 3;
    let block = |i: usize, j: usize| {
        DMat3::from_cols_array_2d(&std::array::from_fn(|c| {
            std::array::from_fn(|r| a[3 * i + r][3 * j + c])
        }))
    };
    let (mut bp, mut bi, mut bx) = (vec![0], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            let m = block(i, j);
            if m != DMat3::ZERO {
                bi.push(i);
                bx.push(m);
            }
        }
        bp.push(bi.len());
    }
    (bp, bi, bx)
}

#[test]
fn solves_a_sparse_spd_system() {
    // A 1D Laplacian over 3 n unknowns plus a long-range coupling:
    // exercises fill-in and full 3 x 3 blocks.
    let n = 12;
    let m = 3 * n;
    let mut a = vec![vec![0.0; m]; m];
    for i in 0..m {
        a[i][i] = 4.0;
        if i + 1 < m {
            a[i][i + 1] = -1.0;
            a[i + 1][i] = -1.0;
        }
        if i + 4 < m {
            a[i][i + 4] = 0.3;
            a[i + 4][i] = 0.3;
        }
    }
    a[0][m - 1] = 0.5;
    a[m - 1][0] = 0.5;
    let (bp, bi, bx) = csc_upper(&a);
    let mut ldl = BlockLdl::symbolic(n, &bp, &bi);
    ldl.factor(&bp, &bi, &bx).unwrap();
    let x_true: Vec<f64> = (0..m).map(|i| (i as f64).sin() + 0.3).collect();
    let b: Vec<f64> = (0..m)
        .map(|i| (0..m).map(|j| a[i][j] * x_true[j]).sum())
        .collect();
    let mut b: Vec<DVec3> = b.chunks(3).map(DVec3::from_slice).collect();
    ldl.solve(&mut b);
    for (k, x) in b.iter().enumerate() {
        for c in 0..3 {
            let t = x_true[3 * k + c];
            assert!((x[c] - t).abs() < 1e-12, "{} vs {t}", x[c]);
        }
    }
}

/// Makes [`wide_vectors`] answer no (results are bit-identical either
/// way, so other tests running meanwhile are only slower).
pub(super) static PORTABLE_ONLY: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// A branched system of `rods` chains of `len` blocks each (a
/// pentadiagonal band in 3 x 3 blocks) hanging from a trunk of `len`
/// blocks, numbered children first, with entries that would show any
/// change in rounding.
fn branched(rods: usize, len: usize) -> (usize, Vec<usize>, Vec<usize>, Vec<DMat3>) {
    let n = (rods + 1) * len;
    let mut cols: Vec<Vec<(usize, DMat3)>> = vec![Vec::new(); n];
    let block = |i: usize, j: usize, diag: bool| {
        let t = (i * 7 + j * 13) as f64;
        let m = DMat3::from_cols_array(&std::array::from_fn(|c| 0.05 * (t + c as f64 * 0.7).sin()));
        let m = m + m.transpose();
        if diag {
            m + DMat3::from_diagonal(DVec3::splat(4.0))
        } else {
            m * 0.3
        }
    };
    let trunk = rods * len;
    for r in 0..=rods {
        for q in 0..len {
            let k = r * len + q;
            for off in [1, 2] {
                if q >= off {
                    cols[k].push((k - off, block(k - off, k, false)));
                }
            }
            cols[k].push((k, block(k, k, true)));
        }
        // A branch's last block couples to a trunk block.
        if r < rods {
            let (last, t) = (r * len + len - 1, trunk + r % len);
            cols[t].push((last, block(last, t, false)));
        }
    }
    let (mut bp, mut bi, mut bx) = (vec![0], vec![], vec![]);
    for c in &mut cols {
        c.sort_by_key(|e| e.0);
        for &(i, m) in c.iter() {
            bi.push(i);
            bx.push(m);
        }
        bp.push(bi.len());
    }
    (n, bp, bi, bx)
}

#[test]
fn the_avx2_build_and_any_thread_count_factor_and_solve_to_the_same_bits() {
    // Large enough to be split into parts factored in parallel.
    let (n, bp, bi, bx) = branched(40, 100);
    assert!(n >= PARALLEL_MIN_BLOCKS);
    let b0: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new((i as f64).sin(), 1.0, (i as f64 * 0.3).cos()))
        .collect();
    let run = |threads: usize, portable: bool| {
        PORTABLE_ONLY.store(portable, std::sync::atomic::Ordering::Relaxed);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = pool.install(|| {
            let mut ldl = BlockLdl::symbolic(n, &bp, &bi);
            ldl.factor(&bp, &bi, &bx).unwrap();
            let mut b = b0.clone();
            ldl.solve(&mut b);
            (ldl, b)
        });
        PORTABLE_ONLY.store(false, std::sync::atomic::Ordering::Relaxed);
        out
    };
    let bits = |(l, b): &(BlockLdl, Vec<DVec3>)| -> Vec<u64> {
        l.lx.iter()
            .map(Block4::from_mat)
            .chain(l.d_inv_t.iter().copied())
            .flat_map(|b| b.0.into_iter().flatten())
            .chain(b.iter().flat_map(|v| v.to_array()))
            .map(f64::to_bits)
            .collect()
    };
    let reference = run(1, true);
    assert!(reference.0.parts.len() > 1, "the system was not split");
    for (threads, portable) in [(1, false), (2, false), (3, true)] {
        assert!(
            bits(&run(threads, portable)) == bits(&reference),
            "{threads} threads, portable {portable}"
        );
    }
    // And the solution solves the system: A x = b to rounding.
    let x = &reference.1;
    let mut ax = vec![DVec3::ZERO; n];
    for j in 0..n {
        for p in bp[j]..bp[j + 1] {
            let i = bi[p];
            ax[i] += bx[p] * x[j];
            if i != j {
                ax[j] += bx[p].transpose() * x[i];
            }
        }
    }
    let worst = ax
        .iter()
        .zip(&b0)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "residual {worst:e}");
}

#[test]
fn rejects_an_indefinite_matrix() {
    let mut a = vec![vec![0.0; 6]; 6];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    a[1][4] = 2.0;
    a[4][1] = 2.0;
    let (bp, bi, bx) = csc_upper(&a);
    let mut ldl = BlockLdl::symbolic(2, &bp, &bi);
    let err = ldl.factor(&bp, &bi, &bx).unwrap_err();
    assert_eq!(err.column, 4);
    assert!(err.pivot < 0.0);
}
