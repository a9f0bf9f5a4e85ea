//! The stiffening rounds of the checking guards, and the blend towards the rigid fit
//! that mends what they leave.
//!
//! Each round multiplies α by [`GUARD_FACTOR`] on the contours the [`Findings`] name, on
//! the frames they are found on, and solves those glyphs again; only the glyphs solved
//! again are checked again. Rounds stop after [`GUARD_ROUNDS`], when a round removes no
//! problem (or adds some, which it then gives back), or after [`DISTORTION_ROUNDS`] when
//! only glyphs over a bound are left.

use kurbo::Point;

use super::geometry::{defect_order, part_is_valid};
use super::{Finding, Frame, Guard, GuardCx};
use crate::deform::nodes::Nodes;
use crate::deform::solve::Solution;
use crate::deform::{DISTORTION_ROUNDS, GUARD_FACTOR, GUARD_ROUNDS};
use crate::geometry::Defect;
use crate::metrics::SimilarityFit;
use crate::{CoreError, DeformParams, Stage};

/// Blend factors towards a glyph's rigid fit, tried in turn when stiffening was not
/// enough; 1 is the rigid glyph itself, which is always valid.
const GUARD_BLEND: [f64; 5] = [0.2, 0.4, 0.6, 0.8, 1.0];

/// How far (a fraction of the line height) a glyph's control points may be from where a
/// remembered check saw them on a frame for that check to stand ([`CheckMemo`]): the
/// joint solve's own tolerance moves them by about this much (2e-5 units of a line
/// height near 100 on the "UIST" puppy), a dragged key point's frame by tenths of a unit.
const SETTLED: f64 = 1e-6;
/// Checks remembered per glyph and frame: one of the solve without stiffness and one of
/// a guard round.
const MEMO_DEPTH: usize = 2;

/// The checks of the last deformations, per glyph and frame, kept with the solvers
/// ([`crate::deform::SolverCache`]): a glyph whose control points on a frame are within
/// [`SETTLED`] line heights of where a remembered check saw them takes that check's points,
/// similarity fit and findings instead of being fitted and checked again. After a dragged
/// key point only the frames near the dragged one move by more (the temporal term's
/// correction fades by about ten times a frame), so most of the checks are not run again.
pub(crate) struct CheckMemo {
    /// The settings the findings were made with.
    params: DeformParams,
    frames: usize,
    parts: usize,
    /// [`SETTLED`] in outline units.
    tolerance: f64,
    /// Per frame and part (`frame * parts + part`), the checks, newest first.
    seen: Vec<Vec<Seen>>,
}

/// One glyph's check on one frame.
struct Seen {
    points: Vec<Point>,
    fit: Option<SimilarityFit>,
    defects: Vec<Defect>,
    over: bool,
}

impl CheckMemo {
    /// An empty memo for deformations of `cx`'s outline on `frames` frames with `params`.
    pub(crate) fn new(cx: &GuardCx<'_>, params: &DeformParams, frames: usize) -> Self {
        let parts = cx.outline.parts.len();
        CheckMemo {
            params: *params,
            frames,
            parts,
            tolerance: SETTLED * cx.outline.line_height(),
            seen: (0..frames * parts).map(|_| Vec::new()).collect(),
        }
    }

    /// Whether the memo holds for a deformation with `params` on `frames` frames (the
    /// outline is the solvers' own).
    pub(crate) fn holds_for(&self, params: &DeformParams, frames: usize) -> bool {
        self.params == *params && self.frames == frames
    }

