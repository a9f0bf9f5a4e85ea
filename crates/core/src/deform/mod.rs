//! The whole deformation for every frame: alignment, then position optimisation.

use kurbo::{Affine, Point};
use serde::{Deserialize, Serialize};

use crate::align::{text_keypoints, Aligner, LayoutMap, MotionMode, TextKeypoints};
use crate::geometry::{Defect, GeometryCheck};
use crate::laplacian::{LaplacianParams, TemporalParams};
use crate::metrics::{SimilarityFit, SimilarityFitter};
mod blocks;

use crate::{neighbors, Animation, CoreError, KeypointTracks, Outline, Verb};

/// Parameters of the deformation. The defaults are the paper's (α = 2, e = 2, K = 3)
/// plus structured neighbourhoods and temporal smoothing; [`DeformParams::paper`] is
/// the paper's method exactly (densify 0, couple_glyphs true, smoothness 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeformParams {
    /// Shape preservation against motion (α). 0 turns the optimisation off.
    pub alpha: f64,
    /// Exponent e of the inverse-distance weights and of the optimisation's norms.
    pub e: f64,
    /// Laplacian neighbours per control point (K).
    pub neighbors: usize,
    /// How GIF key points become text key points: relative to frame 1 (the default) or absolute.
    pub mode: MotionMode,
    /// Scales every displacement; 1 moves the text as much as the character moves.
    pub amplitude: f64,
    /// Longest segment before the outline is densified, as a fraction of the line
    /// height (see [`Outline::densified`]; the rest shape is kept exactly), so that
    /// low-point glyphs ("I", "T") bend with the motion instead of shearing as a few
    /// rigid segments. 0 = off (paper, and the default).
    pub densify: f64,
    /// `true`: the paper's neighbourhoods, K nearest over the whole text, so nearby
    /// glyphs pull on each other. `false`: each point's previous and next point on its
    /// contour plus its K nearest within its own glyph.
    pub couple_glyphs: bool,
    /// λ: weight of the temporal smoothness term (second differences of the control
    /// points over frames), solved over all frames at once. 0 = frames one by one
    /// (paper). Only acts with α > 0.
    pub smoothness: f64,
    /// Whether the animation loops, so smoothness wraps from the last frame to the
    /// first. `None` decides from the key points: it loops when the last frame's are
    /// about as close to the first's as consecutive frames' are to each other.
    pub looping: Option<bool>,
    /// Geometry guard: where a frame's contours cross, flip or collapse
    /// ([`crate::geometry`]), raise α on those contours of that frame and solve again,
    /// up to [`GUARD_ROUNDS`] times while each round lowers the count of problems; then
    /// blend what is still wrong towards the glyph's best rigid fit, as little as needed.
    /// Anything left is reported in [`Deformed::defects`]. Off in the paper's method.
    pub guard: bool,
    /// Legibility guard (with `guard` on): the most a glyph may differ from a rotated,
    /// scaled and moved copy of itself on any frame, as the similarity residual of
    /// [`crate::metrics::similarity_fit`]. Glyphs above it are stiffened like geometry
    /// defects, then blended towards their rigid fit just enough to meet it; a crushed
    /// "e" whose contours stay valid is still unreadable. 0 = off.
    pub max_distortion: f64,
    /// Legibility guard (with `guard` on): the most a glyph's size may differ from the
    /// word's on a frame, as the ratio of its similarity scale to the median over the
    /// frame's glyphs, and to the size its line predicts (see `max_glyph_offset`). A
    /// glyph outside `[1/r, r]` is scaled about its centre back to the bound, which keeps
    /// its shape, its position and (the clamp being continuous) its motion's smoothness:
    /// a crouch that shrinks an "l" to a tick and swells the "o" next to it leaves both
    /// readable. 0 = off.
    pub max_glyph_scale: f64,
    /// Legibility guard (with `guard` on): the most a glyph may leave the line its word
    /// forms on a frame, in line heights, along the line (spacing) and across it
    /// (baseline). The line is the similarity transform the glyphs of a text line
    /// follow, fitted robustly and linearly along it, so tilts, stretches and smooth
    /// bends pass; a glyph that drops below its neighbours or drifts away from them is
    /// moved back to the bound on the alignment's targets, before the joint solve
    /// smooths them. 0 = off.
    pub max_glyph_offset: f64,
    /// Legibility guard (with `guard` on): the most a glyph may turn against its line
    /// (above), in degrees. 0 = off.
    pub max_glyph_turn: f64,
    /// Spacing guard (with `guard` on): the clearance neighbouring glyphs of a line keep
    /// on every frame, in line heights (or their rest clearance, if that is smaller). Where
    /// a motion presses two glyphs closer, the line is opened between them: the glyphs
    /// before the pair move back and those after it forward, half the shortfall each, so
    /// every other gap, every glyph's shape and the word's centre stay. Glyphs that touch
    /// or overlap at rest (joined scripts) are left alone. 0 = off.
    pub min_glyph_gap: f64,
    /// Lean guard (with `guard` on): the most a glyph's upright may lean from the normal
    /// of its line, in degrees. The upright is the image of the rest glyph's vertical under
    /// its best affine fit, so a sheared "l" leans as much as a turned one; the line is the
    /// one its neighbours draw (see `max_glyph_offset`), so a word that tilts as a whole
    /// does not count. A glyph past the bound is sheared back along its line, which keeps
    /// its baseline, area and validity. 0 = off.
    pub max_glyph_lean: f64,
}

/// Most re-solves of the geometry guard; each multiplies the stiffness of the
/// offending contours by [`GUARD_FACTOR`], so α reaches 4⁶ ≈ 4000× locally, where a
/// glyph is all but rigid.
pub const GUARD_ROUNDS: usize = 6;
/// Stiffness multiplier per guard round.
pub const GUARD_FACTOR: f64 = 4.0;
/// Blend factors towards a glyph's rigid fit, tried in turn when stiffening was not
/// enough; 1 is the rigid glyph itself, which is always valid.
const GUARD_BLEND: [f64; 5] = [0.2, 0.4, 0.6, 0.8, 1.0];
/// Default [`DeformParams::max_distortion`]. On the 69 legibility runs (docs/studies.md),
/// frames whose worst glyph residual is at most 0.12 were read by OCR about as well as
/// the rest text (≥ 0.9 of its accuracy) in 99 % of cases, those above it in 81 %.
pub const DEFAULT_MAX_DISTORTION: f64 = 0.12;
/// Default [`DeformParams::max_glyph_scale`]: a glyph may be at most 1.3× larger or
/// smaller than the word's median glyph on any frame.
pub const DEFAULT_MAX_GLYPH_SCALE: f64 = 1.3;
/// Default [`DeformParams::max_glyph_offset`]: off. At 0.06 line heights (with a 12°
/// turn) it read no measurably better by OCR on the 69 legibility runs and added 7 %
/// temporal jerk (docs/deformation.md), so it is opt-in.
pub const DEFAULT_MAX_GLYPH_OFFSET: f64 = 0.0;
/// Default [`DeformParams::max_glyph_turn`], in degrees: off, as the offset.
pub const DEFAULT_MAX_GLYPH_TURN: f64 = 0.0;
/// Default [`DeformParams::max_glyph_lean`], in degrees. On the 69 legibility runs it
/// read better in 3 runs and worse in 2, and raised the mean worst frame from 0.909 to
/// 0.914 of the rest text's accuracy (docs/deformation.md).
pub const DEFAULT_MAX_GLYPH_LEAN: f64 = 8.0;
/// Default [`DeformParams::min_glyph_gap`], in line heights.
pub const DEFAULT_MIN_GLYPH_GAP: f64 = 0.01;
/// Guard rounds that glyphs over [`DeformParams::max_distortion`] (but geometrically
/// valid) may trigger; past them the blend towards the rigid fit does the rest, which
/// costs nothing, where each round re-solves the whole animation.
pub const DISTORTION_ROUNDS: usize = 2;

impl Default for DeformParams {
    fn default() -> Self {
        DeformParams {
            alpha: 2.0,
            e: 2.0,
            neighbors: 3,
            mode: MotionMode::Relative,
            amplitude: 1.0,
            densify: DEFAULT_DENSIFY,
            couple_glyphs: false,
            smoothness: DEFAULT_SMOOTHNESS,
            looping: None,
            guard: true,
            max_distortion: DEFAULT_MAX_DISTORTION,
            max_glyph_scale: DEFAULT_MAX_GLYPH_SCALE,
            max_glyph_offset: DEFAULT_MAX_GLYPH_OFFSET,
            max_glyph_turn: DEFAULT_MAX_GLYPH_TURN,
            min_glyph_gap: DEFAULT_MIN_GLYPH_GAP,
            max_glyph_lean: DEFAULT_MAX_GLYPH_LEAN,
        }
    }
}

