//! The guards that keep a deformation legible: one file per guard, behind one [`Guard`]
//! trait, and the stiffening rounds ([`rounds`]) that drive the checking ones.
//!
//! A guard acts in one [`Phase`]:
//!
//! - [`Phase::Targets`]: it corrects the alignment's targets of every frame before the
//!   solve, so that the joint solve smooths what it changes ([`line::LineClamp`] with a
//!   turn bound);
//! - [`Phase::Checked`]: it finds problems on a solved frame ([`Finding`]s). The rounds
//!   stiffen the contours they name and solve those glyphs again, then blend what is still
//!   wrong towards the glyph's rigid fit ([`geometry::Geometry`],
//!   [`distortion::Distortion`]);
//! - [`Phase::Fixed`]: it corrects each solved frame directly, after the rounds, in the
//!   order of [`Guards::new`] ([`scale::GlyphScale`], [`lean::Lean`],
//!   [`spacing::Spacing`], [`line::LineClamp`]).
//!
//! Adding a guard takes a file here with a type that implements [`Guard`], and one line
//! in [`Guards::new`] that adds it when its parameter (in
//! [`DeformParams`](crate::DeformParams)) is on. A checking guard whose problems are not
//! a [`Defect`] nor a glyph over a bound also adds a [`Finding`] variant.

use kurbo::{Affine, Point};

use crate::deform::nodes::PartPoints;
use crate::deform::rows::{text_rows, Rows};
use crate::geometry::{Defect, GeometryCheck};
use crate::metrics::{SimilarityFit, SimilarityFitter};
use crate::{DeformParams, Outline};

pub(crate) mod distortion;
pub(crate) mod geometry;
pub(crate) mod lean;
pub(crate) mod line;
pub(crate) mod rounds;
pub(crate) mod scale;
pub(crate) mod spacing;
#[cfg(test)]
mod tests;

/// What every guard reads: the rest outline and what is measured on it once.
pub(crate) struct GuardCx<'a> {
    pub outline: &'a Outline,
    /// Each glyph's control points.
    pub members: PartPoints,
    /// Similarity fits of a glyph's rest shape to a frame.
    pub fitter: SimilarityFitter,
    /// The geometry check (rest polylines).
    pub check: GeometryCheck,
    /// The text rows.
    pub rows: Rows,
    /// Each glyph's contours.
    pub part_contours: Vec<Vec<u32>>,
}

impl<'a> GuardCx<'a> {
    pub(crate) fn new(outline: &'a Outline) -> Self {
        let mut part_contours = vec![Vec::new(); outline.parts.len()];
        for (c, contour) in outline.contours.iter().enumerate() {
            part_contours[contour.part as usize].push(c as u32);
        }
        GuardCx {
            outline,
            members: PartPoints::of(outline),
            fitter: SimilarityFitter::new(outline),
            check: GeometryCheck::new(outline),
            rows: text_rows(outline),
            part_contours,
        }
    }

    /// The glyph contour `c` belongs to.
    pub(crate) fn part_of(&self, c: u32) -> u32 {
        self.outline.contours[c as usize].part
    }
}

/// A frame's control points with every glyph's similarity fit on them.
pub(crate) struct Frame<'f> {
    pub points: &'f [Point],
    pub fits: &'f [Option<SimilarityFit>],
}

/// Where a guard acts (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    Targets,
    Checked,
    Fixed,
}

/// A problem a checking guard found on a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Finding {
    /// The frame's geometry is invalid there (it must be mended).
    Defect(Defect),
    /// The glyph is over a legibility bound.
    Glyph(u32),
}

/// One legibility guard. Only the methods of its [`Phase`] are called.
/// `Sync`: the first checks of a deformation run on several threads natively.
pub(crate) trait Guard: Sync {
    /// What it is called in a stop check's message ("the spacing guard").
    fn name(&self) -> &'static str;

    /// When it acts.
    fn phase(&self) -> Phase;