    /// A remembered check of `part` on frame `f` within the tolerance of `frame`'s points;
    /// `frame` takes its points.
    fn recall(&mut self, cx: &GuardCx<'_>, f: usize, part: u32, frame: &mut [Point]) -> Option<&Seen> {
        let members = cx.members.of_part(part as usize);
        let list = self.seen.get_mut(f * self.parts + part as usize)?;
        let tol2 = self.tolerance * self.tolerance;
        let at =
            list.iter().position(|s| members.iter().zip(&s.points).all(|(&j, q)| (frame[j] - *q).hypot2() <= tol2))?;
        list[..=at].rotate_right(1);
        let seen = &list[0];
        for (&j, &q) in members.iter().zip(&seen.points) {
            frame[j] = q;
        }
        Some(seen)
    }

    /// Remembers the check of `part` on frame `f`: what `found` holds for it there.
    fn remember(
        &mut self,
        cx: &GuardCx<'_>,
        f: usize,
        part: u32,
        frame: &[Point],
        fit: Option<SimilarityFit>,
        found: &Findings,
    ) {
        let Some(list) = self.seen.get_mut(f * self.parts + part as usize) else { return };
        let points = cx.members.of_part(part as usize).iter().map(|&j| frame[j]).collect();
        let defects =
            found.defects[f].iter().filter(|d| d.contours().any(|c| cx.part_of(c) == part)).copied().collect();
        let over = found.glyphs[f].binary_search(&part).is_ok();
        list.insert(0, Seen { points, fit, defects, over });
        list.truncate(MEMO_DEPTH);
    }
}

/// Fits and checks `parts` of frame `f`, whose points the solve just set and whose
/// findings `found` has forgotten there. With a memo, a part it recalls takes the
/// remembered points, fit and findings, and the others are remembered.
#[allow(clippy::too_many_arguments, reason = "one frame's check, named at its two call sites")]
pub(crate) fn check_parts(
    cx: &GuardCx<'_>,
    checks: &[Box<dyn Guard>],
    f: usize,
    frame: &mut [Point],
    fits: &mut [Option<SimilarityFit>],
    parts: &[u32],
    found: &mut Findings,
    memo: Option<&mut CheckMemo>,
) {
    let Some(memo) = memo else {
        for &p in parts {
            fits[p as usize] = cx.fitter.fit(cx.outline, p as usize, frame);
        }
        found.add(cx, checks, f, &Frame { points: frame, fits }, Some(parts));
        return;
    };
    let mut fresh = Vec::new();
    for &p in parts {
        if let Some(seen) = memo.recall(cx, f, p, frame) {
            fits[p as usize] = seen.fit;
            found.defects[f].extend_from_slice(&seen.defects);
            if seen.over {
                found.glyphs[f].push(p);
            }
        } else {
            fits[p as usize] = cx.fitter.fit(cx.outline, p as usize, frame);
            fresh.push(p);
        }
    }
    found.glyphs[f].sort_unstable();
    found.glyphs[f].dedup();
    if !fresh.is_empty() {
        found.add(cx, checks, f, &Frame { points: frame, fits }, Some(&fresh));
        for &p in &fresh {
            memo.remember(cx, f, p, frame, fits[p as usize], found);
        }
    }
    found.defects[f].sort_unstable_by_key(defect_order);
}

/// What the checking guards found, per frame.
#[derive(Clone)]
pub(crate) struct Findings {
    /// Per frame, the geometry defects.
    pub defects: Vec<Vec<Defect>>,
    /// Per frame, the glyphs over a bound, ascending.
    pub glyphs: Vec<Vec<u32>>,
}