/// Default [`DeformParams::densify`]: off. Measured on the driving GIFs (see
/// docs/deformation.md), densified outlines follow the alignment's bend more closely
/// and end up *further* from their rest shape at α = 2, so it is opt-in.
pub const DEFAULT_DENSIFY: f64 = 0.0;
/// Default [`DeformParams::smoothness`] (λ): about 35 % less temporal jerk than frames
/// solved one by one, for under 5 % less motion (docs/deformation.md).
pub const DEFAULT_SMOOTHNESS: f64 = 0.06;

impl DeformParams {
    /// The paper's method exactly: no densification, K nearest over the whole text,
    /// frames solved one by one.
    pub fn paper() -> Self {
        DeformParams { densify: 0.0, couple_glyphs: true, smoothness: 0.0, guard: false, ..DeformParams::default() }
    }
}

impl DeformParams {
    /// Checks every parameter's range and their combination; the error names the parameter.
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |m: String| Err(CoreError::InvalidParameter(m));
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return bad(format!("alpha must be a number ≥ 0, got {}", self.alpha));
        }
        if !(self.e.is_finite() && self.e > 0.0 && self.e <= 16.0) {
            return bad(format!("e must be a number in (0, 16], got {}", self.e));
        }
        if !(1..=32).contains(&self.neighbors) {
            return bad(format!("neighbors (K) must be from 1 to 32, got {}", self.neighbors));
        }
        if !(self.amplitude.is_finite() && self.amplitude.abs() <= 10.0) {
            return bad(format!("amplitude must be a number in [-10, 10], got {}", self.amplitude));
        }
        if !(self.densify == 0.0 || (self.densify.is_finite() && (0.005..=10.0).contains(&self.densify))) {
            return bad(format!("densify must be 0 (off) or from 0.005 to 10 line heights, got {}", self.densify));
        }
        if !(self.smoothness.is_finite() && (0.0..=1e6).contains(&self.smoothness)) {
            return bad(format!("smoothness must be a number from 0 to 1e6, got {}", self.smoothness));
        }
        if !(self.max_distortion.is_finite() && (0.0..=10.0).contains(&self.max_distortion)) {
            return bad(format!("max_distortion must be 0 (off) or a number up to 10, got {}", self.max_distortion));
        }
        if !(self.max_glyph_offset.is_finite() && (0.0..=10.0).contains(&self.max_glyph_offset)) {
            return bad(format!(
                "max_glyph_offset must be 0 (off) or up to 10 line heights, got {}",
                self.max_glyph_offset
            ));
        }
        if !(self.max_glyph_turn.is_finite() && (0.0..=180.0).contains(&self.max_glyph_turn)) {
            return bad(format!("max_glyph_turn must be 0 (off) or up to 180 degrees, got {}", self.max_glyph_turn));
        }
        if !(self.max_glyph_lean.is_finite() && (0.0..=89.0).contains(&self.max_glyph_lean)) {
            return bad(format!("max_glyph_lean must be 0 (off) or up to 89 degrees, got {}", self.max_glyph_lean));
        }
        if !(self.min_glyph_gap.is_finite() && (0.0..=1.0).contains(&self.min_glyph_gap)) {
            return bad(format!("min_glyph_gap must be 0 (off) or up to 1 line height, got {}", self.min_glyph_gap));
        }
        if !(self.max_glyph_scale == 0.0 || (self.max_glyph_scale.is_finite() && self.max_glyph_scale >= 1.0)) {
            return bad(format!("max_glyph_scale must be 0 (off) or a ratio ≥ 1, got {}", self.max_glyph_scale));
        }
        Ok(())
    }
}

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
    /// ([`DeformParams::max_distortion`] caps it when the guard is on).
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
    let stopped = |at: &str| if stop() { Err(CoreError::Stopped(at.to_string())) } else { Ok(()) };
    params.validate()?;
    outline.validate()?;
    tracks.validate()?;
    if delays_ms.len() != tracks.frame_count() {
        return Err(CoreError::InvalidKeypoints(format!(
            "the key points have {} frames but the GIF has {}",
            tracks.frame_count(),
            delays_ms.len()
        )));
    }
    // Densify before everything else, so that the new points are aligned and solved
    // like the font's own, and the animation carries the densified outline.
    let dense;
    let outline = if params.densify > 0.0 {
        dense = outline.densified(params.densify * outline.line_height());
        &dense
    } else {
        outline
    };
    let rest = &outline.points;
    let text_box = Outline::bounds_of(rest);
    let map = LayoutMap::fit(tracks.reference_box(), text_box);
    let tk = text_keypoints(tracks, &map, params.mode, params.amplitude, text_anchors)?;
    let aligner = Aligner::new(rest, &tk.anchors, params.e)?;
    // Fonts close most contours on their start point. Coincident rest points get equal
    // alignment, so they are solved as one node: no infinite weights, no opened seams.
    // Without coupling, points are merged only within a glyph so that no node (and
    // so no neighbourhood) spans two glyphs.
    let point_parts = outline.point_parts();
    let members = PartPoints::of(outline);
    let (nodes, node_of) =
        if params.couple_glyphs { merge_coincident(rest, None) } else { merge_coincident(rest, Some(&point_parts)) };
    let node_rest: Vec<Point> = nodes.iter().map(|&j| rest[j]).collect();
    let lap_params = LaplacianParams { alpha: params.alpha, exponent: params.e, neighbors: params.neighbors };
    let node_parts: Vec<u32> = nodes.iter().map(|&j| point_parts[j]).collect();
    let neighbourhoods = if params.couple_glyphs {
        neighbors::k_nearest(&node_rest, params.neighbors)
    } else {
        let edges = contour_edges(outline, &node_of);
        neighbors::structured(&node_rest, &node_parts, &edges, params.neighbors, false)
    };
    let total = tk.frames.len();
    let mut aligned_all = Vec::with_capacity(total);
    let mut node_aligned = Vec::with_capacity(total);
    let fitter = SimilarityFitter::new(outline);
    let layout = LineLayout::new(outline, params);
    let clamp_targets = params.guard && outline.parts.len() > 1 && layout.is_on();
    for (f, kps) in tk.frames.iter().enumerate() {
        stopped(&format!("aligning frame {}", f + 1))?;
        let aligned = aligner.apply(rest, kps)?;
        // The line clamp acts on the targets, so that the joint solve smooths what it
        // changes (clamping its result would put kinks into the glyphs' paths).
        let clamped;
        let target = if clamp_targets {
            let mut t = aligned.clone();
            let mut fits = fitter.fit_all(outline, &t);
            layout.clamp(&members, &mut t, &mut fits);
            clamped = t;
            &clamped
        } else {
            &aligned
        };
        node_aligned.push(nodes.iter().map(|&j| target[j]).collect::<Vec<Point>>());
        aligned_all.push(aligned);
    }
    let joint = params.smoothness > 0.0 && params.alpha > 0.0;
    let temporal = TemporalParams {
        smoothness: if joint { params.smoothness } else { 0.0 },
        looping: params.looping.unwrap_or_else(|| loops(&tk.frames)),
        // Relative mode promises that frame 1 is the rest shape.
        pin_first: params.mode == MotionMode::Relative,
    };
    let part_count = outline.parts.len();
    let mut blocks = blocks::Blocks::new(
        &node_rest,
        (!params.couple_glyphs).then_some(&node_parts[..]),
        part_count,
        neighbourhoods,
        lap_params,
        total,
        joint,
        temporal,
    )?;
    let stop_at = |at: &str| stopped(at);
    let mut solved: Vec<Vec<Point>> = vec![vec![Point::ZERO; nodes.len()]; total];
    if joint {
        stopped("the joint solve")?;
    }
    blocks.solve(&node_aligned, &mut solved, progress, &stop_at)?;
    let mut frames: Vec<Vec<Point>> = solved.iter().map(|s| node_of.iter().map(|&n| s[n]).collect()).collect();
    let check = GeometryCheck::new(outline);
    let cap = if params.guard { params.max_distortion } else { 0.0 };
    // The glyphs of `parts` over the distortion cap on `frame`.
    let over_cap = |frame: &[Point], parts: &mut dyn Iterator<Item = u32>| -> Vec<u32> {
        if cap > 0.0 {
            parts.filter(|&p| fitter.fit(outline, p as usize, frame).is_some_and(|s| s.residual > cap)).collect()
        } else {
            Vec::new()
        }
    };
    let mut defects: Vec<Vec<Defect>> = frames.iter().map(|f| check.check(f)).collect();
    let mut distorted: Vec<Vec<u32>> = frames.iter().map(|f| over_cap(f, &mut (0..part_count as u32))).collect();
    let needs_work = |d: &[Vec<Defect>], x: &[Vec<u32>]| d.iter().zip(x).any(|(d, x)| !d.is_empty() || !x.is_empty());
    let has_defects = |d: &[Vec<Defect>]| d.iter().any(|d| !d.is_empty());
    let mut guard_rounds = 0;
    if params.guard && params.alpha > 0.0 && needs_work(&defects, &distorted) {
        let contour_nodes = contour_nodes(outline, &node_of);
        let mut part_contours = vec![Vec::new(); part_count];
        for (c, contour) in outline.contours.iter().enumerate() {
            part_contours[contour.part as usize].push(c as u32);
        }
        let m = nodes.len();
        let problems = |d: &[Vec<Defect>], x: &[Vec<u32>]| -> usize {
            d.iter().map(Vec::len).sum::<usize>() + x.iter().map(Vec::len).sum::<usize>()
        };
        let mut best = problems(&defects, &distorted);
        while guard_rounds < GUARD_ROUNDS && needs_work(&defects, &distorted) {
            if guard_rounds >= DISTORTION_ROUNDS && !has_defects(&defects) {
                break; // only distortion left: the blend below is enough
            }
            // What the round may have to give back (see the end of the loop).
            let before = (defects.clone(), distorted.clone());
            // The frames' values the round overwrites: (frame, point, old value).
            let mut undo: Vec<(u32, u32, Point)> = Vec::new();
            guard_rounds += 1;
            stopped(&format!("geometry guard round {guard_rounds}"))?;
            let mut touched = vec![false; m];
            for f in 0..total {
                touched.fill(false);
                let by_defect = defects[f].iter().flat_map(Defect::contours);
                let by_distortion = distorted[f].iter().flat_map(|&p| part_contours[p as usize].iter().copied());
                for c in by_defect.chain(by_distortion) {
                    for &n in &contour_nodes[c as usize] {
                        if !touched[n] {
                            touched[n] = true;
                            blocks.stiffen(f, n, GUARD_FACTOR);
                        }
                    }
                }
            }
            let changed = blocks.resolve(&node_aligned, &mut solved, &stop_at)?;
            // Only the glyphs solved again can have changed: update and check just them.
            let mut is_changed = vec![false; part_count];
            for (f, parts) in changed.iter().enumerate() {
                if parts.is_empty() {
                    continue;
                }
                is_changed.fill(false);
                for &p in parts {
                    is_changed[p as usize] = true;
                    for &j in members.of_part(p as usize) {
                        undo.push((f as u32, j as u32, frames[f][j]));
                        frames[f][j] = solved[f][node_of[j]];
                    }
                }
                let part_of = |c: u32| outline.contours[c as usize].part as usize;
                defects[f].retain(|d| !d.contours().any(|c| is_changed[part_of(c)]));
                defects[f].extend(check.check_parts(&frames[f], parts));
                distorted[f].retain(|&p| !is_changed[p as usize]);
                distorted[f].extend(over_cap(&frames[f], &mut parts.iter().copied()));
                distorted[f].sort_unstable();
            }
            // Stiffening helps only while it lowers the problems (defects, and glyphs over
            // the cap): the Laplacian's weights follow the aligned frame, so a glyph that is
            // all but rigid there can fold in new ways, and on a word cloud the defects grew
            // every round (378 to 2,511 over six). A round that adds problems is undone;
            // one that removes none ends the rounds; the blend below does the rest.
            let now = problems(&defects, &distorted);
            if now > best {
                for &(f, j, p) in undo.iter().rev() {
                    frames[f as usize][j as usize] = p;
                }
                (defects, distorted) = before;
                break;
            }
            if now == best {
                break;
            }
            best = now;
        }
    }
    if params.guard && needs_work(&defects, &distorted) {
        // Stiffness alone did not do it (the Laplacian's weights follow the aligned
        // frame, so even a huge α keeps some of its squash). Blend the offending glyphs
        // towards their best rigid fit — a similarity of a valid rest glyph, so valid —
        // as little as makes the frame valid and the glyph within the cap. The blend
        // scales the residual by (1 − t) at most, so t = 1 − cap / residual meets the cap.
        for f in 0..total {
            if defects[f].is_empty() && distorted[f].is_empty() {
                continue;
            }
            let mut parts: Vec<u32> = defects[f]
                .iter()
                .flat_map(Defect::contours)
                .map(|c| outline.contours[c as usize].part)
                .chain(distorted[f].iter().copied())
                .collect();
            parts.sort_unstable();
            parts.dedup();
            for &part in &parts {
                let Some(fit) = fitter.fit(outline, part as usize, &frames[f]) else { continue };
                let t_cap = if cap > 0.0 && fit.residual > cap { 1.0 - cap / fit.residual } else { 0.0 };
                let solved = frames[f].clone();
                let steps = std::iter::once(t_cap).chain(GUARD_BLEND.into_iter().filter(|&t| t > t_cap));
                for t in steps {
                    for &j in members.of_part(part as usize) {
                        frames[f][j] = solved[j].lerp(fit.transform * rest[j], t);
                    }
                    let d = check.check_parts(&frames[f], &[part]);
                    let part_ok =
                        !d.iter().flat_map(Defect::contours).any(|c| outline.contours[c as usize].part == part);
                    if part_ok {
                        break;
                    }
                }
            }
            // Only the blended glyphs changed: check them again, keep the others' defects.
            let part_of = |c: u32| outline.contours[c as usize].part;
            defects[f].retain(|d| !d.contours().any(|c| parts.binary_search(&part_of(c)).is_ok()));
            defects[f].extend(check.check_parts(&frames[f], &parts));
            defects[f].sort_unstable_by_key(defect_order);
        }
    }
    // Every glyph's fit on every frame, once: the layout clamps below keep them up to
    // date (a similarity applied to a glyph maps its fit exactly), and the distortion
    // report reads them.
    let mut fits: Vec<Vec<Option<SimilarityFit>>> = frames.iter().map(|f| fitter.fit_all(outline, f)).collect();
    if params.guard && part_count > 1 && params.max_glyph_scale >= 1.0 {
        for (frame, fits) in frames.iter_mut().zip(fits.iter_mut()) {
            clamp_glyph_scales(&members, frame, fits, params.max_glyph_scale);
        }
    }
    if params.guard && params.max_glyph_lean > 0.0 {
        let max = params.max_glyph_lean.to_radians().tan();
        for (frame, fits) in frames.iter_mut().zip(fits.iter_mut()) {
            layout.upright(&outline.points, &members, frame, fits, max);
        }
    }
    if params.guard && part_count > 1 && params.min_glyph_gap > 0.0 {
        let h = outline.line_height();
        let spacing = Spacing::new(&layout.lines, &check, &outline.points, params.min_glyph_gap * h, h);
        for (f, (frame, fits)) in frames.iter_mut().zip(fits.iter_mut()).enumerate() {
            stopped(&format!("the spacing guard on frame {}", f + 1))?;
            spacing.open(&check, &members, frame, fits);
        }
    }
    let distortion: Vec<f64> =
        fits.iter().map(|f| f.iter().flatten().map(|s| s.residual).fold(0.0, f64::max)).collect();
    if joint {
        progress(total, total);
    }
    let flipped = frames.iter().map(|f: &Vec<Point>| crate::metrics::flipped_contour_list(outline, f)).collect();
    Ok(Deformed {
        animation: Animation { outline: outline.clone(), frames, delays_ms: delays_ms.to_vec() },
        text_keypoints: tk,
        aligned: aligned_all,
        flipped,
        defects,
        guard_rounds,
        distortion,
    })
}

