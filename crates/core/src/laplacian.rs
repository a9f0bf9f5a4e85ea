//! Position optimisation on Laplacian coordinates (the paper's §3.3).
//!
//! `L_j(C) = Σ_k ω_jk C_k − C_j` over the K nearest neighbours `N_j` of the rest shape,
//! with `ω_jk ∝ 1/‖C_k − C_j‖²` normalised over `N_j`. Each frame minimises
//! `α Σ_j ‖L_j(C') − L_j^0‖^e + Σ_j ‖C'_j − C_j^f‖^e`.
//!
//! Conventions, precisely:
//! - `L^0` uses weights computed on the rest shape C⁰. Per frame the weights are
//!   frozen at the aligned positions C^f, so with e = 2 the problem is linear:
//!   `(α WᵀW + I) C' = α Wᵀ L⁰ + C^f`, one matrix for x and y.
//! - Distances in the weights are floored at [`DISTANCE_FLOOR`] times the rest shape's
//!   bounding-box diagonal, so coincident control points (common in fonts) get a large
//!   finite weight that keeps them together instead of a division by zero.
//! - A point without neighbours (a one-point shape) has no glyph term.
//! - e ≠ 2 uses iteratively reweighted least squares from the e = 2 solution. For
//!   e < 1 the objective is not convex and the result is a local minimum near it.
//!
//! The sparsity pattern of the normal matrix depends only on the neighbourhoods, so
//! its symbolic Cholesky factorisation (with AMD ordering) is computed once in
//! [`LaplacianSolver::new`]; each frame only refills values into the fixed pattern and
//! refactorises numerically.

use faer::sparse::SymbolicSparseColMat;
use kurbo::{Point, Vec2};

use crate::error::{OutlineError, ParameterError};
use crate::neighbors::k_nearest;
use crate::CoreError;

mod cholesky;
mod temporal;
pub use temporal::TemporalParams;

/// Weight distances are floored at this fraction of the rest shape's size.
pub const DISTANCE_FLOOR: f64 = 1e-6;
/// IRLS residuals are floored at this fraction of the rest shape's size.
const IRLS_FLOOR: f64 = 1e-6;
/// IRLS iteration cap; each iteration is one numeric factorisation and solve.
const IRLS_MAX_ITERATIONS: usize = 8;
/// IRLS stops once an iteration lowers the objective by less than this fraction.
const IRLS_REL_TOL: f64 = 1e-10;

/// Parameters of the position optimisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaplacianParams {
    /// Weight of shape preservation against motion (α, the paper's default 2).
    pub alpha: f64,
    /// Norm exponent (e, default 2). e = 2 is one linear solve; other values use
    /// iteratively reweighted least squares.
    pub exponent: f64,
    /// Neighbours per point (K, default 3).
    pub neighbors: usize,
}

impl Default for LaplacianParams {
    fn default() -> Self {
        LaplacianParams { alpha: 2.0, exponent: 2.0, neighbors: 3 }
    }
}

/// The two terms of the objective for one frame, each `Σ_j ‖·‖^e`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// `Σ_j ‖L_j(C') − L_j^0‖^e`, with weights frozen at the aligned positions.
    pub glyph: f64,
    /// `Σ_j ‖C'_j − C_j^f‖^e`.
    pub motion: f64,
}

impl Energy {
    /// `α · glyph + motion`, the minimised objective.
    pub fn total(&self, alpha: f64) -> f64 {
        alpha * self.glyph + self.motion
    }
}

/// A solver built once for a rest shape and reused for every frame: neighbourhoods,
/// rest Laplacian coordinates and the symbolic factorisation are computed once.
pub struct LaplacianSolver {
    params: LaplacianParams,
    /// Rest shape size (bounding-box diagonal, 1 when degenerate).
    scale: f64,
    /// Neighbourhoods as CSR: `nbr_idx[nbr_ptr[j]..nbr_ptr[j + 1]]` is `N_j`.
    nbr_ptr: Vec<usize>,
    nbr_idx: Vec<u32>,
    rest_lap: Vec<Vec2>,
    /// Per row j, the positions in `values` of the upper-triangle products of its
    /// slots `[j, N_j...]`, in the order `for p { for q in p.. }`.
    pair_ptr: Vec<usize>,
    pair_pos: Vec<u32>,
    diag_pos: Vec<u32>,
    system: Option<NormalSystem>,
    /// The joint (temporal) system of the last [`solve_sequence`](Self::solve_sequence):
    /// its pattern and symbolic factor do not change with the values (stiffness, the
    /// aligned frames), so the geometry guard's re-solves only factor it again.
    temporal: Option<temporal::TemporalSystem>,
    /// The per-frame factors of the iterative joint solve, kept between solves so that
    /// only frames whose system changed are factorised again.
    frame_factors: Option<temporal::FrameFactors>,
    /// The joint solve's pinned first frame, solved on its own, with what it was solved
    /// from: a guard round or the next deformation that leaves frame 1 alone reuses it.
    pinned: Option<temporal::PinnedFrame>,
    /// Serves one deformation only ([`LaplacianSolver::set_single_use`]).
    single_use: bool,
    // Per-frame scratch, kept to avoid reallocating.
    frame_w: Vec<f64>,
    glyph_w: Vec<f64>,
    motion_w: Vec<f64>,
    /// Per-point multiplier of α (1 everywhere unless the geometry guard stiffened
    /// a region): see [`LaplacianSolver::set_stiffness`].
    stiffness: Vec<f64>,
}

