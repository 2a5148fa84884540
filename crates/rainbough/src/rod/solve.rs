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

mod passes;

use passes::{Lower, backward, diagonal, forward};

/// Pivots below this share of the largest diagonal entry of the matrix
/// mean the matrix is not positive definite to working precision.
const PIVOT_TOLERANCE: f64 = 1e-14;

/// A symbolic and numeric sparse block LDL^T factorisation of a symmetric
/// positive definite matrix of 3 x 3 blocks.
///
/// The matrix is given as its upper block triangle in compressed sparse
/// columns (the layout of [`StepMatrix`](crate::rod::StepMatrix)): for
/// block column `j`, the entries `bp[j]` to `bp[j + 1]` (excluded) of `bi`
/// and `bx` are its block rows `i <= j`, sorted, the diagonal among them
/// and last, and their blocks `A_ij`. The numbering is the elimination
/// order: there is no reordering, so a numbering with children before
/// parents (a tree's leaves first) factors without fill outside each
/// branch's band. [`Self::symbolic`] analyses the pattern once,
/// [`Self::factor`] factors values of that pattern, [`Self::solve`]
/// solves with the last factors. Large systems are split into
/// independent subtrees of the elimination tree, factored and solved on
/// rayon's threads; the result does not depend on their number.
#[derive(Clone, Debug, Default)]
pub struct BlockLdl {
    n: usize,
    lp: Vec<usize>,
    /// `L` by block column `j`: its block rows `li[lp[j]..lp[j + 1]]` and
    /// blocks `lx[..]`, packed (32-bit rows, `DMat3` blocks: 76 bytes an
    /// entry, where four-lane blocks and 64-bit rows took 104), since
    /// every solve streams `L` twice.
    li: Vec<u32>,
    lx: Vec<DMat3>,
    /// `D^-1` per block column, transposed (a symmetric matrix's inverse
    /// is symmetric only up to rounding, and `L_ki = Y_i^T D_i^-1` is taken
    /// as `(D_i^-T Y_i)^T`).
    d_inv_t: Vec<Block4>,
    /// Per block row `k` of `L`: its nonzero columns `rows[rp[k]..rp[k +
    /// 1]]`, in an order where each comes after those it depends on (the
    /// elimination tree's), fixed by the pattern and so found once.
    rp: Vec<usize>,
    rows: Vec<usize>,
    /// Independent subtrees of the elimination tree, as ranges of block
    /// columns `[start, end)` in order, factored and solved in parallel;
    /// then the `separator`, their ancestors, in order. Fixed by the
    /// pattern, so the arithmetic, and so the result, does not depend on
    /// the number of threads.
    parts: Vec<(usize, usize)>,
    separator: Vec<usize>,
    // scratch
    lnz: Vec<usize>,
    y: Vec<Block4>,
    /// The separator's rows after its backward pass, for the parts'
    /// (the other rows are stale).
    done: Vec<DVec3>,
}

/// Systems smaller than this many blocks are not split: the threads'
/// start would cost more than they save.
const PARALLEL_MIN_BLOCKS: usize = 2048;

/// The columns `[start, end)` of a factor and their scratch, borrowed
/// apart from the other parts'.
struct Part<'a> {
    start: usize,
    end: usize,
    /// Index of the part's first entry of `L`.
    lstart: usize,
    lnz: &'a mut [usize],
    li: &'a mut [u32],
    lx: &'a mut [DMat3],
    d_inv_t: &'a mut [Block4],
    y: &'a mut [Block4],
}

/// What the rows of every part read and nobody writes.
#[derive(Clone, Copy)]
struct Shared<'a> {
    lp: &'a [usize],
    rp: &'a [usize],
    rows: &'a [usize],
    bp: &'a [usize],
    bi: &'a [usize],
    bx: &'a [DMat3],
    tol: f64,
}

/// The factorisation met a pivot that is not positive: at or below 1e-14
/// of the largest magnitude on the matrix's diagonal, or not a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Scalar column of the failing pivot.
    pub column: usize,
    /// Its value.
    pub pivot: f64,
}

impl std::fmt::Display for NotPositiveDefinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the matrix is not positive definite to working precision (pivot {:.3e} at column {})",
            self.pivot, self.column
        )
    }
}

impl std::error::Error for NotPositiveDefinite {}

const NONE: usize = usize::MAX;

