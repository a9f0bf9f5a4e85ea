//! Sparse Cholesky factorisation of the solver's small normal matrices.
//!
//! A glyph's normal matrix has about 7 nonzeros a column and its factor about 13 (AMD
//! ordering), so at a few hundred unknowns faer's general simplicial routines spend
//! most of their time on bookkeeping (elimination reaches, permuted copies, scratch
//! stacks). Here faer computes the ordering and the factor's pattern once; the numeric
//! factorisation (left-looking, over the known pattern) and the triangular solves are
//! plain loops over it. Systems large enough for faer to choose its supernodal
//! factorisation (dense fronts) use faer throughout.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::error::SolveError;
use crate::CoreError;

/// Up to this many unknowns the factorisation is always the simplicial one here; above
/// it faer decides (and its supernodal factorisation wins on large coupled texts).
const SIMPLICIAL_UP_TO: usize = 20_000;

/// The symbolic factorisation of one sparsity pattern, with what its numeric
/// factorisations and solves need.
pub(super) enum Factor {
    Simplicial(Simplicial),
    Faer { symbolic: SymbolicCholesky<usize>, scratch: MemBuffer },
}

/// `P A Pᵀ = L Lᵀ` with L stored by columns, rows ascending and the diagonal first (as
/// its reciprocal, so that the solves multiply).
#[derive(Clone)]
pub(super) struct Simplicial {
    /// `fwd[i]`: the original index at position i of the ordering; `inv` its inverse.
    fwd: Vec<u32>,
    inv: Vec<u32>,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    /// Where each value of A (its upper-triangle CSC order) lands in L.
    a_to_l: Vec<u32>,
    /// Row j of L below the diagonal, by columns k < j: `row_pos` is the position of
    /// L(j, k) and `row_end` the end of column k.
    row_ptr: Vec<u32>,
    row_pos: Vec<u32>,
    row_end: Vec<u32>,
    /// The column k of each of those entries.
    row_col: Vec<u32>,
    /// For the numeric factorisation, in its order (columns j, then their entries L(j, k)):
    /// where each product L(i, k) L(j, k), i ≥ j, lands in column j. Fixed by the pattern,
    /// so the factorisation scatters without a row map.
    update_at: Vec<u32>,
    /// Scratch of the solves and of `mul_add`: per position, up to [`BATCH`] systems'
    /// permuted right-hand sides (or x).
    work_batch: Vec<[[f64; 2]; BATCH]>,
}

/// Systems of one pattern that [`Factor::solve_batch`] solves in one pass over it.
pub(super) const BATCH: usize = 4;