/// Scales each glyph of `frame` about its centre so that its similarity scale is within
/// `[m / r, m · r]`, where m is the median over the frame's glyphs; `fits` (one per
/// glyph) follow.
fn clamp_glyph_scales(point_parts: &PartPoints, frame: &mut [Point], fits: &mut [Option<SimilarityFit>], r: f64) {
    let scales: Vec<Option<f64>> = fits.iter().map(|f| f.map(|f| scale_of(&f.transform))).collect();
    let mut known: Vec<f64> = scales.iter().flatten().copied().filter(|s| s.is_finite() && *s > 0.0).collect();
    if known.len() < 2 {
        return;
    }
    known.sort_by(f64::total_cmp);
    let median = known[known.len() / 2];
    for (part, s) in scales.iter().enumerate() {
        let Some(s) = *s else { continue };
        let target = s.clamp(median / r, median * r);
        if s.is_nan() || s <= 0.0 || (target - s).abs() <= 1e-12 * s {
            continue;
        }
        let Some(c) = part_centre(point_parts, frame, part) else { continue };
        let k = target / s;
        let about = Affine::translate(c.to_vec2()) * Affine::scale(k) * Affine::translate(-c.to_vec2());
        apply_to_part(point_parts, frame, &mut fits[part], part, about);
    }
}

