//! The sparse system of the implicit steps: its pattern and elimination
//! order, built once, and its assembly at a state.

use glam::{DMat3, DVec3};

use crate::rod::solve::{BlockLdl, Ranges, max_abs_diagonal, split_rows};
use crate::rod::springs::{Geometric, SpringTerms, max_keeping_nan};
use crate::rod::{RodError, RodRoot, RodSystem};

/// The sparse system of the implicit steps.
#[derive(Clone, Debug)]
pub(super) struct Implicit {
    /// Block (node) index of each node in elimination order; `NONE` if fixed.
    node_block: Vec<usize>,
    /// Node of each block.
    pub(super) block_node: Vec<usize>,
    /// The upper block triangle of the matrix, block CSC.
    bp: Vec<usize>,
    bi: Vec<usize>,
    bx: Vec<DMat3>,
    /// Per block: index in `bx` of its diagonal block.
    diag_slot: Vec<usize>,
    /// Per spring: index in `bx` of its off-diagonal block (if both ends
    /// free).
    off_slot: Vec<Option<usize>>,
    /// Per part of the factorisation ([`BlockLdl::parts`]): the springs
    /// whose free ends are all in it, assembled in parallel; then the
    /// others, after them.
    part_springs: Vec<Vec<SpringSlots>>,
    other_springs: Vec<SpringSlots>,
    /// Each spring's unit direction at the last assembly, in the order of
    /// `part_springs` and `other_springs`, for the dashpots' products of
    /// [`RodSystem::solve_rosenbrock_stage`].
    part_directions: Vec<Vec<DVec3>>,
    other_directions: Vec<DVec3>,
    /// The ranges of `bx` of the columns in no part.
    separator_slots: Vec<(usize, usize)>,
    /// Forces on the free nodes, by block, N.
    pub(super) forces: Vec<DVec3>,
    ldl: BlockLdl,
    pub(super) rhs: Vec<DVec3>,
    /// The springs' geometric stiffness in the last assembly: in full
    /// unless that system was not positive definite
    /// ([`RodSystem::linearise`]).
    geometric: Geometric,
    /// Per spring, the floor of its geometric part in full
    /// ([`SpringSet::geometric_floors`](crate::rod::springs::SpringSet::geometric_floors));
    /// empty until first needed and after the rest lengths change.
    floors: Vec<f64>,
    /// The largest magnitude on the diagonal of `bx` at the last assembly,
    /// for the factorisation's pivot tolerance.
    max_diag: f64,
    /// Per block: whether its node's own terms wait for the springs
    /// between parts (a block of the separator, or one such a spring
    /// reaches), rather than going in with its part's.
    deferred: Vec<bool>,
    /// Per end of each spring of `other_springs` (`2 k` its `a`, `2 k + 1`
    /// its `b`): whether it is a free node in a part.
    other_ends_in_parts: Vec<bool>,
}

const NONE: usize = usize::MAX;

/// A symmetric block matrix of 3 x 3 blocks, one block row and column per
/// free node, as its upper block triangle in compressed sparse columns:
/// the entries `col_ptr[j]` to `col_ptr[j + 1]` (excluded) of `row_index`
/// and `blocks` are block column `j`'s rows `i <= j`, sorted, the
/// diagonal last, and their blocks `A_ij` ([`RodSystem::step_matrix`]).
#[derive(Clone, Debug, PartialEq)]
pub struct StepMatrix {
    /// The node of each block row and column: its index in
    /// [`RodSystem::positions`] (a [`NodeId`](crate::rod::NodeId)'s
    /// number).
    pub nodes: Vec<usize>,
    /// Start of each block column in `row_index` and `blocks`, and the
    /// end of the last.
    pub col_ptr: Vec<usize>,
    /// Block row of each stored block.
    pub row_index: Vec<usize>,
    /// The stored blocks.
    pub blocks: Vec<DMat3>,
}

/// Where one spring's terms are assembled: its ends, their blocks and
/// their diagonal slots in `bx`, and its off-diagonal slot (`NO_SLOT`
/// where an end is fixed), found once so that the assembly reads them in
/// one record.
#[derive(Clone, Copy, Debug)]
struct SpringSlots {
    spring: u32,
    a: u32,
    b: u32,
    a_block: u32,
    b_block: u32,
    a_diag: u32,
    b_diag: u32,
    off: u32,
}