impl Findings {
    /// Fits and checks every glyph of every frame; returns the findings and, per frame,
    /// every glyph's fit. With a memo, glyphs it recalls take its points (see
    /// [`CheckMemo`]).
    pub(crate) fn of(
        cx: &GuardCx<'_>,
        checks: &[Box<dyn Guard>],
        frames: &mut [Vec<Point>],
        mut memo: Option<&mut CheckMemo>,
    ) -> (Self, Vec<Vec<Option<SimilarityFit>>>) {
        let mut found = Findings { defects: vec![Vec::new(); frames.len()], glyphs: vec![Vec::new(); frames.len()] };
        let mut all_fits = Vec::with_capacity(frames.len());
        let all: Vec<u32> = (0..cx.outline.parts.len() as u32).collect();
        // Without a memo, each frame's fits and checks on their own, on several threads.
        let check_one = |points: &[Point]| {
            let fits = cx.fitter.fit_all(cx.outline, points);
            let mut one = Findings { defects: vec![Vec::new()], glyphs: vec![Vec::new()] };
            one.add(cx, checks, 0, &Frame { points, fits: &fits }, None);
            (one.defects.pop().unwrap_or_default(), one.glyphs.pop().unwrap_or_default(), fits)
        };
        let mut checked = if memo.is_none() { map_frames(frames, &check_one) } else { Vec::new() }.into_iter();
        for (f, points) in frames.iter_mut().enumerate() {
            let fits = match memo.as_deref_mut() {
                None => {
                    let (defects, glyphs, fits) = checked.next().unwrap_or_default();
                    found.defects[f] = defects;
                    found.glyphs[f] = glyphs;
                    fits
                }
                Some(memo) => {
                    let mut fits = vec![None; all.len()];
                    check_parts(cx, checks, f, points, &mut fits, &all, &mut found, Some(memo));
                    fits
                }
            };
            all_fits.push(fits);
        }
        (found, all_fits)
    }

    /// Checks `parts` (all when `None`) of frame `f` and adds what is found.
    fn add(&mut self, cx: &GuardCx<'_>, checks: &[Box<dyn Guard>], f: usize, frame: &Frame<'_>, parts: Option<&[u32]>) {
        let mut out = Vec::new();
        for g in checks {
            g.check(cx, frame, parts, &mut out);
        }
        for x in out {
            match x {
                Finding::Defect(d) => self.defects[f].push(d),
                Finding::Glyph(p) => self.glyphs[f].push(p),
            }
        }
        self.glyphs[f].sort_unstable();
        self.glyphs[f].dedup();
    }

    /// Forgets what was found on frame `f` for the parts `is_changed` marks.
    fn forget(&mut self, cx: &GuardCx<'_>, f: usize, is_changed: &[bool]) {
        self.defects[f].retain(|d| !d.contours().any(|c| is_changed[cx.part_of(c) as usize]));
        self.glyphs[f].retain(|&p| !is_changed[p as usize]);
    }

    /// Per part, whether nothing was found on it on any frame.
    pub(crate) fn settled(&self, cx: &GuardCx<'_>) -> Vec<bool> {
        let mut settled = vec![true; cx.outline.parts.len()];
        for f in 0..self.defects.len() {
            for p in self.parts(cx, f) {
                settled[p as usize] = false;
            }
        }
        settled
    }

    /// Whether anything is left on any frame.
    pub(crate) fn any(&self) -> bool {
        (0..self.defects.len()).any(|f| !self.is_clear(f))
    }

    /// Whether frame `f` is clear.
    fn is_clear(&self, f: usize) -> bool {
        self.defects[f].is_empty() && self.glyphs[f].is_empty()
    }

    /// How many problems there are in all.
    fn count(&self) -> usize {
        self.defects.iter().map(Vec::len).sum::<usize>() + self.glyphs.iter().map(Vec::len).sum::<usize>()
    }

    fn has_defects(&self) -> bool {
        self.defects.iter().any(|d| !d.is_empty())
    }

    /// The contours to stiffen on frame `f`.
    fn contours<'a>(&'a self, cx: &'a GuardCx<'_>, f: usize) -> impl Iterator<Item = u32> + 'a {
        let by_defect = self.defects[f].iter().flat_map(Defect::contours);
        let by_glyph = self.glyphs[f].iter().flat_map(|&p| cx.part_contours[p as usize].iter().copied());
        by_defect.chain(by_glyph)
    }

    /// The parts with a problem on frame `f`, ascending.
    fn parts(&self, cx: &GuardCx<'_>, f: usize) -> Vec<u32> {
        let mut parts: Vec<u32> = self.defects[f]
            .iter()
            .flat_map(Defect::contours)
            .map(|c| cx.part_of(c))
            .chain(self.glyphs[f].iter().copied())
            .collect();
        parts.sort_unstable();
        parts.dedup();
        parts
    }
}