/// The spacing guard ([`DeformParams::min_glyph_gap`]): per text line, the glyphs in
/// reading order and the clearance each neighbouring pair must keep.
struct Spacing {
    /// Per line: the parts in order, and per neighbouring pair the clearance to keep.
    lines: Vec<(Vec<usize>, Vec<f64>)>,
    /// The longest the guard opens one gap by: a line height.
    reach: f64,
}

/// Bisection steps of the spacing guard: the opening is found to 2⁻¹⁰ of a line height.
const SPACING_STEPS: usize = 10;

impl Spacing {
    fn new(lines: &[Vec<(usize, Point)>], check: &GeometryCheck, rest: &[Point], gap: f64, line_height: f64) -> Self {
        let shapes = check.glyph_shapes(rest);
        let lines = lines
            .iter()
            .map(|line| {
                let parts: Vec<usize> = line.iter().map(|&(p, _)| p).collect();
                let keep = parts
                    .windows(2)
                    .map(|w| match (&shapes[w[0]], &shapes[w[1]]) {
                        (Some(a), Some(b)) => crate::geometry::clearance(a, b, gap).min(gap),
                        _ => 0.0,
                    })
                    .collect();
                (parts, keep)
            })
            .collect();
        Spacing { lines, reach: line_height }
    }

