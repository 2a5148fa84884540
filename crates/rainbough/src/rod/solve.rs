//! Sparse block LDL^T factorisation of the symmetric matrices of implicit
//! steps.
//!
//! The backward Euler step solves `(M + h D + h^2 K) dv = rhs`, a symmetric
//! positive definite system with the fixed sparsity of the spring graph,
//! in 3 x 3 blocks (one per pair of coupled nodes). The pattern is analysed
//! once (elimination tree and column counts, as in T. A. Davis, "Algorithm
//! 849: a concise sparse Cholesky factorization package", ACM TOMS 31(4),
//! 2005, here over blocks) and each step only refactors the values:
//! `A = L D L^T` with `L` unit block lower triangular and `D` block
//! diagonal. Working on 3 x 3 blocks rather than scalars does the same
//! arithmetic with a ninth of the index work. The caller supplies the
//! elimination order through its numbering: rods are numbered from their
//! tips to their roots and children before parents, so a branched system
//! factors without fill outside each rod's band.
//!
//! The matrix is given as its upper block triangle in compressed sparse
//! column form: block column `j` holds block rows `i <= j`, sorted,
//! diagonal included; the block `(i, j)` is `A_ij`.

use glam::{DMat3, DVec3};

/// Pivots below this share of the largest diagonal entry of the matrix
/// mean the matrix is not positive definite to working precision.
const PIVOT_TOLERANCE: f64 = 1e-14;

/// A symbolic and numeric sparse block LDL^T factorisation.
#[derive(Clone, Debug, Default)]
pub struct BlockLdl {
    n: usize,
    lp: Vec<usize>,
    li: Vec<usize>,
    lx: Vec<Block4>,
    /// `D^-1` per block column, transposed (a symmetric matrix's inverse
    /// is symmetric only up to rounding, and `L_ki = Y_i^T D_i^-1` is taken
    /// as `(D_i^-T Y_i)^T`).
    d_inv_t: Vec<Block4>,
    /// Per block row `k` of `L`: its nonzero columns `rows[rp[k]..rp[k +
    /// 1]]`, in an order where each comes after those it depends on (the
    /// elimination tree's), fixed by the pattern and so found once.
    rp: Vec<usize>,
    rows: Vec<usize>,
    // scratch
    lnz: Vec<usize>,
    y: Vec<Block4>,
}

/// The factorisation met a pivot that is not positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Scalar column of the failing pivot.
    pub column: usize,
    /// Its value.
    pub pivot: f64,
}

const NONE: usize = usize::MAX;

/// Whether this CPU has the AVX2 and FMA instructions, checked once.
#[cfg(target_arch = "x86_64")]
fn wide_vectors() -> bool {
    static WIDE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
}

/// The pivots of the LDL^T factorisation of a symmetric 3 x 3 matrix.
fn pivots(m: &DMat3) -> [f64; 3] {
    let (a, b, c) = (m.x_axis.x, m.y_axis.x, m.z_axis.x);
    let (e, f, i) = (m.y_axis.y, m.z_axis.y, m.z_axis.z);
    let p0 = a;
    let p1 = e - b * b / p0;
    let q = f - c * b / p0;
    let p2 = i - c * c / p0 - q * q / p1;
    [p0, p1, p2]
}

impl BlockLdl {
    /// Analyses the pattern `(bp, bi)` of an upper block triangle of `n`
    /// block columns.
    #[must_use]
    pub fn symbolic(n: usize, bp: &[usize], bi: &[usize]) -> Self {
        let mut parent = vec![NONE; n];
        let mut lnz = vec![0usize; n];
        let mut flag = vec![NONE; n];
        for k in 0..n {
            flag[k] = k;
            for &row in &bi[bp[k]..bp[k + 1]] {
                let mut i = row;
                if i >= k {
                    continue;
                }
                // Walk up the elimination tree from i to the root of the
                // part already seen for column k.
                while flag[i] != k {
                    if parent[i] == NONE {
                        parent[i] = k;
                    }
                    lnz[i] += 1;
                    flag[i] = k;
                    i = parent[i];
                }
            }
        }
        let mut lp = vec![0usize; n + 1];
        for k in 0..n {
            lp[k + 1] = lp[k] + lnz[k];
        }
        let nnz = lp[n];
        // The row patterns: for row k, the reach of its entries in the
        // elimination tree, each path stacked so that a node comes before
        // its ancestors.
        let mut rp = vec![0usize; n + 1];
        let mut rows = Vec::with_capacity(nnz);
        let mut stack = vec![0usize; n];
        flag.fill(NONE);
        for k in 0..n {
            let mut top = n;
            flag[k] = k;
            for &row in &bi[bp[k]..bp[k + 1]] {
                let mut i = row;
                if i >= k {
                    continue;
                }
                let mut len = 0;
                while flag[i] != k {
                    stack[len] = i;
                    len += 1;
                    flag[i] = k;
                    i = parent[i];
                }
                while len > 0 {
                    top -= 1;
                    len -= 1;
                    stack[top] = stack[len];
                }
            }
            rows.extend_from_slice(&stack[top..n]);
            rp[k + 1] = rows.len();
        }
        Self {
            n,
            lp,
            li: vec![0; nnz],
            lx: vec![Block4::ZERO; nnz],
            d_inv_t: vec![Block4::ZERO; n],
            rp,
            rows,
            lnz,
            y: vec![Block4::ZERO; n],
        }
    }

