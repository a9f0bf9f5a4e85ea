//! The spacing guard ([`crate::deform::GuardParams::min_glyph_gap`]): where a motion presses two
//! neighbouring glyphs of a row closer than the gap, the row is opened between them.

use kurbo::{Affine, Point};

use super::{apply_to_part, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::geometry::{GeometryCheck, GlyphShape};
use crate::metrics::SimilarityFit;

/// The spacing guard ([`crate::deform::GuardParams::min_glyph_gap`]): per text line, the glyphs in
/// reading order and the clearance each neighbouring pair must keep.
pub(crate) struct Spacing {
    /// Per line: the parts in order, and per neighbouring pair the clearance to keep.
    lines: Vec<(Vec<usize>, Vec<f64>)>,
    /// The longest the guard opens one gap by: a line height.
    reach: f64,
}

/// Bisection steps of the spacing guard: the opening is found to 2⁻¹⁰ of a line height.
const SPACING_STEPS: usize = 10;

impl Spacing {
    /// The guard for `cx`'s rows and a gap of `gap` line heights.
    pub(crate) fn new(cx: &GuardCx<'_>, gap: f64) -> Self {
        let h = cx.outline.line_height();
        Spacing::with_rows(&cx.rows, &cx.check, &cx.outline.points, gap * h, h)
    }

    /// The guard for `rows` of glyphs of rest shape `rest`, a gap of `gap` units.
    pub(crate) fn with_rows(
        lines: &[Vec<(usize, Point)>],
        check: &GeometryCheck,
        rest: &[Point],
        gap: f64,
        line_height: f64,
    ) -> Self {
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
    pub(crate) fn open(
        &self,
        check: &GeometryCheck,
        point_parts: &PartPoints,
        frame: &mut [Point],
        fits: &mut [Option<SimilarityFit>],
    ) {
        use crate::geometry::apart_at;
        // A glyph's flattened contours lie within the box of its control points (curves
        // within their hulls), so a pair whose control boxes are `need` apart is as far
        // apart: its shapes are flattened only when the boxes come closer.
        let n = point_parts.len();
        let boxes: Vec<Option<kurbo::Rect>> = (0..n).map(|p| control_box(point_parts, frame, p)).collect();
        let mut shapes: Vec<Option<Option<GlyphShape>>> = vec![None; n];
        for (parts, keep) in &self.lines {
            // Opening pair i moves the glyphs up to i back and those after it forward, so
            // both glyphs of a later pair move alike: the pairs are measured where the
            // frame has them, and each glyph is moved once, by the sum of its openings.
            let mut shift = vec![kurbo::Vec2::ZERO; parts.len()];
            let mut opened = false;
            for (i, &need) in keep.iter().enumerate() {
                if need <= 0.0 {
                    continue;
                }
                let (pa, pb) = (parts[i], parts[i + 1]);
                let (Some(ba), Some(bb)) = (boxes[pa], boxes[pb]) else { continue };
                if box_gap(ba, bb) >= need {
                    continue;
                }
                for p in [pa, pb] {
                    if shapes[p].is_none() {
                        shapes[p] = Some(check.glyph_shape(frame, p));
                    }
                }
                let (Some(Some(a)), Some(Some(b))) = (&shapes[pa], &shapes[pb]) else { continue };
                if apart_at(a, b, kurbo::Vec2::ZERO, need) {
                    continue;
                }
                let d = b.bounds().center() - a.bounds().center();
                let u = if d.hypot() > 1e-9 { d / d.hypot() } else { kurbo::Vec2::new(1.0, 0.0) };
                // Clearance depends only on where the glyphs sit relative to each other.
                let apart = |s: f64| apart_at(a, b, u * s, need);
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
                for (k, t) in shift.iter_mut().enumerate() {
                    *t += if k <= i { -half } else { half };
                }
                opened = true;
            }
            if opened {
                for (&part, &t) in parts.iter().zip(&shift) {
                    apply_to_part(point_parts, frame, &mut fits[part], part, Affine::translate(t));
                }
            }
        }
    }
}

impl Guard for Spacing {
    fn name(&self) -> &'static str {
        "the spacing guard"
    }

    fn phase(&self) -> Phase {
        Phase::Fixed
    }

    fn fix(&self, cx: &GuardCx<'_>, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        self.open(&cx.check, &cx.members, frame, fits);
    }
}

/// The box of a part's control points on `frame`.
fn control_box(point_parts: &PartPoints, frame: &[Point], part: usize) -> Option<kurbo::Rect> {
    let idx = point_parts.of_part(part);
    let first = frame[*idx.first()?];
    Some(idx.iter().fold(kurbo::Rect::from_points(first, first), |r, &j| r.union_pt(frame[j])))
}

/// The distance between two boxes (0 when they meet), as [`crate::geometry::clearance`]
/// measures it for glyphs far apart.
fn box_gap(a: kurbo::Rect, b: kurbo::Rect) -> f64 {
    let gap_x = (b.x0 - a.x1).max(a.x0 - b.x1).max(0.0);
    let gap_y = (b.y0 - a.y1).max(a.y0 - b.y1).max(0.0);
    gap_x.hypot(gap_y)
}
