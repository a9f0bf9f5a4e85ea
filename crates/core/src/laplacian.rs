//! Position optimisation on Laplacian coordinates (the paper's §3.3).
//!
//! `L_j(C) = Σ_k ω_jk C_k − C_j` over the K nearest neighbours `N_j` of the rest shape,
//! with `ω_jk ∝ 1/‖C_k − C_j‖²` normalised over `N_j`. Each frame minimises
//! `α Σ_j ‖L_j(C') − L_j^0‖^e + Σ_j ‖C'_j − C_j^f‖^e`.

use kurbo::Point;

use crate::CoreError;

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

/// A solver built once for a rest shape and reused for every frame: neighbourhoods,
/// rest Laplacian coordinates and the symbolic factorisation are computed once.
pub struct LaplacianSolver {
    _private: (),
}

impl LaplacianSolver {
    /// Prepares the solver for the rest shape `rest` (C⁰).
    pub fn new(rest: &[Point], params: LaplacianParams) -> Result<Self, CoreError> {
        let _ = (rest, params);
        todo!()
    }

    /// Optimises one frame: `aligned` is C^f from the alignment step; returns C'^f.
    /// At α = 0 this returns `aligned` exactly.
    pub fn solve_frame(&mut self, aligned: &[Point]) -> Result<Vec<Point>, CoreError> {
        let _ = aligned;
        todo!()
    }
}