const NO_SLOT: u32 = u32::MAX;

impl SpringSlots {
    fn new(
        s: usize,
        springs: &crate::rod::springs::SpringSet,
        node_block: &[usize],
        diag_slot: &[usize],
        off_slot: Option<usize>,
    ) -> Self {
        let index = |i: usize| u32::try_from(i).expect("a rod system of under 2^32 blocks");
        let (a, b) = (springs.a[s], springs.b[s]);
        let block = |n: u32| match node_block[n as usize] {
            NONE => NO_SLOT,
            k => index(k),
        };
        let diag = |n: u32| match node_block[n as usize] {
            NONE => NO_SLOT,
            k => index(diag_slot[k]),
        };
        Self {
            spring: index(s),
            a,
            b,
            a_block: block(a),
            b_block: block(b),
            a_diag: diag(a),
            b_diag: diag(b),
            off: off_slot.map_or(NO_SLOT, index),
        }
    }
}

impl Implicit {
    /// Forgets what depends on the rest lengths.
    pub(super) fn rest_lengths_changed(&mut self) {
        self.floors.clear();
    }

    /// Solves for `rhs` in place with the factors of the last
    /// [`RodSystem::linearise`].
    pub(super) fn solve_again(&mut self) {
        let mut rhs = std::mem::take(&mut self.rhs);
        self.ldl.solve(&mut rhs);
        self.rhs = rhs;
    }

    /// [`Self::solve_again`], then `finish(start, rows, by_row)` on the
    /// solved rows in the solve's parallel pass
    /// ([`BlockLdl::solve_with`]).
    pub(super) fn solve_then<S: Send + Sync>(
        &mut self,
        by_row: &mut [S],
        finish: impl Fn(usize, &mut [DVec3], &mut [S]) + Sync,
    ) {
        let mut rhs = std::mem::take(&mut self.rhs);
        self.ldl
            .solve_with(&mut rhs, by_row, |_, _, _, _| {}, |_, _| {}, finish);
        self.rhs = rhs;
    }

