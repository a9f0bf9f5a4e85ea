//! The whole deformation for every frame: alignment, then position optimisation, then
//! the guards.
//!
//! [`deform_until`] runs the stages of one `Deformation`, a context that owns what each
//! stage makes, one small method per stage:
//!
//! 1. `Deformation::new`: nodes (coincident control points merged, `nodes.rs`) and the
//!    guards' measures of the rest outline (`GuardCx`);
//! 2. `Deformation::align`: key points to text units and each frame's aligned control
//!    points, then the target guards (the line clamp's turn bound, when set);
//! 3. `Deformation::solve`: the Laplacian position optimisation, in independent blocks
//!    (one per glyph unless glyphs are coupled, `solve.rs`);
//! 4. `Deformation::check`, `Deformation::stiffen` and `Deformation::blend`: the
//!    checking guards, their stiffening rounds, and the blend towards the rigid fit;
//! 5. `Deformation::fix`: the guards that correct each frame (scale, lean, spacing, and
//!    last the line guard's offset bound, on by default);
//! 6. `Deformation::finish`: the report.
//!
//! The parameters are in `params.rs`; the guards, one file each, in `guard/`.

use kurbo::Point;

use crate::align::{text_keypoints, Aligner, LayoutMap, TextKeypoints};
use crate::geometry::Defect;
use crate::guard::rounds::{self, CheckMemo, Findings};
use crate::guard::{GuardCx, Guards};
use crate::laplacian::{LaplacianParams, TemporalParams};
use crate::metrics::SimilarityFit;
use crate::{neighbors, Animation, CoreError, KeypointTracks, Outline, Stage};

pub(crate) mod nodes;
mod params;
pub(crate) mod rows;
pub(crate) mod solve;
#[cfg(test)]
mod tests;

pub use crate::guard::line::line_offsets;
pub use params::*;

use nodes::{contour_edges, Nodes};
pub use solve::SolverCache;
use solve::{Blocks, BlocksKey, Solution};

/// What the deformation produced, with the intermediate key points the views show.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformed {
    /// The rest outline with its control points on every frame.
    pub animation: Animation,
    /// Key points in text units (anchors and per frame) that drove the control points.
    pub text_keypoints: TextKeypoints,
    /// Control points after alignment, before optimisation (C^f).
    pub aligned: Vec<Vec<Point>>,
    /// Per frame, the contours of `animation.outline` that turned inside out or
    /// collapsed ([`crate::metrics::flipped_contours`]): where a user should look.
    pub flipped: Vec<Vec<u32>>,
    /// Per frame, the geometry defects left in the result (after the guard, when on).
    pub defects: Vec<Vec<Defect>>,
    /// Guard rounds that ran (0: every frame was valid at once, or the guard is off).
    pub guard_rounds: usize,
    /// Per frame, the largest glyph similarity residual in the result
    /// ([`GuardParams::max_distortion`] caps it when the guard is on).
    pub distortion: Vec<f64>,
}