/// Runs the stiffening rounds on `frames` (the control points of `solution`'s nodes),
/// keeping `fits` (per frame, every glyph's) and `found` up to date (through `memo`, if
/// any: see [`check_parts`]); returns how many rounds ran. `stopped` is asked before each round (and by the solve between blocks).
#[allow(clippy::too_many_arguments, reason = "the rounds' inputs, each named in the doc above")]
pub(crate) fn stiffen(
    cx: &GuardCx<'_>,
    checks: &[Box<dyn Guard>],
    nodes: &Nodes,
    solution: &mut Solution,
    frames: &mut [Vec<Point>],
    fits: &mut [Vec<Option<SimilarityFit>>],
    found: &mut Findings,
    mut memo: Option<&mut CheckMemo>,
    stopped: &dyn Fn(Stage) -> Result<(), CoreError>,
) -> Result<usize, CoreError> {
    let contour_nodes = crate::deform::nodes::contour_nodes(cx.outline, &nodes.of_point);
    let part_count = cx.outline.parts.len();
    let total = frames.len();
    let mut rounds = 0;
    let mut best = found.count();
    let mut touched = vec![false; nodes.len()];
    let mut is_changed = vec![false; part_count];
    while rounds < GUARD_ROUNDS && found.any() {
        if rounds >= DISTORTION_ROUNDS && !found.has_defects() {
            break; // only glyphs over a bound left: the blend is enough
        }
        // What the round may have to give back (see the end of the loop).
        let before = found.clone();
        // The frames' values the round overwrites, the points of each (frame, part) in
        // `undo_fits` in turn, and the glyphs' fits: (frame, part, old fit). A round can
        // change every point of every frame (4.25 M on issue #16's word cloud), so the
        // values are counted first and kept without their indices.
        let mut undo: Vec<Point> = Vec::new();
        let mut undo_fits: Vec<(u32, u32, Option<SimilarityFit>)> = Vec::new();
        rounds += 1;
        stopped(Stage::GuardRound { round: rounds })?;
        for f in 0..total {
            touched.fill(false);
            for c in found.contours(cx, f) {
                for &n in &contour_nodes[c as usize] {
                    if !touched[n] {
                        touched[n] = true;
                        solution.stiffen(f, n, GUARD_FACTOR);
                    }
                }
            }
        }
        let changed = solution.resolve(stopped)?;
        let overwritten = changed.iter().flatten().map(|&p| cx.members.of_part(p as usize).len()).sum();
        undo.reserve_exact(overwritten);
        // Only the glyphs solved again can have changed: update and check just them.
        for (f, parts) in changed.iter().enumerate() {
            if parts.is_empty() {
                continue;
            }
            is_changed.fill(false);
            for &p in parts {
                is_changed[p as usize] = true;
                for &j in cx.members.of_part(p as usize) {
                    undo.push(frames[f][j]);
                    frames[f][j] = solution.solved[f][nodes.of_point[j]];
                }
                undo_fits.push((f as u32, p, fits[f][p as usize]));
            }
            found.forget(cx, f, &is_changed);
            check_parts(cx, checks, f, &mut frames[f], &mut fits[f], parts, found, memo.as_deref_mut());
        }
        // Stiffening helps only while it lowers the problems (defects, and glyphs over a
        // bound): the Laplacian's weights follow the aligned frame, so a glyph that is all
        // but rigid there can fold in new ways, and on a word cloud the defects grew every
        // round (378 to 2,511 over six). A round that adds problems is undone; one that
        // removes none ends the rounds; the blend does the rest.
        let now = found.count();
        if now > best {
            // Last overwritten first, as a part could be overwritten twice.
            let mut end = undo.len();
            for &(f, p, fit) in undo_fits.iter().rev() {
                let members = cx.members.of_part(p as usize);
                let start = end - members.len();
                for (&j, &q) in members.iter().zip(&undo[start..end]) {
                    frames[f as usize][j] = q;
                }
                end = start;
                fits[f as usize][p as usize] = fit;
            }
            *found = before;
            break;
        }
        if now == best {
            break;
        }
        best = now;
    }
    Ok(rounds)
}