impl Factor {
    /// The symbolic factorisation of the n × n symmetric matrix whose upper triangle is
    /// `pattern` (CSC, rows sorted within columns).
    pub(super) fn new(pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Self, CoreError> {
        let n = pattern.nrows();
        let nnz = pattern.row_idx().len();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: if n <= SIMPLICIAL_UP_TO {
                SupernodalThreshold::FORCE_SIMPLICIAL
            } else {
                SupernodalThreshold::AUTO
            },
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(pattern, Side::Upper, SymmetricOrdering::Amd, params)
            .map_err(|e| CoreError::Solve(SolveError::Symbolic(format!("{e:?}"))))?;
        let fits = |len: usize| len < u32::MAX as usize;
        if let (SymbolicCholeskyRaw::Simplicial(s), true) = (symbolic.raw(), fits(symbolic.len_val()) && fits(nnz)) {
            let (fwd, inv): (Vec<u32>, Vec<u32>) = match symbolic.perm() {
                Some(p) => {
                    let (f, i) = p.arrays();
                    (f.iter().map(|&v| v as u32).collect(), i.iter().map(|&v| v as u32).collect())
                }
                None => ((0..n as u32).collect(), (0..n as u32).collect()),
            };
            let col_ptr: Vec<u32> = s.col_ptr().iter().map(|&v| v as u32).collect();
            let row_idx: Vec<u32> = s.row_idx().iter().map(|&v| v as u32).collect();
            let (ptr, idx) = (pattern.col_ptr(), pattern.row_idx());
            let mut a_to_l = Vec::with_capacity(nnz);
            for c in 0..n {
                for &r in &idx[ptr[c]..ptr[c + 1]] {
                    // (r, c) of A is (inv r, inv c) of P A Pᵀ; L holds its lower triangle.
                    let (pr, pc) = (inv[r] as usize, inv[c] as usize);
                    let (row, col) = (pr.max(pc), pr.min(pc));
                    let range = col_ptr[col] as usize..col_ptr[col + 1] as usize;
                    let k = row_idx[range.clone()]
                        .binary_search(&(row as u32))
                        .map_err(|_| CoreError::Solve(SolveError::PatternMissesEntry))?;
                    a_to_l.push((range.start + k) as u32);
                }
            }
            // Rows of L: L(j, k) for each column k, gathered by j (k ascending).
            let mut row_ptr = vec![0u32; n + 1];
            for &r in &row_idx {
                row_ptr[r as usize + 1] += 1;
            }
            for k in 0..n {
                row_ptr[k + 1] += row_ptr[k];
                // The diagonal is not part of a row's list.
                row_ptr[k + 1] -= 1;
            }
            let mut next = row_ptr.clone();
            let mut row_pos = vec![0u32; row_ptr[n] as usize];
            let mut row_end = vec![0u32; row_ptr[n] as usize];
            let mut row_col = vec![0u32; row_ptr[n] as usize];
            for k in 0..n {
                let (s, e) = (col_ptr[k], col_ptr[k + 1]);
                for p in s + 1..e {
                    let j = row_idx[p as usize] as usize;
                    let at = next[j] as usize;
                    next[j] += 1;
                    row_pos[at] = p;
                    row_end[at] = e;
                    row_col[at] = k as u32;
                }
            }
            let mut update_at = Vec::new();
            let mut map = vec![0u32; n];
            for j in 0..n {
                let (s, e) = (col_ptr[j] as usize, col_ptr[j + 1] as usize);
                for p in s..e {
                    map[row_idx[p] as usize] = p as u32;
                }
                let rows = row_ptr[j] as usize..row_ptr[j + 1] as usize;
                for (&pos, &end) in row_pos[rows.clone()].iter().zip(&row_end[rows]) {
                    update_at.extend((pos..end).map(|p| map[row_idx[p as usize] as usize]));
                }
            }
            if !fits(update_at.len()) {
                return Err(CoreError::Solve(SolveError::TooLarge));
            }
            return Ok(Factor::Simplicial(Simplicial {
                fwd,
                inv,
                col_ptr,
                row_idx,
                a_to_l,
                row_ptr,
                row_pos,
                row_end,
                row_col,
                update_at,
                work_batch: vec![[[0.0; 2]; BATCH]; n],
            }));
        }
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(2, Par::Seq),
        ]);
        let scratch = MemBuffer::try_new(req).map_err(|_| CoreError::Solve(SolveError::OutOfMemory))?;
        Ok(Factor::Faer { symbolic, scratch })
    }

    /// A copy of a simplicial symbolic factor (`None` for faer's), for another matrix of
    /// the same pattern: equal glyphs share their pattern, and copying it costs a fraction
    /// of ordering and analysing it again.
    pub(super) fn clone_simplicial(&self) -> Option<Factor> {
        match self {
            Factor::Simplicial(s) => Some(Factor::Simplicial(s.clone())),
            Factor::Faer { .. } => None,
        }
    }

    /// Length of a numeric factor's values.
    pub(super) fn len_val(&self) -> usize {
        match self {
            Factor::Simplicial(s) => s.row_idx.len(),
            Factor::Faer { symbolic, .. } => symbolic.len_val(),
        }
    }

    /// Whether `l_values` alone give back the matrix ([`mul_add`](Self::mul_add)).
    pub(super) fn is_simplicial(&self) -> bool {
        matches!(self, Factor::Simplicial(_))
    }

    /// Factorises the matrix with upper-triangle `values` (of `pattern`) into `l_values`.
    pub(super) fn factor(
        &mut self,
        pattern: SymbolicSparseColMatRef<'_, usize>,
        values: &[f64],
        l_values: &mut [f64],
    ) -> Result<(), CoreError> {
        match self {
            Factor::Simplicial(s) => s.factor(values, l_values),
            Factor::Faer { symbolic, scratch } => {
                let a = SparseColMatRef::new(pattern, values);
                symbolic
                    .factorize_numeric_llt(
                        l_values,
                        a,
                        Side::Upper,
                        Default::default(),
                        Par::Seq,
                        MemStack::new(scratch),
                        Default::default(),
                    )
                    .map_err(|e| CoreError::Solve(SolveError::Numeric(e.to_string())))?;
                Ok(())
            }
        }
    }

    /// [`Factor::factor`] for `B` ≤ [`BATCH`] matrices of this pattern at once, each with its
    /// upper-triangle `values[b]` into `l_values[b]` (each `len_val` long). Each matrix's
    /// arithmetic is [`Factor::factor`]'s, in the same order, so the factors are the same
    /// to the bit; one pass over the pattern serves them all, and their independent
    /// updates overlap. Returns `false` when a matrix is not positive definite (the
    /// factors are then unspecified: factorise one at a time for the error) and for faer's
    /// factor, which this does not batch. `work` is scratch, a caller's, so that the many
    /// symbolic factors a text keeps (one a glyph) do not each hold [`BATCH`] factors' worth.
    pub(super) fn factor_lanes<const B: usize>(
        &self,
        values: [&[f64]; B],
        l_values: [&mut [f64]; B],
        work: &mut Vec<[f64; BATCH]>,
    ) -> bool {
        match self {
            Factor::Simplicial(s) => s.factor_lanes(values, l_values, work),
            Factor::Faer { .. } => false,
        }
    }

    /// Solves in place with the factor `l_values` for `rhs` (column-major n × 2).
    pub(super) fn solve(&mut self, l_values: &[f64], rhs: &mut [f64]) {
        match self {
            Factor::Simplicial(s) => s.solve(l_values, rhs),
            Factor::Faer { symbolic, scratch } => {
                let n = symbolic.nrows();
                let llt = LltRef::new(symbolic, l_values);
                let rhs = MatMut::from_column_major_slice_mut(rhs, n, 2);
                llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(scratch));
            }
        }
    }

    /// [`Factor::solve`] for `B` ≤ [`BATCH`] systems of this pattern at once, each with its own
    /// factor `l_values[b]` and right-hand sides `rhs[b]`. Each system's arithmetic is
    /// [`Factor::solve`]'s, in the same order, so the results are the same to the bit; one
    /// pass over the pattern serves them all, and their independent sums overlap.
    pub(super) fn solve_batch<const B: usize>(&mut self, l_values: [&[f64]; B], rhs: [&mut [f64]; B]) {
        match self {
            Factor::Simplicial(s) => s.solve_lanes(l_values, rhs),
            Factor::Faer { .. } => {
                for (l, r) in l_values.into_iter().zip(rhs) {
                    self.solve(l, r);
                }
            }
        }
    }

    /// `y += L Lᵀ x` (the factorised matrix times x; column-major n × 2). Only for the
    /// simplicial factor; does nothing otherwise.
    pub(super) fn mul_add(&mut self, l_values: &[f64], x: &[f64], y: &mut [f64]) {
        if let Factor::Simplicial(s) = self {
            s.mul_add_lanes([l_values], [x], [y]);
        }
    }

    /// [`Factor::mul_add`] for `B` ≤ [`BATCH`] factors of this pattern at once, each
    /// with its own `x[b]` and `y[b]`: each one's arithmetic is the single one's, in the
    /// same order, so the same sums to the bit.
    pub(super) fn mul_add_batch<const B: usize>(&mut self, l_values: [&[f64]; B], x: [&[f64]; B], y: [&mut [f64]; B]) {
        if let Factor::Simplicial(s) = self {
            s.mul_add_lanes(l_values, x, y);
        }
    }
}

