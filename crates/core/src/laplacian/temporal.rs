//! All frames solved together, with a temporal smoothness term.
//!
//! The per-frame objective of the parent module is summed over frames and joined by
//! `λ Σ_t Σ_j ‖C'_{t−1,j} − 2 C'_{t,j} + C'_{t+1,j}‖²` (second differences; indices
//! wrap when the animation loops). With e = 2 and the weights frozen at each frame's
//! alignment this is still linear least squares, now over F × M unknowns: block
//! diagonal in space, banded (cyclic when looping) in time. Its normal matrix is
//! assembled once per run and factorised with a sparse Cholesky (AMD ordering).
//!
//! Why second differences: they penalise acceleration, so steady motion (a constant
//! drift, a slow sway) passes untouched while frame-to-frame wobble from the tracker
//! is damped. For the data term alone the filter's gain is `1 / (1 + λ (2 − 2 cos ω)²)`:
//! at the default λ = 0.06 a motion with a period of 20 frames keeps 99.9 % of its
//! amplitude, 10 frames 99 %, 6 frames 94 %, 4 frames 81 %, and frame-to-frame
//! alternation (2 frames, tracker jitter) 51 %. For e ≠ 2, λ is scaled by each point's
//! mean motion weight, so that it keeps this meaning.
//!
//! A pinned first frame is fixed to its per-frame solution (the rest shape in
//! relative mode) and eliminated from the unknowns. For e ≠ 2 the glyph and motion
//! weights of each frame are taken from its per-frame IRLS solution, so the joint solve
//! minimises the objective's quadratic model there (a majoriser for e ≤ 2).

use faer::sparse::Triplet;
use kurbo::Point;

use super::cholesky::BATCH;
use super::{LaplacianSolver, NormalSystem, IRLS_FLOOR};
use crate::error::{ParameterError, SolveError};
use crate::CoreError;

/// How frames are tied together in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemporalParams {
    /// λ, the weight of the second differences; 0 solves frames one by one.
    pub smoothness: f64,
    /// Second differences wrap from the last frame to the first.
    pub looping: bool,
    /// Keep the first frame at its own per-frame solution.
    pub pin_first: bool,
}

/// The joint system's pattern and symbolic factor, with where each assembly triplet
/// lands in its values.
pub(super) struct TemporalSystem {
    /// (frames, pinned frames, looping, triplet count): what the pattern depends on.
    key: (usize, usize, bool, usize),
    slots: Vec<u32>,
    system: NormalSystem,
}

impl TemporalSystem {
    fn new(
        key: (usize, usize, bool, usize),
        unknowns: usize,
        triplets: &[Triplet<usize, usize, f64>],
    ) -> Result<Self, CoreError> {
        // (column, row) with row ≤ column, as the triplets are pushed.
        let mut entries: Vec<(usize, usize)> = triplets.iter().map(|t| (t.col, t.row)).collect();
        entries.sort_unstable();
        entries.dedup();
        if entries.len() > u32::MAX as usize {
            return Err(CoreError::InvalidParameter(ParameterError::TemporalTooLarge));
        }
        let system = NormalSystem::with_pattern(unknowns, &entries)?;
        let slots = triplets.iter().map(|t| system.position(t.row, t.col)).collect();
        Ok(TemporalSystem { key, slots, system })
    }
}

/// Second-difference coefficients of frames (c − 1, c, c + 1).
const D: [f64; 3] = [1.0, -2.0, 1.0];
/// The iterative joint solve stops once each coordinate's residual is below this
/// fraction of its right-hand side. At 1e-6 the 69 study runs of docs/deformation.md are
/// within 0.0042 units of 1e-7's and the reference set within its 0.02; 1e-5 moved four
/// reference cases by up to 0.044 (2026-12-23). A 200-word cloud costs 6 % fewer
/// instructions than at 1e-7.
const PCG_TOLERANCE: f64 = 1e-6;
/// Iterations after which the iterative joint solve gives up for the direct one. At the
/// default λ it needs a handful; only a λ in the tens or more gets here.
const PCG_MAX_ITERATIONS: usize = 80;
/// Starts of the iteration from the true residual (the first and restarts after the
/// recurrences drifted) before it gives up for the direct solve.
const PCG_STARTS: usize = 3;
/// A window is spent when its own residual is below this share of the tolerance.
const WINDOW_SPENT: f64 = 0.25;

/// What one joint solve is made of, besides the aligned frames.
struct Joint<'a> {
    frames: usize,
    /// 1 when the first frame is pinned (not an unknown), else 0.
    first: usize,
    looping: bool,
    /// Frames (c − 1, c, c + 1) of each second difference.
    centres: &'a [[usize; 3]],
    /// Per point, λ times its mean motion weight.
    time_w: &'a [f64],
    /// Per frame and point (`frames × n`).
    glyph_w: &'a [f64],
    motion_w: &'a [f64],
    stiffness: Option<&'a [f64]>,
}

/// The per-frame blocks of the joint system, factorised, kept from one joint solve to
/// the next: a frame whose inputs (targets, stiffness, weights) did not change keeps its
/// factor, so a guard round that stiffens a few frames factorises only those.
pub(super) struct FrameFactors {
    /// (frames, pinned frames, looping).
    key: (usize, usize, bool),
    time_w: Vec<f64>,
    /// Per unknown frame.
    blocks: Vec<FrameBlock>,
    /// Per unknown frame, the block it had before it was last built again: a frame that a
    /// guard round stiffened keeps its unstiffened block here, and the next deformation
    /// (a solve without stiffness, then the round again) swaps the two instead of
    /// factorising either again.
    spare: Vec<Option<FrameBlock>>,
    /// Where the next solve may start: the last solution without stiffness and the last
    /// with. The next deformation's first solve starts from the first, with only the
    /// frames whose targets changed to correct (not those the guard stiffened), and its
    /// guard round from the second when it stiffens the same frames again.
    plain: Option<Start>,
    stiffened: Option<Start>,
    /// The id the next block built gets.
    next_id: u64,
}

/// A solution of the joint system that a later solve can start from.
#[derive(Clone)]
struct Start {
    /// Frame by frame (n × 2 column-major each).
    solution: Vec<f64>,
    /// Its residual (same layout), so that a solve starting here computes the residual
    /// again only on the frames whose block changed.
    residual: Vec<f64>,
    /// The pinned frame it was solved with (its share of the right-hand side).
    pinned: Vec<Point>,
    /// Per unknown frame, the id of the block it was solved with.
    ids: Vec<u64>,
}

/// The pinned first frame's own solution and its inputs (stiffness `None`: all ones).
pub(crate) struct PinnedFrame {
    aligned: Vec<Point>,
    stiffness: Option<Vec<f64>>,
    solution: Vec<Point>,
}

/// One frame's diagonal block M_f: its spatial system plus the temporal term's diagonal.
#[derive(Default)]
struct FrameBlock {
    /// Distinct for each block built from new inputs (a start's residual holds where
    /// its blocks' ids do).
    id: u64,
    /// Fingerprints of the inputs the block was built from ([`fingerprint`]; stiffness
    /// `None`: all ones), to tell a changed input from the same one: the inputs
    /// themselves would be a copy of every target and stiffness (16 bytes a point and
    /// frame, 68 MB on issue #16's word cloud).
    aligned: u64,
    stiffness: Option<u64>,
    weights: Option<(Vec<f64>, Vec<f64>)>,
    /// M_f's values (its pattern's upper triangle), kept only when the factor alone
    /// cannot give M_f back (faer's supernodal factor of a large system).
    values: Option<Vec<f64>>,
    /// M_f's Cholesky factor.
    l_values: Vec<f64>,
    /// The frame's own right-hand side (n × 2), without the pinned frame's share.
    rhs: Vec<f64>,
}