/// Deforms `outline` on every frame of `tracks`.
///
/// `delays_ms` gives each frame's delay (one per track frame); `text_anchors` are key
/// points found on the text, if any. `progress(done, total)` is called after each frame.
pub fn deform(
    outline: &Outline,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    params: &DeformParams,
    text_anchors: Option<&[Point]>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Deformed, CoreError> {
    deform_until(outline, tracks, delays_ms, params, text_anchors, progress, &|| false)
}

/// [`deform`] that asks `stop()` between frames and between stages, and gives up with
/// [`CoreError::Stopped`] when it says yes: the caller's deadline, as this crate reads no
/// clock (it runs in WebAssembly).
pub fn deform_until(
    outline: &Outline,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    params: &DeformParams,
    text_anchors: Option<&[Point]>,
    progress: &mut dyn FnMut(usize, usize),
    stop: &dyn Fn() -> bool,
) -> Result<Deformed, CoreError> {
    run(outline, tracks, delays_ms, params, text_anchors, progress, stop, None)
}

/// [`deform_until`] that takes its per-glyph solvers from `cache` when an earlier
/// deformation of the same outline, solve parameters and frame count left them there,
/// and leaves its own there for the next: the re-solve after an edit (a dragged key
/// point, a guard setting) factorises again only the frames whose targets changed. The
/// result agrees with [`deform_until`]'s to the joint solve's tolerance; see
/// [`SolverCache`] for its bounds.
#[allow(clippy::too_many_arguments, reason = "deform_until's arguments and the cache")]
pub fn deform_cached(
    outline: &Outline,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    params: &DeformParams,
    text_anchors: Option<&[Point]>,
    progress: &mut dyn FnMut(usize, usize),
    stop: &dyn Fn() -> bool,
    cache: &mut SolverCache,
) -> Result<Deformed, CoreError> {
    run(outline, tracks, delays_ms, params, text_anchors, progress, stop, Some(cache))
}

#[allow(clippy::too_many_arguments, reason = "deform_cached's arguments")]
fn run(
    outline: &Outline,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    params: &DeformParams,
    text_anchors: Option<&[Point]>,
    progress: &mut dyn FnMut(usize, usize),
    stop: &dyn Fn() -> bool,
    mut cache: Option<&mut SolverCache>,
) -> Result<Deformed, CoreError> {
    params.validate()?;
    outline.validate()?;
    tracks.validate()?;
    if delays_ms.len() != tracks.frame_count() {
        return Err(CoreError::FrameCount { keypoints: tracks.frame_count(), gif: delays_ms.len() });
    }
    // Densify before everything else, so that the new points are aligned and solved
    // like the font's own, and the animation carries the densified outline.
    let dense;
    let outline = if let Some(step) = params.solve.densify.filter(|&d| d > 0.0) {
        dense = outline.densified(step * outline.line_height());
        &dense
    } else {
        outline
    };
    let mut d = Deformation::new(outline, params, stop);
    d.align(tracks, text_anchors)?;
    let (mut solution, key) = d.solve(progress, cache.as_deref_mut())?;
    // With a cache, the checks of the last deformations are kept with the solvers.
    let mut memo = key.is_some().then(|| d.memo(solution.take_memo()));
    let mut found = d.check(memo.as_mut());
    if params.guards.is_some() && params.solve.alpha > 0.0 && found.any() {
        // Glyphs with nothing found are never solved again: what their solvers keep for
        // another solve (the factors went after the first) can go, unless a cache keeps
        // them for the next deformation.
        if cache.is_none() {
            solution.release_settled(&found.settled(&d.cx));
        }
        d.stiffen(&mut solution, &mut found, memo.as_mut())?;
    }
    if params.guards.is_some() && found.any() {
        d.blend(&mut found);
    }
    d.fix()?;
    let targets = solution.take_targets();
    if let Some((cache, key)) = cache.zip(key) {
        solution.put_memo(memo);
        cache.put(key, solution.into_blocks());
    } else {
        // Nothing keeps the solvers: free them before the result is made.
        drop(solution);
    }
    Ok(d.finish(found, &targets, delays_ms, progress))
}

/// One deformation on its way through the stages of [`deform_until`]: the inputs, what
/// the stages made so far, and the caller's stop check.
struct Deformation<'a> {
    outline: &'a Outline,
    params: &'a DeformParams,
    stop: &'a dyn Fn() -> bool,
    nodes: Nodes,
    cx: GuardCx<'a>,
    guards: Guards,
    /// Key points in text units (from [`Deformation::align`]).
    tk: TextKeypoints,
    /// Per frame, the aligned control points, kept only when the target guards change
    /// the targets: else they are the targets' scattered (coincident rest points align
    /// alike), made again for the result (68 MB on issue #16's word cloud not held
    /// through the solve).
    aligned: Vec<Vec<Point>>,
    /// Per frame, the nodes' targets: aligned, after the target guards.
    targets: Vec<Vec<Point>>,
    /// Per frame, the control points: solved, then guarded.
    frames: Vec<Vec<Point>>,
    /// Per frame, every glyph's similarity fit on `frames`, kept up to date by the guards
    /// (a similarity applied to a glyph maps its fit exactly).
    fits: Vec<Vec<Option<SimilarityFit>>>,
    /// Guard rounds that ran.
    rounds: usize,
}

impl<'a> Deformation<'a> {
    fn new(outline: &'a Outline, params: &'a DeformParams, stop: &'a dyn Fn() -> bool) -> Self {
        let cx = GuardCx::new(outline);
        let guards = Guards::new(&cx, params);
        Deformation {
            outline,
            params,
            stop,
            nodes: Nodes::of(outline, params.solve.couple_glyphs),
            cx,
            guards,
            tk: TextKeypoints { anchors: Vec::new(), frames: Vec::new() },
            aligned: Vec::new(),
            targets: Vec::new(),
            frames: Vec::new(),
            fits: Vec::new(),
            rounds: 0,
        }
    }