    pub(super) fn new(sys: &RodSystem) -> Self {
        // Elimination order: rods children-first, each from tip to root.
        let nrods = sys.rods.len();
        let mut children = vec![Vec::new(); nrods];
        let mut roots = Vec::new();
        for (i, rod) in sys.rods.iter().enumerate() {
            match rod.root {
                RodRoot::Clamped => roots.push(i),
                RodRoot::Ring(ring) => children[sys.ring_rod[ring.0 as usize].0 as usize].push(i),
            }
        }
        let mut post = Vec::with_capacity(nrods);
        for root in roots {
            // Iterative post-order.
            let mut stack = vec![(root, false)];
            while let Some((r, expanded)) = stack.pop() {
                if expanded {
                    post.push(r);
                } else {
                    stack.push((r, true));
                    for &ch in children[r].iter().rev() {
                        stack.push((ch, false));
                    }
                }
            }
        }
        let nnodes = sys.positions.len();
        let mut node_block = vec![NONE; nnodes];
        let mut block_node = Vec::new();
        // Nodes in no ring (rigid attachments such as leaves) just before
        // the ring they hang from: each couples to one ring only, so
        // eliminating them first adds no fill, and with them there the
        // subtree of every rod (its children and its own rings) is a
        // contiguous range of blocks, which the factorisation splits among
        // threads.
        let mut ring_of = vec![NONE; nnodes];
        for (r, ring) in sys.ring_nodes.iter().enumerate() {
            for n in ring {
                ring_of[n.0 as usize] = r;
            }
        }
        let mut hanging: Vec<Vec<usize>> = vec![Vec::new(); sys.ring_nodes.len()];
        let mut placed = vec![false; nnodes];
        for s in 0..sys.springs.len() {
            let (a, b) = (sys.springs.a[s] as usize, sys.springs.b[s] as usize);
            for (free, other) in [(a, b), (b, a)] {
                if ring_of[free] == NONE && !placed[free] && ring_of[other] != NONE {
                    placed[free] = true;
                    hanging[ring_of[other]].push(free);
                }
            }
        }
        let push = |i: usize, node_block: &mut Vec<usize>, block_node: &mut Vec<usize>| {
            if sys.inv_masses[i] != 0.0 && node_block[i] == NONE {
                node_block[i] = block_node.len();
                block_node.push(i);
            }
        };
        for i in 0..nnodes {
            if ring_of[i] == NONE && !placed[i] {
                push(i, &mut node_block, &mut block_node);
            }
        }
        for r in post {
            let rod = &sys.rods[r];
            let own = match rod.root {
                RodRoot::Clamped => &rod.rings[..],
                RodRoot::Ring(_) => &rod.rings[1..],
            };
            for ring in own.iter().rev() {
                for &i in &hanging[ring.0 as usize] {
                    push(i, &mut node_block, &mut block_node);
                }
                for node in sys.ring_nodes[ring.0 as usize] {
                    push(node.0 as usize, &mut node_block, &mut block_node);
                }
            }
        }
        // Every ring belongs to a rod, so this places nothing; it keeps a
        // node the loops above missed free rather than fixed.
        for nodes in &hanging {
            for &i in nodes {
                push(i, &mut node_block, &mut block_node);
            }
        }
        let nb = block_node.len();
        // Block pattern: per block column, the block rows <= it.
        let mut cols: Vec<Vec<usize>> = (0..nb).map(|j| vec![j]).collect();
        for s in 0..sys.springs.len() {
            let (a, b) = (
                node_block[sys.springs.a[s] as usize],
                node_block[sys.springs.b[s] as usize],
            );
            if a != NONE && b != NONE {
                let (i, j) = (a.min(b), a.max(b));
                cols[j].push(i);
            }
        }
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
        }
        // Block CSC of the upper triangle.
        let mut bp = vec![0usize];
        let mut bi = Vec::new();
        for rows in &cols {
            bi.extend_from_slice(rows);
            bp.push(bi.len());
        }
        let find = |i: usize, j: usize| -> usize {
            bp[j] + cols[j].binary_search(&i).expect("block in pattern")
        };
        let diag_slot: Vec<usize> = (0..nb).map(|j| find(j, j)).collect();
        let off_slot: Vec<Option<usize>> = (0..sys.springs.len())
            .map(|s| {
                let (a, b) = (
                    node_block[sys.springs.a[s] as usize],
                    node_block[sys.springs.b[s] as usize],
                );
                (a != NONE && b != NONE).then(|| find(a.min(b), a.max(b)))
            })
            .collect();
        let ldl = BlockLdl::symbolic(nb, &bp, &bi);
        let nnz = bi.len();
        let parts = ldl.parts();
        let mut part_springs = vec![Vec::new(); parts.len()];
        let mut other_springs = Vec::new();
        for s in 0..sys.springs.len() {
            let ends = [
                node_block[sys.springs.a[s] as usize],
                node_block[sys.springs.b[s] as usize],
            ];
            // A spring between two fixed nodes adds nothing to the system.
            if ends == [NONE, NONE] {
                continue;
            }
            let free = ends.iter().filter(|&&e| e != NONE);
            let part = parts
                .iter()
                .position(|&(start, end)| free.clone().all(|&e| (start..end).contains(&e)));
            let slots = SpringSlots::new(s, &sys.springs, &node_block, &diag_slot, off_slot[s]);
            match part {
                Some(p) => part_springs[p].push(slots),
                None => other_springs.push(slots),
            }
        }
        let other_ends_in_parts: Vec<bool> = other_springs
            .iter()
            .flat_map(|s| [s.a_block, s.b_block])
            .map(|k| k != NO_SLOT && ldl.in_part(k as usize))
            .collect();
        let mut deferred: Vec<bool> = (0..nb).map(|k| !ldl.in_part(k)).collect();
        for slots in &other_springs {
            for blk in [slots.a_block, slots.b_block] {
                if blk != NO_SLOT {
                    deferred[blk as usize] = true;
                }
            }
        }
        let mut separator_slots: Vec<(usize, usize)> = Vec::new();
        for &k in ldl.separator() {
            match separator_slots.last_mut() {
                Some(last) if last.1 == bp[k] => last.1 = bp[k + 1],
                _ => separator_slots.push((bp[k], bp[k + 1])),
            }
        }
        Self {
            node_block,
            block_node,
            bp,
            bi,
            bx: vec![DMat3::ZERO; nnz],
            diag_slot,
            off_slot,
            part_directions: part_springs
                .iter()
                .map(|list| vec![DVec3::ZERO; list.len()])
                .collect(),
            other_directions: vec![DVec3::ZERO; other_springs.len()],
            part_springs,
            other_springs,
            separator_slots,
            forces: vec![DVec3::ZERO; nb],
            ldl,
            rhs: vec![DVec3::ZERO; nb],
            geometric: Geometric::Full,
            floors: Vec::new(),
            max_diag: 0.0,
            deferred,
            other_ends_in_parts,
        }
    }
}