impl Simplicial {
    fn factor(&mut self, values: &[f64], l: &mut [f64]) -> Result<(), CoreError> {
        let n = self.fwd.len();
        l.fill(0.0);
        for (&v, &at) in values.iter().zip(&self.a_to_l) {
            l[at as usize] += v;
        }
        let mut next = 0usize;
        for j in 0..n {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            // Column j less L(j:, k) L(j, k) for each earlier column k with L(j, k) ≠ 0.
            let rows = self.row_ptr[j] as usize..self.row_ptr[j + 1] as usize;
            for (&pos, &end) in self.row_pos[rows.clone()].iter().zip(&self.row_end[rows]) {
                let (pos, end) = (pos as usize, end as usize);
                let ljk = l[pos];
                let targets = &self.update_at[next..next + (end - pos)];
                next += end - pos;
                for (p, &at) in (pos..end).zip(targets) {
                    l[at as usize] -= l[p] * ljk;
                }
            }
            let d = l[s];
            if !(d > 0.0 && d.is_finite()) {
                return Err(CoreError::Solve(SolveError::NotPositiveDefinite { pivot: d, column: j }));
            }
            let d = d.sqrt();
            let r = 1.0 / d;
            // The diagonal is kept as its reciprocal; the column below is L's.
            l[s] = r;
            for v in &mut l[s + 1..e] {
                *v *= r;
            }
        }
        Ok(())
    }