    /// Factors the values `bx` (same pattern as the symbolic analysis).
    pub fn factor(
        &mut self,
        bp: &[usize],
        bi: &[usize],
        bx: &[DMat3],
    ) -> Result<(), NotPositiveDefinite> {
        #[cfg(target_arch = "x86_64")]
        if wide_vectors() {
            // SAFETY: the CPU has AVX2 and FMA (checked at run time).
            return unsafe { self.factor_avx2(bp, bi, bx) };
        }
        self.factor_portable(bp, bi, bx)
    }

    /// [`Self::factor`] compiled for AVX2. The arithmetic is the same
    /// IEEE operations in the same order (nothing is contracted into fused
    /// multiply-adds), so the factors are bit-identical to the portable
    /// build's; only the vector width differs.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn factor_avx2(
        &mut self,
        bp: &[usize],
        bi: &[usize],
        bx: &[DMat3],
    ) -> Result<(), NotPositiveDefinite> {
        self.factor_portable(bp, bi, bx)
    }

    #[inline(always)]
    fn factor_portable(
        &mut self,
        bp: &[usize],
        bi: &[usize],
        bx: &[DMat3],
    ) -> Result<(), NotPositiveDefinite> {
        let n = self.n;
        let mut max_diag = 0.0f64;
        for k in 0..n {
            // Block column k, last block is the diagonal.
            if let Some(m) = bx[bp[k]..bp[k + 1]].last() {
                max_diag = max_diag
                    .max(m.x_axis.x.abs())
                    .max(m.y_axis.y.abs())
                    .max(m.z_axis.z.abs());
            }
        }
        let tol = PIVOT_TOLERANCE * max_diag;
        for k in 0..n {
            // Y = the block column of A above the diagonal, solved against
            // L in elimination-tree order (its pattern: the reach of the
            // column's rows).
            self.lnz[k] = 0;
            let mut d = Block4::ZERO;
            for p in bp[k]..bp[k + 1] {
                let i = bi[p];
                if i < k {
                    self.y[i] = Block4::from_mat(&bx[p]);
                } else if i == k {
                    d = Block4::from_mat(&bx[p]);
                }
            }
            for &i in &self.rows[self.rp[k]..self.rp[k + 1]] {
                let yi = self.y[i];
                self.y[i] = Block4::ZERO;
                let start = self.lp[i];
                let end = start + self.lnz[i];
                for p in start..end {
                    let r = self.li[p];
                    self.y[r].sub_product(&self.lx[p], &yi);
                }
                // L_ki = Y_i^T D_i^-1, and D_k -= L_ki Y_i.
                let l_ki = self.d_inv_t[i].product(&yi).transpose();
                d.sub_product(&l_ki, &yi);
                self.li[end] = k;
                self.lx[end] = l_ki;
                self.lnz[i] += 1;
            }
            // D_k is symmetric up to rounding: use its mean with its
            // transpose.
            let d = d.to_mat();
            let d = (d + d.transpose()) * 0.5;
            for (c, pivot) in pivots(&d).into_iter().enumerate() {
                if pivot.is_nan() || pivot <= tol {
                    return Err(NotPositiveDefinite {
                        column: 3 * k + c,
                        pivot,
                    });
                }
            }
            self.d_inv_t[k] = Block4::from_mat(&d.inverse().transpose());
        }
        Ok(())
    }

    /// Solves `L D L^T x = b` in place.
    pub fn solve(&self, b: &mut [DVec3]) {
        let n = self.n;
        for j in 0..n {
            let bj = b[j];
            for p in self.lp[j]..self.lp[j + 1] {
                b[self.li[p]] -= self.lx[p].mul_vec(bj);
            }
        }
        for j in 0..n {
            b[j] = self.d_inv_t[j].transpose_mul_vec(b[j]);
        }
        for j in (0..n).rev() {
            let mut bj = b[j];
            for p in self.lp[j]..self.lp[j + 1] {
                bj -= self.lx[p].transpose_mul_vec(b[self.li[p]]);
            }
            b[j] = bj;
        }
    }
}