impl RodSystem {
    /// The linear static displacement `u` of the free nodes under `loads`
    /// (N per node), `K u = loads`, with `K` the springs' stiffness at the
    /// current state (back springs left out); `None` if `K` is singular,
    /// that is if the structure is not held rigidly by its clamped roots.
    pub(crate) fn static_displacement(&mut self, loads: &[DVec3]) -> Option<Vec<DVec3>> {
        let mut sys = self.take_implicit();
        sys.bx.iter_mut().for_each(|a| *a = DMat3::ZERO);
        for s in 0..self.springs.len() {
            let (a, b) = (self.springs.a[s] as usize, self.springs.b[s] as usize);
            let (ba, bb) = (sys.node_block[a], sys.node_block[b]);
            let k_e = self.springs.stiffness_block(s, &self.positions);
            if ba != NONE {
                sys.bx[sys.diag_slot[ba]] += k_e;
            }
            if bb != NONE {
                sys.bx[sys.diag_slot[bb]] += k_e;
            }
            if let Some(slot) = sys.off_slot[s] {
                sys.bx[slot] -= k_e;
            }
        }
        for (blk, &i) in sys.block_node.iter().enumerate() {
            sys.rhs[blk] = loads[i];
        }
        let solved = sys.ldl.factor(&sys.bp, &sys.bi, &sys.bx).is_ok();
        let mut u = vec![DVec3::ZERO; self.positions.len()];
        if solved {
            let mut rhs = std::mem::take(&mut sys.rhs);
            sys.ldl.solve(&mut rhs);
            for (blk, &i) in sys.block_node.iter().enumerate() {
                u[i] = rhs[blk];
            }
            sys.rhs = rhs;
        }
        self.cache.implicit = Some(sys);
        (solved && u.iter().all(|v| v.is_finite())).then_some(u)
    }

    /// The matrix `M + c D + c^2 K` that an implicit step factors at the
    /// current state, for benchmarks of other solvers and for study
    /// outside: `c` is the step `h` for backward Euler, `2 h / 3` for
    /// BDF2 and [`ROS34_GAMMA`](super::ROS34_GAMMA)` * h` for ROS34. `D`
    /// holds the springs' dashpots, the mass damping and the back
    /// dashpots, and `K` the springs' stiffness with their geometric part
    /// (the rare step whose matrix is then not positive definite, under a
    /// strongly compressed spring, factors one with the geometric part of
    /// stretched springs alone instead, which this does not give). Its
    /// rows and columns are the free nodes in the factorisation's
    /// elimination order ([`StepMatrix::nodes`]). Takes `&mut self` to
    /// build and keep the sparsity analysis on first use; the state, and
    /// what the next step does, stay as they were.
    pub fn step_matrix(&mut self, c: f64) -> StepMatrix {
        self.ensure_damping();
        let lengths_current = self.lengths_current;
        let mut sys = self.take_implicit();
        let d: Vec<DVec3> = self.velocities.iter().map(|v| c * *v).collect();
        // The next step's linearisation sets the geometric stiffness it
        // assembles with again; only the lengths' flag must be restored.
        self.assemble_exact(&mut sys, c, &d);
        self.lengths_current = lengths_current;
        let matrix = StepMatrix {
            nodes: sys.block_node.clone(),
            col_ptr: sys.bp.clone(),
            row_index: sys.bi.clone(),
            blocks: sys.bx.clone(),
        };
        self.cache.implicit = Some(sys);
        matrix
    }

    /// The implicit system, built on first use.
    pub(super) fn take_implicit(&mut self) -> Implicit {
        match self.cache.implicit.take() {
            Some(sys) => sys,
            None => Implicit::new(self),
        }
    }