    /// [`Simplicial::factor`] for `B` ≤ [`BATCH`] matrices, one a lane of the scratch: the
    /// same steps for each, in the same order.
    fn factor_lanes<const B: usize>(&self, values: [&[f64]; B], l: [&mut [f64]; B], w: &mut Vec<[f64; BATCH]>) -> bool {
        const { assert!(B <= BATCH) };
        let n = self.fwd.len();
        w.clear();
        w.resize(self.row_idx.len(), [0.0; BATCH]);
        for (i, &at) in self.a_to_l.iter().enumerate() {
            let slot = &mut w[at as usize];
            for b in 0..B {
                slot[b] += values[b][i];
            }
        }
        let mut next = 0usize;
        for j in 0..n {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let rows = self.row_ptr[j] as usize..self.row_ptr[j + 1] as usize;
            for (&pos, &end) in self.row_pos[rows.clone()].iter().zip(&self.row_end[rows]) {
                let (pos, end) = (pos as usize, end as usize);
                let ljk = w[pos];
                let targets = &self.update_at[next..next + (end - pos)];
                next += end - pos;
                for (p, &at) in (pos..end).zip(targets) {
                    let lp = w[p];
                    let t = &mut w[at as usize];
                    for b in 0..B {
                        t[b] -= lp[b] * ljk[b];
                    }
                }
            }
            let d = w[s];
            if !d[..B].iter().all(|&d| d > 0.0 && d.is_finite()) {
                return false;
            }
            let r: [f64; B] = std::array::from_fn(|b| 1.0 / d[b].sqrt());
            w[s][..B].copy_from_slice(&r);
            for v in &mut w[s + 1..e] {
                for b in 0..B {
                    v[b] *= r[b];
                }
            }
        }
        for (b, lb) in l.into_iter().enumerate() {
            for (x, v) in lb.iter_mut().zip(w.iter()) {
                *x = v[b];
            }
        }
        true
    }

    fn solve(&mut self, l: &[f64], rhs: &mut [f64]) {
        self.solve_lanes([l], [rhs]);
    }