/// Stiffness alone did not do it (the Laplacian's weights follow the aligned frame, so
/// even a huge α keeps some of its squash). Blends the offending glyphs towards their
/// best rigid fit — a similarity of a valid rest glyph, so valid — as little as makes
/// the glyph valid and within every checking guard's bound
/// ([`Guard::blend_floor`]); `fits` follow, and `found` keeps the defects left.
pub(crate) fn blend(
    cx: &GuardCx<'_>,
    checks: &[Box<dyn Guard>],
    frames: &mut [Vec<Point>],
    fits: &mut [Vec<Option<SimilarityFit>>],
    found: &mut Findings,
) {
    let rest = &cx.outline.points;
    for (f, (frame, fits)) in frames.iter_mut().zip(fits.iter_mut()).enumerate() {
        if found.is_clear(f) {
            continue;
        }
        let parts = found.parts(cx, f);
        for &part in &parts {
            let Some(fit) = fits[part as usize] else { continue };
            let floor = checks.iter().map(|g| g.blend_floor(&fit)).fold(0.0, f64::max);
            // The glyph's own solved points (a whole frame is 42k points on a word cloud).
            let members = cx.members.of_part(part as usize);
            let solved: Vec<Point> = members.iter().map(|&j| frame[j]).collect();
            let steps = std::iter::once(floor).chain(GUARD_BLEND.into_iter().filter(|&t| t > floor));
            for t in steps {
                for (&j, &s) in members.iter().zip(&solved) {
                    frame[j] = s.lerp(fit.transform * rest[j], t);
                }
                if part_is_valid(cx, frame, part) {
                    break;
                }
            }
            fits[part as usize] = cx.fitter.fit(cx.outline, part as usize, frame);
        }
        // Only the blended glyphs changed: check them again, keep the others' defects.
        let defects = &mut found.defects[f];
        defects.retain(|d| !d.contours().any(|c| parts.binary_search(&cx.part_of(c)).is_ok()));
        defects.extend(cx.check.check_parts(frame, &parts));
        defects.sort_unstable_by_key(defect_order);
    }
}

/// `one` of every frame, in frame order: on the deformation's threads
/// ([`crate::deform::solve::threads`]), each taking a run of consecutive frames.
fn map_frames<T: Send>(frames: &[Vec<Point>], one: &(dyn Fn(&[Point]) -> T + Sync)) -> Vec<T> {
    let threads = crate::deform::solve::threads();
    if threads <= 1 || frames.len() < 2 {
        return frames.iter().map(|p| one(p)).collect();
    }
    let run = frames.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let mut chunks = frames.chunks(run);
        let first = chunks.next().unwrap_or_default();
        // A run whose thread the system will not give is checked on this one.
        let others: Vec<_> = chunks
            .map(|c| {
                std::thread::Builder::new()
                    .spawn_scoped(scope, move || c.iter().map(|p| one(p)).collect::<Vec<T>>())
                    .map_err(|_| c)
            })
            .collect();
        let mut all: Vec<T> = first.iter().map(|p| one(p)).collect();
        for h in others {
            match h {
                Ok(h) => match h.join() {
                    Ok(v) => all.extend(v),
                    Err(panic) => std::panic::resume_unwind(panic),
                },
                Err(c) => all.extend(c.iter().map(|p| one(p))),
            }
        }
        all
    })
}