/// Whether this CPU has the AVX2 and FMA instructions, checked once.
#[cfg(target_arch = "x86_64")]
fn wide_vectors() -> bool {
    #[cfg(test)]
    if tests::PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed) {
        return false;
    }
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
    /// block columns (see [`BlockLdl`] for the layout).
    ///
    /// # Panics
    ///
    /// If `n` is 2^32 or more, or `bp` has fewer than `n + 1` entries, or
    /// a row in `bi` is `n` or more.
    #[must_use]
    pub fn symbolic(n: usize, bp: &[usize], bi: &[usize]) -> Self {
        // Block rows of `L` are kept as `u32`.
        assert!(
            u32::try_from(n).is_ok(),
            "{n} block columns: more than the factor's 32-bit row indices hold"
        );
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
        let (parts, separator) = split_subtrees(&parent);
        Self {
            n,
            lp,
            parts,
            separator,
            li: vec![0; nnz],
            lx: vec![DMat3::ZERO; nnz],
            d_inv_t: vec![Block4::ZERO; n],
            rp,
            rows,
            lnz,
            y: vec![Block4::ZERO; n],
            done: Vec::new(),
        }
    }

    /// The independent parts, ranges of block columns `[start, end)` in
    /// order (one covering every column if the system is not split).
    pub(crate) fn parts(&self) -> &[(usize, usize)] {
        &self.parts
    }

    /// The separator's block columns, in order (empty if the system is
    /// not split).
    pub(crate) fn separator(&self) -> &[usize] {
        &self.separator
    }

    /// Factors the values `bx` of the pattern given to [`Self::symbolic`]
    /// (`bp` and `bi` the same).
    ///
    /// # Errors
    ///
    /// [`NotPositiveDefinite`] if a pivot is at or below 1e-14 of the
    /// largest magnitude on the diagonal; the factors are then not usable.
    ///
    /// # Panics
    ///
    /// If the pattern is not the analysed one's size.
    pub fn factor(
        &mut self,
        bp: &[usize],
        bi: &[usize],
        bx: &[DMat3],
    ) -> Result<(), NotPositiveDefinite> {
        let mut max_diag = 0.0f64;
        for k in 0..self.n {
            // Block column k, last block is the diagonal.
            if let Some(m) = bx[bp[k]..bp[k + 1]].last() {
                max_diag = max_abs_diagonal(max_diag, m);
            }
        }
        self.factor_scaled(bp, bi, bx, max_diag)
    }

    /// [`Self::factor`] with the largest magnitude on the diagonal of `bx`
    /// given, as an assembly that has just written the diagonal blocks
    /// finds it without reading them again: a pivot at or below 1e-14 of
    /// `max_diag` is refused.
    ///
    /// # Errors
    ///
    /// As [`Self::factor`].
    ///
    /// # Panics
    ///
    /// As [`Self::factor`].
    pub fn factor_scaled(
        &mut self,
        bp: &[usize],
        bi: &[usize],
        bx: &[DMat3],
        max_diag: f64,
    ) -> Result<(), NotPositiveDefinite> {
        let BlockLdl {
            n,
            lp,
            li,
            lx,
            d_inv_t,
            rp,
            rows,
            parts,
            separator,
            lnz,
            y,
            ..
        } = self;
        let shared = Shared {
            lp,
            rp,
            rows,
            bp,
            bi,
            bx,
            tol: PIVOT_TOLERANCE * max_diag,
        };
        if parts.len() > 1 {
            use rayon::prelude::*;
            let views = split_parts(
                parts,
                lp,
                &mut lnz[..],
                &mut li[..],
                &mut lx[..],
                &mut d_inv_t[..],
                &mut y[..],
            );
            // The first failure of the first part that fails (fixed by
            // the pattern, not by the threads; a sequential pass might
            // have met a later part's or the separator's first).
            let results: Vec<Result<(), NotPositiveDefinite>> = views
                .into_par_iter()
                .map(|mut part| {
                    (part.start..part.end)
                        .try_for_each(|k| factor_row_dispatch(&shared, &mut part, k))
                })
                .collect();
            results.into_iter().collect::<Result<(), _>>()?;
        }
        let mut all = Part {
            start: 0,
            end: *n,
            lstart: 0,
            lnz,
            li,
            lx,
            d_inv_t,
            y,
        };
        if parts.len() == 1 {
            // One part (a small system): no threads.
            let (start, end) = parts[0];
            (start..end).try_for_each(|k| factor_row_dispatch(&shared, &mut all, k))?;
        }
        for &k in separator.iter() {
            factor_row_dispatch(&shared, &mut all, k)?;
        }
        Ok(())
    }

    /// Solves `L D L^T x = b` in place with the factors of the last
    /// successful [`Self::factor`] (before any, the result is meaningless).
    ///
    /// # Panics
    ///
    /// If `b` does not have one entry per block row.
    pub fn solve(&mut self, b: &mut [DVec3]) {
        assert_eq!(
            b.len(),
            self.n,
            "a right-hand side of {} blocks for a matrix of {}",
            b.len(),
            self.n
        );
        let mut rows = vec![(); b.len()];
        self.solve_with(b, &mut rows, |_, _, _, _| {}, |_, _| {}, |_, _, _| {});
    }

    /// Solves `L D L^T x = b` in place, with work on the rows of `b` fused
    /// into the solve's passes, so that it runs on the threads without
    /// passes of its own: the forward pass of the parts in parallel, each
    /// first handing its rows to `prepare(part, start, rows, by_row)`,
    /// keeping what it owes its separator's rows, and at the end taking
    /// its own rows through `D^-1` (they owe nothing more by then); then
    /// `prepare_separator(b, by_row)`, the debts paid in part order, and
    /// the separator's forward pass, diagonal and backward pass; the
    /// backward pass of the parts in parallel, reading the separator's
    /// rows from a copy of them, each then handing its solved rows to
    /// `finish(start, rows, by_row_of_them)`; last `finish` for each
    /// separator row on its own. `by_row` has one entry per row of `b`.
    /// A system that is not split runs the same steps on the calling
    /// thread.
    pub(crate) fn solve_with<S: Send + Sync>(
        &mut self,
        b: &mut [DVec3],
        by_row: &mut [S],
        prepare: impl Fn(usize, usize, &mut [DVec3], &[S]) + Sync,
        prepare_separator: impl FnOnce(&mut [DVec3], &[S]),
        finish: impl Fn(usize, &mut [DVec3], &mut [S]) + Sync,
    ) {
        use rayon::prelude::*;
        let n = self.n;
        assert_eq!(by_row.len(), n, "one entry per row");
        let l = Lower {
            lp: &self.lp,
            li: &self.li,
            lx: &self.lx,
        };
        let d_inv_t = &self.d_inv_t[..];
        if self.parts.len() <= 1 && self.separator.is_empty() {
            // Not split (a small system): no threads.
            prepare(0, 0, b, by_row);
            prepare_separator(b, by_row);
            let mut owed = Vec::new();
            forward(l, 0..n, 0, b, &mut owed);
            diagonal(d_inv_t, b);
            backward(l, (0..n).rev(), 0, b, &[]);
            finish(0, b, by_row);
            return;
        }
        let shared = &*by_row;
        let owed: Vec<Vec<(usize, DVec3)>> = split_rows(&self.parts, b)
            .into_par_iter()
            .enumerate()
            .map(|(part, (start, end, bs))| {
                prepare(part, start, bs, shared);
                let mut owed = Vec::new();
                forward(l, start..end, start, bs, &mut owed);
                diagonal(&d_inv_t[start..end], bs);
                owed
            })
            .collect();
        prepare_separator(b, shared);
        for (r, v) in owed.into_iter().flatten() {
            b[r] -= v;
        }
        let mut none = Vec::new();
        forward(l, self.separator.iter().copied(), 0, b, &mut none);
        for &k in &self.separator {
            diagonal(&d_inv_t[k..=k], &mut b[k..=k]);
        }
        backward(l, self.separator.iter().rev().copied(), 0, b, &[]);
        // The parts read only the separator's rows (their columns' rows
        // are in the part or among its ancestors).
        let done = &mut self.done;
        done.resize(n, DVec3::ZERO);
        for &k in &self.separator {
            done[k] = b[k];
        }
        let done = &self.done[..];
        split_rows(&self.parts, b)
            .into_par_iter()
            .zip(split_rows(&self.parts, by_row).into_par_iter())
            .for_each(|((start, end, bs), (_, _, rows))| {
                backward(l, (start..end).rev(), start, bs, done);
                finish(start, bs, rows);
            });
        for &k in &self.separator {
            finish(k, &mut b[k..=k], &mut by_row[k..=k]);
        }
    }

    /// Whether block row `k` is in one of the parts (not the separator).
    pub(crate) fn in_part(&self, k: usize) -> bool {
        let p = self.parts.partition_point(|&(_, end)| end <= k);
        p < self.parts.len() && self.parts[p].0 <= k
    }
}