    /// Linearises the forces at the current state and factors the system
    /// ([`Self::assemble`]): with the springs' geometric stiffness in full,
    /// the exact Jacobian, whose error would otherwise damp the ringing by
    /// a share that grows with the step (the `single-leaf` leaf's flapping
    /// under ROS34 at 1/60 s: a damping ratio of 0.94 with it dropped
    /// under compression, 0.036 with it, 0.030 at 0.2 ms); where that
    /// system is not positive definite (a strongly compressed spring),
    /// again with it only under tension, which is positive definite at any
    /// step. Returns the largest strain at this state, as
    /// [`Self::assemble`] does.
    pub(super) fn linearise(
        &mut self,
        sys: &mut Implicit,
        c: f64,
        d: &[DVec3],
    ) -> Result<f64, RodError> {
        let strain = self.assemble_exact(sys, c, d);
        if sys
            .ldl
            .factor_scaled(&sys.bp, &sys.bi, &sys.bx, sys.max_diag)
            .is_ok()
        {
            return Ok(strain);
        }
        sys.geometric = Geometric::TensionOnly;
        let again = self.assemble(sys, c, d);
        if let Err(e) = sys
            .ldl
            .factor_scaled(&sys.bp, &sys.bi, &sys.bx, sys.max_diag)
        {
            return Err(RodError::Unstable {
                time: self.time,
                reason: format!(
                    "the implicit system lost positive definiteness (pivot {:.3e} at column {})",
                    e.pivot, e.column
                ),
            });
        }
        Ok(max_keeping_nan(strain, again))
    }

    /// [`Self::assemble`] with the springs' geometric stiffness in full
    /// (their floors found first if the rest lengths changed): the exact
    /// Jacobian.
    fn assemble_exact(&mut self, sys: &mut Implicit, c: f64, d: &[DVec3]) -> f64 {
        if sys.floors.len() != self.springs.len() {
            sys.floors = self.springs.geometric_floors(&self.rest_positions);
        }
        sys.geometric = Geometric::Full;
        self.assemble(sys, c, d)
    }