    /// Opens each line of `frame` where two neighbouring glyphs come closer than they
    /// must, left to right; `fits` follow. Opening a gap moves both of its glyphs' sides
    /// as blocks, so the gaps already opened keep their width.
    fn open(
        &self,
        check: &GeometryCheck,
        point_parts: &PartPoints,
        frame: &mut [Point],
        fits: &mut [Option<SimilarityFit>],
    ) {
        use crate::geometry::clearance;
        let mut shapes = check.glyph_shapes(frame);
        for (parts, keep) in &self.lines {
            for (i, &need) in keep.iter().enumerate() {
                if need <= 0.0 {
                    continue;
                }
                let (Some(a), Some(b)) = (&shapes[parts[i]], &shapes[parts[i + 1]]) else { continue };
                if clearance(a, b, need) >= need {
                    continue;
                }
                let d = b.bounds().center() - a.bounds().center();
                let u = if d.hypot() > 1e-9 { d / d.hypot() } else { kurbo::Vec2::new(1.0, 0.0) };
                // Clearance depends only on where the glyphs sit relative to each other.
                let apart = |s: f64| clearance(a, &b.translated(u * s), need) >= need;
                // Not apart within reach: a glyph inside another, which no spacing mends.
                let (mut lo, mut hi) = (0.0, self.reach);
                if !apart(hi) {
                    continue;
                }
                for _ in 0..SPACING_STEPS {
                    let mid = 0.5 * (lo + hi);
                    if apart(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                let half = u * (0.5 * hi);
                for (k, &part) in parts.iter().enumerate() {
                    let t = if k <= i { -half } else { half };
                    apply_to_part(point_parts, frame, &mut fits[part], part, Affine::translate(t));
                    if let Some(s) = &mut shapes[part] {
                        *s = s.translated(t);
                    }
                }
            }
        }
    }
}

/// The legibility guard's line clamp ([`DeformParams::max_glyph_offset`] and
/// [`DeformParams::max_glyph_turn`]): per text line, the glyphs in order and where each
/// sits at rest.
struct LineLayout {
    /// Per line: (part, rest centre) from left to right, parts with contours only.
    lines: Vec<Vec<(usize, Point)>>,
    max_offset: f64,
    max_turn: f64,
    /// ln of the most a glyph may grow or shrink against its line (0 = off).
    max_log_scale: f64,
}

impl LineLayout {
    fn new(outline: &Outline, params: &DeformParams) -> Self {
        let mut boxes: Vec<Option<kurbo::Rect>> = vec![None; outline.parts.len()];
        for c in &outline.contours {
            let s = c.first_point as usize;
            for &q in &outline.points[s..s + c.point_count as usize] {
                let b = &mut boxes[c.part as usize];
                *b = Some(b.map_or(kurbo::Rect::from_points(q, q), |b| b.union_pt(q)));
            }
        }
        let line_count = outline.parts.iter().map(|p| p.line as usize + 1).max().unwrap_or(0);
        let mut by_line: Vec<Vec<(usize, kurbo::Rect)>> = vec![Vec::new(); line_count];
        for (p, part) in outline.parts.iter().enumerate() {
            // Parts without text (an SVG's paths) are shapes, not letters on a line.
            if let (Some(b), false) = (boxes[p], part.text.trim().is_empty()) {
                by_line[part.line as usize].push((p, b));
            }
        }
        let mut lines = Vec::new();
        for mut line in by_line {
            line.sort_by(|a, b| a.1.center().x.total_cmp(&b.1.center().x));
            lines.extend(rows_of(&line));
        }
        let h = outline.line_height();
        LineLayout {
            lines,
            max_offset: params.max_glyph_offset * h,
            max_turn: params.max_glyph_turn.to_radians(),
            max_log_scale: if params.max_glyph_scale >= 1.0 { params.max_glyph_scale.ln() } else { 0.0 },
        }
    }

    /// Moves and turns each glyph that leaves its line by more than the bounds back onto
    /// them. The line is fitted to the glyphs' similarity coefficients, linear in each
    /// glyph's rest position along the line, so a word may tilt, stretch, shrink and bend
    /// smoothly; only a glyph's own departure from it is bounded. Two passes, as the line
    /// is fitted to the glyphs it then corrects.
    /// Whether any bound is set: off unless an offset or turn bound is, and the scale
    /// bound then joins them.
    fn is_on(&self) -> bool {
        self.max_offset > 0.0 || self.max_turn > 0.0
    }

    fn clamp(&self, point_parts: &PartPoints, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        if !self.is_on() {
            return;
        }
        // Two passes, each correcting every glyph against lines drawn from the fits
        // before it: the robust line ignores the glyph it corrects, so one pass nearly
        // settles it, and the correction stays a continuous function of the motion
        // (no choice of which glyph goes first, which would pop between frames).
        for _ in 0..2 {
            for line in &self.lines {
                let glyphs = fitted(line, fits);
                // A line through two glyphs is theirs: it needs three to tell.
                if glyphs.len() < 3 {
                    continue;
                }
                for (line_t, &(part, c, t)) in robust_lines(&glyphs).into_iter().zip(&glyphs) {
                    if let Some(fix) = self.fix(line_t, c, t) {
                        apply_to_part(point_parts, frame, &mut fits[part], part, fix);
                    }
                }
            }
        }
    }

    /// Turns each glyph whose upright leans from its line's normal by more than
    /// `max_tan` (the tangent of the bound) back to the bound, about its centre; `fits`
    /// follow. Lines of one glyph have no direction to lean from.
    fn upright(
        &self,
        rest: &[Point],
        point_parts: &PartPoints,
        frame: &mut [Point],
        fits: &mut [Option<SimilarityFit>],
        max_tan: f64,
    ) {
        for line in &self.lines {
            let glyphs = fitted(line, fits);
            if glyphs.len() < 2 {
                continue;
            }
            // The line's direction at each glyph: through the centres (each glyph's rest
            // centre where its fit puts it) of the glyphs [`LINE_WINDOW`] before and after
            // it, so a turned word is upright, a long line may bend, and two neighbours
            // that lean alike do not tilt the reference.
            let at: Vec<Point> = glyphs.iter().map(|&(_, c, t)| t * c).collect();
            for (g, &(part, _, _)) in glyphs.iter().enumerate() {
                let (i, j) = (g.saturating_sub(LINE_WINDOW), (g + LINE_WINDOW).min(glyphs.len() - 1));
                let d = at[j] - at[i];
                if d.hypot() < 1e-12 {
                    continue;
                }
                let along = d / d.hypot();
                let normal = kurbo::Vec2::new(-along.y, along.x);
                let Some((up, centre)) = affine_upright(rest, frame, point_parts, part) else { continue };
                let (a, b) = (up.dot(along), up.dot(normal));
                if b <= 1e-12 {
                    continue; // upside down or collapsed: not a lean
                }
                let lean = a / b;
                if lean.abs() <= max_tan {
                    continue;
                }
                // Turned back, not sheared: a turn keeps the glyph's shape, so the
                // distortion cap still holds. The upright leans by θ from the normal
                // towards `along`, which is clockwise; turning by θ − bound undoes it.
                let theta = lean.atan();
                let excess = theta - max_tan.atan().copysign(theta);
                let about =
                    Affine::translate(centre.to_vec2()) * Affine::rotate(excess) * Affine::translate(-centre.to_vec2());
                apply_to_part(point_parts, frame, &mut fits[part], part, about);
            }
        }
    }

    /// For a glyph of rest centre `c` and fit `t` against its line `line_t`: the
    /// similarity that brings it back within the bounds; `None` when it is within them.
    fn fix(&self, line_t: Affine, c: Point, t: Affine) -> Option<Affine> {
        if line_t.determinant().abs() < 1e-18 {
            return None;
        }
        // The glyph against its line, in rest units: D = L⁻¹ T.
        let d = line_t.inverse() * t;
        let dc = d.as_coeffs();
        let turn = dc[1].atan2(dc[0]);
        let offset = (d * c) - c;
        let log_scale = dc[0].hypot(dc[1]).ln();
        let ratio = |v: f64, m: f64| if m > 0.0 { v.abs() / m } else { 0.0 };
        let over = ratio(turn, self.max_turn)
            .max(ratio(offset.x, self.max_offset))
            .max(ratio(offset.y, self.max_offset))
            .max(ratio(log_scale, self.max_log_scale));
        if over <= 1.0 {
            return None;
        }
        let clamp = |v: f64, m: f64| if m > 0.0 { v.clamp(-m, m) } else { v };
        let turn2 = clamp(turn, self.max_turn);
        let offset2 = kurbo::Vec2::new(clamp(offset.x, self.max_offset), clamp(offset.y, self.max_offset));
        let scale2 = clamp(log_scale, self.max_log_scale).exp();
        // D' takes the bounded turn, scale and offset, about c.
        let a = Affine::rotate(turn2) * Affine::scale(scale2);
        let d2 = Affine::translate(c.to_vec2() + offset2) * a * Affine::translate(-c.to_vec2());
        Some(line_t * d2 * t.inverse())
    }
}

/// A row's glyphs that have a fit: (part, rest centre, fit), in reading order.
fn fitted(line: &[(usize, Point)], fits: &[Option<SimilarityFit>]) -> Vec<(usize, Point, Affine)> {
    line.iter().filter_map(|&(p, c)| fits[p].map(|f| (p, c, f.transform))).collect()
}

/// Splits one text line's glyphs (sorted by rest x) into the rows a reader sees: a glyph
/// joins the row whose last glyph it overlaps vertically and follows within a glyph's
/// height, else starts a row. A text line is one row; a word cloud, whose words all come
/// from one-line layouts, is one row per run of words side by side, so no guard reads a
/// line through words stacked above each other.
fn rows_of(line: &[(usize, kurbo::Rect)]) -> Vec<Vec<(usize, Point)>> {
    /// A row's glyphs, the union of their boxes (so an apostrophe does not end a row: the
    /// next letter overlaps the row, not the apostrophe), and its last glyph's box.
    struct Row {
        glyphs: Vec<(usize, Point)>,
        all: kurbo::Rect,
        last: kurbo::Rect,
    }
    let mut rows: Vec<Row> = Vec::new();
    for &(p, b) in line {
        let joins = rows.iter_mut().find(|r| {
            let overlap = b.y1.min(r.all.y1) - b.y0.max(r.all.y0);
            overlap > 0.0 && b.x0 - r.last.x1 <= b.height().max(r.last.height())
        });
        match joins {
            Some(r) => {
                r.glyphs.push((p, b.center()));
                r.all = r.all.union(b);
                r.last = b;
            }
            None => rows.push(Row { glyphs: vec![(p, b.center())], all: b, last: b }),
        }
    }
    rows.into_iter().map(|r| r.glyphs).collect()
}

/// Glyphs on each side of a glyph that draw its line (so a line bends over a long text).
const LINE_WINDOW: usize = 3;

/// For each glyph (rest centre, fit, in reading order), the similarity its line
/// predicts for it: per coefficient (a, b, tx, ty of z ↦ (a + ib) z + t), a Theil–Sen
/// line against rest x through the glyphs of its window: the median of the pairwise
/// slopes, then the median intercept. Robust, so that a glyph that left the line drags
/// neither its own line nor its neighbours' along.
fn robust_lines(glyphs: &[(usize, Point, Affine)]) -> Vec<Affine> {
    let coeffs = |t: &Affine| {
        let c = t.as_coeffs();
        [c[0], c[1], c[4], c[5]]
    };
    let values: Vec<[f64; 4]> = glyphs.iter().map(|g| coeffs(&g.2)).collect();
    let n = glyphs.len();
    let width = (2 * LINE_WINDOW + 1).min(n);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let m = v.len() / 2;
        if v.len() % 2 == 1 {
            v[m]
        } else {
            0.5 * (v[m - 1] + v[m])
        }
    };
    (0..n)
        .map(|g| {
            let start = g.saturating_sub(LINE_WINDOW).min(n - width);
            let window = start..start + width;
            let x = glyphs[g].1.x;
            let at = |k: usize| {
                let mut slopes = Vec::new();
                for i in window.clone() {
                    for j in i + 1..window.end {
                        let dx = glyphs[j].1.x - glyphs[i].1.x;
                        if dx.abs() > 1e-9 {
                            slopes.push((values[j][k] - values[i][k]) / dx);
                        }
                    }
                }
                let slope = if slopes.is_empty() { 0.0 } else { median(&mut slopes) };
                let mut icepts: Vec<f64> = window.clone().map(|i| values[i][k] - slope * (glyphs[i].1.x - x)).collect();
                median(&mut icepts)
            };
            Affine::new([at(0), at(1), -at(1), at(0), at(2), at(3)])
        })
        .collect()
}

/// The image of a part's rest vertical (0, 1) under its least-squares affine fit from
/// `rest` to `frame`, and the part's centre on `frame`; `None` for a degenerate part.
fn affine_upright(
    rest: &[Point],
    frame: &[Point],
    point_parts: &PartPoints,
    part: usize,
) -> Option<(kurbo::Vec2, Point)> {
    let idx = point_parts.of_part(part);
    if idx.len() < 3 {
        return None;
    }
    let mean = |v: &[Point]| idx.iter().fold(kurbo::Vec2::ZERO, |a, &j| a + v[j].to_vec2()) / idx.len() as f64;
    let (rc, fc) = (mean(rest), mean(frame));
    // A = (Σ q pᵀ)(Σ p pᵀ)⁻¹ over centred points; only its second column is needed.
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let (mut qx_px, mut qx_py, mut qy_px, mut qy_py) = (0.0, 0.0, 0.0, 0.0);
    for &j in idx {
        let p = rest[j].to_vec2() - rc;
        let q = frame[j].to_vec2() - fc;
        sxx += p.x * p.x;
        sxy += p.x * p.y;
        syy += p.y * p.y;
        qx_px += q.x * p.x;
        qx_py += q.x * p.y;
        qy_px += q.y * p.x;
        qy_py += q.y * p.y;
    }
    let det = sxx * syy - sxy * sxy;
    if det.abs() <= 1e-12 * (sxx * syy).max(1e-300) {
        return None;
    }
    // Second column of the inverse of [[sxx, sxy], [sxy, syy]]: (−sxy, sxx) / det.
    let (i0, i1) = (-sxy / det, sxx / det);
    Some((kurbo::Vec2::new(qx_px * i0 + qx_py * i1, qy_px * i0 + qy_py * i1), fc.to_point()))
}

fn scale_of(t: &Affine) -> f64 {
    let c = t.as_coeffs();
    c[0].hypot(c[1])
}

/// The mean of a part's points on `frame`.
fn part_centre(point_parts: &PartPoints, frame: &[Point], part: usize) -> Option<Point> {
    let idx = point_parts.of_part(part);
    let sum = idx.iter().fold(kurbo::Vec2::ZERO, |a, &j| a + frame[j].to_vec2());
    (!idx.is_empty()).then(|| (sum / idx.len() as f64).to_point())
}

/// Applies the similarity `t` to one part's points and keeps its fit exact: the best
/// fit of a similar copy is the same similarity of the fit, and the residual (relative
/// to the rest size) scales with it.
fn apply_to_part(
    point_parts: &PartPoints,
    frame: &mut [Point],
    fit: &mut Option<SimilarityFit>,
    part: usize,
    t: Affine,
) {
    for &j in point_parts.of_part(part) {
        frame[j] = t * frame[j];
    }
    if let Some(f) = fit {
        f.transform = t * f.transform;
        f.residual *= scale_of(&t);
    }
}

/// The order [`GeometryCheck::check`] reports defects in (flips and collapses by
/// contour, escapes, crossings), for merging checks of some parts into a frame's list.
fn defect_order(d: &Defect) -> (u8, u32, u32) {
    match *d {
        Defect::Flipped { contour } | Defect::Collapsed { contour } => (0, contour, 0),
        Defect::Escaped { contour, of } => (1, contour, of),
        Defect::Crossing { a, b } => (2, a, b),
    }
}

/// Each part's control points, in outline order, so that a guard touching one glyph
/// costs that glyph's points, not the whole text's.
pub(crate) struct PartPoints(Vec<Vec<usize>>);

impl PartPoints {
    pub(crate) fn of(outline: &Outline) -> Self {
        let mut v = vec![Vec::new(); outline.parts.len()];
        for (j, &p) in outline.point_parts().iter().enumerate() {
            if p as usize >= v.len() {
                v.resize(p as usize + 1, Vec::new());
            }
            v[p as usize].push(j);
        }
        PartPoints(v)
    }