/// The larger of `max` and the magnitudes on the diagonal of `m`
/// (`f64::max`, so the largest over a set of blocks does not depend on
/// their order).
#[inline]
pub(crate) fn max_abs_diagonal(max: f64, m: &DMat3) -> f64 {
    max.max(m.x_axis.x.abs())
        .max(m.y_axis.y.abs())
        .max(m.z_axis.z.abs())
}

/// Splits the elimination tree `parent` into independent subtrees that
/// are contiguous ranges of columns (children are numbered before their
/// parents, so a subtree of `size` nodes rooted at `r` is contiguous when
/// it is `[r + 1 - size, r]`), with their ancestors as the separator.
/// Subtrees are kept whole up to an eighth of the system; neighbouring
/// ones are merged while a part is smaller than a sixteenth. A subtree
/// that is not contiguous (a rod's upper rings, numbered after the rods
/// that grow from all of its rings) joins the separator by its root alone,
/// and its children's subtrees are split in turn.
fn split_subtrees(parent: &[usize]) -> (Vec<(usize, usize)>, Vec<usize>) {
    let n = parent.len();
    if n < PARALLEL_MIN_BLOCKS {
        return (vec![(0, n)], Vec::new());
    }
    let mut size = vec![1usize; n];
    let mut first = (0..n).collect::<Vec<_>>();
    for k in 0..n {
        if parent[k] != NONE {
            let p = parent[k];
            size[p] += size[k];
            first[p] = first[p].min(first[k]);
        }
    }
    let big = n / 8;
    // Parents come after their children, so each column's parent is
    // settled before it.
    let mut in_separator: Vec<bool> = size.iter().map(|&s| s > big).collect();
    let mut subtrees = Vec::new();
    for k in (0..n).rev() {
        if in_separator[k] || !(parent[k] == NONE || in_separator[parent[k]]) {
            continue;
        }
        if first[k] + size[k] == k + 1 {
            subtrees.push((first[k], k + 1));
        } else {
            in_separator[k] = true;
        }
    }
    subtrees.sort_unstable();
    // Merge neighbours into parts of a useful size.
    let mut parts: Vec<(usize, usize)> = Vec::new();
    for (s, e) in subtrees {
        match parts.last_mut() {
            Some(last) if last.1 == s && last.1 - last.0 < n / 16 => last.1 = e,
            _ => parts.push((s, e)),
        }
    }
    let mut in_part = vec![false; n];
    for &(s, e) in &parts {
        in_part[s..e].iter_mut().for_each(|x| *x = true);
    }
    let separator = (0..n).filter(|&k| !in_part[k]).collect();
    (parts, separator)
}