    /// [`CoreError::Stopped`] at `at` when the caller's stop check says so.
    fn stopped(&self, at: Stage) -> Result<(), CoreError> {
        if (self.stop)() {
            Err(CoreError::Stopped(at))
        } else {
            Ok(())
        }
    }

    /// Aligns every frame: the key points in text units, each frame's control points
    /// moved by them, and the nodes' targets after the target guards. With a turn bound
    /// set, the line clamp acts on the targets too, so that the joint solve smooths what it
    /// changes; its offset bound acts on the solved frames (in `fix`), moving whole glyphs.
    fn align(&mut self, tracks: &KeypointTracks, text_anchors: Option<&[Point]>) -> Result<(), CoreError> {
        let (outline, params) = (self.outline, self.params);
        let rest = &outline.points;
        let map = LayoutMap::fit(tracks.reference_box(), Outline::bounds_of(rest));
        self.tk = text_keypoints(tracks, &map, params.solve.mode, params.solve.amplitude, text_anchors)?;
        let aligner = Aligner::new(rest, &self.tk.anchors, params.solve.e)?;
        let total = self.tk.frames.len();
        self.aligned = Vec::with_capacity(total);
        self.targets = Vec::with_capacity(total);
        for f in 0..total {
            self.stopped(Stage::Aligning { frame: f + 1 })?;
            let aligned = aligner.apply(rest, &self.tk.frames[f])?;
            if self.guards.targets.is_empty() {
                // The targets are the aligned frame gathered; `finish` scatters them again.
                self.targets.push(self.nodes.gather(&aligned));
            } else {
                let mut t = aligned.clone();
                let mut fits = self.cx.fitter.fit_all(outline, &t);
                for g in &self.guards.targets {
                    g.fix(&self.cx, &mut t, &mut fits);
                }
                self.targets.push(self.nodes.gather(&t));
                self.aligned.push(aligned);
            }
        }
        Ok(())
    }

    /// Whether the frames are solved jointly (temporal smoothing on).
    fn joint(&self) -> bool {
        self.params.solve.smoothness.unwrap_or(0.0) > 0.0 && self.params.solve.alpha > 0.0
    }

    /// The position optimisation of every frame; the control points follow their nodes.
    /// With a `cache`, the blocks come from it when it kept them for this outline and
    /// these parameters; the key to put them back under comes with the solution.
    fn solve(
        &mut self,
        progress: &mut dyn FnMut(usize, usize),
        cache: Option<&mut SolverCache>,
    ) -> Result<(Solution, Option<BlocksKey>), CoreError> {
        let params = &self.params.solve;
        let nodes = &self.nodes;
        let lap_params = LaplacianParams { alpha: params.alpha, exponent: params.e, neighbors: params.neighbors };
        let joint = self.joint();
        let temporal = TemporalParams {
            smoothness: if joint { params.smoothness.unwrap_or(0.0) } else { 0.0 },
            looping: params.looping.unwrap_or_else(|| loops(&self.tk.frames)),
            // Relative mode promises that frame 1 is the rest shape.
            pin_first: params.mode == crate::MotionMode::Relative,
        };
        let frames = self.targets.len();
        let key = cache
            .is_some()
            .then(|| BlocksKey::new(self.outline, lap_params, params.couple_glyphs, frames, joint, temporal));
        let kept = cache.zip(key.as_ref()).and_then(|(c, k)| c.take(k));
        let blocks = match kept {
            Some(blocks) => blocks,
            None => {
                let neighbourhoods = if params.couple_glyphs {
                    neighbors::k_nearest(&nodes.rest, params.neighbors)
                } else {
                    let edges = contour_edges(self.outline, &nodes.of_point);
                    neighbors::structured(&nodes.rest, &nodes.parts, &edges, params.neighbors, false)
                };
                let blocks = Blocks::new(
                    &nodes.rest,
                    (!params.couple_glyphs).then_some(&nodes.parts[..]),
                    self.outline.parts.len(),
                    neighbourhoods,
                    lap_params,
                    frames,
                    joint,
                    temporal,
                )?;
                // Without a cache, nothing is kept for the next deformation.
                if key.is_some() {
                    blocks
                } else {
                    blocks.for_one_deformation()
                }
            }
        };
        if joint {
            self.stopped(Stage::JointSolve)?;
        }
        let targets = std::mem::take(&mut self.targets);
        let solution = Solution::new(blocks, targets, progress, &|at: Stage| self.stopped(at))?;
        self.frames = solution.solved.iter().map(|s| self.nodes.scatter(s)).collect();
        Ok((solution, key))
    }

