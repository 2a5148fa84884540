//! Sparse LDL^T factorisation of the symmetric matrices of implicit steps.
//!
//! The backward Euler step solves `(M + h D + h^2 K) dv = rhs`, a symmetric
//! positive definite system with the fixed sparsity of the spring graph.
//! The pattern is analysed once (elimination tree and column counts, as in
//! T. A. Davis, "Algorithm 849: a concise sparse Cholesky factorization
//! package", ACM TOMS 31(4), 2005) and each step only refactors the values.
//! The caller supplies the elimination order through its numbering: rods are
//! numbered from their tips to their roots and children before parents, so
//! a branched system factors without fill outside each rod's band.
//!
//! The matrix is given as its upper triangle in compressed sparse column
//! form: column `j` holds rows `i <= j`, sorted, diagonal included.

/// Pivots below this share of the largest diagonal entry of the matrix
/// mean the matrix is not positive definite to working precision.
const PIVOT_TOLERANCE: f64 = 1e-14;

/// A symbolic and numeric sparse LDL^T factorisation.
#[derive(Clone, Debug, Default)]
pub struct SparseLdl {
    n: usize,
    parent: Vec<usize>,
    lp: Vec<usize>,
    li: Vec<usize>,
    lx: Vec<f64>,
    d: Vec<f64>,
    // scratch
    lnz: Vec<usize>,
    flag: Vec<usize>,
    pattern: Vec<usize>,
    y: Vec<f64>,
}

/// The factorisation met a pivot that is not positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Column of the failing pivot.
    pub column: usize,
    /// Its value.
    pub pivot: f64,
}

const NONE: usize = usize::MAX;

impl SparseLdl {
    /// Analyses the pattern `(ap, ai)` of an `n x n` upper triangle.
    #[must_use]
    pub fn symbolic(n: usize, ap: &[usize], ai: &[usize]) -> Self {
        let mut parent = vec![NONE; n];
        let mut lnz = vec![0usize; n];
        let mut flag = vec![NONE; n];
        for k in 0..n {
            flag[k] = k;
            for &row in &ai[ap[k]..ap[k + 1]] {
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
        Self {
            n,
            parent,
            lp,
            li: vec![0; nnz],
            lx: vec![0.0; nnz],
            d: vec![0.0; n],
            lnz,
            flag,
            pattern: vec![0; n],
            y: vec![0.0; n],
        }
    }

    /// Factors the values `ax` (same pattern as the symbolic analysis).
    pub fn factor(
        &mut self,
        ap: &[usize],
        ai: &[usize],
        ax: &[f64],
    ) -> Result<(), NotPositiveDefinite> {
        let n = self.n;
        let mut max_diag = 0.0f64;
        for k in 0..n {
            // Column k, last entry is the diagonal.
            if let Some(&v) = ax[ap[k]..ap[k + 1]].last() {
                max_diag = max_diag.max(v.abs());
            }
        }
        let tol = PIVOT_TOLERANCE * max_diag;
        for k in 0..n {
            self.y[k] = 0.0;
            let mut top = n;
            self.flag[k] = k;
            self.lnz[k] = 0;
            for p in ap[k]..ap[k + 1] {
                let mut i = ai[p];
                if i > k {
                    continue;
                }
                self.y[i] += ax[p];
                let mut len = 0;
                while self.flag[i] != k {
                    self.pattern[len] = i;
                    len += 1;
                    self.flag[i] = k;
                    i = self.parent[i];
                }
                while len > 0 {
                    top -= 1;
                    len -= 1;
                    self.pattern[top] = self.pattern[len];
                }
            }
            self.d[k] = self.y[k];
            self.y[k] = 0.0;
            while top < n {
                let i = self.pattern[top];
                top += 1;
                let yi = self.y[i];
                self.y[i] = 0.0;
                let start = self.lp[i];
                let end = start + self.lnz[i];
                for p in start..end {
                    self.y[self.li[p]] -= self.lx[p] * yi;
                }
                let l_ki = yi / self.d[i];
                self.d[k] -= l_ki * yi;
                self.li[end] = k;
                self.lx[end] = l_ki;
                self.lnz[i] += 1;
            }
            if self.d[k].is_nan() || self.d[k] <= tol {
                return Err(NotPositiveDefinite {
                    column: k,
                    pivot: self.d[k],
                });
            }
        }
        Ok(())
    }

    /// Solves `L D L^T x = b` in place.
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        for j in 0..n {
            let bj = b[j];
            for p in self.lp[j]..self.lp[j + 1] {
                b[self.li[p]] -= self.lx[p] * bj;
            }
        }
        for j in 0..n {
            b[j] /= self.d[j];
        }
        for j in (0..n).rev() {
            let mut bj = b[j];
            for p in self.lp[j]..self.lp[j + 1] {
                bj -= self.lx[p] * b[self.li[p]];
            }
            b[j] = bj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Upper-triangle CSC of a dense symmetric matrix.
    fn csc_upper(a: &[Vec<f64>]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let n = a.len();
        let (mut ap, mut ai, mut ax) = (vec![0], vec![], vec![]);
        for j in 0..n {
            for (i, row) in a.iter().enumerate().take(j + 1) {
                if row[j] != 0.0 {
                    ai.push(i);
                    ax.push(row[j]);
                }
            }
            ap.push(ai.len());
        }
        (ap, ai, ax)
    }

    #[test]
    fn solves_a_sparse_spd_system() {
        // A 1D Laplacian plus a long-range coupling: exercises fill-in.
        let n = 12;
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            a[i][i] = 4.0;
            if i + 1 < n {
                a[i][i + 1] = -1.0;
                a[i + 1][i] = -1.0;
            }
        }
        a[0][n - 1] = 0.5;
        a[n - 1][0] = 0.5;
        let (ap, ai, ax) = csc_upper(&a);
        let mut ldl = SparseLdl::symbolic(n, &ap, &ai);
        ldl.factor(&ap, &ai, &ax).unwrap();
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 0.3).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i][j] * x_true[j]).sum())
            .collect();
        ldl.solve(&mut b);
        for (x, t) in b.iter().zip(&x_true) {
            assert!((x - t).abs() < 1e-12, "{x} vs {t}");
        }
    }

    #[test]
    fn rejects_an_indefinite_matrix() {
        let a = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
        let (ap, ai, ax) = csc_upper(&a);
        let mut ldl = SparseLdl::symbolic(2, &ap, &ai);
        let err = ldl.factor(&ap, &ai, &ax).unwrap_err();
        assert_eq!(err.column, 1);
        assert!(err.pivot < 0.0);
    }
}
