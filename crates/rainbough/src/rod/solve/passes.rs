//! The passes of a solve with a block LDL^T factor, each compiled for AVX2
//! and FMA where the CPU has them (the same operations in the same order,
//! so the same bits: only the vector width differs), else portably.

use glam::{DMat3, DVec3};

use super::Block4;
#[cfg(target_arch = "x86_64")]
use super::wide_vectors;

/// The strict lower triangle of a factor, by block column.
#[derive(Clone, Copy)]
pub(super) struct Lower<'a> {
    pub(super) lp: &'a [usize],
    pub(super) li: &'a [u32],
    pub(super) lx: &'a [DMat3],
}

/// The forward pass `b -= L b` over the block columns `cols` of rows `b`
/// starting at row `offset`: rows past the slice's end are owed, pushed
/// on `owed`, to be paid by the caller.
pub(super) fn forward(
    l: Lower,
    cols: impl Iterator<Item = usize>,
    offset: usize,
    b: &mut [DVec3],
    owed: &mut Vec<(usize, DVec3)>,
) {
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { wide::forward(l, cols, offset, b, owed) };
    }
    forward_pass(l, cols, offset, b, owed);
}

/// `b = D^-1 b`, with `D^-1` transposed by block.
pub(super) fn diagonal(d_inv_t: &[Block4], b: &mut [DVec3]) {
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: as in `forward`.
        return unsafe { wide::diagonal(d_inv_t, b) };
    }
    diagonal_pass(d_inv_t, b);
}

/// The backward pass `b -= L^T b` over the block columns `cols`, which
/// the caller gives in reverse order, of rows `b` starting at row
/// `offset`; rows past the slice's end are read from `done`.
pub(super) fn backward(
    l: Lower,
    cols: impl Iterator<Item = usize>,
    offset: usize,
    b: &mut [DVec3],
    done: &[DVec3],
) {
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: as in `forward`.
        return unsafe { wide::backward(l, cols, offset, b, done) };
    }
    backward_pass(l, cols, offset, b, done);
}

/// The passes compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
mod wide {
    use super::{Block4, DVec3, Lower};

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn forward(
        l: Lower,
        cols: impl Iterator<Item = usize>,
        offset: usize,
        b: &mut [DVec3],
        owed: &mut Vec<(usize, DVec3)>,
    ) {
        super::forward_pass(l, cols, offset, b, owed);
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn diagonal(d_inv_t: &[Block4], b: &mut [DVec3]) {
        super::diagonal_pass(d_inv_t, b);
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn backward(
        l: Lower,
        cols: impl Iterator<Item = usize>,
        offset: usize,
        b: &mut [DVec3],
        done: &[DVec3],
    ) {
        super::backward_pass(l, cols, offset, b, done);
    }
}

#[inline(always)]
fn forward_pass(
    l: Lower,
    cols: impl Iterator<Item = usize>,
    offset: usize,
    b: &mut [DVec3],
    owed: &mut Vec<(usize, DVec3)>,
) {
    let end = offset + b.len();
    for j in cols {
        let bj = b[j - offset];
        for p in l.lp[j]..l.lp[j + 1] {
            // glam's product sums `(x_axis x + y_axis y) + z_axis z`, as
            // the padded blocks' product did: the same bits.
            let r = l.li[p] as usize;
            let v = l.lx[p].mul_vec3(bj);
            if r < end {
                b[r - offset] -= v;
            } else {
                owed.push((r, v));
            }
        }
    }
}

#[inline(always)]
fn diagonal_pass(d_inv_t: &[Block4], b: &mut [DVec3]) {
    for (bj, d) in b.iter_mut().zip(d_inv_t) {
        *bj = d.transpose_mul_vec(*bj);
    }
}

#[inline(always)]
fn backward_pass(
    l: Lower,
    cols: impl Iterator<Item = usize>,
    offset: usize,
    b: &mut [DVec3],
    done: &[DVec3],
) {
    let end = offset + b.len();
    for j in cols {
        let mut bj = b[j - offset];
        for p in l.lp[j]..l.lp[j + 1] {
            let r = l.li[p] as usize;
            let br = if r < end { b[r - offset] } else { done[r] };
            bj -= l.lx[p].mul_transpose_vec3(br);
        }
        b[j - offset] = bj;
    }
}
