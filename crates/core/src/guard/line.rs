//! The line guard ([`crate::DeformParams::max_glyph_offset`] and
//! [`crate::DeformParams::max_glyph_turn`]): a glyph that leaves the line its row draws
//! on a frame (drops, drifts, turns, or grows against it) is moved back to the bounds on
//! the alignment's targets, before the joint solve smooths them.

use kurbo::{Affine, Point};

use super::{apply_to_part, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::deform::rows::{fitted, robust_lines, text_rows, Rows};
use crate::metrics::{SimilarityFit, SimilarityFitter};
use crate::{DeformParams, Outline};

/// The legibility guard's line clamp ([`crate::DeformParams::max_glyph_offset`] and
/// [`crate::DeformParams::max_glyph_turn`]): per text line, the glyphs in order and where each
/// sits at rest.
pub(crate) struct LineClamp {
    /// Per line: (part, rest centre) from left to right, parts with contours only.
    lines: Rows,
    max_offset: f64,
    max_turn: f64,
    /// ln of the most a glyph may grow or shrink against its line (0 = off).
    max_log_scale: f64,
}

impl LineClamp {
    pub(crate) fn new(outline: &Outline, params: &DeformParams) -> Self {
        let h = outline.line_height();
        LineClamp {
            lines: text_rows(outline),
            max_offset: params.max_glyph_offset * h,
            max_turn: params.max_glyph_turn.to_radians(),
            max_log_scale: if params.max_glyph_scale >= 1.0 { params.max_glyph_scale.ln() } else { 0.0 },
        }
    }

    /// Whether any bound is set: off unless an offset or turn bound is, and the scale
    /// bound then joins them.
    pub(crate) fn is_on(&self) -> bool {
        self.max_offset > 0.0 || self.max_turn > 0.0
    }

    /// Moves and turns each glyph that leaves its line by more than the bounds back onto
    /// them. The line is fitted to the glyphs' similarity coefficients, linear in each
    /// glyph's rest position along the line, so a word may tilt, stretch, shrink and bend
    /// smoothly; only a glyph's own departure from it is bounded. Two passes, as the line
    /// is fitted to the glyphs it then corrects.
    pub(crate) fn clamp(&self, point_parts: &PartPoints, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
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
                    if let Some(fix) = self.correction(line_t, c, t) {
                        apply_to_part(point_parts, frame, &mut fits[part], part, fix);
                    }
                }
            }
        }
    }

    /// For a glyph of rest centre `c` and fit `t` against its line `line_t`: the
    /// similarity that brings it back within the bounds; `None` when it is within them.
    fn correction(&self, line_t: Affine, c: Point, t: Affine) -> Option<Affine> {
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

impl Guard for LineClamp {
    fn name(&self) -> &'static str {
        "the line guard"
    }

    fn phase(&self) -> Phase {
        Phase::Targets
    }

    fn fix(&self, cx: &GuardCx<'_>, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        self.clamp(&cx.members, frame, fits);
    }
}

/// How far each glyph of `frame` sits from the line its word forms there, across the
/// line, in line heights (the measure [`crate::DeformParams::max_glyph_offset`] bounds): per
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