    /// Solves `B` ≤ [`BATCH`] systems of the pattern, one a lane of the scratch: for each, the
    /// permuted right-hand sides, L u = w by rows (independent loads, where going by columns
    /// chains stores), then Lᵀ v = u by columns of L (rows of Lᵀ), and back. One system's
    /// arithmetic does not depend on `B`.
    fn solve_lanes<const B: usize>(&mut self, l: [&[f64]; B], rhs: [&mut [f64]; B]) {
        const { assert!(B <= BATCH) };
        let n = self.fwd.len();
        let w = &mut self.work_batch;
        for (b, r) in rhs.iter().enumerate() {
            let (x, y) = r.split_at(n);
            for (wi, &f) in w.iter_mut().zip(&self.fwd) {
                wi[b] = [x[f as usize], y[f as usize]];
            }
        }
        for j in 0..n {
            let rows = self.row_ptr[j] as usize..self.row_ptr[j + 1] as usize;
            let mut acc = w[j];
            for (&pos, &k) in self.row_pos[rows.clone()].iter().zip(&self.row_col[rows]) {
                let wk = w[k as usize];
                for b in 0..B {
                    let v = l[b][pos as usize];
                    acc[b][0] -= v * wk[b][0];
                    acc[b][1] -= v * wk[b][1];
                }
            }
            let d = self.col_ptr[j] as usize;
            for b in 0..B {
                let r = l[b][d];
                w[j][b] = [acc[b][0] * r, acc[b][1] * r];
            }
        }
        for j in (0..n).rev() {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let mut acc = w[j];
            for (p, &i) in (s + 1..e).zip(&self.row_idx[s + 1..e]) {
                let wi = w[i as usize];
                for b in 0..B {
                    let v = l[b][p];
                    acc[b][0] -= v * wi[b][0];
                    acc[b][1] -= v * wi[b][1];
                }
            }
            for b in 0..B {
                let r = l[b][s];
                w[j][b] = [acc[b][0] * r, acc[b][1] * r];
            }
        }
        for (b, r) in rhs.into_iter().enumerate() {
            let (x, y) = r.split_at_mut(n);
            for (i, &p) in self.inv.iter().enumerate() {
                let v = w[p as usize][b];
                x[i] = v[0];
                y[i] = v[1];
            }
        }
    }