    /// [`Phase::Checked`]: the problems on `parts` of `frame` (every part when `None`),
    /// pushed onto `out`; `fits` are every glyph's similarity fits on `frame`.
    fn check(&self, _cx: &GuardCx<'_>, _frame: &Frame<'_>, _parts: Option<&[u32]>, _out: &mut Vec<Finding>) {}

    /// [`Phase::Checked`]: the least blend of a glyph with fit `fit` towards its rigid fit
    /// that meets this guard's bound (0: blending does not help by itself).
    fn blend_floor(&self, _fit: &SimilarityFit) -> f64 {
        0.0
    }

    /// [`Phase::Targets`] and [`Phase::Fixed`]: corrects `frame` in place; `fits` (every
    /// glyph's similarity fit on `frame`) follow.
    fn fix(&self, _cx: &GuardCx<'_>, _frame: &mut [Point], _fits: &mut [Option<SimilarityFit>]) {}
}

/// The guards `params` turn on, by phase, in the order they act.
pub(crate) struct Guards {
    pub targets: Vec<Box<dyn Guard>>,
    pub checks: Vec<Box<dyn Guard>>,
    pub fixes: Vec<Box<dyn Guard>>,
}

impl Guards {
    /// The guards that `params` turn on (only the geometry check with `guard` off, which
    /// then reports and mends nothing).
    pub(crate) fn new(cx: &GuardCx<'_>, params: &DeformParams) -> Self {
        // The geometry check always runs: its defects are reported with the guard off too.
        let mut all: Vec<Box<dyn Guard>> = vec![Box::new(geometry::Geometry)];
        if let Some(bounds) = &params.guards {
            let outline = cx.outline;
            let many = outline.parts.len() > 1;
            // The line guard acts on the solved frames (after the spacing guard, below), so
            // its bounds hold on every frame. On the targets as well it raised the jerk of
            // the 69 study runs by 0.6 % more (docs/deformation.md); a turn bound acts there
            // too, so that the solve smooths the turns it corrects.
            let line = line::LineClamp::new(outline, bounds, Phase::Fixed);
            let line_on = many && line.is_on();
            if line_on && bounds.line.max_turn.is_some_and(|t| t > 0.0) {
                all.push(Box::new(line::LineClamp::new(outline, bounds, Phase::Targets)));
            }
            if let Some(cap) = bounds.max_distortion.filter(|&c| c > 0.0) {
                all.push(Box::new(distortion::Distortion { cap }));
            }
            if let Some(ratio) = bounds.max_glyph_scale.filter(|&r| many && r >= 1.0) {
                all.push(Box::new(scale::GlyphScale { ratio }));
            }
            if let Some(lean) = bounds.max_glyph_lean.filter(|&l| l > 0.0) {
                all.push(Box::new(lean::Lean::new(lean)));
            }
            if let Some(gap) = bounds.min_glyph_gap.filter(|&g| many && g > 0.0) {
                all.push(Box::new(spacing::Spacing::new(cx, gap)));
            }
            if line_on {
                all.push(Box::new(line));
            }
        }
        let mut guards = Guards { targets: Vec::new(), checks: Vec::new(), fixes: Vec::new() };
        for g in all {
            match g.phase() {
                Phase::Targets => guards.targets.push(g),
                Phase::Checked => guards.checks.push(g),
                Phase::Fixed => guards.fixes.push(g),
            }
        }
        guards
    }
}

/// The similarity scale of `t`.
pub(crate) fn scale_of(t: &Affine) -> f64 {
    let c = t.as_coeffs();
    c[0].hypot(c[1])
}

/// The mean of a part's points on `frame`.
pub(crate) fn part_centre(point_parts: &PartPoints, frame: &[Point], part: usize) -> Option<Point> {
    let idx = point_parts.of_part(part);
    let sum = idx.iter().fold(kurbo::Vec2::ZERO, |a, &j| a + frame[j].to_vec2());
    (!idx.is_empty()).then(|| (sum / idx.len() as f64).to_point())
}

/// Applies the similarity `t` to one part's points and keeps its fit exact: the best
/// fit of a similar copy is the same similarity of the fit, and the residual (relative
/// to the rest size) scales with it.
pub(crate) fn apply_to_part(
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