    /// Assembles the forces at the current state: the forces on the free
    /// nodes into `sys.forces` (by block; [`Self::total_forces`]'s), the
    /// block matrix `M + c D + c^2 K` into `sys.bx`, where `D` holds the
    /// mass damping, the back dashpots and the springs' dashpots and `K`
    /// the springs' stiffness blocks (with `sys.geometric`'s geometric
    /// stiffness) and the back springs, and `c f - c K d` into `sys.rhs`.
    /// The springs of each part of the factorisation's partition are
    /// assembled in parallel, then those between parts. Returns the
    /// largest strain at this state, or 0 where the step that reached it
    /// returned it already.
    fn assemble(&mut self, sys: &mut Implicit, c: f64, d: &[DVec3]) -> f64 {
        use rayon::prelude::*;
        let mut frames = std::mem::take(&mut self.scratch_frames);
        let back_springs = self.params.back_spring_ratio > 0.0;
        if back_springs {
            self.anchor_frames_into(&mut frames);
        }
        let (x, v) = (&self.positions, &self.velocities);
        let springs = &self.springs;
        let mut lengths = std::mem::take(&mut self.scratch_lengths);
        // The strain at this state was returned by the step that reached
        // it, if that step found these lengths.
        let start_strain = if !self.lengths_current || lengths.len() != springs.len() {
            springs.lengths_and_max_strain(x, &mut lengths)
        } else {
            0.0
        };
        self.lengths_current = false;
        let this = &*self;
        // External, gravity, mass damping and back springs on free node
        // `i`.
        let node_force = |i: usize| {
            let mut f = this.external[i]
                + this.masses[i] * (this.params.gravity - this.mass_damping[i] * v[i]);
            if back_springs && let Some(back) = this.back_spring_force(i, &frames) {
                f -= back;
            }
            f
        };
        // The terms of node `i` itself, after every spring's: its mass,
        // mass damping and back spring on the diagonal block, and its
        // share of `c f - c K d` (the springs' went in with them).
        let node_terms = |i: usize, diagonal: &mut DMat3, force: DVec3, rhs: &mut DVec3| {
            let m = this.masses[i];
            let diag = m * (1.0 + c * this.mass_damping[i])
                + c * c * this.back_stiffness[i]
                + c * this.back_damping[i];
            *diagonal += DMat3::from_diagonal(DVec3::splat(diag));
            *rhs += c * (force - this.back_stiffness[i] * d[i]);
        };
        let Implicit {
            bp,
            bx,
            block_node,
            diag_slot,
            part_springs,
            other_springs,
            part_directions,
            other_directions,
            separator_slots,
            deferred,
            forces,
            rhs,
            ldl,
            geometric,
            floors,
            ..
        } = &mut *sys;
        let (block_node, diag_slot, deferred) = (&block_node[..], &diag_slot[..], &deferred[..]);
        let (geometric, floors) = (*geometric, &floors[..]);
        let assemble = |list: &[SpringSlots], directions: &mut [DVec3], view: &mut Assembly| {
            for (slots, direction) in list.iter().zip(directions) {
                let (s, a, b) = (slots.spring as usize, slots.a as usize, slots.b as usize);
                let floor = match geometric {
                    Geometric::Full => floors[s],
                    Geometric::TensionOnly => 0.0,
                };
                let t = springs.terms_between(s, a, b, x, v, lengths[s], floor);
                *direction = t.n;
                let block = SpringTerms::outer_plus_identity(
                    t.n,
                    c * (c * t.axial + springs.damping[s]),
                    c * c * t.lateral,
                );
                // -c (K d)_a = c K_e (d_b - d_a) goes to a, minus to b.
                let dd = d[b] - d[a];
                let kds = c * (t.n * (t.axial * t.n.dot(dd)) + t.lateral * dd);
                if slots.a_block != NO_SLOT {
                    let k = slots.a_block as usize - view.start;
                    view.forces[k] += t.force;
                    view.bx[slots.a_diag as usize - view.slot] += block;
                    view.rhs[k] += kds;
                }
                if slots.b_block != NO_SLOT {
                    let k = slots.b_block as usize - view.start;
                    view.forces[k] -= t.force;
                    view.bx[slots.b_diag as usize - view.slot] += block;
                    view.rhs[k] -= kds;
                }
                if slots.off != NO_SLOT {
                    view.bx[slots.off as usize - view.slot] -= block;
                }
            }
        };
        // Each part: its nodes' forces, its springs, then the node terms of
        // its blocks that no spring between parts reaches (the others
        // wait for those springs); the largest diagonal magnitude of the
        // blocks it finished.
        let parts = ldl.parts();
        let mut views = split_assembly(parts, bp, &mut bx[..], &mut forces[..], &mut rhs[..]);
        let part_assemble =
            |((view, list), directions): ((&mut Assembly, &Vec<SpringSlots>), &mut Vec<DVec3>)| {
                let start = view.start;
                for (k, f) in view.forces.iter_mut().enumerate() {
                    *f = node_force(block_node[start + k]);
                }
                view.rhs.fill(DVec3::ZERO);
                view.bx.fill(DMat3::ZERO);
                assemble(list, directions, view);
                let mut max_diag = 0.0f64;
                for k in 0..view.forces.len() {
                    let blk = start + k;
                    if deferred[blk] {
                        continue;
                    }
                    let diagonal = &mut view.bx[diag_slot[blk] - view.slot];
                    node_terms(block_node[blk], diagonal, view.forces[k], &mut view.rhs[k]);
                    max_diag = max_abs_diagonal(max_diag, diagonal);
                }
                max_diag
            };
        let part_max: Vec<f64> = if views.len() > 1 {
            views
                .par_iter_mut()
                .zip(part_springs.par_iter())
                .zip(part_directions.par_iter_mut())
                .map(part_assemble)
                .collect()
        } else {
            views
                .iter_mut()
                .zip(part_springs.iter())
                .zip(part_directions.iter_mut())
                .map(part_assemble)
                .collect()
        };
        drop(views);
        // The separator's nodes' forces, then the springs between parts and
        // the separator's, after all parts, into the separator's columns
        // (zeroed first); then the node terms the parts left.
        let separator = ldl.separator();
        for &k in separator {
            forces[k] = node_force(block_node[k]);
            rhs[k] = DVec3::ZERO;
        }
        for &(from, to) in separator_slots.iter() {
            bx[from..to].fill(DMat3::ZERO);
        }
        let mut all = Assembly {
            start: 0,
            slot: 0,
            bx: &mut bx[..],
            forces: &mut forces[..],
            rhs: &mut rhs[..],
        };
        assemble(other_springs, other_directions, &mut all);
        let mut max_diag = part_max.into_iter().fold(0.0f64, f64::max);
        for (blk, _) in deferred.iter().enumerate().filter(|(_, late)| **late) {
            let diagonal = &mut bx[diag_slot[blk]];
            node_terms(block_node[blk], diagonal, forces[blk], &mut rhs[blk]);
            max_diag = max_abs_diagonal(max_diag, diagonal);
        }
        self.scratch_lengths = lengths;
        self.scratch_frames = frames;
        sys.max_diag = max_diag;
        start_strain
    }