    /// The points of `part` (none for a part out of range).
    pub(crate) fn of_part(&self, part: usize) -> &[usize] {
        self.0.get(part).map_or(&[], |v| &v[..])
    }
}

/// The distinct nodes of each contour.
fn contour_nodes(outline: &Outline, node_of: &[usize]) -> Vec<Vec<usize>> {
    outline
        .contours
        .iter()
        .map(|c| {
            let s = c.first_point as usize;
            let mut v: Vec<usize> = node_of[s..s + c.point_count as usize].to_vec();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect()
}

/// How far each glyph of `frame` sits from the line its word forms there, across the
/// line, in line heights (the measure [`DeformParams::max_glyph_offset`] bounds): per
/// text row of three glyphs or more, the robust line of its neighbours' similarity fits
/// (as the line guard draws it), and the glyph's rest centre under its own fit against
/// that line's. `None` for glyphs on no such row or without a fit.
pub fn line_offsets(outline: &Outline, frame: &[Point]) -> Vec<Option<f64>> {
    let layout = LineLayout::new(outline, &DeformParams::default());
    let fits = SimilarityFitter::new(outline).fit_all(outline, frame);
    let h = outline.line_height();
    let mut out = vec![None; outline.parts.len()];
    for line in &layout.lines {
        let glyphs = fitted(line, &fits);
        if glyphs.len() < 3 {
            continue;
        }
        for (line_t, &(part, c, t)) in robust_lines(&glyphs).into_iter().zip(&glyphs) {
            if line_t.determinant().abs() < 1e-18 {
                continue;
            }
            let d = line_t.inverse() * t;
            out[part] = Some(((d * c).y - c.y).abs() / h);
        }
    }
    out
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

/// Node pairs that follow each other on a contour (wrapping at `Close`), skipping
/// pairs that merged into one node.
fn contour_edges(outline: &Outline, node_of: &[usize]) -> Vec<(u32, u32)> {
    let mut edges = Vec::with_capacity(outline.len());
    for c in &outline.contours {
        let s = c.first_point as usize;
        let run = &node_of[s..s + c.point_count as usize];
        for w in run.windows(2) {
            if w[0] != w[1] {
                edges.push((w[0] as u32, w[1] as u32));
            }
        }
        if let (Some(&first), Some(&last), true) = (run.first(), run.last(), c.verbs.last() == Some(&Verb::Close)) {
            if first != last {
                edges.push((last as u32, first as u32));
            }
        }
    }
    edges
}

/// Groups exactly coincident points (of one group, when `groups` is given): the first
/// index of each distinct position, and for every point the group it belongs to.
fn merge_coincident(points: &[Point], groups: Option<&[u32]>) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let key = |j: usize| (groups.map_or(0, |g| g[j]), points[j].x.to_bits(), points[j].y.to_bits());
    order.sort_by_key(|&j| (key(j), j));
    let mut first_of_group = Vec::new();
    let mut node_of = vec![0; points.len()];
    let mut group_first: Vec<usize> = Vec::new();
    for (pos, &j) in order.iter().enumerate() {
        if pos == 0 || key(order[pos - 1]) != key(j) {
            group_first.push(j);
        }
        node_of[j] = group_first.len() - 1;
    }
    // Number the nodes in point order so the solve is laid out like the outline.
    let mut renumber = vec![usize::MAX; group_first.len()];
    for (j, node) in node_of.iter_mut().enumerate() {
        let g = *node;
        if renumber[g] == usize::MAX {
            renumber[g] = first_of_group.len();
            first_of_group.push(j);
        }
        *node = renumber[g];
    }
    (first_of_group, node_of)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Contour, Part};

    #[test]
    fn coincident_points_merge_into_one_node() {
        let p = |x: f64, y: f64| Point::new(x, y);
        let (nodes, node_of) =
            merge_coincident(&[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 0.0), p(2.0, 2.0), p(1.0, 0.0)], None);
        assert_eq!(nodes, vec![0, 1, 3]);
        assert_eq!(node_of, vec![0, 1, 0, 2, 1]);
    }

    #[test]
    fn old_params_load_with_the_new_defaults() {
        let p: DeformParams = serde_json::from_str(r#"{"alpha": 3.0, "e": 2.0, "neighbors": 3}"#).unwrap();
        assert_eq!(p, DeformParams { alpha: 3.0, ..DeformParams::default() });
        let paper = DeformParams::paper();
        assert_eq!((paper.densify, paper.couple_glyphs, paper.smoothness), (0.0, true, 0.0));
        for bad in [
            DeformParams { densify: 0.001, ..DeformParams::default() },
            DeformParams { densify: f64::NAN, ..DeformParams::default() },
            DeformParams { smoothness: -1.0, ..DeformParams::default() },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn loop_detection() {
        let f = |x: f64| vec![Point::new(x, 0.0)];
        // Out and back: the last frame is one step from the first.
        assert!(loops(&[f(0.0), f(1.0), f(2.0), f(1.0)]));
        // A one-way drift ends far from where it began.
        assert!(!loops(&[f(0.0), f(1.0), f(2.0), f(3.0), f(4.0)]));
        assert!(!loops(&[f(0.0), f(1.0)]));
    }

    #[test]
    fn closed_contours_stay_closed() {
        // A diamond whose last quadratic ends on its start point, as fonts write them.
        let pts = vec![
            Point::new(0.0, 10.0),
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(20.0, 0.0),
            Point::new(20.0, 10.0),
            Point::new(20.0, 20.0),
            Point::new(10.0, 20.0),
            Point::new(0.0, 20.0),
            Point::new(0.0, 10.0),
        ];
        let outline = Outline {
            points: pts.clone(),
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Quad, Verb::Quad, Verb::Quad, Verb::Quad, Verb::Close],
                first_point: 0,
                point_count: 9,
            }],
            parts: vec![Part { text: "o".into(), ..Part::default() }],
            layout_box: kurbo::Rect::new(0.0, 0.0, 20.0, 20.0),
        };
        let tracks = KeypointTracks {
            width: 100,
            height: 100,
            frames: vec![
                vec![Point::new(10.0, 10.0), Point::new(90.0, 90.0)],
                vec![Point::new(30.0, 10.0), Point::new(90.0, 60.0)],
            ],
            confidence: None,
            subject: Some(kurbo::Rect::new(0.0, 0.0, 100.0, 100.0)),
        };
        for params in [DeformParams::default(), DeformParams::paper()] {
            let d = deform(&outline, &tracks, &[100, 100], &params, None, &mut |_, _| {}).unwrap();
            let f = &d.animation.frames[1];
            let last = d.animation.outline.len() - 1;
            assert_eq!(d.animation.outline.points[last], pts[8]);
            assert_eq!(f[0], f[last]);
            assert!((f[0] - pts[0]).hypot() > 0.1, "the frame should move");
            assert_eq!(d.flipped, vec![Vec::<u32>::new(); 2]);
        }
    }

    /// An "o" whose counter is dragged out through its side by one key point.
    fn torn_ring() -> (Outline, KeypointTracks) {
        let p = Point::new;
        let square = |x: f64, s: f64, cw: bool| {
            let mut c = vec![p(x, x), p(x + s, x), p(x + s, x + s), p(x, x + s)];
            if !cw {
                c.reverse();
            }
            c.push(c[0]);
            c
        };
        let mut points = square(0.0, 20.0, true);
        points.extend(square(7.0, 6.0, false));
        let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
        let outline = Outline {
            points,
            contours: vec![
                Contour { part: 0, verbs: verbs.clone(), first_point: 0, point_count: 5 },
                Contour { part: 0, verbs, first_point: 5, point_count: 5 },
            ],
            parts: vec![Part { text: "o".into(), ..Part::default() }],
            layout_box: kurbo::Rect::new(0.0, 0.0, 20.0, 20.0),
        };
        let still = [p(0.0, 0.0), p(100.0, 0.0), p(0.0, 100.0), p(100.0, 100.0)];
        let frame = |dx: f64| {
            let mut f = still.to_vec();
            f.push(p(50.0 + dx, 50.0));
            f
        };
        let tracks = KeypointTracks {
            width: 100,
            height: 100,
            frames: vec![frame(0.0), frame(40.0), frame(80.0), frame(40.0)],
            confidence: None,
            subject: Some(kurbo::Rect::new(0.0, 0.0, 100.0, 100.0)),
        };
        (outline, tracks)
    }

    #[test]
    fn the_guard_repairs_a_counter_torn_through_its_glyph() {
        let (outline, tracks) = torn_ring();
        let delays = [100; 4];
        // Amplitude 2 drags the counter through the glyph's side; 3 pulls it right out.
        for (amplitude, smoothness) in [(2.0, 0.0), (2.0, DEFAULT_SMOOTHNESS), (3.0, 0.0), (3.0, DEFAULT_SMOOTHNESS)] {
            let off = DeformParams { guard: false, smoothness, amplitude, ..DeformParams::default() };
            let d = deform(&outline, &tracks, &delays, &off, None, &mut |_, _| {}).unwrap();
            let torn = |x: &Defect| {
                matches!(x, Defect::Crossing { .. }) && amplitude == 2.0
                    || matches!(x, Defect::Escaped { contour: 1, of: 0 }) && amplitude == 3.0
            };
            assert!(d.defects[2].iter().any(torn), "{amplitude}: {:?}", d.defects);
            assert_eq!(d.guard_rounds, 0);

            let on = DeformParams { smoothness, amplitude, ..DeformParams::default() };
            let d = deform(&outline, &tracks, &delays, &on, None, &mut |_, _| {}).unwrap();
            assert!(d.defects.iter().all(Vec::is_empty), "{:?}", d.defects);
            assert!(d.guard_rounds > 0);
            let check = GeometryCheck::new(&outline);
            assert!(d.animation.frames.iter().all(|f| check.check(f).is_empty()));
            // Repaired, not frozen: the glyph still moves with the key point.
            let moved = (d.animation.frames[2][5] - outline.points[5]).hypot();
            assert!(moved > 1.0, "{moved}");
        }
    }

    #[test]
    fn the_legibility_guard_caps_glyph_distortion() {
        let (outline, tracks) = torn_ring();
        let delays = [100; 4];
        for smoothness in [0.0, DEFAULT_SMOOTHNESS] {
            // Amplitude 1 squashes the "o" without tearing it: valid, but distorted.
            let uncapped = DeformParams { smoothness, max_distortion: 0.0, ..DeformParams::default() };
            let d = deform(&outline, &tracks, &delays, &uncapped, None, &mut |_, _| {}).unwrap();
            let worst = d.distortion.iter().fold(0.0, |a: f64, &b| a.max(b));
            assert!(worst > 0.15, "{:?}", d.distortion);

            let capped = DeformParams { smoothness, max_distortion: 0.1, ..DeformParams::default() };
            let d = deform(&outline, &tracks, &delays, &capped, None, &mut |_, _| {}).unwrap();
            assert!(d.distortion.iter().all(|&r| r <= 0.1 + 1e-9), "{:?}", d.distortion);
            assert!(d.defects.iter().all(Vec::is_empty), "{:?}", d.defects);
            assert!(d.guard_rounds > 0);
            let moved = (d.animation.frames[2][5] - outline.points[5]).hypot();
            assert!(moved > 1.0, "{moved}");
            for (f, &r) in d.distortion.iter().enumerate() {
                let direct = crate::metrics::similarity_fit(&outline, 0, &d.animation.frames[f]).unwrap().residual;
                assert!((direct - r).abs() < 1e-12);
            }
        }
    }

    /// `n` 20×20 squares in a row, 30 apart, as one line of `n` glyphs.
    fn row_of_squares(n: u32) -> Outline {
        let p = Point::new;
        let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
        let mut points = Vec::new();
        let mut contours = Vec::new();
        for g in 0..n {
            let x = 30.0 * g as f64;
            points.extend([p(x, 0.0), p(x + 20.0, 0.0), p(x + 20.0, 20.0), p(x, 20.0)]);
            contours.push(Contour { part: g, verbs: verbs.clone(), first_point: 4 * g, point_count: 4 });
        }
        Outline {
            points,
            contours,
            parts: (0..n).map(|_| Part { text: "x".into(), ..Part::default() }).collect(),
            layout_box: kurbo::Rect::new(0.0, 0.0, 30.0 * (n as f64 - 1.0) + 20.0, 20.0),
        }
    }

    #[test]
    fn glyph_scales_are_clamped_to_the_word() {
        let p = Point::new;
        let outline = row_of_squares(3);
        let scale_of = |f: &[Point], g: usize| {
            let c = crate::metrics::similarity_fit(&outline, g, f).unwrap().transform.as_coeffs();
            c[0].hypot(c[1])
        };
        // Glyph 1 shrunk to 0.4 about its centre (40, 10), glyph 2 grown to 2.
        let mut frame = outline.points.clone();
        for (i, q) in frame.iter_mut().enumerate() {
            let (c, k) = match i / 4 {
                1 => (p(40.0, 10.0), 0.4),
                2 => (p(70.0, 10.0), 2.0),
                _ => continue,
            };
            *q = c + (*q - c) * k;
        }
        let fitter = SimilarityFitter::new(&outline);
        let mut fits = fitter.fit_all(&outline, &frame);
        clamp_glyph_scales(&PartPoints::of(&outline), &mut frame, &mut fits, 1.3);
        // The fits were kept exact.
        for (g, fit) in fits.iter().enumerate() {
            let direct = fitter.fit(&outline, g, &frame).unwrap();
            assert!((fit.unwrap().residual - direct.residual).abs() < 1e-9);
            assert!((super::scale_of(&fit.unwrap().transform) - super::scale_of(&direct.transform)).abs() < 1e-9);
        }
        assert!((scale_of(&frame, 0) - 1.0).abs() < 1e-9);
        // The median is glyph 0's 1: the others go to the bounds 1/1.3 and 1.3.
        let (s1, s2) = (scale_of(&frame, 1), scale_of(&frame, 2));
        assert!((s1 - 1.0 / 1.3).abs() < 1e-9, "{s1}");
        assert!((s2 - 1.3).abs() < 1e-9, "{s2}");
        // Shape and centre kept.
        assert!(crate::metrics::similarity_fit(&outline, 2, &frame).unwrap().residual < 1e-9);
        let centre = frame[8..12].iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / 4.0;
        assert!((centre - kurbo::Vec2::new(70.0, 10.0)).hypot() < 1e-9);
    }

    #[test]
    fn the_spacing_guard_opens_the_line_where_two_glyphs_are_pressed_together() {
        // Four 20-unit squares 10 apart (line height 20); glyph 2 pushed left by 15 and
        // up by 4, into glyph 1.
        let outline = row_of_squares(4);
        let params = DeformParams::default();
        let layout = LineLayout::new(&outline, &params);
        let check = GeometryCheck::new(&outline);
        let gap = params.min_glyph_gap * 20.0;
        let spacing = Spacing::new(&layout.lines, &check, &outline.points, gap, 20.0);
        let mut frame = outline.points.clone();
        for q in &mut frame[8..12] {
            *q += kurbo::Vec2::new(-15.0, -4.0);
        }
        let before = frame.clone();
        let fitter = SimilarityFitter::new(&outline);
        let mut fits = fitter.fit_all(&outline, &frame);
        spacing.open(&check, &PartPoints::of(&outline), &mut frame, &mut fits);
        let shapes = check.glyph_shapes(&frame);
        let gap_of = |a: usize, b: usize| {
            crate::geometry::clearance(shapes[a].as_ref().unwrap(), shapes[b].as_ref().unwrap(), 100.0)
        };
        // Opened to the gap, to within the bisection's step, and no more.
        assert!(gap_of(1, 2) >= gap - 1e-9 && gap_of(1, 2) < gap + 0.1, "{}", gap_of(1, 2));
        // The other gaps are as they were (10, and 25 after the push), every glyph moved
        // rigidly, and the word kept its centre.
        assert!((gap_of(0, 1) - 10.0).abs() < 1e-6 && (gap_of(2, 3) - 25.0).abs() < 1e-6);
        for g in 0..4 {
            let d = frame[4 * g] - before[4 * g];
            assert!((4 * g..4 * g + 4).all(|i| (frame[i] - before[i] - d).hypot() < 1e-9));
            assert!(
                (fits[g].unwrap().transform.as_coeffs()[4]
                    - fitter.fit(&outline, g, &frame).unwrap().transform.as_coeffs()[4])
                    .abs()
                    < 1e-9
            );
        }
        let centre = |f: &[Point]| f.iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / f.len() as f64;
        assert!((centre(&frame) - centre(&before)).hypot() < 1e-9);
        // Glyphs that touch at rest are left touching.
        let mut joined = row_of_squares(2);
        for q in &mut joined.points[4..8] {
            q.x -= 10.0;
        }
        let check = GeometryCheck::new(&joined);
        let layout = LineLayout::new(&joined, &params);
        let spacing = Spacing::new(&layout.lines, &check, &joined.points, gap, 20.0);
        let mut frame = joined.points.clone();
        for q in &mut frame[4..8] {
            q.x -= 3.0;
        }
        let pressed = frame.clone();
        let mut fits = SimilarityFitter::new(&joined).fit_all(&joined, &frame);
        spacing.open(&check, &PartPoints::of(&joined), &mut frame, &mut fits);
        assert_eq!(frame, pressed);
    }

    #[test]
    fn a_leaning_glyph_is_turned_upright_and_a_turned_word_is_left_alone() {
        let outline = row_of_squares(5);
        let params = DeformParams { max_glyph_lean: 8.0, ..DeformParams::default() };
        let layout = LineLayout::new(&outline, &params);
        let fitter = SimilarityFitter::new(&outline);
        let parts = PartPoints::of(&outline);
        let max_tan = 8f64.to_radians().tan();
        let lean_of = |f: &[Point], g: usize, along: kurbo::Vec2| {
            let (up, _) = affine_upright(&outline.points, f, &parts, g).unwrap();
            let normal = kurbo::Vec2::new(-along.y, along.x);
            (up.dot(along) / up.dot(normal)).atan().to_degrees()
        };
        // The whole word turned by 25° and scaled: every glyph is upright on its line.
        let word = Affine::translate((5.0, 9.0)) * Affine::rotate(25f64.to_radians()) * Affine::scale(1.2);
        let mut turned: Vec<Point> = outline.points.iter().map(|&q| word * q).collect();
        let before = turned.clone();
        let mut fits = fitter.fit_all(&outline, &turned);
        layout.upright(&outline.points, &parts, &mut turned, &mut fits, max_tan);
        assert!(turned.iter().zip(&before).all(|(a, b)| (*a - *b).hypot() < 1e-9));
        // Glyph 2 sheared by 30° about its centre (70, 10), and glyph 3 turned by 5°.
        let mut frame = outline.points.clone();
        let c = Point::new(70.0, 10.0);
        for q in &mut frame[8..12] {
            q.x += (q.y - c.y) * 30f64.to_radians().tan();
        }
        let c3 = Point::new(100.0, 10.0);
        let turn3 =
            Affine::translate(c3.to_vec2()) * Affine::rotate(5f64.to_radians()) * Affine::translate(-c3.to_vec2());
        for q in &mut frame[12..16] {
            *q = turn3 * *q;
        }
        let sheared = frame.clone();
        let x = kurbo::Vec2::new(1.0, 0.0);
        assert!((lean_of(&frame, 2, x) - 30.0).abs() < 1e-6);
        let mut fits = fitter.fit_all(&outline, &frame);
        layout.upright(&outline.points, &parts, &mut frame, &mut fits, max_tan);
        // Back to the bound, turned about its centre: its shape (so its distortion) and
        // its centre are kept.
        assert!((lean_of(&frame, 2, x) - 8.0).abs() < 0.01, "{}", lean_of(&frame, 2, x));
        let before = fitter.fit(&outline, 2, &sheared).unwrap();
        let after = fitter.fit(&outline, 2, &frame).unwrap();
        assert!((after.residual - before.residual).abs() < 1e-9);
        let centre = |f: &[Point]| f[8..12].iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / 4.0;
        assert!((centre(&frame) - centre(&sheared)).hypot() < 1e-9);
        // The fit was kept exact, the small turn and the other glyphs were left alone.
        assert!((fits[2].unwrap().residual - after.residual).abs() < 1e-9);
        let (t, u) = (fits[2].unwrap().transform.as_coeffs(), after.transform.as_coeffs());
        assert!(t.iter().zip(&u).all(|(a, b)| (a - b).abs() < 1e-9));
        assert_eq!(&frame[..8], &sheared[..8]);
        assert_eq!(&frame[12..], &sheared[12..]);
    }

    #[test]
    fn words_stacked_in_one_layout_line_are_separate_rows_and_shapes_are_not_letters() {
        // Two rows of three squares, all on layout line 0 (as a word cloud's words are),
        // the lower row shifted so that the rows interleave in x.
        let mut outline = row_of_squares(3);
        let lower = row_of_squares(3);
        let n = outline.points.len() as u32;
        outline.points.extend(lower.points.iter().map(|q| *q + kurbo::Vec2::new(12.0, 40.0)));
        for mut c in lower.contours {
            c.part += 3;
            c.first_point += n;
            outline.contours.push(c);
        }
        outline.parts.extend(lower.parts);
        outline.layout_box = kurbo::Rect::new(0.0, 0.0, 100.0, 60.0);
        let layout = LineLayout::new(&outline, &DeformParams::default());
        let rows: Vec<Vec<usize>> = layout.lines.iter().map(|l| l.iter().map(|&(p, _)| p).collect()).collect();
        assert_eq!(rows, vec![vec![0, 1, 2], vec![3, 4, 5]]);
        // Parts without text (an SVG's paths) are on no line.
        for part in &mut outline.parts {
            part.text.clear();
        }
        assert!(LineLayout::new(&outline, &DeformParams::default()).lines.is_empty());
    }

    #[test]
    fn line_offsets_measure_a_dropped_glyph() {
        let outline = row_of_squares(5);
        let mut frame = outline.points.clone();
        for q in &mut frame[8..12] {
            q.y += 8.0; // 0.4 line heights
        }
        let off = line_offsets(&outline, &frame);
        assert!((off[2].unwrap() - 0.4).abs() < 1e-6, "{off:?}");
        assert!([0, 1, 3, 4].iter().all(|&g| off[g].unwrap() < 1e-6), "{off:?}");
        assert!(line_offsets(&row_of_squares(2), &row_of_squares(2).points).iter().all(Option::is_none));
    }

    #[test]
    fn a_glyph_that_leaves_its_line_is_brought_back_and_a_tilted_word_is_not() {
        let outline = row_of_squares(5);
        let params = DeformParams { max_glyph_offset: 0.05, max_glyph_turn: 5.0, ..DeformParams::default() };
        let layout = LineLayout::new(&outline, &params);
        let fitter = SimilarityFitter::new(&outline);
        let parts = PartPoints::of(&outline);
        // The whole word turned by 20°, scaled by 1.5 and moved: a line, left alone.
        let word = Affine::translate((7.0, -3.0)) * Affine::rotate(0.35) * Affine::scale(1.5);
        let mut tilted: Vec<Point> = outline.points.iter().map(|&q| word * q).collect();
        let before = tilted.clone();
        let mut fits = fitter.fit_all(&outline, &tilted);
        layout.clamp(&parts, &mut tilted, &mut fits);
        assert!(tilted.iter().zip(&before).all(|(a, b)| (*a - *b).hypot() < 1e-9));
        // Glyph 2 dropped by 8 (0.4 line heights) and turned by 30° about its centre.
        let c = Point::new(70.0, 10.0);
        let off = Affine::translate((0.0, 8.0))
            * Affine::translate(c.to_vec2())
            * Affine::rotate(0.52)
            * Affine::translate(-c.to_vec2());
        let mut frame = outline.points.clone();
        for q in &mut frame[8..12] {
            *q = off * *q;
        }
        let mut fits = fitter.fit_all(&outline, &frame);
        layout.clamp(&parts, &mut frame, &mut fits);
        let fit2 = fitter.fit(&outline, 2, &frame).unwrap();
        let k = fit2.transform.as_coeffs();
        let turn = k[1].atan2(k[0]).to_degrees();
        assert!(turn.abs() <= 5.0 + 0.5, "turned {turn}°");
        let drop = (fit2.transform * c).y - c.y;
        assert!(drop.abs() <= 0.05 * 20.0 + 0.3, "dropped {drop}");
        assert!(drop > 0.3, "still a little low, not snapped: {drop}");
        // The fits were kept exact, and the glyph's shape too.
        assert!((fits[2].unwrap().transform.as_coeffs()[5] - k[5]).abs() < 1e-9);
        assert!(fit2.residual < 1e-9);
        // Its neighbours hardly moved (they follow the line the dropped glyph pulled).
        let moved = (0..8).map(|i| (frame[i] - outline.points[i]).hypot()).fold(0.0, f64::max);
        assert!(moved < 1.5, "{moved}");
    }
}