    /// The memo of checks a cache kept, if it holds for this deformation, else a new one.
    fn memo(&self, kept: Option<CheckMemo>) -> CheckMemo {
        let frames = self.frames.len();
        kept.filter(|m| m.holds_for(self.params, frames))
            .unwrap_or_else(|| CheckMemo::new(&self.cx, self.params, frames))
    }

    /// The glyphs' similarity fits on the solved frames, and what the checking guards
    /// find there (through `memo`, if any: glyphs it recalls take its points).
    fn check(&mut self, memo: Option<&mut CheckMemo>) -> Findings {
        let (found, fits) = Findings::of(&self.cx, &self.guards.checks, &mut self.frames, memo);
        self.fits = fits;
        found
    }

    /// The stiffening rounds ([`rounds::stiffen`]).
    fn stiffen(
        &mut self,
        solution: &mut Solution,
        found: &mut Findings,
        memo: Option<&mut CheckMemo>,
    ) -> Result<(), CoreError> {
        let stop = self.stop;
        let stopped = |at: Stage| if stop() { Err(CoreError::Stopped(at)) } else { Ok(()) };
        let (cx, checks, nodes) = (&self.cx, &self.guards.checks, &self.nodes);
        let (frames, fits) = (&mut self.frames, &mut self.fits);
        self.rounds = rounds::stiffen(cx, checks, nodes, solution, frames, fits, found, memo, &stopped)?;
        Ok(())
    }

    /// The blend towards the rigid fit of what the rounds left ([`rounds::blend`]).
    fn blend(&mut self, found: &mut Findings) {
        rounds::blend(&self.cx, &self.guards.checks, &mut self.frames, &mut self.fits, found);
    }

    /// The guards that correct each frame, in turn (the fits follow).
    fn fix(&mut self) -> Result<(), CoreError> {
        let cx = &self.cx;
        for g in &self.guards.fixes {
            for (f, (frame, fits)) in self.frames.iter_mut().zip(self.fits.iter_mut()).enumerate() {
                if (self.stop)() {
                    return Err(CoreError::Stopped(Stage::Fix { guard: g.name(), frame: f + 1 }));
                }
                g.fix(cx, frame, fits);
            }
        }
        Ok(())
    }

    /// The result, with the defects left and each frame's largest glyph distortion.
    /// `targets` are the nodes' targets per frame (the aligned frames when not kept).
    fn finish(
        self,
        found: Findings,
        targets: &[Vec<Point>],
        delays_ms: &[u32],
        progress: &mut dyn FnMut(usize, usize),
    ) -> Deformed {
        let distortion: Vec<f64> =
            self.fits.iter().map(|f| f.iter().flatten().map(|s| s.residual).fold(0.0, f64::max)).collect();
        if self.joint() {
            let total = self.frames.len();
            progress(total, total);
        }
        let outline = self.outline;
        let flipped = crate::metrics::flipped_contour_lists(outline, &self.frames);
        let defects: Vec<Vec<Defect>> = found.defects;
        Deformed {
            animation: Animation { outline: outline.clone(), frames: self.frames, delays_ms: delays_ms.to_vec() },
            text_keypoints: self.tk,
            aligned: if self.guards.targets.is_empty() {
                targets.iter().map(|t| self.nodes.scatter(t)).collect()
            } else {
                self.aligned
            },
            flipped,
            defects,
            guard_rounds: self.rounds,
            distortion,
        }
    }
}

/// Whether key point frames loop: the jump from the last frame back to the first is
/// no bigger than twice the median step between consecutive frames (RMS over key
/// points). A GIF that ends where it starts is made to be played in a loop.
pub fn loops(frames: &[Vec<Point>]) -> bool {
    let rms = |a: &[Point], b: &[Point]| {
        let s: f64 = a.iter().zip(b).map(|(p, q)| (*p - *q).hypot2()).sum();
        (s / a.len().max(1) as f64).sqrt()
    };
    if frames.len() < 3 {
        return false;
    }
    let mut steps: Vec<f64> = frames.windows(2).map(|w| rms(&w[0], &w[1])).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    rms(&frames[frames.len() - 1], &frames[0]) <= 2.0 * median
}