/// What a joint solve does with a frame's kept block ([`FrameFactors`]).
#[derive(Clone, Copy, PartialEq)]
enum Plan {
    /// It serves as it is.
    Keep,
    /// The spare serves: the two swap.
    Swap,
    /// A block is built, with these fingerprints of its aligned frame and stiffness.
    Build(u64, Option<u64>),
}

/// A 64-bit fingerprint of `values` (their bits, in order): tells a changed input of a
/// frame block from the same one (the chance that two different inputs share one is
/// about 2⁻⁶⁴).
fn fingerprint(values: impl Iterator<Item = f64>) -> u64 {
    let mut h: u64 = 0x243F_6A88_85A3_08D3;
    let mut len: u64 = 0;
    for v in values {
        // One step of a multiply-xorshift mix (as in splitmix64) per value.
        let mut x = h ^ v.to_bits();
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h = x ^ (x >> 31);
        len += 1;
    }
    h ^ len.wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// [`fingerprint`] of points' coordinates (x then y of each).
fn fingerprint_points(points: &[Point]) -> u64 {
    fingerprint(points.iter().flat_map(|p| [p.x, p.y]))
}

/// The temporal term without its diagonal: `(f, g, c)` adds `c · time_w · x_g` to
/// frame f's rows, f ≠ g (unknown frames, numbered from 0).
fn temporal_couplings(j: &Joint<'_>) -> Vec<(usize, usize, f64)> {
    let mut out: Vec<(usize, usize, f64)> = Vec::new();
    for fs in j.centres {
        for (p, &fp) in fs.iter().enumerate() {
            for (q, &fq) in fs.iter().enumerate() {
                if fp != fq && fp >= j.first && fq >= j.first {
                    out.push((fp - j.first, fq - j.first, D[p] * D[q]));
                }
            }
        }
    }
    out.sort_by_key(|&(f, g, _)| (f, g));
    let mut merged: Vec<(usize, usize, f64)> = Vec::with_capacity(out.len());
    for (f, g, c) in out {
        match merged.last_mut() {
            Some(last) if (last.0, last.1) == (f, g) => last.2 += c,
            _ => merged.push((f, g, c)),
        }
    }
    merged
}

/// The preconditioner on frames `ks` (distinct) of `src` into `z` (2n values a frame): each
/// frame's own block M_k, factorised, solved for; [`BATCH`] frames at a time (the last
/// fewer), which gives the same values as one at a time.
fn precondition(sys: &mut NormalSystem, blocks: &[FrameBlock], ks: &[usize], src: &[f64], z: &mut [f64], n: usize) {
    let frame = |k: usize| k * 2 * n..(k + 1) * 2 * n;
    for &k in ks {
        z[frame(k)].copy_from_slice(&src[frame(k)]);
    }
    for g in ks.chunks(BATCH) {
        match g.len() {
            4 => solve_group::<4>(sys, blocks, g, src, z, n),
            3 => solve_group::<3>(sys, blocks, g, src, z, n),
            2 => solve_group::<2>(sys, blocks, g, src, z, n),
            _ => {
                for &k in g {
                    sys.solve_with(&blocks[k].l_values, &mut z[frame(k)]);
                }
            }
        }
    }
}

/// [`precondition`] on the `B` frames `g` (their `z` already a copy of `src`).
fn solve_group<const B: usize>(
    sys: &mut NormalSystem,
    blocks: &[FrameBlock],
    g: &[usize],
    src: &[f64],
    z: &mut [f64],
    n: usize,
) {
    let frame = |k: usize| k * 2 * n..(k + 1) * 2 * n;
    match z.get_disjoint_mut(std::array::from_fn::<_, B, _>(|i| frame(g[i]))) {
        Ok(parts) => sys.factor.solve_batch::<B>(std::array::from_fn(|i| &blocks[g[i]].l_values[..]), parts),
        // Not distinct after all: one at a time, each from `src` again.
        Err(_) => {
            for &k in g {
                z[frame(k)].copy_from_slice(&src[frame(k)]);
                sys.solve_with(&blocks[k].l_values, &mut z[frame(k)]);
            }
        }
    }
}

/// `M_k x_k` of the `B` frames `g` (simplicial factors) into `ys` (2n values a frame, zero
/// before), as `Factor::mul_add` gives each.
fn mul_add_group<const B: usize>(
    sys: &mut NormalSystem,
    blocks: &[FrameBlock],
    g: &[usize],
    x: &[f64],
    ys: &mut [f64],
    n: usize,
) {
    let frame = |k: usize| k * 2 * n..(k + 1) * 2 * n;
    let mut out = ys.chunks_exact_mut(2 * n);
    sys.factor.mul_add_batch::<B>(
        std::array::from_fn(|i| &blocks[g[i]].l_values[..]),
        std::array::from_fn(|i| &x[frame(g[i])]),
        std::array::from_fn(|_| out.next().expect("ys holds B frames")),
    );
}

impl LaplacianSolver {
    /// Builds and factorises frame `f`'s block M_f of the joint system into `block`.
    #[allow(clippy::too_many_arguments, reason = "one frame's terms of the joint system, named at the one call site")]
    fn build_block(
        &self,
        aligned: &[Vec<Point>],
        j: &Joint<'_>,
        f: usize,
        diag: &[f64],
        sys: &mut NormalSystem,
        values: &mut [f64],
        w: &mut Vec<f64>,
        keep_values: bool,
        block: &mut FrameBlock,
    ) -> Result<(), CoreError> {
        self.assemble_block(aligned, j, f, diag, values, w, &mut block.rhs);
        block.l_values.resize(sys.factor.len_val(), 0.0);
        sys.factor_into(values, &mut block.l_values)
            .map_err(|e| CoreError::Solve(SolveError::TemporalFrame { frame: f, cause: Box::new(e) }))?;
        self.finish_block(aligned, j, f, None, keep_values.then_some(values), block);
        Ok(())
    }

    /// Frame `f`'s block M_f into `values` (its pattern's upper triangle) and its own
    /// right-hand side into `rhs`, not yet factorised.
    #[allow(clippy::too_many_arguments, reason = "one frame's terms of the joint system, as build_block's")]
    fn assemble_block(
        &self,
        aligned: &[Vec<Point>],
        j: &Joint<'_>,
        f: usize,
        diag: &[f64],
        values: &mut [f64],
        w: &mut Vec<f64>,
        rhs: &mut Vec<f64>,
    ) {
        let n = self.len();
        let ones = vec![1.0; n];
        let stiff = j.stiffness.map_or(&ones[..], |s| &s[f * n..(f + 1) * n]);
        let (gw, mw) = (&j.glyph_w[f * n..(f + 1) * n], &j.motion_w[f * n..(f + 1) * n]);
        self.weights_into(&aligned[f], w);
        rhs.resize(2 * n, 0.0);
        self.assemble(w, gw, mw, stiff, &aligned[f], values, rhs);
        for (i, t) in j.time_w.iter().enumerate() {
            values[self.diag_pos[i] as usize] += t * diag[f];
        }
    }

    /// What a factorised block of frame `f` keeps besides its factor and right-hand side:
    /// the fingerprints of its inputs (`prints`, the aligned frame's and the stiffness's,
    /// when already taken) and its weights, and its values when given.
    fn finish_block(
        &self,
        aligned: &[Vec<Point>],
        j: &Joint<'_>,
        f: usize,
        prints: Option<(u64, Option<u64>)>,
        values: Option<&[f64]>,
        block: &mut FrameBlock,
    ) {
        let n = self.len();
        let all_ones = |v: &[f64]| v.iter().all(|&x| x == 1.0);
        let (gw, mw) = (&j.glyph_w[f * n..(f + 1) * n], &j.motion_w[f * n..(f + 1) * n]);
        (block.aligned, block.stiffness) = prints.unwrap_or_else(|| {
            let stiff = j.stiffness.map(|s| &s[f * n..(f + 1) * n]).filter(|s| !all_ones(s));
            (fingerprint_points(&aligned[f]), stiff.map(|s| fingerprint(s.iter().copied())))
        });
        block.weights = (!(all_ones(gw) && all_ones(mw))).then(|| (gw.to_vec(), mw.to_vec()));
        block.values = values.map(<[f64]>::to_vec);
    }

    /// Marks the solver as serving one deformation only (no [`crate::deform::SolverCache`]
    /// keeps it): its joint solves keep only what a later solve of the same deformation
    /// (a guard round) starts from, not the blocks and start that the next deformation
    /// would swap back. Results are the same either way.
    pub fn set_single_use(&mut self, single_use: bool) {
        self.single_use = single_use;
    }

    /// Frees the per-frame factors the joint solve keeps for the next one (the bulk of a
    /// solver's memory: a factor per frame), keeping what tells which frames change. The
    /// next joint solve factorises every frame again and gives the same result; the
    /// deformation releases each glyph's factors once solved, so that a long text holds
    /// one glyph's factors at a time.
    ///
    /// A [single-use](Self::set_single_use) solver frees its starts as well: its glyph is
    /// not solved again.
    pub fn release_frame_factors(&mut self) {
        if self.single_use {
            self.frame_factors = None;
            return;
        }
        self.release_factors_keeping_start();
    }

    /// Frees the per-frame factors as [`release_frame_factors`](Self::release_frame_factors)
    /// does, but keeps the starts even when single-use: a later solve of the same
    /// deformation (a guard round) starts from them and factorises again only the frames
    /// its window reaches, to the same factors, so its result is the same.
    pub fn release_factors_keeping_start(&mut self) {
        if let Some(cache) = &mut self.frame_factors {
            for block in &mut cache.blocks {
                block.l_values = Vec::new();
                block.values = None;
            }
            cache.spare.iter_mut().for_each(|s| *s = None);
        }
    }

    /// The joint solve by conjugate gradients, preconditioned by the factorised
    /// per-frame blocks (block Jacobi over frames). The temporal coupling is weak next
    /// to a frame's own terms (at λ = 0.06 the preconditioned system's condition number
    /// is below 2), so a few iterations reach a residual of [`PCG_TOLERANCE`], where a direct
    /// factorisation of all frames at once fills in densely. Returns the solution frame
    /// by frame (unknown frames only, n × 2 column-major each), or `None` if it did not
    /// converge.
    fn solve_iterative(
        &mut self,
        aligned: &[Vec<Point>],
        per_frame: &[Vec<Point>],
        j: &Joint<'_>,
    ) -> Result<Option<Vec<f64>>, CoreError> {
        let Some(mut sys) = self.system.take() else { return Ok(None) };
        let mut cache = self.frame_factors.take();
        let result = self.iterate(aligned, per_frame, j, &mut sys, &mut cache);
        self.system = Some(sys);
        self.frame_factors = cache;
        result
    }

    fn iterate(
        &self,
        aligned: &[Vec<Point>],
        per_frame: &[Vec<Point>],
        j: &Joint<'_>,
        sys: &mut NormalSystem,
        cache: &mut Option<FrameFactors>,
    ) -> Result<Option<Vec<f64>>, CoreError> {
        let n = self.len();
        let (frames, first) = (j.frames, j.first);
        let unknown = frames - first;
        let len = 2 * n * unknown;
        let key = (frames, first, j.looping);
        if cache.as_ref().is_none_or(|c| c.key != key || c.time_w != j.time_w) {
            *cache = Some(FrameFactors {
                key,
                time_w: j.time_w.to_vec(),
                blocks: (0..unknown).map(|_| FrameBlock::default()).collect(),
                spare: (0..unknown).map(|_| None).collect(),
                plain: None,
                stiffened: None,
                next_id: 1,
            });
        }
        let cache = cache.as_mut().expect("just built");
        // The temporal term's diagonal: per frame, Σ D² over the differences it is in.
        let mut diag = vec![0.0; frames];
        for fs in j.centres {
            for (p, &f) in fs.iter().enumerate() {
                diag[f] += D[p] * D[p];
            }
        }
        let ones = vec![1.0; n];
        let all_ones = |v: &[f64]| v.iter().all(|&x| x == 1.0);
        let keep_values = !sys.factor.is_simplicial();
        let mut w = Vec::new();
        let mut values = vec![0.0; sys.values.len()];
        let pinned: &[Point] = if first == 1 { &per_frame[0] } else { &[] };
        // Frames whose factor was released (see [`LaplacianSolver::release_frame_factors`])
        // but whose inputs are the same: they are factorised again only when the window
        // reaches them (every frame on a cold start), and get the same factor.
        let mut missing = vec![false; unknown];
        // What each frame's block needs: kept, its spare swapped in, or built (with the
        // fingerprints of its aligned frame and stiffness). Deciding reads only the frame's
        // own blocks, so it is done for all frames before any is changed.
        let plan: Vec<Plan> = (first..frames)
            .map(|f| {
                let k = f - first;
                let stiff = j.stiffness.map_or(&ones[..], |s| &s[f * n..(f + 1) * n]);
                let (gw, mw) = (&j.glyph_w[f * n..(f + 1) * n], &j.motion_w[f * n..(f + 1) * n]);
                let stiff_print = (!all_ones(stiff)).then(|| fingerprint(stiff.iter().copied()));
                let aligned_print = fingerprint_points(&aligned[f]);
                // A block not built yet has id 0.
                let same = |block: &FrameBlock| {
                    let same_weights =
                        block.weights.as_ref().map_or(all_ones(gw) && all_ones(mw), |(g, m)| g == gw && m == mw);
                    block.id != 0 && block.stiffness == stiff_print && same_weights && block.aligned == aligned_print
                };
                if same(&cache.blocks[k]) {
                    Plan::Keep
                } else if cache.spare[k].as_ref().is_some_and(|s| !s.l_values.is_empty() && same(s)) {
                    Plan::Swap
                } else {
                    Plan::Build(aligned_print, stiff_print)
                }
            })
            .collect();
        // Frame k's block as the plan says; a block to build is built here unless `built`
        // gives its factor and right-hand side (swapped out of a batch's scratch).
        let mut apply = |k: usize,
                         built: Option<(&mut Vec<f64>, &mut Vec<f64>)>,
                         sys: &mut NormalSystem,
                         values: &mut [f64],
                         w: &mut Vec<f64>,
                         cache: &mut FrameFactors|
         -> Result<(), CoreError> {
            let f = k + first;
            let Plan::Build(aligned_print, stiff_print) = plan[k] else {
                if plan[k] == Plan::Keep {
                    missing[k] = cache.blocks[k].l_values.is_empty();
                } else if let Some(spare) = cache.spare[k].as_mut() {
                    std::mem::swap(&mut cache.blocks[k], spare);
                }
                return Ok(());
            };
            let build =
                |block: &mut FrameBlock, sys: &mut NormalSystem, values: &mut [f64], w: &mut Vec<f64>| match built {
                    Some((l_values, rhs)) => {
                        std::mem::swap(&mut block.l_values, l_values);
                        std::mem::swap(&mut block.rhs, rhs);
                        self.finish_block(aligned, j, f, Some((aligned_print, stiff_print)), None, block);
                        Ok(())
                    }
                    None => self.build_block(aligned, j, f, &diag, sys, values, w, keep_values, block),
                };
            if self.single_use {
                // No later deformation swaps the old block back: build over it.
                let block = &mut cache.blocks[k];
                block.id = 0;
                build(block, sys, values, w)?;
                block.id = cache.next_id;
                cache.next_id += 1;
                return Ok(());
            }
            let mut block = cache.spare[k].take().unwrap_or_default();
            build(&mut block, sys, values, w)?;
            block.id = cache.next_id;
            cache.next_id += 1;
            let old = std::mem::replace(&mut cache.blocks[k], block);
            cache.spare[k] = (!old.l_values.is_empty()).then_some(old);
            Ok(())
        };
        // The blocks to build, [`BATCH`] frames' factorisations at a time (the last batch
        // fewer; each the same as alone); the frames up to a batch's last are then updated
        // in order, as one at a time would. From a batch with a matrix that is not positive
        // definite on, frames go one at a time (which gives the error of the first such).
        let mut done = 0;
        if sys.factor.is_simplicial() {
            let builds: Vec<usize> = (0..unknown).filter(|&k| matches!(plan[k], Plan::Build(..))).collect();
            let len_val = sys.factor.len_val();
            let mut scratch: [(Vec<f64>, Vec<f64>, Vec<f64>); BATCH] =
                std::array::from_fn(|_| (vec![0.0; values.len()], Vec::new(), Vec::new()));
            let mut work = Vec::new();
            for batch in builds.chunks(BATCH) {
                for (&k, (v, l, rhs)) in batch.iter().zip(&mut scratch) {
                    self.assemble_block(aligned, j, k + first, &diag, v, &mut w, rhs);
                    l.resize(len_val, 0.0);
                }
                let [a, b, c, d] = &mut scratch;
                let ok = match batch.len() {
                    4 => sys.factor.factor_lanes(
                        [&a.0, &b.0, &c.0, &d.0],
                        [&mut a.1, &mut b.1, &mut c.1, &mut d.1],
                        &mut work,
                    ),
                    3 => sys.factor.factor_lanes([&a.0, &b.0, &c.0], [&mut a.1, &mut b.1, &mut c.1], &mut work),
                    2 => sys.factor.factor_lanes([&a.0, &b.0], [&mut a.1, &mut b.1], &mut work),
                    _ => sys.factor.factor_lanes([&a.0], [&mut a.1], &mut work),
                };
                if !ok {
                    break;
                }
                let last = batch[batch.len() - 1];
                let mut lanes = scratch.iter_mut();
                for (k, todo) in plan.iter().enumerate().take(last + 1).skip(done) {
                    let built =
                        if matches!(todo, Plan::Build(..)) { lanes.next().map(|(_, l, rhs)| (l, rhs)) } else { None };
                    apply(k, built, sys, &mut values, &mut w, cache)?;
                }
                done = last + 1;
            }
        }
        for k in done..unknown {
            apply(k, None, sys, &mut values, &mut w, cache)?;
        }
        // The start: the kept solution whose blocks differ from these on the fewest
        // frames (of the same kind on a tie), or a cold start.
        let ids: Vec<u64> = cache.blocks.iter().map(|b| b.id).collect();
        let plain = cache.blocks.iter().all(|b| b.stiffness.is_none());
        let changed_from = |s: &Start| -> Vec<bool> { ids.iter().zip(&s.ids).map(|(a, b)| a != b).collect() };
        let (same_kind, other) =
            if plain { (&cache.plain, &cache.stiffened) } else { (&cache.stiffened, &cache.plain) };
        let start = [same_kind.as_ref(), other.as_ref()]
            .into_iter()
            .flatten()
            .filter(|s| s.solution.len() == len && s.residual.len() == len && s.pinned == pinned)
            .min_by_key(|s| changed_from(s).iter().filter(|&&c| c).count());
        let warm = start.is_some();
        let couplings = temporal_couplings(j);
        let time_w = j.time_w;
        // Unknown index of frame f, point i, coordinate c.
        let at = |f: usize, c: usize, i: usize| (f - first) * 2 * n + c * n + i;
        // Right-hand side: each frame's own, less the pinned frame's share of the
        // differences it is in.
        let mut b: Vec<f64> = cache.blocks.iter().flat_map(|bl| bl.rhs.iter().copied()).collect();
        if first == 1 {
            for fs in j.centres {
                for (q, &fq) in fs.iter().enumerate() {
                    if fq != 0 {
                        continue;
                    }
                    for (p, &fp) in fs.iter().enumerate() {
                        if fp == 0 {
                            continue;
                        }
                        for i in 0..n {
                            let coeff = time_w[i] * D[p] * D[q];
                            let known = per_frame[0][i];
                            b[at(fp, 0, i)] -= coeff * known.x;
                            b[at(fp, 1, i)] -= coeff * known.y;
                        }
                    }
                }
            }
        }
        let frame = |k: usize| k * 2 * n..(k + 1) * 2 * n;
        // Per unknown frame, the frames the temporal term couples it to, with the factor.
        let mut coupled: Vec<Vec<(usize, f64)>> = vec![Vec::new(); unknown];
        for &(f, g, c) in &couplings {
            coupled[f].push((g, c));
        }
        // Row block k of A x: M_k x_k + Σ_g T_kg x_g, into `y` (2n values).
        // The temporal term's share of row block k: y += Σ_g T_kg x_g.
        let couple = |k: usize, x: &[f64], y: &mut [f64]| {
            for &(g, c) in &coupled[k] {
                for (ys, xs) in y.chunks_exact_mut(n).zip(x[frame(g)].chunks_exact(n)) {
                    for ((yv, xv), t) in ys.iter_mut().zip(xs).zip(time_w) {
                        *yv += c * t * xv;
                    }
                }
            }
        };
        let row = |sys: &mut NormalSystem, blocks: &[FrameBlock], k: usize, x: &[f64], y: &mut [f64]| {
            y.fill(0.0);
            let bl = &blocks[k];
            match &bl.values {
                Some(v) => sys.mul_add(v, &x[frame(k)], y),
                None => sys.factor.mul_add(&bl.l_values, &x[frame(k)], y),
            }
            couple(k, x, y);
        };
        // The residual b − A x on frames `ks`, into `r`: the rows [`BATCH`] frames at a time
        // when the factors are simplicial (the same products as `row`'s; faer's factors give
        // their blocks back from the values, one at a time).
        let simplicial = sys.factor.is_simplicial();
        let mut ys = if simplicial { vec![0.0; BATCH * 2 * n] } else { vec![0.0; 2 * n] };
        let mut residual = |sys: &mut NormalSystem, blocks: &[FrameBlock], ks: &[usize], x: &[f64], r: &mut [f64]| {
            for g in ks.chunks(BATCH) {
                if !simplicial {
                    for &k in g {
                        row(sys, blocks, k, x, &mut ys);
                        for ((rv, bv), yv) in r[frame(k)].iter_mut().zip(&b[frame(k)]).zip(&ys) {
                            *rv = bv - yv;
                        }
                    }
                    continue;
                }
                let ys = &mut ys[..g.len() * 2 * n];
                ys.fill(0.0);
                match g.len() {
                    4 => mul_add_group::<4>(sys, blocks, g, x, ys, n),
                    3 => mul_add_group::<3>(sys, blocks, g, x, ys, n),
                    2 => mul_add_group::<2>(sys, blocks, g, x, ys, n),
                    _ => mul_add_group::<1>(sys, blocks, g, x, ys, n),
                }
                for (&k, y) in g.iter().zip(ys.chunks_exact_mut(2 * n)) {
                    couple(k, x, y);
                    for ((rv, bv), yv) in r[frame(k)].iter_mut().zip(&b[frame(k)]).zip(&*y) {
                        *rv = bv - yv;
                    }
                }
            }
        };
        let dot = |a: &[f64], b: &[f64], c: usize, rows: &[usize]| -> f64 {
            rows.iter()
                .map(|&k| {
                    let r = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                    a[r.clone()].iter().zip(&b[r]).map(|(x, y)| x * y).sum::<f64>()
                })
                .sum()
        };
        let all: Vec<usize> = (0..unknown).collect();
        let goal: [f64; 2] = std::array::from_fn(|c| PCG_TOLERANCE * dot(&b, &b, c, &all).sqrt());
        // A warm start from the last solve of this system: only the frames whose block or
        // right-hand side changed (a guard round's stiffened frames) have a new residual,
        // and the correction they need fades within a few frames of them, so the
        // iteration runs on a window around them, widened until the whole residual
        // (every frame's) meets the tolerance. A cold start is the window of all frames.
        // A cold start from the per-frame solutions (at e = 2 the alignment): they are
        // within the deformation of the answer, where 0 is a whole text's coordinates
        // away, so the iteration starts a few hundred times closer.
        let mut x = if let Some(s) = start {
            s.solution.clone()
        } else {
            let mut x = vec![0.0; len];
            for (k, pf) in per_frame[first..].iter().enumerate() {
                let (xs, ys) = x[frame(k)].split_at_mut(n);
                for ((xv, yv), p) in xs.iter_mut().zip(ys).zip(pf) {
                    (*xv, *yv) = (p.x, p.y);
                }
            }
            x
        };
        let mut r = start.map_or_else(|| b.clone(), |s| s.residual.clone());
        // A frame's right-hand side is its block's plus the pinned frame's share, and the
        // pinned frame is the start's (else the start is cold).
        let changed: Vec<bool> = start.map_or_else(|| vec![true; unknown], changed_from);
        // Hops in the temporal coupling from the nearest changed frame.
        let mut hops = vec![usize::MAX; unknown];
        let mut queue: std::collections::VecDeque<usize> = (0..unknown).filter(|&k| changed[k]).collect();
        for &k in &queue {
            hops[k] = 0;
        }
        while let Some(k) = queue.pop_front() {
            for &(g, _) in &coupled[k] {
                if hops[g] == usize::MAX {
                    hops[g] = hops[k] + 1;
                    queue.push_back(g);
                }
            }
        }
        let mut z = vec![0.0; len];
        let mut p = vec![0.0; len];
        let mut mp = vec![0.0; len];
        let mut q = vec![0.0; len];
        let mut converged = false;
        let mut iterations = 0;
        let mut in_window = vec![false; unknown];
        // A warm start's window is set by its first correction (below); a cold start's is
        // every frame.
        let mut radius = usize::MAX;
        if warm {
            // A warm start first corrects only the changed frames' residual `rp` (the rest of
            // `r` is the start's, within the tolerance): conjugate gradients on it alone,
            // whose iterates reach one hop of the temporal coupling further with each
            // product, so that an iteration costs only the frames reached so far (exact:
            // the others are still zero). The window iteration below checks the result
            // against the true residual and takes over if what is left lies elsewhere.
            let mut order: Vec<usize> = (0..unknown).filter(|&k| hops[k] != usize::MAX).collect();
            order.sort_by_key(|&k| hops[k]);
            let upto = |s: usize| &order[..order.partition_point(|&k| hops[k] <= s)];
            let mut rp = vec![0.0; len];
            for &k in upto(0) {
                if std::mem::take(&mut missing[k]) {
                    let block = &mut cache.blocks[k];
                    self.build_block(aligned, j, k + first, &diag, sys, &mut values, &mut w, keep_values, block)?;
                }
            }
            // The changed frames' residual is new (their block or right-hand side is).
            residual(sys, &cache.blocks, upto(0), &x, &mut r);
            for &k in upto(0) {
                rp[frame(k)].copy_from_slice(&r[frame(k)]);
            }
            let mut s = 0;
            precondition(sys, &cache.blocks, upto(0), &rp, &mut z, n);
            for &k in upto(0) {
                p[frame(k)].copy_from_slice(&z[frame(k)]);
                mp[frame(k)].copy_from_slice(&rp[frame(k)]);
            }
            let mut rz: [f64; 2] = std::array::from_fn(|c| dot(&rp, &z, c, upto(0)));
            loop {
                let done: [bool; 2] = std::array::from_fn(|c| dot(&r, &r, c, &all).sqrt() <= goal[c]);
                if (done[0] && done[1])
                    || (0..2).all(|c| done[c] || dot(&rp, &rp, c, upto(s)).sqrt() <= WINDOW_SPENT * goal[c])
                    || iterations >= PCG_MAX_ITERATIONS
                {
                    break;
                }
                iterations += 1;
                let next = upto(s + 1);
                for &k in next {
                    if hops[k] <= s {
                        q[frame(k)].copy_from_slice(&mp[frame(k)]);
                    } else {
                        q[frame(k)].fill(0.0);
                    }
                    for &(g, c) in &coupled[k] {
                        if hops[g] > s {
                            continue;
                        }
                        let (qs, ps) = (&mut q[frame(k)], &p[frame(g)]);
                        for (qc, pc) in qs.chunks_exact_mut(n).zip(ps.chunks_exact(n)) {
                            for ((qv, pv), t) in qc.iter_mut().zip(pc).zip(time_w) {
                                *qv += c * t * pv;
                            }
                        }
                    }
                }
                for c in 0..2 {
                    let pq = dot(&p, &q, c, upto(s));
                    let a = if done[c] || pq <= 0.0 || !pq.is_finite() { 0.0 } else { rz[c] / pq };
                    for &k in upto(s) {
                        let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                        for (xv, pv) in x[rg.clone()].iter_mut().zip(&p[rg]) {
                            *xv += a * pv;
                        }
                    }
                    for &k in next {
                        let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                        for ((rv, rpv), qv) in r[rg.clone()].iter_mut().zip(&mut rp[rg.clone()]).zip(&q[rg]) {
                            *rv -= a * qv;
                            *rpv -= a * qv;
                        }
                    }
                }
                s += 1;
                for &k in next {
                    if std::mem::take(&mut missing[k]) {
                        let block = &mut cache.blocks[k];
                        self.build_block(aligned, j, k + first, &diag, sys, &mut values, &mut w, keep_values, block)?;
                    }
                }
                precondition(sys, &cache.blocks, next, &rp, &mut z, n);
                for (c, rzc) in rz.iter_mut().enumerate() {
                    let rz_new = dot(&rp, &z, c, next);
                    let beta = if *rzc > 0.0 { rz_new / *rzc } else { 0.0 };
                    *rzc = rz_new;
                    for &k in next {
                        let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                        for ((pv, mv), (zv, rv)) in
                            p[rg.clone()].iter_mut().zip(&mut mp[rg.clone()]).zip(z[rg.clone()].iter().zip(&rp[rg]))
                        {
                            *pv = zv + beta * *pv;
                            *mv = rv + beta * *mv;
                        }
                    }
                }
            }
            // The window below covers what moved (and its border gets the true residual).
            radius = s.max(1);
        }
        'window: loop {
            // The window, and its border (the frames the window's unknowns reach).
            let window: Vec<usize> = (0..unknown).filter(|&k| hops[k] <= radius).collect();
            in_window.fill(false);
            for &k in &window {
                in_window[k] = true;
            }
            let mut reach: Vec<usize> = window.clone();
            for &k in &window {
                reach.extend(coupled[k].iter().map(|&(g, _)| g).filter(|&g| !in_window[g]));
            }
            reach.sort_unstable();
            reach.dedup();
            for &k in &reach {
                if missing[k] {
                    missing[k] = false;
                    let block = &mut cache.blocks[k];
                    self.build_block(aligned, j, k + first, &diag, sys, &mut values, &mut w, keep_values, block)?;
                }
            }
            let whole = window.len() == unknown;
            let mut starts = 0;
            // Conjugate gradients on the window's unknowns (the others held), restarted
            // from the true residual if the recurrences drifted: each start costs one
            // product with the window's rows, and inside the iterations M p follows from
            // M z = r, so only the temporal term is multiplied.
            'restart: loop {
                if x.iter().any(|&v| v != 0.0) {
                    residual(sys, &cache.blocks, &reach, &x, &mut r);
                }
                let done: [bool; 2] = std::array::from_fn(|c| dot(&r, &r, c, &all).sqrt() <= goal[c]);
                if done[0] && done[1] {
                    converged = true;
                    break 'window;
                }
                starts += 1;
                if iterations > PCG_MAX_ITERATIONS || starts > PCG_STARTS {
                    if whole {
                        break 'window;
                    }
                    break 'restart;
                }
                for v in [&mut z, &mut p, &mut mp, &mut q] {
                    for &k in &reach {
                        v[frame(k)].fill(0.0);
                    }
                }
                precondition(sys, &cache.blocks, &window, &r, &mut z, n);
                for &k in &window {
                    p[frame(k)].copy_from_slice(&z[frame(k)]);
                    mp[frame(k)].copy_from_slice(&r[frame(k)]);
                }
                let mut rz: [f64; 2] = std::array::from_fn(|c| dot(&r, &z, c, &window));
                loop {
                    let full: [f64; 2] = std::array::from_fn(|c| dot(&r, &r, c, &all).sqrt());
                    let done: [bool; 2] = std::array::from_fn(|c| full[c] <= goal[c]);
                    if done[0] && done[1] {
                        // Checked against the true residual at the next start.
                        continue 'restart;
                    }
                    // The window's own residual is gone but the whole one is not: what is
                    // left lies outside it, so widen it.
                    if !whole && (0..2).all(|c| done[c] || dot(&r, &r, c, &window).sqrt() <= WINDOW_SPENT * goal[c]) {
                        break 'restart;
                    }
                    iterations += 1;
                    if iterations > PCG_MAX_ITERATIONS {
                        if whole {
                            break 'window;
                        }
                        break 'restart;
                    }
                    for &k in &reach {
                        if in_window[k] {
                            q[frame(k)].copy_from_slice(&mp[frame(k)]);
                        } else {
                            q[frame(k)].fill(0.0);
                        }
                        for &(g, c) in &coupled[k] {
                            if !in_window[g] {
                                continue;
                            }
                            let (qs, ps) = (&mut q[frame(k)], &p[frame(g)]);
                            for (qc, pc) in qs.chunks_exact_mut(n).zip(ps.chunks_exact(n)) {
                                for ((qv, pv), t) in qc.iter_mut().zip(pc).zip(time_w) {
                                    *qv += c * t * pv;
                                }
                            }
                        }
                    }
                    for c in 0..2 {
                        let pq = dot(&p, &q, c, &window);
                        let a = if done[c] || pq <= 0.0 || !pq.is_finite() { 0.0 } else { rz[c] / pq };
                        for &k in &window {
                            let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                            for (xv, pv) in x[rg.clone()].iter_mut().zip(&p[rg]) {
                                *xv += a * pv;
                            }
                        }
                        for &k in &reach {
                            let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                            for (rv, qv) in r[rg.clone()].iter_mut().zip(&q[rg]) {
                                *rv -= a * qv;
                            }
                        }
                    }
                    precondition(sys, &cache.blocks, &window, &r, &mut z, n);
                    for (c, rzc) in rz.iter_mut().enumerate() {
                        let rz_new = dot(&r, &z, c, &window);
                        let beta = if *rzc > 0.0 { rz_new / *rzc } else { 0.0 };
                        *rzc = rz_new;
                        for &k in &window {
                            let rg = k * 2 * n + c * n..k * 2 * n + (c + 1) * n;
                            for ((pv, mv), (zv, rv)) in
                                p[rg.clone()].iter_mut().zip(&mut mp[rg.clone()]).zip(z[rg.clone()].iter().zip(&r[rg]))
                            {
                                *pv = zv + beta * *pv;
                                *mv = rv + beta * *mv;
                            }
                        }
                    }
                }
            }
            // Widen the window (to every frame at last).
            radius = if whole { break 'window } else { radius.saturating_mul(2) };
        }
        if !converged || x.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        let solved = Some(Start { solution: x.clone(), residual: r, pinned: pinned.to_vec(), ids });
        if plain {
            cache.plain = solved;
        } else {
            cache.stiffened = solved;
            // Stiffness only grows within a deformation, so a later solve of it differs
            // from the stiffened start on no more frames than from the plain one, and
            // starts from the stiffened one: only the next deformation needs the plain.
            if self.single_use {
                cache.plain = None;
            }
        }
        Ok(Some(x))
    }

    /// Optimises every frame of `aligned` (C^f per frame) together; returns C'^f per
    /// frame. With λ = 0, α = 0 or fewer than 3 frames this is
    /// [`solve_frame`](Self::solve_frame) on each frame, exactly.
    pub fn solve_sequence(&mut self, aligned: &[Vec<Point>], t: &TemporalParams) -> Result<Vec<Vec<Point>>, CoreError> {
        self.solve_sequence_stiffened(aligned, t, None)
    }

    /// [`solve_sequence`](Self::solve_sequence) with α multiplied per frame and point
    /// by `stiffness[f * M + j]` (see [`set_stiffness`](Self::set_stiffness)).
    pub fn solve_sequence_stiffened(
        &mut self,
        aligned: &[Vec<Point>],
        t: &TemporalParams,
        stiffness: Option<&[f64]>,
    ) -> Result<Vec<Vec<Point>>, CoreError> {
        let result = self.solve_sequence_inner(aligned, t, stiffness);
        self.set_stiffness(None)?;
        result
    }

    fn solve_sequence_inner(
        &mut self,
        aligned: &[Vec<Point>],
        t: &TemporalParams,
        stiffness: Option<&[f64]>,
    ) -> Result<Vec<Vec<Point>>, CoreError> {
        if !(t.smoothness.is_finite() && t.smoothness >= 0.0) {
            return Err(CoreError::OutOfRange { name: "smoothness", range: "a number ≥ 0", value: t.smoothness });
        }
        let frames = aligned.len();
        let n = self.len();
        if let Some(s) = stiffness {
            if s.len() != frames * n {
                return Err(CoreError::InvalidParameter(ParameterError::FrameStiffnessCount {
                    got: s.len(),
                    frames,
                    points: n,
                }));
            }
        }
        let stiff_of = |f: usize| stiffness.map(|s| &s[f * n..(f + 1) * n]);
        let joint = !(t.smoothness == 0.0 || self.params.alpha == 0.0 || frames < 3 || n == 0);
        let e = self.params.exponent;
        // Per-frame solutions: the answer without smoothing, the pinned frame, and the
        // IRLS weights for e ≠ 2. At e = 2 the other frames need none.
        let mut per_frame = Vec::with_capacity(frames);
        for (f, a) in aligned.iter().enumerate() {
            if joint && e == 2.0 && f == 0 && t.pin_first {
                // The pinned frame: solved again only when its inputs changed.
                let stiff = stiff_of(0).filter(|s| s.iter().any(|&v| v != 1.0));
                let kept = self.pinned.as_ref().filter(|p| p.aligned == *a && p.stiffness.as_deref() == stiff);
                if let Some(p) = kept {
                    per_frame.push(p.solution.clone());
                } else {
                    self.set_stiffness(stiff)?;
                    let solution = self.solve_frame(a)?;
                    self.pinned = Some(PinnedFrame {
                        aligned: a.clone(),
                        stiffness: stiff.map(<[f64]>::to_vec),
                        solution: solution.clone(),
                    });
                    per_frame.push(solution);
                }
            } else if !joint || e != 2.0 || (f == 0 && t.pin_first) {
                self.set_stiffness(stiff_of(f))?;
                per_frame.push(self.solve_frame(a)?);
            } else {
                self.check_frame(a)?;
                per_frame.push(a.clone());
            }
        }
        if !joint {
            return Ok(per_frame);
        }
        let lambda = t.smoothness;
        let alpha = self.params.alpha;
        let first = usize::from(t.pin_first);
        let unknowns = (frames - first) * n;
        let var = |f: usize, j: usize| (f >= first).then(|| (f - first) * n + j);

        let mut w = Vec::new();
        // Per frame and point, the IRLS weights at the per-frame solution (1 at e = 2).
        let mut glyph_w = vec![1.0; frames * n];
        let mut motion_w = vec![1.0; frames * n];
        if e != 2.0 {
            let floor = IRLS_FLOOR * self.scale;
            for f in 0..frames {
                self.weights_into(&aligned[f], &mut w);
                let lap = self.apply(&w, &per_frame[f]);
                for j in 0..n {
                    let r = (lap[j] - self.rest_lap[j]).hypot().max(floor) / self.scale;
                    glyph_w[f * n + j] = r.powf(e - 2.0);
                    let d = (per_frame[f][j] - aligned[f][j]).hypot().max(floor) / self.scale;
                    motion_w[f * n + j] = d.powf(e - 2.0);
                }
            }
        }
        // λ is relative to each point's data weight (its mean over frames), so that it
        // means the same for every e.
        let time_w: Vec<f64> =
            (0..n).map(|j| lambda * (0..frames).map(|f| motion_w[f * n + j]).sum::<f64>() / frames as f64).collect();
        // Second differences centred on frame c: frames (c − 1, c, c + 1).
        let centres: Vec<[usize; 3]> = if t.looping {
            (0..frames).map(|c| [(c + frames - 1) % frames, c, (c + 1) % frames]).collect()
        } else {
            (1..frames - 1).map(|c| [c - 1, c, c + 1]).collect()
        };
        let spec = Joint {
            frames,
            first,
            looping: t.looping,
            centres: &centres,
            time_w: &time_w,
            glyph_w: &glyph_w,
            motion_w: &motion_w,
            stiffness,
        };
        if let Some(x) = self.solve_iterative(aligned, &per_frame, &spec)? {
            let mut out = per_frame;
            for (f, frame) in out.iter_mut().enumerate().skip(first) {
                let base = (f - first) * 2 * n;
                for (j, p) in frame.iter_mut().enumerate() {
                    *p = Point::new(x[base + j], x[base + n + j]);
                }
            }
            if out.iter().flatten().any(|p| !p.is_finite()) {
                return Err(CoreError::NotFinite { cause: "coordinates, α or λ too large" });
            }
            return Ok(out);
        }
        // The iteration did not converge (a very large λ): factorise the joint system.
        let per_row: usize = (0..n).map(|j| (self.neighbors(j).len() + 1).pow(2)).sum();
        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(frames * (per_row + 7 * n));
        let mut rhs = vec![0.0; 2 * unknowns];
        let push = |r: usize, c: usize, v: f64, triplets: &mut Vec<Triplet<usize, usize, f64>>| {
            triplets.push(Triplet::new(r.min(c), r.max(c), v));
        };
        for f in first..frames {
            let a = &aligned[f];
            self.weights_into(a, &mut w);
            let (glyph_w, motion_w) = (&glyph_w[f * n..(f + 1) * n], &motion_w[f * n..(f + 1) * n]);
            let base = (f - first) * n;
            for j in 0..n {
                let m = motion_w[j];
                push(base + j, base + j, m, &mut triplets);
                rhs[base + j] += m * a[j].x;
                rhs[unknowns + base + j] += m * a[j].y;
                let range = self.nbr_ptr[j]..self.nbr_ptr[j + 1];
                if range.is_empty() {
                    continue;
                }
                let g = alpha * stiff_of(f).map_or(1.0, |s| s[j]) * glyph_w[j];
                let nb = &self.nbr_idx[range.clone()];
                let wj = &w[range];
                let coef = |p: usize| if p == 0 { -1.0 } else { wj[p - 1] };
                let slot = |p: usize| base + if p == 0 { j } else { nb[p - 1] as usize };
                let l0 = self.rest_lap[j];
                for p in 0..=nb.len() {
                    let gc = g * coef(p);
                    for q in p..=nb.len() {
                        push(slot(p), slot(q), gc * coef(q), &mut triplets);
                    }
                    rhs[slot(p)] += gc * l0.x;
                    rhs[unknowns + slot(p)] += gc * l0.y;
                }
            }
        }
        for fs in &centres {
            for j in 0..n {
                for p in 0..3 {
                    let Some(vp) = var(fs[p], j) else {
                        continue;
                    };
                    for q in 0..3 {
                        let coeff = time_w[j] * D[p] * D[q];
                        match var(fs[q], j) {
                            // Each unordered pair once (upper triangle), diagonal included.
                            Some(vq) if q >= p => push(vp, vq, coeff, &mut triplets),
                            Some(_) => {}
                            None => {
                                // The pinned frame's known position moves to the right side.
                                let known = per_frame[fs[q]][j];
                                rhs[vp] -= coeff * known.x;
                                rhs[unknowns + vp] -= coeff * known.y;
                            }
                        }
                    }
                }
            }
        }
        // The pattern depends only on the structure (frames, pinning, looping and the
        // neighbourhoods, fixed per solver), and `triplets` come in the same order each
        // time: build it and its symbolic factor once, then only scatter the values.
        let key = (frames, first, t.looping, triplets.len());
        if self.temporal.as_ref().is_none_or(|c| c.key != key) {
            self.temporal = Some(TemporalSystem::new(key, unknowns, &triplets)?);
        }
        let cache = self.temporal.as_mut().expect("just built");
        let system = &mut cache.system;
        system.values.fill(0.0);
        for (tr, &slot) in triplets.iter().zip(&cache.slots) {
            system.values[slot as usize] += tr.val;
        }
        drop(triplets);
        system.rhs.copy_from_slice(&rhs);
        system.factor_and_solve().map_err(|e| CoreError::Solve(SolveError::Temporal(Box::new(e))))?;
        let rhs = &system.rhs;
        let mut out = per_frame;
        for (f, frame) in out.iter_mut().enumerate().skip(first) {
            let base = (f - first) * n;
            for (j, p) in frame.iter_mut().enumerate() {
                *p = Point::new(rhs[base + j], rhs[unknowns + base + j]);
            }
        }
        if out.iter().flatten().any(|p| !p.is_finite()) {
            return Err(CoreError::NotFinite { cause: "coordinates, α or λ too large" });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laplacian::LaplacianParams;
    use crate::metrics::temporal_jerk;
    use crate::test_rng::Rng;
    use kurbo::Vec2;

    fn rest() -> Vec<Point> {
        let mut pts = Vec::new();
        for c in 0..3 {
            for i in 0..12 {
                let t = std::f64::consts::TAU * i as f64 / 12.0;
                pts.push(Point::new(30.0 * c as f64 + 8.0 * t.cos(), 12.0 * t.sin()));
            }
        }
        pts
    }

    /// A smooth swaying warp plus per-frame noise, as a jittery tracker gives; frame 0
    /// is the rest shape (relative mode).
    fn noisy_track(rest: &[Point], frames: usize, noise: f64, seed: u64) -> Vec<Vec<Point>> {
        let mut rng = Rng(seed);
        (0..frames)
            .map(|f| {
                let ph = std::f64::consts::TAU * f as f64 / frames as f64;
                let jitter =
                    if f == 0 { Vec2::ZERO } else { Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * noise };
                rest.iter()
                    .map(|p| {
                        let sway = Vec2::new(
                            6.0 * ph.sin() * (p.y / 12.0),
                            3.0 * (ph + p.x / 20.0).sin() - 3.0 * (p.x / 20.0).sin(),
                        );
                        *p + sway + jitter * (1.0 + p.x / 60.0)
                    })
                    .collect()
            })
            .collect()
    }

    fn solver(rest: &[Point], e: f64) -> LaplacianSolver {
        LaplacianSolver::new(rest, LaplacianParams { alpha: 2.0, exponent: e, neighbors: 3 }).unwrap()
    }

    fn tp(smoothness: f64, looping: bool, pin_first: bool) -> TemporalParams {
        TemporalParams { smoothness, looping, pin_first }
    }

    #[test]
    fn zero_smoothness_is_the_per_frame_method_exactly() {
        let rest = rest();
        let track = noisy_track(&rest, 9, 2.0, 1);
        for e in [2.0, 1.5] {
            let mut s = solver(&rest, e);
            let per: Vec<Vec<Point>> = track.iter().map(|a| s.solve_frame(a).unwrap()).collect();
            for (looping, pin) in [(false, false), (true, true)] {
                assert_eq!(s.solve_sequence(&track, &tp(0.0, looping, pin)).unwrap(), per);
            }
        }
    }

    #[test]
    fn tiny_smoothness_approaches_the_per_frame_method() {
        // Checks the joint assembly against the per-frame systems.
        let rest = rest();
        let track = noisy_track(&rest, 7, 2.0, 2);
        let mut s = solver(&rest, 2.0);
        let per: Vec<Vec<Point>> = track.iter().map(|a| s.solve_frame(a).unwrap()).collect();
        for (looping, pin) in [(false, false), (true, false), (false, true), (true, true)] {
            let joint = s.solve_sequence(&track, &tp(1e-9, looping, pin)).unwrap();
            let err =
                joint.iter().flatten().zip(per.iter().flatten()).map(|(a, b)| (*a - *b).hypot()).fold(0.0, f64::max);
            assert!(err < 1e-6, "looping {looping}, pin {pin}: {err}");
        }
    }

    /// The joint objective with the frames' frozen weights.
    fn joint_energy(s: &LaplacianSolver, track: &[Vec<Point>], c: &[Vec<Point>], lambda: f64, looping: bool) -> f64 {
        let mut total: f64 = track.iter().zip(c).map(|(a, x)| s.energy(a, x).unwrap().total(2.0)).sum();
        let f = c.len();
        let centres: Vec<usize> = if looping { (0..f).collect() } else { (1..f - 1).collect() };
        for t in centres {
            let (p, q) = ((t + f - 1) % f, (t + 1) % f);
            for ((a, b), d) in c[p].iter().zip(&c[t]).zip(&c[q]) {
                total += lambda * (a.to_vec2() - 2.0 * b.to_vec2() + d.to_vec2()).hypot2();
            }
        }
        total
    }

    #[test]
    fn the_joint_solution_is_a_minimum_and_pins_frame_one() {
        let rest = rest();
        let track = noisy_track(&rest, 8, 2.0, 3);
        let mut s = solver(&rest, 2.0);
        for looping in [false, true] {
            let lambda = 3.0;
            let out = s.solve_sequence(&track, &tp(lambda, looping, false)).unwrap();
            let f0 = joint_energy(&s, &track, &out, lambda, looping);
            let mut rng = Rng(4);
            for _ in 0..300 {
                let (f, j) = ((rng.next_f64() * 8.0) as usize, (rng.next_f64() * rest.len() as f64) as usize);
                let mut c = out.clone();
                c[f][j] += Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 0.01;
                let f1 = joint_energy(&s, &track, &c, lambda, looping);
                assert!(f1 >= f0 - 1e-9 * f0, "looping {looping}: nudge at ({f}, {j}) lowers {f0} to {f1}");
            }
            let pinned = s.solve_sequence(&track, &tp(lambda, looping, true)).unwrap();
            let first = s.solve_frame(&track[0]).unwrap();
            assert_eq!(pinned[0], first);
            assert!(pinned[0].iter().zip(&rest).all(|(a, b)| (*a - *b).hypot() < 1e-9));
        }
    }

    #[test]
    fn jerk_falls_as_smoothness_rises() {
        let rest = rest();
        let track = noisy_track(&rest, 20, 3.0, 5);
        for e in [2.0, 1.5] {
            let mut s = solver(&rest, e);
            let mut prev = f64::INFINITY;
            let mut jerks = Vec::new();
            for lambda in [0.0, 0.1, 1.0, 10.0, 100.0] {
                let out = s.solve_sequence(&track, &tp(lambda, true, true)).unwrap();
                let j = temporal_jerk(&out);
                assert!(j < prev, "e = {e}, λ = {lambda}: jerk {prev} → {j}");
                prev = j;
                jerks.push(j);
            }
            assert!(jerks[2] < 0.5 * jerks[0], "e = {e}: {jerks:?}");
        }
    }

    #[test]
    fn bad_smoothness_is_refused() {
        let rest = rest();
        let track = noisy_track(&rest, 4, 1.0, 6);
        let mut s = solver(&rest, 2.0);
        for l in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(s.solve_sequence(&track, &tp(l, false, false)).is_err());
        }
        let short = &track[..2];
        assert!(s.solve_sequence(short, &tp(1.0, true, true)).is_ok());
        assert!(s.solve_sequence(&[], &tp(1.0, true, true)).unwrap().is_empty());
    }
}
