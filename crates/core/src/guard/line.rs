//! The line guard ([`crate::deform::LineGuard::max_offset`] and
//! [`crate::deform::LineGuard::max_turn`]): where a glyph leaves the line its row draws
//! on a frame (drops or rises across it, turns, or grows against it), the row bends back
//! towards its line until the glyph is on the bounds. It acts on the solved frames, so the
//! bounds hold on every frame; with a turn bound, also on the alignment's targets first.

use kurbo::{Affine, Point};

use super::{apply_to_part, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::deform::rows::{fitted, robust_lines, text_rows, Rows, LINE_WINDOW};
use crate::deform::GuardParams;
use crate::metrics::{SimilarityFit, SimilarityFitter};
use crate::Outline;

/// The legibility guard's line clamp ([`crate::deform::LineGuard::max_offset`] and
/// [`crate::deform::LineGuard::max_turn`]): per text line, the glyphs in order and where each
/// sits at rest.
pub(crate) struct LineClamp {
    /// Per line: (part, rest centre) from left to right, parts with contours only.
    lines: Rows,
    max_offset: f64,
    max_turn: f64,
    /// ln of the most a glyph may grow or shrink against its line (0 = off).
    max_log_scale: f64,
    /// On the alignment's targets (before the solve) or on the solved frames.
    phase: Phase,
}

impl LineClamp {
    /// The clamp of `params`' bounds, acting in `phase` ([`Phase::Targets`] or
    /// [`Phase::Fixed`]).
    pub(crate) fn new(outline: &Outline, bounds: &GuardParams, phase: Phase) -> Self {
        let h = outline.line_height();
        let off = |v: Option<f64>| v.unwrap_or(0.0);
        LineClamp {
            lines: text_rows(outline),
            max_offset: off(bounds.line.max_offset) * h,
            max_turn: off(bounds.line.max_turn).to_radians(),
            max_log_scale: match bounds.max_glyph_scale {
                Some(r) if r >= 1.0 => r.ln(),
                _ => 0.0,
            },
            phase,
        }
    }

    /// Whether any bound is set: off unless an offset or turn bound is, and the scale
    /// bound then joins them.
    pub(crate) fn is_on(&self) -> bool {
        self.max_offset > 0.0 || self.max_turn > 0.0
    }

    /// Brings every glyph within the bounds of its line. The line is fitted to the glyphs'
    /// similarity coefficients, linear in each glyph's rest position along the line, so a
    /// word may tilt, stretch, shrink and bend smoothly; only the glyphs' departures from
    /// it are bounded.
    ///
    /// Where a row's worst glyph is over a bound by the factor `over`, every glyph of the
    /// row (of the glyphs within two line windows on a long row) has its departure from its
    /// line scaled by `1 / over`, in the similarity's coefficients: the row bends back
    /// towards its line as a whole, so its shape stays and the glyphs keep their order. The
    /// line is a Theil–Sen fit, equivariant under exactly that (the departures of a row that
    /// one window covers shrink, the line stays put), so the worst glyph lands on the bound;
    /// a clamp of the offending glyph alone would drag the line after it and leave the
    /// glyph over the bound. The factor is a continuous function of the motion, so the
    /// correction adds no pops. A few passes settle long rows, whose windows overlap.
    pub(crate) fn clamp(&self, point_parts: &PartPoints, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        if !self.is_on() {
            return;
        }
        for line in &self.lines {
            for _ in 0..LINE_PASSES {
                let glyphs = fitted(line, fits);
                // A line through two glyphs is theirs: it needs three to tell.
                if glyphs.len() < 3 {
                    break;
                }
                let lines = robust_lines(&glyphs);
                let over: Vec<f64> = lines.iter().zip(&glyphs).map(|(l, &(_, c, t))| self.over(*l, c, t)).collect();
                if over.iter().all(|&o| o <= 1.0 + OVER_SLACK) {
                    break;
                }
                let n = glyphs.len();
                for (g, (line_t, &(part, _, t))) in lines.iter().zip(&glyphs).enumerate() {
                    let near = g.saturating_sub(2 * LINE_WINDOW)..(g + 2 * LINE_WINDOW + 1).min(n);
                    let worst = over[near].iter().copied().fold(1.0, f64::max);
                    if worst <= 1.0 {
                        continue;
                    }
                    // The target similarity: the line plus the departure scaled by 1 / worst.
                    let k = 1.0 / worst;
                    let (l, tc) = (line_t.as_coeffs(), t.as_coeffs());
                    let target = Affine::new(std::array::from_fn(|i| l[i] + k * (tc[i] - l[i])));
                    if target.determinant().abs() < 1e-18 || t.determinant().abs() < 1e-18 {
                        continue;
                    }
                    apply_to_part(point_parts, frame, &mut fits[part], part, target * t.inverse());
                }
            }
        }
    }

    /// How far over its bounds a glyph of rest centre `c` and fit `t` is against its line
    /// `line_t`: the largest of its offset across the line (what [`line_offsets`]
    /// measures; along the line, spacing is the spacing guard's), its turn and its log
    /// scale, each over its bound (≤ 1: within them; 0 for a degenerate line).
    fn over(&self, line_t: Affine, c: Point, t: Affine) -> f64 {
        if line_t.determinant().abs() < 1e-18 {
            return 0.0;
        }
        // The glyph against its line, in rest units: D = L⁻¹ T.
        let d = line_t.inverse() * t;
        let dc = d.as_coeffs();
        let turn = dc[1].atan2(dc[0]);
        let offset = (d * c) - c;
        let log_scale = dc[0].hypot(dc[1]).ln();
        let ratio = |v: f64, m: f64| if m > 0.0 { v.abs() / m } else { 0.0 };
        ratio(turn, self.max_turn).max(ratio(offset.y, self.max_offset)).max(ratio(log_scale, self.max_log_scale))
    }
}

/// Most passes of [`LineClamp::clamp`] over a row; one settles a row of up to
/// 2 × [`LINE_WINDOW`] + 1 glyphs.
const LINE_PASSES: usize = 4;
/// How far over a bound a glyph may stay after a pass (rounding).
const OVER_SLACK: f64 = 1e-6;

impl Guard for LineClamp {
    fn name(&self) -> &'static str {
        "the line guard"
    }

    fn phase(&self) -> Phase {
        self.phase
    }

    fn fix(&self, cx: &GuardCx<'_>, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        self.clamp(&cx.members, frame, fits);
    }
}

/// How far each glyph of `frame` sits from the line its word forms there, across the
/// line, in line heights (the measure [`crate::deform::LineGuard::max_offset`] bounds): per
/// text row of three glyphs or more, the robust line of its neighbours' similarity fits
/// (as the line guard draws it), and the glyph's rest centre under its own fit against
/// that line's. `None` for glyphs on no such row or without a fit.
pub fn line_offsets(outline: &Outline, frame: &[Point]) -> Vec<Option<f64>> {
    let rows = text_rows(outline);
    let fits = SimilarityFitter::new(outline).fit_all(outline, frame);
    let h = outline.line_height();
    let mut out = vec![None; outline.parts.len()];
    for line in &rows {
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