/// Hands out ascending, disjoint ranges of a slice as mutable slices of
/// their own, for parts that work on them at the same time.
pub(crate) struct Ranges<'a, T> {
    rest: &'a mut [T],
    at: usize,
}

impl<'a, T> Ranges<'a, T> {
    pub(crate) fn new(slice: &'a mut [T]) -> Self {
        Self { rest: slice, at: 0 }
    }

    /// Elements `[start, end)` of the slice (`start` at or after the end
    /// of the last range taken).
    pub(crate) fn take(&mut self, start: usize, end: usize) -> &'a mut [T] {
        let rest = std::mem::take(&mut self.rest);
        let (mine, rest) = rest[start - self.at..].split_at_mut(end - start);
        self.rest = rest;
        self.at = end;
        mine
    }
}

/// Each part's columns of the factor and its scratch, borrowed apart.
fn split_parts<'a>(
    parts: &[(usize, usize)],
    lp: &[usize],
    lnz: &'a mut [usize],
    li: &'a mut [u32],
    lx: &'a mut [DMat3],
    d_inv_t: &'a mut [Block4],
    y: &'a mut [Block4],
) -> Vec<Part<'a>> {
    let (mut lnz, mut li, mut lx) = (Ranges::new(lnz), Ranges::new(li), Ranges::new(lx));
    let (mut d_inv_t, mut y) = (Ranges::new(d_inv_t), Ranges::new(y));
    parts
        .iter()
        .map(|&(s, e)| Part {
            start: s,
            end: e,
            lstart: lp[s],
            lnz: lnz.take(s, e),
            li: li.take(lp[s], lp[e]),
            lx: lx.take(lp[s], lp[e]),
            d_inv_t: d_inv_t.take(s, e),
            y: y.take(s, e),
        })
        .collect()
}

/// Each part's rows of `b`, borrowed apart: `(start, end, rows)`.
pub(crate) fn split_rows<'a, T>(
    parts: &[(usize, usize)],
    b: &'a mut [T],
) -> Vec<(usize, usize, &'a mut [T])> {
    let mut b = Ranges::new(b);
    parts.iter().map(|&(s, e)| (s, e, b.take(s, e))).collect()
}