    /// `y[b] += L_b L_bᵀ x[b]` for `B` ≤ [`BATCH`] factors of the pattern, one a lane of
    /// the scratch. One product's arithmetic does not depend on `B`.
    fn mul_add_lanes<const B: usize>(&mut self, l: [&[f64]; B], x: [&[f64]; B], y: [&mut [f64]; B]) {
        const { assert!(B <= BATCH) };
        let n = self.fwd.len();
        let w = &mut self.work_batch;
        for (b, xb) in x.iter().enumerate() {
            let (x0, x1) = xb.split_at(n);
            for (wi, &f) in w.iter_mut().zip(&self.fwd) {
                wi[b] = [x0[f as usize], x1[f as usize]];
            }
        }
        // u = Lᵀ w: row j of Lᵀ is column j of L. Ascending j reads only later entries,
        // which are still w's.
        for j in 0..n {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let mut acc = [[0.0; 2]; B];
            for b in 0..B {
                let d = 1.0 / l[b][s];
                acc[b] = [w[j][b][0] * d, w[j][b][1] * d];
            }
            for (p, &i) in (s + 1..e).zip(&self.row_idx[s + 1..e]) {
                let wi = w[i as usize];
                for b in 0..B {
                    let v = l[b][p];
                    acc[b][0] += v * wi[b][0];
                    acc[b][1] += v * wi[b][1];
                }
            }
            w[j][..B].copy_from_slice(&acc);
        }
        // L u, by columns from the last: column j adds to rows below j, which are done.
        for j in (0..n).rev() {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let u = w[j];
            for (p, &i) in (s + 1..e).zip(&self.row_idx[s + 1..e]) {
                let wi = &mut w[i as usize];
                for b in 0..B {
                    let v = l[b][p];
                    wi[b][0] += v * u[b][0];
                    wi[b][1] += v * u[b][1];
                }
            }
            for b in 0..B {
                let d = 1.0 / l[b][s];
                w[j][b] = [u[b][0] * d, u[b][1] * d];
            }
        }
        for (b, yb) in y.into_iter().enumerate() {
            let (y0, y1) = yb.split_at_mut(n);
            for (i, &p) in self.inv.iter().enumerate() {
                let v = w[p as usize][b];
                y0[i] += v[0];
                y1[i] += v[1];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use faer::sparse::SymbolicSparseColMat;

    /// A random sparse symmetric positive definite matrix: a weighted graph Laplacian (each
    /// node joined to a few random others) plus `shift` on the diagonal, as the upper triangle
    /// in CSC with rows sorted, and its full dense form for checking.
    fn spd(n: usize, links: usize, shift: f64, rng: &mut Rng) -> (SymbolicSparseColMat<usize>, Vec<f64>, Vec<f64>) {
        let mut dense = vec![0.0; n * n];
        for i in 0..n {
            dense[i * n + i] += shift;
            for _ in 0..links {
                let j = (rng.next_f64() * n as f64) as usize % n;
                if j == i {
                    continue;
                }
                let w = 0.1 + rng.next_f64();
                dense[i * n + i] += w;
                dense[j * n + j] += w;
                dense[i * n + j] -= w;
                dense[j * n + i] -= w;
            }
        }
        let (mut col_ptr, mut row_idx, mut values) = (vec![0usize], Vec::new(), Vec::new());
        for c in 0..n {
            for r in 0..=c {
                if dense[r * n + c] != 0.0 {
                    row_idx.push(r);
                    values.push(dense[r * n + c]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        (SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx), values, dense)
    }

    fn residual(dense: &[f64], n: usize, x: &[f64], b: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for c in 0..2 {
            for i in 0..n {
                let ax: f64 = (0..n).map(|j| dense[i * n + j] * x[c * n + j]).sum();
                worst = worst.max((ax - b[c * n + i]).abs());
            }
        }
        worst
    }

    /// [`BATCH`] factors of `values` scaled by 1, 1.25, 1.5 and 1.75, for the batched
    /// solves and products to be compared with single ones.
    fn scaled_factors(f: &mut Factor, pattern: &SymbolicSparseColMat<usize>, values: &[f64]) -> Vec<Vec<f64>> {
        (0..BATCH)
            .map(|b| {
                let scaled: Vec<f64> = values.iter().map(|v| v * (1.0 + 0.25 * b as f64)).collect();
                let mut l = vec![0.0; f.len_val()];
                f.factor(pattern.as_ref(), &scaled, &mut l).unwrap();
                l
            })
            .collect()
    }

    /// The batched solve is the single one, to the bit, for each of its systems (four
    /// factors of one pattern, as a glyph's frames are). faer's factors (larger systems)
    /// are solved one at a time by it.
    #[test]
    fn a_batch_solves_each_system_as_alone() {
        let mut rng = Rng(0x5eed_ba7c);
        for (n, links) in [(1, 0), (7, 2), (60, 3), (300, 3)] {
            let (pattern, values, _) = spd(n, links, 0.05, &mut rng);
            let mut f = Factor::new(pattern.as_ref()).unwrap();
            assert!(f.is_simplicial());
            let ls = scaled_factors(&mut f, &pattern, &values);
            let rhs: Vec<Vec<f64>> = (0..BATCH).map(|_| (0..2 * n).map(|_| rng.next_f64() - 0.5).collect()).collect();
            let alone: Vec<Vec<f64>> = ls
                .iter()
                .zip(&rhs)
                .map(|(l, b)| {
                    let mut x = b.clone();
                    f.solve(l, &mut x);
                    x
                })
                .collect();
            let mut batch = rhs.clone();
            let [a, b, c, d] = &mut batch[..] else { unreachable!("BATCH is 4") };
            f.solve_batch(std::array::from_fn(|i| &ls[i][..]), [a, b, c, d]);
            for (x, y) in batch.iter().zip(&alone) {
                assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()), "n = {n}");
            }
        }
    }

    /// The batched factorisation is the single one, to the bit, for each of its matrices;
    /// one matrix that is not positive definite fails the batch.
    #[test]
    fn a_batch_factorises_each_matrix_as_alone() {
        let mut rng = Rng(0x5eed_fac7);
        for (n, links) in [(1, 0), (7, 2), (60, 3), (300, 3)] {
            let (pattern, values, _) = spd(n, links, 0.05, &mut rng);
            let mut f = Factor::new(pattern.as_ref()).unwrap();
            let scaled: Vec<Vec<f64>> = (0..BATCH)
                .map(|b| values.iter().map(|v| v * (1.0 + 0.3 * b as f64 + 0.01 * rng.next_f64())).collect())
                .collect();
            let alone: Vec<Vec<f64>> = scaled
                .iter()
                .map(|v| {
                    let mut l = vec![0.0; f.len_val()];
                    f.factor(pattern.as_ref(), v, &mut l).unwrap();
                    l
                })
                .collect();
            let mut batch = vec![vec![f64::NAN; f.len_val()]; BATCH];
            let [a, b, c, d] = &mut batch[..] else { unreachable!("BATCH is 4") };
            let mut work = Vec::new();
            assert!(f.factor_lanes(std::array::from_fn(|i| &scaled[i][..]), [a, b, c, d], &mut work), "n = {n}");
            for (x, y) in batch.iter().zip(&alone) {
                assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()), "n = {n}");
            }
            // The last diagonal entry of one matrix negated: that one alone fails, and so
            // does the batch.
            let mut bad = scaled.clone();
            let last = values.len() - 1;
            bad[2][last] = -bad[2][last];
            let mut l = vec![0.0; f.len_val()];
            assert!(f.factor(pattern.as_ref(), &bad[2], &mut l).is_err());
            let [a, b, c, d] = &mut batch[..] else { unreachable!("BATCH is 4") };
            assert!(!f.factor_lanes(std::array::from_fn(|i| &bad[i][..]), [a, b, c, d], &mut work), "n = {n}");
        }
    }

    /// The batched product L Lᵀ x is the single one, to the bit, for each factor, on
    /// two to four factors at once; so are the solves of fewer than [`BATCH`] systems.
    #[test]
    fn batched_products_and_short_batches_are_each_as_alone() {
        let mut rng = Rng(0x5eed_3a11);
        for (n, links) in [(1, 0), (7, 2), (60, 3), (300, 3)] {
            let (pattern, values, _) = spd(n, links, 0.05, &mut rng);
            let mut f = Factor::new(pattern.as_ref()).unwrap();
            let ls = scaled_factors(&mut f, &pattern, &values);
            let xs: Vec<Vec<f64>> = (0..BATCH).map(|_| (0..2 * n).map(|_| rng.next_f64() - 0.5).collect()).collect();
            let (products, solved): (Vec<Vec<f64>>, Vec<Vec<f64>>) = ls
                .iter()
                .zip(&xs)
                .map(|(l, x)| {
                    let mut y: Vec<f64> = x.iter().map(|v| v * 0.5).collect();
                    f.mul_add(l, x, &mut y);
                    let mut s = x.clone();
                    f.solve(l, &mut s);
                    (y, s)
                })
                .unzip();
            let same = |a: &[Vec<f64>], b: &[Vec<f64>]| {
                a.iter().zip(b).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
            };
            let mut ys: Vec<Vec<f64>> = xs.iter().map(|x| x.iter().map(|v| v * 0.5).collect()).collect();
            let [a, b, c, d] = &mut ys[..] else { unreachable!("BATCH is 4") };
            f.mul_add_batch([&ls[0][..], &ls[1], &ls[2], &ls[3]], [&xs[0][..], &xs[1], &xs[2], &xs[3]], [a, b, c, d]);
            assert!(same(&ys, &products), "n = {n}: four products");
            let mut ys: Vec<Vec<f64>> = xs.iter().map(|x| x.iter().map(|v| v * 0.5).collect()).collect();
            let [a, b, ..] = &mut ys[..] else { unreachable!("BATCH is 4") };
            f.mul_add_batch([&ls[0][..], &ls[1]], [&xs[0][..], &xs[1]], [a, b]);
            assert!(same(&ys[..2], &products[..2]), "n = {n}: two products");
            let mut s = xs.clone();
            let [a, b, c, ..] = &mut s[..] else { unreachable!("BATCH is 4") };
            f.solve_batch([&ls[0][..], &ls[1], &ls[2]], [a, b, c]);
            assert!(same(&s[..3], &solved[..3]), "n = {n}: three solves");
        }
    }

    #[test]
    fn solves_random_spd_systems_to_rounding() {
        let mut rng = Rng(0x5eed_c401);
        for (n, links) in [(1, 0), (2, 1), (7, 2), (60, 3), (300, 3)] {
            let (pattern, values, dense) = spd(n, links, 0.05, &mut rng);
            let mut f = Factor::new(pattern.as_ref()).unwrap();
            assert!(f.is_simplicial(), "n = {n} is below the simplicial limit");
            let mut l = vec![0.0; f.len_val()];
            f.factor(pattern.as_ref(), &values, &mut l).unwrap();
            let b: Vec<f64> = (0..2 * n).map(|_| rng.next_f64() - 0.5).collect();
            let mut x = b.clone();
            f.solve(&l, &mut x);
            let r = residual(&dense, n, &x, &b);
            assert!(r < 1e-10, "n = {n}: residual {r}");
            // L Lᵀ x gives back b.
            let mut y = vec![0.0; 2 * n];
            f.mul_add(&l, &x, &mut y);
            let worst = y.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-10, "n = {n}: L Lᵀ x is off by {worst}");
            // Factorising new values on the same pattern (as the guard rounds do) works too.
            let stiffer: Vec<f64> = values.iter().map(|v| v * 2.0).collect();
            f.factor(pattern.as_ref(), &stiffer, &mut l).unwrap();
            let mut x2 = b.clone();
            f.solve(&l, &mut x2);
            assert!(x2.iter().zip(&x).all(|(a, b)| (a * 2.0 - b).abs() < 1e-9), "n = {n}: half the solution");
        }
    }

    #[test]
    fn an_indefinite_matrix_is_an_error_not_a_wrong_answer() {
        let mut rng = Rng(7);
        let (pattern, mut values, _) = spd(20, 2, 0.05, &mut rng);
        // Flip the sign of the last diagonal entry (the last value of the last column).
        let last = values.len() - 1;
        values[last] = -values[last];
        let mut f = Factor::new(pattern.as_ref()).unwrap();
        let mut l = vec![0.0; f.len_val()];
        let err = f.factor(pattern.as_ref(), &values, &mut l).unwrap_err();
        assert!(err.to_string().contains("not positive definite"), "{err}");
        // NaN in the input is refused the same way.
        values[last] = f64::NAN;
        assert!(f.factor(pattern.as_ref(), &values, &mut l).is_err());
    }

    #[test]
    fn large_systems_go_to_faer_and_agree() {
        // A chain past SIMPLICIAL_UP_TO: faer chooses the factorisation there.
        let n = SIMPLICIAL_UP_TO + 500;
        let (mut col_ptr, mut row_idx, mut values) = (vec![0usize], Vec::new(), Vec::new());
        for c in 0..n {
            if c > 0 {
                row_idx.push(c - 1);
                values.push(-1.0);
            }
            row_idx.push(c);
            values.push(2.5);
            col_ptr.push(row_idx.len());
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let mut f = Factor::new(pattern.as_ref()).unwrap();
        let mut l = vec![0.0; f.len_val()];
        f.factor(pattern.as_ref(), &values, &mut l).unwrap();
        let b: Vec<f64> = (0..2 * n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let mut x = b.clone();
        f.solve(&l, &mut x);
        for c in 0..2 {
            for i in 0..n {
                let at = |j: usize| x[c * n + j];
                let ax = 2.5 * at(i) - if i > 0 { at(i - 1) } else { 0.0 } - if i + 1 < n { at(i + 1) } else { 0.0 };
                assert!((ax - b[c * n + i]).abs() < 1e-9, "row {i}");
            }
        }
    }
}