    /// `-c (K d + D e)` into `sys.rhs`, by block, with `K` and `D` the
    /// stiffness and damping of the last [`Self::assemble`], whose state
    /// must still be the current one (its spring lengths are still in
    /// `scratch_lengths`): the springs' blocks and dashpots, the back
    /// springs and dashpots and the mass damping.
    pub(super) fn stiffness_rhs(&self, sys: &mut Implicit, c: f64, d: &[DVec3], e: &[DVec3]) {
        use rayon::prelude::*;
        let (x, v) = (&self.positions, &self.velocities);
        let (springs, lengths) = (&self.springs, &self.scratch_lengths);
        let (geometric, floors) = (sys.geometric, &sys.floors[..]);
        // The springs of `list` into `rhs`, whose first block is `start`.
        let add = |list: &[SpringSlots], start: usize, rhs: &mut [DVec3]| {
            for slots in list {
                let (s, a, b) = (slots.spring as usize, slots.a as usize, slots.b as usize);
                let floor = match geometric {
                    Geometric::Full => floors[s],
                    Geometric::TensionOnly => 0.0,
                };
                let t = springs.terms_between(s, a, b, x, v, lengths[s], floor);
                let (dd, de) = (d[b] - d[a], e[b] - e[a]);
                let along = t.axial * t.n.dot(dd) + springs.damping[s] * t.n.dot(de);
                let kds = c * (t.n * along + t.lateral * dd);
                if slots.a_block != NO_SLOT {
                    rhs[slots.a_block as usize - start] += kds;
                }
                if slots.b_block != NO_SLOT {
                    rhs[slots.b_block as usize - start] -= kds;
                }
            }
        };
        sys.rhs.fill(DVec3::ZERO);
        // Each part's springs in parallel, as in the assembly, then the
        // others.
        let mut views = split_rows(sys.ldl.parts(), &mut sys.rhs);
        if views.len() > 1 {
            views
                .par_iter_mut()
                .zip(sys.part_springs.par_iter())
                .for_each(|((start, _, rhs), list)| add(list, *start, rhs));
        } else {
            for ((start, _, rhs), list) in views.iter_mut().zip(&sys.part_springs) {
                add(list, *start, rhs);
            }
        }
        drop(views);
        add(&sys.other_springs, 0, &mut sys.rhs);
        for (blk, &i) in sys.block_node.iter().enumerate() {
            let damping = self.masses[i] * self.mass_damping[i] + self.back_damping[i];
            sys.rhs[blk] -= c * (self.back_stiffness[i] * d[i] + damping * e[i]);
        }
    }