/// [`factor_row`], compiled for AVX2 and FMA where the CPU has them: the
/// same IEEE operations in the same order, its block products fused
/// multiply-adds in both builds (`f64::mul_add` rounds once wherever it
/// runs), so bit-identical factors; only the vector width differs.
#[inline(always)]
fn factor_row_dispatch(
    shared: &Shared,
    part: &mut Part,
    k: usize,
) -> Result<(), NotPositiveDefinite> {
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { factor_row_avx2(shared, part, k) };
    }
    factor_row(shared, part, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn factor_row_avx2(
    shared: &Shared,
    part: &mut Part,
    k: usize,
) -> Result<(), NotPositiveDefinite> {
    factor_row(shared, part, k)
}

/// Row `k` of `L` and `D_k` (up-looking: `Y`, the block column of `A`
/// above the diagonal, solved against `L` in elimination-tree order),
/// reading and writing only the part's columns.
#[inline(always)]
fn factor_row(sh: &Shared, part: &mut Part, k: usize) -> Result<(), NotPositiveDefinite> {
    let (o, lo) = (part.start, part.lstart);
    part.lnz[k - o] = 0;
    let mut d = Block4::ZERO;
    for p in sh.bp[k]..sh.bp[k + 1] {
        let i = sh.bi[p];
        if i < k {
            part.y[i - o] = Block4::from_mat(&sh.bx[p]);
        } else if i == k {
            d = Block4::from_mat(&sh.bx[p]);
        }
    }
    for &i in &sh.rows[sh.rp[k]..sh.rp[k + 1]] {
        let yi = part.y[i - o];
        part.y[i - o] = Block4::ZERO;
        let start = sh.lp[i] - lo;
        let end = start + part.lnz[i - o];
        let y = &mut part.y;
        for (&r, l) in part.li[start..end].iter().zip(&part.lx[start..end]) {
            y[r as usize - o].sub_mat_product(l, &yi);
        }
        // L_ki = Y_i^T D_i^-1, and D_k -= L_ki Y_i.
        let l_ki = part.d_inv_t[i - o].product(&yi).transpose();
        d.sub_product(&l_ki, &yi);
        part.li[end] = k as u32;
        part.lx[end] = l_ki.to_mat();
        part.lnz[i - o] += 1;
    }
    // D_k is symmetric up to rounding: use its mean with its transpose.
    let d = d.to_mat();
    let d = (d + d.transpose()) * 0.5;
    for (c, pivot) in pivots(&d).into_iter().enumerate() {
        if pivot.is_nan() || pivot <= sh.tol {
            return Err(NotPositiveDefinite {
                column: 3 * k + c,
                pivot,
            });
        }
    }
    part.d_inv_t[k - o] = Block4::from_mat(&d.inverse().transpose());
    Ok(())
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

    /// `self b`, each column summed with fused multiply-adds (one
    /// rounding each: the same bits from the AVX2 build's instructions as
    /// from the portable build's `fma`).
    #[inline(always)]
    fn product(&self, b: &Self) -> Self {
        let a = &self.0;
        let mut out = [[0.0; 4]; 3];
        for (o, bj) in out.iter_mut().zip(&b.0) {
            let (x, y, z) = (bj[0], bj[1], bj[2]);
            let mut col = [0.0; 4];
            for r in 0..4 {
                col[r] = a[2][r].mul_add(z, a[1][r].mul_add(y, a[0][r] * x));
            }
            *o = col;
        }
        Self(out)
    }

    /// `self -= a b`, with fused multiply-adds.
    #[inline(always)]
    fn sub_product(&mut self, a: &Self, b: &Self) {
        let a = &a.0;
        for (c, bj) in self.0.iter_mut().zip(&b.0) {
            let (x, y, z) = (bj[0], bj[1], bj[2]);
            for r in 0..4 {
                c[r] = (-a[2][r]).mul_add(z, (-a[1][r]).mul_add(y, (-a[0][r]).mul_add(x, c[r])));
            }
        }
    }

    /// `self -= a b` as [`Self::sub_product`] with `a` packed (the same
    /// operations on the three lanes it has; the fourth stays as it is,
    /// zero, as `sub_product` leaves it).
    #[inline(always)]
    fn sub_mat_product(&mut self, a: &DMat3, b: &Self) {
        let (a0, a1, a2) = (a.x_axis, a.y_axis, a.z_axis);
        for (c, bj) in self.0.iter_mut().zip(&b.0) {
            let (x, y, z) = (bj[0], bj[1], bj[2]);
            c[0] = (-a2.x).mul_add(z, (-a1.x).mul_add(y, (-a0.x).mul_add(x, c[0])));
            c[1] = (-a2.y).mul_add(z, (-a1.y).mul_add(y, (-a0.y).mul_add(x, c[1])));
            c[2] = (-a2.z).mul_add(z, (-a1.z).mul_add(y, (-a0.z).mul_add(x, c[2])));
        }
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
mod tests;