/// A 3 x 3 block as three columns of four lanes, the fourth zero, so that
/// its products run in vector registers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
struct Block4([[f64; 4]; 3]);

impl Block4 {
    const ZERO: Self = Self([[0.0; 4]; 3]);

    #[inline(always)]
    fn from_mat(m: &DMat3) -> Self {
        let c = |v: DVec3| [v.x, v.y, v.z, 0.0];
        Self([c(m.x_axis), c(m.y_axis), c(m.z_axis)])
    }

    #[inline(always)]
    fn to_mat(self) -> DMat3 {
        let c = |v: [f64; 4]| DVec3::new(v[0], v[1], v[2]);
        DMat3::from_cols(c(self.0[0]), c(self.0[1]), c(self.0[2]))
    }

    #[inline(always)]
    fn transpose(self) -> Self {
        let m = self.0;
        Self(std::array::from_fn(|j| [m[0][j], m[1][j], m[2][j], 0.0]))
    }

    /// `self b`.
    #[inline(always)]
    fn product(&self, b: &Self) -> Self {
        let a = &self.0;
        let mut out = [[0.0; 4]; 3];
        for (o, bj) in out.iter_mut().zip(&b.0) {
            let (x, y, z) = (bj[0], bj[1], bj[2]);
            let mut col = [0.0; 4];
            for r in 0..4 {
                col[r] = a[0][r] * x;
            }
            for r in 0..4 {
                col[r] += a[1][r] * y;
            }
            for r in 0..4 {
                col[r] += a[2][r] * z;
            }
            *o = col;
        }
        Self(out)
    }

    /// `self -= a b`.
    #[inline(always)]
    fn sub_product(&mut self, a: &Self, b: &Self) {
        let p = a.product(b);
        for (c, pc) in self.0.iter_mut().zip(&p.0) {
            for r in 0..4 {
                c[r] -= pc[r];
            }
        }
    }

    /// `self v`.
    #[inline(always)]
    fn mul_vec(&self, v: DVec3) -> DVec3 {
        let a = &self.0;
        let r = |i: usize| a[0][i] * v.x + a[1][i] * v.y + a[2][i] * v.z;
        DVec3::new(r(0), r(1), r(2))
    }

    /// `self^T v`.
    #[inline(always)]
    fn transpose_mul_vec(&self, v: DVec3) -> DVec3 {
        let c = |j: usize| {
            let a = self.0[j];
            a[0] * v.x + a[1] * v.y + a[2] * v.z
        };
        DVec3::new(c(0), c(1), c(2))
    }
}

#[cfg(test)]
mod tests {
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

    #[test]
    fn the_avx2_build_factors_to_the_same_bits() {
        // A banded SPD matrix with irrational-looking entries, so that any
        // change in rounding would show.
        let n = 20;
        let m = 3 * n;
        let mut a = vec![vec![0.0; m]; m];
        for i in 0..m {
            a[i][i] = 7.0 + (i as f64 * 0.37).sin();
            for off in [1usize, 3, 5, 8] {
                if i + off < m {
                    let v = 0.4 * ((i * off) as f64 * 0.91).cos();
                    a[i][i + off] = v;
                    a[i + off][i] = v;
                }
            }
        }
        let (bp, bi, bx) = csc_upper(&a);
        let mut portable = BlockLdl::symbolic(n, &bp, &bi);
        portable.factor_portable(&bp, &bi, &bx).unwrap();
        let mut dispatched = BlockLdl::symbolic(n, &bp, &bi);
        dispatched.factor(&bp, &bi, &bx).unwrap();
        let bits = |l: &BlockLdl| -> Vec<u64> {
            l.lx.iter()
                .chain(&l.d_inv_t)
                .flat_map(|b| b.0.into_iter().flatten())
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&portable), bits(&dispatched));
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
}