    /// Solves a Rosenbrock stage after the first: its right-hand side
    /// completed with the springs' dashpots, then solved in place, then
    /// `finish(start, rows, by_row)` on the solved rows
    /// ([`BlockLdl::solve_with`], which runs the dashpots of each part's
    /// rows and the work of `finish` in its parallel passes). Where the
    /// last solve gave `A sigma = rho` (`A = M + c D + c^2 K` of the last
    /// [`Self::linearise`]) with `rho = c M r_v - c^2 K r_x`, the next
    /// stage solves for `u = (r_x + sigma, sigma / c)`, whose right-hand
    /// side `c M u_v - c^2 K u_x` is, as `c^2 K sigma = rho - M sigma - c D
    /// sigma`, `2 M sigma - c M r_v + c D sigma`: no stiffness product.
    /// The caller has put `(2 M + c D_node) sigma - c M r_v` in `sys.rhs`
    /// (`D_node` the mass damping and back dashpots); this adds `c D sigma`
    /// of the springs' dashpots along their directions at the assembly,
    /// with `sigma_of` the last solve's `sigma` of a block's entry in
    /// `by_row`, and the state must still be the assembly's. Each row
    /// receives the same terms in the same order as in passes of their
    /// own: its block term, its part's springs, then the springs between
    /// parts, in list order.
    pub(super) fn solve_rosenbrock_stage<S: Send + Sync>(
        &self,
        sys: &mut Implicit,
        c: f64,
        by_row: &mut [S],
        sigma_of: impl Fn(&S) -> DVec3 + Sync,
        finish: impl Fn(usize, &mut [DVec3], &mut [S]) + Sync,
    ) {
        let damping = &self.springs.damping[..];
        let Implicit {
            ldl,
            rhs,
            part_springs,
            part_directions,
            other_springs,
            other_directions,
            other_ends_in_parts,
            ..
        } = sys;
        let mut b = std::mem::take(rhs);
        let in_part = &other_ends_in_parts[..];
        let sigma_at = |by_row: &[S], blk: u32| {
            if blk == NO_SLOT {
                DVec3::ZERO
            } else {
                sigma_of(&by_row[blk as usize])
            }
        };
        // The dashpots of `list` on the ends `side` accepts, into `rows`,
        // whose first block is `start`.
        let add = |list: &[SpringSlots],
                   directions: &[DVec3],
                   by_row: &[S],
                   start: usize,
                   rows: &mut [DVec3],
                   side: &dyn Fn(usize, u32) -> bool| {
            for (k, (slots, &n)) in list.iter().zip(directions).enumerate() {
                let d = damping[slots.spring as usize];
                let on_a = slots.a_block != NO_SLOT && side(2 * k, slots.a_block);
                let on_b = slots.b_block != NO_SLOT && side(2 * k + 1, slots.b_block);
                if d == 0.0 || !(on_a || on_b) {
                    continue;
                }
                let f = n
                    * (c * d
                        * n.dot(sigma_at(by_row, slots.a_block) - sigma_at(by_row, slots.b_block)));
                if on_a {
                    rows[slots.a_block as usize - start] += f;
                }
                if on_b {
                    rows[slots.b_block as usize - start] -= f;
                }
            }
        };
        let (part_springs, part_directions) = (&*part_springs, &*part_directions);
        let (other_springs, other_directions) = (&*other_springs, &*other_directions);
        ldl.solve_with(
            &mut b,
            by_row,
            |part, start, rows, by_row| {
                add(
                    &part_springs[part],
                    &part_directions[part],
                    by_row,
                    start,
                    rows,
                    &|_, _| true,
                );
                let end = start + rows.len();
                let mine = |_, blk: u32| (start..end).contains(&(blk as usize));
                add(other_springs, other_directions, by_row, start, rows, &mine);
            },
            |b, by_row| {
                let in_separator = |side: usize, _| !in_part[side];
                add(other_springs, other_directions, by_row, 0, b, &in_separator);
            },
            finish,
        );
        sys.rhs = b;
    }
}

/// The part of the matrix, forces and right-hand side one part assembles:
/// blocks `[start, ..)` and matrix slots `[slot, ..)`.
struct Assembly<'a> {
    start: usize,
    slot: usize,
    bx: &'a mut [DMat3],
    forces: &'a mut [DVec3],
    rhs: &'a mut [DVec3],
}

/// Each part's columns of the matrix and rows of the forces and the
/// right-hand side, borrowed apart.
fn split_assembly<'a>(
    parts: &[(usize, usize)],
    bp: &[usize],
    bx: &'a mut [DMat3],
    forces: &'a mut [DVec3],
    rhs: &'a mut [DVec3],
) -> Vec<Assembly<'a>> {
    let (mut bx, mut forces, mut rhs) = (Ranges::new(bx), Ranges::new(forces), Ranges::new(rhs));
    parts
        .iter()
        .map(|&(s, e)| Assembly {
            start: s,
            slot: bp[s],
            bx: bx.take(bp[s], bp[e]),
            forces: forces.take(s, e),
            rhs: rhs.take(s, e),
        })
        .collect()
}