/// The normal matrix in a fixed upper-triangular CSC pattern, its symbolic factor
/// and all numeric scratch.
struct NormalSystem {
    pattern: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    factor: cholesky::Factor,
    l_values: Vec<f64>,
    /// Right-hand sides, column-major n × 2 (x then y); overwritten by the solution.
    rhs: Vec<f64>,
}

impl NormalSystem {
    /// The system of an n × n symmetric matrix whose upper triangle has nonzeros at
    /// `entries` ((column, row) with row ≤ column, sorted, distinct), with the symbolic
    /// factor (AMD ordering) and scratch for a numeric factorisation and a 2-column solve.
    fn with_pattern(n: usize, entries: &[(usize, usize)]) -> Result<Self, CoreError> {
        let mut col_ptr = vec![0usize; n + 1];
        for &(c, _) in entries {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let row_idx: Vec<usize> = entries.iter().map(|&(_, r)| r).collect();
        let nnz = row_idx.len();
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let factor = cholesky::Factor::new(pattern.as_ref())?;
        Ok(NormalSystem {
            pattern,
            values: vec![0.0; nnz],
            l_values: vec![0.0; factor.len_val()],
            factor,
            rhs: vec![0.0; 2 * n],
        })
    }

    /// A copy for another matrix of this pattern, when its factor is simplicial.
    fn clone_simplicial(&self) -> Option<Self> {
        Some(NormalSystem {
            pattern: self.pattern.clone(),
            values: vec![0.0; self.values.len()],
            factor: self.factor.clone_simplicial()?,
            l_values: vec![0.0; self.l_values.len()],
            rhs: vec![0.0; self.rhs.len()],
        })
    }

    /// Where (column, row) lies in `values`; the entry must be in the pattern.
    fn position(&self, row: usize, col: usize) -> u32 {
        let (ptr, idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        let range = ptr[col]..ptr[col + 1];
        // Present by construction; rows within a column are sorted.
        let k = idx[range.clone()].binary_search(&row).unwrap_or(0);
        (range.start + k) as u32
    }

    /// Factorises the matrix with `values` (this pattern) numerically into `l_values`.
    fn factor_into(&mut self, values: &[f64], l_values: &mut [f64]) -> Result<(), CoreError> {
        self.factor.factor(self.pattern.as_ref(), values, l_values)
    }

    /// Solves in place with the factor `l_values` (from [`factor_into`](Self::factor_into))
    /// for the right-hand sides `rhs` (column-major n × 2).
    fn solve_with(&mut self, l_values: &[f64], rhs: &mut [f64]) {
        self.factor.solve(l_values, rhs);
    }

    /// `y += A x` for the symmetric matrix with `values` (this pattern, upper triangle)
    /// and column-major n × 2 `x` and `y`.
    fn mul_add(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        let n = self.pattern.nrows();
        let (ptr, idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        let (x0, x1) = x.split_at(n);
        let (y0, y1) = y.split_at_mut(n);
        for c in 0..n {
            let (mut s0, mut s1) = (0.0, 0.0);
            for k in ptr[c]..ptr[c + 1] {
                let (r, v) = (idx[k], values[k]);
                s0 += v * x0[r];
                s1 += v * x1[r];
                if r != c {
                    y0[r] += v * x0[c];
                    y1[r] += v * x1[c];
                }
            }
            y0[c] += s0;
            y1[c] += s1;
        }
    }

    fn factor_and_solve(&mut self) -> Result<(), CoreError> {
        let mut l_values = std::mem::take(&mut self.l_values);
        let mut rhs = std::mem::take(&mut self.rhs);
        let values = std::mem::take(&mut self.values);
        let result = self.factor_into(&values, &mut l_values);
        if result.is_ok() {
            self.solve_with(&l_values, &mut rhs);
        }
        self.values = values;
        self.rhs = rhs;
        self.l_values = l_values;
        result
    }
}

fn check_params(p: &LaplacianParams) -> Result<(), CoreError> {
    if !(p.alpha.is_finite() && p.alpha >= 0.0) {
        return Err(CoreError::OutOfRange { name: "α", range: "a finite number ≥ 0", value: p.alpha });
    }
    if !(p.exponent.is_finite() && p.exponent > 0.0) {
        return Err(CoreError::OutOfRange { name: "e", range: "a finite number > 0", value: p.exponent });
    }
    if p.neighbors == 0 {
        return Err(CoreError::InvalidParameter(ParameterError::NoNeighbors));
    }
    Ok(())
}

pub(crate) fn shape_scale(points: &[Point]) -> f64 {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in points {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let d = (x1 - x0).hypot(y1 - y0);
    if d.is_normal() {
        d
    } else {
        1.0
    }
}

/// ‖v‖^e, with the common e = 2 kept exact.
fn pow_norm(v: Vec2, e: f64) -> f64 {
    if e == 2.0 {
        v.hypot2()
    } else {
        v.hypot().powf(e)
    }
}

impl LaplacianSolver {
    /// Prepares the solver for the rest shape `rest` (C⁰).
    /// Neighbourhoods are the paper's: the K nearest points of the rest shape.
    pub fn new(rest: &[Point], params: LaplacianParams) -> Result<Self, CoreError> {
        check_params(&params)?;
        if rest.iter().any(|p| !p.is_finite()) {
            return Err(CoreError::InvalidOutline(OutlineError::RestNotFinite));
        }
        let neighbours = k_nearest(rest, params.neighbors);
        Self::with_neighbors(rest, neighbours, params)
    }

    /// Prepares the solver with precomputed neighbourhoods `neighbours[j]` = `N_j`
    /// (e.g. [`crate::neighbors::structured`]); `params.neighbors` is then unused.
    /// Indices must be in range and not the point itself.
    pub fn with_neighbors(
        rest: &[Point],
        neighbours: Vec<Vec<u32>>,
        params: LaplacianParams,
    ) -> Result<Self, CoreError> {
        Self::with_neighbors_at_scale(rest, neighbours, params, shape_scale(rest))
    }

    /// [`with_neighbors`](Self::with_neighbors) for a piece of a larger shape whose size
    /// (bounding-box diagonal) is `scale`: the distance and IRLS floors are relative to
    /// it, so that solving a text glyph by glyph gives what solving it whole does.
    pub fn with_neighbors_at_scale(
        rest: &[Point],
        neighbours: Vec<Vec<u32>>,
        params: LaplacianParams,
        scale: f64,
    ) -> Result<Self, CoreError> {
        Self::with_neighbors_like(rest, neighbours, params, scale, None)
    }

    /// [`with_neighbors_at_scale`](Self::with_neighbors_at_scale) that takes the normal
    /// matrix's pattern and symbolic factor from `like` when its neighbourhoods are the
    /// same (a glyph that appears again in the text): the same pattern gives the same
    /// ordering and factor pattern, so the result is the same as building them.
    pub(crate) fn with_neighbors_like(
        rest: &[Point],
        neighbours: Vec<Vec<u32>>,
        params: LaplacianParams,
        scale: f64,
        like: Option<&LaplacianSolver>,
    ) -> Result<Self, CoreError> {
        check_params(&params)?;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(CoreError::OutOfRange { name: "shape size", range: "finite and > 0", value: scale });
        }
        if rest.iter().any(|p| !p.is_finite()) {
            return Err(CoreError::InvalidOutline(OutlineError::RestNotFinite));
        }
        let n = rest.len();
        if n > u32::MAX as usize {
            return Err(CoreError::InvalidOutline(OutlineError::TooManyPoints { count: n }));
        }
        if neighbours.len() != n {
            return Err(CoreError::InvalidParameter(ParameterError::Neighbourhoods {
                got: neighbours.len(),
                points: n,
            }));
        }
        for (j, nb) in neighbours.iter().enumerate() {
            if nb.iter().any(|&k| k as usize >= n || k as usize == j) {
                return Err(CoreError::InvalidParameter(ParameterError::NeighbourMissing { point: j }));
            }
            // The normal matrix's assembly counts each slot pair once.
            if nb.iter().enumerate().any(|(i, k)| nb[..i].contains(k)) {
                return Err(CoreError::InvalidParameter(ParameterError::NeighbourTwice { point: j }));
            }
        }
        let mut nbr_ptr = Vec::with_capacity(n + 1);
        nbr_ptr.push(0);
        let mut nbr_idx = Vec::new();
        for nb in &neighbours {
            nbr_idx.extend_from_slice(nb);
            nbr_ptr.push(nbr_idx.len());
        }
        let mut solver = LaplacianSolver {
            params,
            scale,
            nbr_ptr,
            nbr_idx,
            rest_lap: Vec::new(),
            pair_ptr: Vec::new(),
            pair_pos: Vec::new(),
            diag_pos: Vec::new(),
            system: None,
            temporal: None,
            frame_factors: None,
            pinned: None,
            single_use: false,
            frame_w: Vec::new(),
            glyph_w: vec![1.0; n],
            motion_w: vec![1.0; n],
            stiffness: vec![1.0; n],
        };
        let mut w = Vec::new();
        solver.weights_into(rest, &mut w);
        solver.rest_lap = solver.apply(&w, rest);
        if solver.rest_lap.iter().any(|l| !l.is_finite()) {
            return Err(CoreError::InvalidOutline(OutlineError::RestTooLarge));
        }
        if n > 0 {
            let same = like.filter(|l| l.nbr_ptr == solver.nbr_ptr && l.nbr_idx == solver.nbr_idx);
            match same.and_then(|l| Some((l, l.system.as_ref()?.clone_simplicial()?))) {
                Some((l, system)) => {
                    solver.diag_pos.clone_from(&l.diag_pos);
                    solver.pair_ptr.clone_from(&l.pair_ptr);
                    solver.pair_pos.clone_from(&l.pair_pos);
                    solver.system = Some(system);
                }
                None => solver.build_system()?,
            }
        }
        Ok(solver)
    }

    /// Builds the fixed CSC pattern of `WᵀW + I` (upper triangle), the value mapping
    /// and the symbolic factorisation.
    fn build_system(&mut self) -> Result<(), CoreError> {
        let n = self.len();
        // (column, row) with row ≤ column.
        let mut entries: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        let mut slots = Vec::new();
        for j in 0..n {
            self.slots_into(j, &mut slots);
            for p in 0..slots.len() {
                for q in p..slots.len() {
                    let (a, b) = (slots[p].min(slots[q]), slots[p].max(slots[q]));
                    entries.push((b, a));
                }
            }
        }
        entries.sort_unstable();
        entries.dedup();
        if entries.len() > u32::MAX as usize {
            return Err(CoreError::InvalidParameter(ParameterError::NeighbourhoodsTooLarge));
        }
        let system = NormalSystem::with_pattern(n, &entries)?;
        self.diag_pos = (0..n).map(|i| system.position(i, i)).collect();
        self.pair_ptr = Vec::with_capacity(n + 1);
        self.pair_ptr.push(0);
        for j in 0..n {
            self.slots_into(j, &mut slots);
            for p in 0..slots.len() {
                for q in p..slots.len() {
                    let (a, b) = (slots[p].min(slots[q]), slots[p].max(slots[q]));
                    self.pair_pos.push(system.position(a, b));
                }
            }
            self.pair_ptr.push(self.pair_pos.len());
        }
        self.system = Some(system);
        Ok(())
    }

    /// Slots of row j of W: the point itself, then its neighbours (empty without any).
    fn slots_into(&self, j: usize, slots: &mut Vec<usize>) {
        slots.clear();
        let nb = self.neighbors(j);
        if !nb.is_empty() {
            slots.push(j);
            slots.extend(nb.iter().map(|&k| k as usize));
        }
    }

    /// Multiplies α point by point for the following solves (`None`: 1 everywhere).
    /// The geometry guard raises it where a frame folds, so that region keeps its
    /// rest shape more firmly while the rest of the text moves freely.
    pub fn set_stiffness(&mut self, stiffness: Option<&[f64]>) -> Result<(), CoreError> {
        match stiffness {
            None => self.stiffness.fill(1.0),
            Some(s) => {
                if s.len() != self.len() {
                    return Err(CoreError::InvalidParameter(ParameterError::StiffnessCount {
                        got: s.len(),
                        points: self.len(),
                    }));
                }
                if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(CoreError::InvalidParameter(ParameterError::Stiffness));
                }
                self.stiffness.copy_from_slice(s);
            }
        }
        Ok(())
    }

    /// The parameters the solver was built with.
    pub fn params(&self) -> LaplacianParams {
        self.params
    }

    /// Number of control points M.
    pub fn len(&self) -> usize {
        self.nbr_ptr.len() - 1
    }

    /// Whether there are no control points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `N_j`: the neighbours of point j on the rest shape, nearest first.
    /// Panics if `j >= self.len()`, like slice indexing.
    pub fn neighbors(&self, j: usize) -> &[u32] {
        &self.nbr_idx[self.nbr_ptr[j]..self.nbr_ptr[j + 1]]
    }

    /// `L^0`: the rest shape's Laplacian coordinates.
    pub fn rest_laplacian(&self) -> &[Vec2] {
        &self.rest_lap
    }

    /// Laplacian coordinates of `points` with the weights computed at `weights_at`
    /// (e.g. the aligned positions, as the solver freezes them). Both must have the
    /// rest shape's length and be finite.
    pub fn laplacian(&self, weights_at: &[Point], points: &[Point]) -> Result<Vec<Vec2>, CoreError> {
        self.check_frame(weights_at)?;
        self.check_frame(points)?;
        let mut w = Vec::new();
        self.weights_into(weights_at, &mut w);
        Ok(self.apply(&w, points))
    }

    /// Both terms of the objective of `solution` for the frame `aligned` (C^f), with
    /// the weights frozen at `aligned` and the solver's exponent.
    pub fn energy(&self, aligned: &[Point], solution: &[Point]) -> Result<Energy, CoreError> {
        let lap = self.laplacian(aligned, solution)?;
        let e = self.params.exponent;
        let glyph = lap.iter().zip(&self.rest_lap).map(|(l, l0)| pow_norm(*l - *l0, e)).sum();
        let motion = solution.iter().zip(aligned).map(|(c, a)| pow_norm(*c - *a, e)).sum();
        Ok(Energy { glyph, motion })
    }

    fn check_frame(&self, points: &[Point]) -> Result<(), CoreError> {
        if points.len() != self.len() {
            return Err(CoreError::InvalidOutline(OutlineError::FramePoints {
                got: points.len(),
                expected: self.len(),
            }));
        }
        if points.iter().any(|p| !p.is_finite()) {
            return Err(CoreError::InvalidOutline(OutlineError::FrameNotFinite));
        }
        Ok(())
    }

    /// `ω_jk` at `pos`, laid out like `nbr_idx`.
    fn weights_into(&self, pos: &[Point], w: &mut Vec<f64>) {
        w.clear();
        w.resize(self.nbr_idx.len(), 0.0);
        let floor = DISTANCE_FLOOR * self.scale;
        for j in 0..self.len() {
            let range = self.nbr_ptr[j]..self.nbr_ptr[j + 1];
            let row = &mut w[range.clone()];
            for (wk, &k) in row.iter_mut().zip(&self.nbr_idx[range]) {
                *wk = (pos[k as usize] - pos[j]).hypot().max(floor);
            }
            // Ratios to the nearest distance cannot overflow, however small the shape.
            let d_min = row.iter().copied().fold(f64::INFINITY, f64::min);
            let mut sum = 0.0;
            for wk in row.iter_mut() {
                let r = d_min / *wk;
                *wk = r * r;
                sum += *wk;
            }
            row.iter_mut().for_each(|wk| *wk /= sum);
        }
    }

    /// `W C` for weights `w` (points without neighbours give zero).
    fn apply(&self, w: &[f64], c: &[Point]) -> Vec<Vec2> {
        (0..self.len())
            .map(|j| {
                let range = self.nbr_ptr[j]..self.nbr_ptr[j + 1];
                if range.is_empty() {
                    return Vec2::ZERO;
                }
                let mut l = -c[j].to_vec2();
                for (wk, &k) in w[range.clone()].iter().zip(&self.nbr_idx[range]) {
                    l += c[k as usize].to_vec2() * *wk;
                }
                l
            })
            .collect()
    }

    /// Optimises one frame: `aligned` is C^f from the alignment step; returns C'^f.
    /// At α = 0 this returns `aligned` exactly.
    pub fn solve_frame(&mut self, aligned: &[Point]) -> Result<Vec<Point>, CoreError> {
        let mut out = Vec::with_capacity(aligned.len());
        self.solve_frame_into(aligned, &mut out)?;
        Ok(out)
    }

    /// [`solve_frame`](Self::solve_frame) into a caller's buffer, so a whole
    /// animation can be solved without per-frame allocation. On error the contents
    /// of `out` are unspecified.
    pub fn solve_frame_into(&mut self, aligned: &[Point], out: &mut Vec<Point>) -> Result<(), CoreError> {
        self.check_frame(aligned)?;
        out.clear();
        if self.params.alpha == 0.0 || self.is_empty() {
            out.extend_from_slice(aligned);
            return Ok(());
        }
        let mut frame_w = std::mem::take(&mut self.frame_w);
        self.weights_into(aligned, &mut frame_w);
        self.frame_w = frame_w;
        self.glyph_w.fill(1.0);
        self.motion_w.fill(1.0);
        self.weighted_solve(aligned, out)?;
        let e = self.params.exponent;
        if e != 2.0 {
            self.irls(aligned, e, out)?;
        }
        if out.iter().any(|p| !p.is_finite()) {
            return Err(CoreError::NotFinite { cause: "coordinates or α too large" });
        }
        Ok(())
    }

    /// Solves `(α Wᵀ G W + M) C' = α Wᵀ G L⁰ + M C^f` for the current glyph weights G
    /// and motion weights M (both diagonal) and the frozen frame weights W.
    fn weighted_solve(&mut self, aligned: &[Point], out: &mut Vec<Point>) -> Result<(), CoreError> {
        let n = self.len();
        let Some(mut sys) = self.system.take() else { return Ok(()) };
        self.assemble(
            &self.frame_w,
            &self.glyph_w,
            &self.motion_w,
            &self.stiffness,
            aligned,
            &mut sys.values,
            &mut sys.rhs,
        );
        let result = sys.factor_and_solve();
        self.system = Some(sys);
        result?;
        let sys = self.system.as_ref().expect("just put back");
        out.clear();
        out.extend((0..n).map(|i| Point::new(sys.rhs[i], sys.rhs[n + i])));
        Ok(())
    }

    /// Fills `values` (the per-frame pattern of [`NormalSystem`]) with
    /// `α Wᵀ S G W + M` and `rhs` (n × 2, x then y) with `α Wᵀ S G L⁰ + M C^f`, for
    /// frame weights `frame_w` (W), stiffness S, glyph weights G and motion weights M.
    #[allow(clippy::too_many_arguments, reason = "the terms of the system, each named in the doc above")]
    fn assemble(
        &self,
        frame_w: &[f64],
        glyph_w: &[f64],
        motion_w: &[f64],
        stiffness: &[f64],
        aligned: &[Point],
        values: &mut [f64],
        rhs: &mut [f64],
    ) {
        let n = self.len();
        let alpha = self.params.alpha;
        values.fill(0.0);
        let (rx, ry) = rhs.split_at_mut(n);
        for (i, (&m, p)) in motion_w.iter().zip(aligned).enumerate() {
            values[self.diag_pos[i] as usize] += m;
            rx[i] = m * p.x;
            ry[i] = m * p.y;
        }
        for j in 0..n {
            let range = self.nbr_ptr[j]..self.nbr_ptr[j + 1];
            if range.is_empty() {
                continue;
            }
            let g = alpha * stiffness[j] * glyph_w[j];
            let nb = &self.nbr_idx[range.clone()];
            let w = &frame_w[range];
            // Row j of W: −1 at j, ω_jk at each neighbour.
            let coef = |p: usize| if p == 0 { -1.0 } else { w[p - 1] };
            let slot = |p: usize| if p == 0 { j } else { nb[p - 1] as usize };
            let mut pos = self.pair_pos[self.pair_ptr[j]..self.pair_ptr[j + 1]].iter();
            let l0 = self.rest_lap[j];
            for p in 0..=nb.len() {
                let gc = g * coef(p);
                for q in p..=nb.len() {
                    if let Some(&k) = pos.next() {
                        values[k as usize] += gc * coef(q);
                    }
                }
                let s = slot(p);
                rhs[s] += gc * l0.x;
                rhs[n + s] += gc * l0.y;
            }
        }
    }

    /// `α Σ ‖L_j − L⁰_j‖^e + Σ ‖C'_j − C^f_j‖^e` with the frozen frame weights.
    fn objective(&self, aligned: &[Point], c: &[Point], e: f64) -> f64 {
        let lap = self.apply(&self.frame_w, c);
        let glyph: f64 =
            lap.iter().zip(&self.rest_lap).zip(&self.stiffness).map(|((l, l0), k)| k * pow_norm(*l - *l0, e)).sum();
        let motion: f64 = c.iter().zip(aligned).map(|(p, a)| pow_norm(*p - *a, e)).sum();
        self.params.alpha * glyph + motion
    }

    /// Iteratively reweighted least squares for e ≠ 2, starting from the e = 2
    /// solution in `out`. Each term `‖r‖^e` becomes `w ‖r‖²` with
    /// `w = max(‖r‖, ε)^(e−2)` (ε relative to the shape size). For e ≤ 2 this is a
    /// majorise-minimise step; for e > 2 plain IRLS can overshoot, so the step is
    /// damped by 1/(e − 1) and halved until the objective decreases. An iteration
    /// that cannot lower the objective ends the loop, so the result is never worse
    /// than the e = 2 start.
    fn irls(&mut self, aligned: &[Point], e: f64, out: &mut Vec<Point>) -> Result<(), CoreError> {
        let floor = IRLS_FLOOR * self.scale;
        let mut f = self.objective(aligned, out, e);
        let mut trial = Vec::with_capacity(out.len());
        let mut candidate = Vec::with_capacity(out.len());
        for _ in 0..IRLS_MAX_ITERATIONS {
            let lap = self.apply(&self.frame_w, out);
            // Normalised by the scale so the weights stay near 1 (a common factor
            // does not change the minimiser).
            for j in 0..out.len() {
                let r = (lap[j] - self.rest_lap[j]).hypot().max(floor) / self.scale;
                self.glyph_w[j] = r.powf(e - 2.0);
                let d = (out[j] - aligned[j]).hypot().max(floor) / self.scale;
                self.motion_w[j] = d.powf(e - 2.0);
            }
            self.weighted_solve(aligned, &mut trial)?;
            let mut step = if e > 2.0 { 1.0 / (e - 1.0) } else { 1.0 };
            let mut accepted = None;
            for _ in 0..4 {
                candidate.clear();
                candidate.extend(out.iter().zip(&trial).map(|(o, t)| *o + (*t - *o) * step));
                let fc = self.objective(aligned, &candidate, e);
                if fc < f {
                    accepted = Some(fc);
                    break;
                }
                step *= 0.5;
            }
            let Some(fc) = accepted else { break };
            std::mem::swap(out, &mut candidate);
            let done = f - fc <= IRLS_REL_TOL * f;
            f = fc;
            if done {
                break;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    /// Glyph-like points: several small circles, with one duplicated point each.
    fn glyphs(rng: &mut Rng, circles: usize, per: usize) -> Vec<Point> {
        let mut pts = Vec::new();
        for c in 0..circles {
            let centre = Point::new(30.0 * c as f64, 10.0 * rng.next_f64());
            let r = 5.0 + 5.0 * rng.next_f64();
            for i in 0..per {
                let t = std::f64::consts::TAU * (i as f64 + 0.3 * rng.next_f64()) / per as f64;
                pts.push(centre + Vec2::new(r * t.cos(), 1.3 * r * t.sin()));
            }
            pts.push(pts[pts.len() - per]);
        }
        pts
    }

    /// A smooth, non-rigid warp standing in for the alignment output.
    fn warp(rest: &[Point]) -> Vec<Point> {
        rest.iter()
            .map(|p| Point::new(p.x + 3.0 * (p.y / 7.0).sin() + 0.05 * p.x, p.y + 4.0 * (p.x / 11.0).cos()))
            .collect()
    }

    fn solver(rest: &[Point], alpha: f64, exponent: f64) -> LaplacianSolver {
        LaplacianSolver::new(rest, LaplacianParams { alpha, exponent, neighbors: 3 }).unwrap()
    }

    fn max_dist(a: &[Point], b: &[Point]) -> f64 {
        a.iter().zip(b).map(|(p, q)| (*p - *q).hypot()).fold(0.0, f64::max)
    }

    #[test]
    fn alpha_zero_returns_alignment_exactly() {
        let rest = glyphs(&mut Rng(1), 4, 12);
        let aligned = warp(&rest);
        let out = solver(&rest, 0.0, 2.0).solve_frame(&aligned).unwrap();
        assert!(out
            .iter()
            .zip(&aligned)
            .all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits()));
    }

    #[test]
    fn translation_equivariant() {
        let rest = glyphs(&mut Rng(2), 5, 10);
        let aligned = warp(&rest);
        let d = Vec2::new(37.5, -12.25);
        let moved: Vec<Point> = aligned.iter().map(|p| *p + d).collect();
        for e in [2.0, 1.5] {
            let mut s = solver(&rest, 2.0, e);
            let a = s.solve_frame(&aligned).unwrap();
            let b = s.solve_frame(&moved).unwrap();
            assert!(max_dist(&a, &aligned) > 1e-3, "the optimisation should move something");
            let err = a.iter().zip(&b).map(|(p, q)| ((*q - *p) - d).hypot()).fold(0.0, f64::max);
            assert!(err < 1e-9, "e = {e}: {err}");
        }
    }

    #[test]
    fn large_alpha_restores_rest_laplacian_of_a_similarity() {
        // Rotating, scaling and moving the rest shape keeps the weights, so the rest
        // Laplacian is reachable; large α must get there (weights frozen at aligned).
        let rest = glyphs(&mut Rng(3), 3, 16);
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let aligned: Vec<Point> =
            rest.iter().map(|p| Point::new(1.5 * (c * p.x - s * p.y) + 4.0, 1.5 * (s * p.x + c * p.y) - 2.0)).collect();
        // Smooth modes have small singular values in W, so the residual falls like 1/α.
        let mut errs = Vec::new();
        for alpha in [1e4, 1e6] {
            let sol = solver(&rest, alpha, 2.0);
            let out = sol_solve(sol, &aligned);
            errs.push(out);
        }
        let before = errs[0].0;
        assert!(before > 0.1, "{before}");
        assert!(errs[0].1 < 0.05 * before, "α = 1e4: {before} → {}", errs[0].1);
        assert!(errs[1].1 < 1e-3 * before, "α = 1e6: {before} → {}", errs[1].1);
    }

    /// Largest ‖L_j − L⁰_j‖ (weights frozen at `aligned`) before and after the solve.
    fn sol_solve(mut sol: LaplacianSolver, aligned: &[Point]) -> (f64, f64) {
        let out = sol.solve_frame(aligned).unwrap();
        let err = |pts: &[Point]| {
            let lap = sol.laplacian(aligned, pts).unwrap();
            lap.iter().zip(sol.rest_laplacian()).map(|(l, l0)| (*l - *l0).hypot()).fold(0.0, f64::max)
        };
        (err(aligned), err(&out))
    }

    #[test]
    fn alpha_trades_glyph_against_motion() {
        let rest = glyphs(&mut Rng(4), 4, 12);
        let aligned = warp(&rest);
        let mut prev: Option<Energy> = None;
        for alpha in [0.0, 0.1, 0.5, 2.0, 8.0, 100.0, 1e4] {
            let mut s = solver(&rest, alpha, 2.0);
            let out = s.solve_frame(&aligned).unwrap();
            let en = s.energy(&aligned, &out).unwrap();
            if let Some(p) = prev {
                assert!(en.glyph < p.glyph, "α = {alpha}: glyph {} → {}", p.glyph, en.glyph);
                assert!(en.motion > p.motion, "α = {alpha}: motion {} → {}", p.motion, en.motion);
            }
            prev = Some(en);
        }
        // Small α: the output stays at the alignment (displacement is linear in α).
        let small = solver(&rest, 1e-6, 2.0).solve_frame(&aligned).unwrap();
        let unit = solver(&rest, 1.0, 2.0).solve_frame(&aligned).unwrap();
        assert!(max_dist(&small, &aligned) < 1e-5 * max_dist(&unit, &aligned));
    }

    /// Dense Gaussian elimination with partial pivoting on `a` (n × n, row-major).
    fn dense_solve(mut a: Vec<f64>, mut b: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
        let n = b.len();
        for col in 0..n {
            let piv = (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs())).unwrap();
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            b.swap(col, piv);
            for r in col + 1..n {
                let f = a[r * n + col] / a[col * n + col];
                for k in col..n {
                    a[r * n + k] -= f * a[col * n + k];
                }
                let pivot_row = b[col];
                for (v, pv) in b[r].iter_mut().zip(pivot_row) {
                    *v -= f * pv;
                }
            }
        }
        for col in (0..n).rev() {
            let mut x = b[col];
            for (d, v) in x.iter_mut().enumerate() {
                let s: f64 = (col + 1..n).map(|k| a[col * n + k] * b[k][d]).sum();
                *v = (*v - s) / a[col * n + col];
            }
            b[col] = x;
        }
        b
    }

    #[test]
    fn sparse_solve_matches_dense_normal_equations() {
        let mut rng = Rng(5);
        let n = 14;
        let mut rest: Vec<Point> = (0..n).map(|_| Point::new(10.0 * rng.next_f64(), 10.0 * rng.next_f64())).collect();
        rest[7] = rest[3]; // a coincident pair
        let aligned: Vec<Point> =
            rest.iter().map(|p| Point::new(p.x + rng.next_f64() - 0.5, p.y + rng.next_f64() - 0.5)).collect();
        let alpha = 2.5;
        // Independent dense W from brute-force neighbours.
        let scale = shape_scale(&rest);
        let dense_w = |pos: &[Point]| {
            let mut w = vec![0.0; n * n];
            for j in 0..n {
                let mut order: Vec<usize> = (0..n).filter(|&k| k != j).collect();
                order.sort_by(|&a, &b| {
                    (rest[a] - rest[j]).hypot2().total_cmp(&(rest[b] - rest[j]).hypot2()).then(a.cmp(&b))
                });
                let inv: Vec<f64> = order[..3]
                    .iter()
                    .map(|&k| (pos[k] - pos[j]).hypot().max(DISTANCE_FLOOR * scale).powi(-2))
                    .collect();
                let sum: f64 = inv.iter().sum();
                w[j * n + j] = -1.0;
                for (&k, v) in order[..3].iter().zip(&inv) {
                    w[j * n + k] += v / sum;
                }
            }
            w
        };
        let (w0, wf) = (dense_w(&rest), dense_w(&aligned));
        let l0: Vec<[f64; 2]> = (0..n)
            .map(|j| {
                let x = (0..n).map(|k| w0[j * n + k] * rest[k].x).sum();
                let y = (0..n).map(|k| w0[j * n + k] * rest[k].y).sum();
                [x, y]
            })
            .collect();
        let mut a = vec![0.0; n * n];
        let mut b: Vec<[f64; 2]> = aligned.iter().map(|p| [p.x, p.y]).collect();
        for r in 0..n {
            a[r * n + r] += 1.0;
            for c in 0..n {
                a[r * n + c] += alpha * (0..n).map(|j| wf[j * n + r] * wf[j * n + c]).sum::<f64>();
            }
            for d in 0..2 {
                b[r][d] += alpha * (0..n).map(|j| wf[j * n + r] * l0[j][d]).sum::<f64>();
            }
        }
        let dense = dense_solve(a, b);
        let sparse = solver(&rest, alpha, 2.0).solve_frame(&aligned).unwrap();
        for (s, d) in sparse.iter().zip(&dense) {
            assert!((s.x - d[0]).abs() < 1e-9 && (s.y - d[1]).abs() < 1e-9, "{s:?} vs {d:?}");
        }
    }

    #[test]
    fn irls_at_e2_equals_direct_solve() {
        let rest = glyphs(&mut Rng(6), 3, 10);
        let aligned = warp(&rest);
        let mut s = solver(&rest, 2.0, 2.0);
        let direct = s.solve_frame(&aligned).unwrap();
        let mut out = direct.clone();
        s.irls(&aligned, 2.0, &mut out).unwrap();
        assert!(max_dist(&out, &direct) < 1e-9);
    }

    #[test]
    fn irls_lowers_its_own_objective_and_is_near_stationary() {
        let rest = glyphs(&mut Rng(7), 4, 12);
        let aligned = warp(&rest);
        let start = solver(&rest, 2.0, 2.0).solve_frame(&aligned).unwrap();
        for e in [1.0, 1.5, 3.0] {
            let mut s = solver(&rest, 2.0, e);
            let out = s.solve_frame(&aligned).unwrap();
            let f = |c: &[Point]| s.energy(&aligned, c).unwrap().total(2.0);
            let (f_start, f_out) = (f(&start), f(&out));
            assert!(f_out < (1.0 - 1e-3) * f_start, "e = {e}: {f_start} → {f_out}");
            // No single-point nudge should improve much on the result.
            let mut rng = Rng(8);
            for _ in 0..200 {
                let j = (rng.next_f64() * out.len() as f64) as usize;
                let mut c = out.clone();
                c[j] += Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 0.02;
                assert!(f(&c) > f_out - 1e-3 * f_out, "e = {e}: nudge at {j} lowers {f_out} to {}", f(&c));
            }
        }
    }

    #[test]
    fn invalid_input_is_rejected() {
        let rest = glyphs(&mut Rng(9), 2, 6);
        for (alpha, e, k) in [
            (-1.0, 2.0, 3),
            (f64::NAN, 2.0, 3),
            (f64::INFINITY, 2.0, 3),
            (2.0, 0.0, 3),
            (2.0, -1.0, 3),
            (2.0, f64::INFINITY, 3),
            (2.0, 2.0, 0),
        ] {
            let r = LaplacianSolver::new(&rest, LaplacianParams { alpha, exponent: e, neighbors: k });
            assert!(matches!(r, Err(CoreError::InvalidParameter(_) | CoreError::OutOfRange { .. })), "{alpha} {e} {k}");
        }
        let mut bad = rest.clone();
        bad[2].x = f64::NAN;
        assert!(LaplacianSolver::new(&bad, LaplacianParams::default()).is_err());
        let mut s = solver(&rest, 2.0, 2.0);
        assert!(s.solve_frame(&bad).is_err());
        assert!(s.solve_frame(&rest[1..]).is_err());
        let mut s0 = solver(&rest, 0.0, 2.0);
        assert!(s0.solve_frame(&bad).is_err());
    }

    #[test]
    fn small_and_degenerate_shapes() {
        let mut empty = solver(&[], 2.0, 2.0);
        assert!(empty.solve_frame(&[]).unwrap().is_empty());
        // One point has no neighbours and so no glyph term.
        let one = [Point::new(1.0, 2.0)];
        assert_eq!(solver(&one, 2.0, 1.5).solve_frame(&[Point::new(3.0, 4.0)]).unwrap(), vec![Point::new(3.0, 4.0)]);
        // All points coincident, K ≥ M, e < 1.
        let same = vec![Point::new(5.0, 5.0); 4];
        let moved: Vec<Point> = (0..4).map(|i| Point::new(5.0 + i as f64, 5.0)).collect();
        for e in [2.0, 0.5] {
            let out = LaplacianSolver::new(&same, LaplacianParams { alpha: 2.0, exponent: e, neighbors: 10 })
                .unwrap()
                .solve_frame(&moved)
                .unwrap();
            assert!(out.iter().all(|p| p.is_finite()));
        }
        // Huge and tiny coordinates: an answer or an error, never a panic.
        for s in [1e-300, 1e150, 1e300] {
            let rest: Vec<Point> = glyphs(&mut Rng(10), 2, 5).iter().map(|p| Point::new(p.x * s, p.y * s)).collect();
            let aligned = warp(&rest);
            if let Ok(mut sol) = LaplacianSolver::new(&rest, LaplacianParams::default()) {
                let _ = sol.solve_frame(&aligned);
            }
        }
    }
}
