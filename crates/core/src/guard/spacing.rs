//! The spacing guard ([`crate::DeformParams::min_glyph_gap`]): where a motion presses two
//! neighbouring glyphs of a row closer than the gap, the row is opened between them.

use kurbo::{Affine, Point};

use super::{apply_to_part, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::geometry::GeometryCheck;
use crate::metrics::SimilarityFit;

/// The spacing guard ([`crate::DeformParams::min_glyph_gap`]): per text line, the glyphs in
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
    pub(crate) fn new(cx: &GuardCx, gap: f64) -> Self {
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

impl Guard for Spacing {
    fn name(&self) -> &'static str {
        "the spacing guard"
    }

    fn phase(&self) -> Phase {
        Phase::Fixed
    }

    fn fix(&self, cx: &GuardCx, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        self.open(&cx.check, &cx.members, frame, fits);
    }
}
