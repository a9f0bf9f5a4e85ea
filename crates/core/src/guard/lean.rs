//! The lean guard ([`crate::deform::GuardParams::max_glyph_lean`]): a glyph whose upright leans
//! from the normal of its line by more than the bound is turned back to it.

use kurbo::{Affine, Point};

use super::{apply_to_part, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::deform::rows::{fitted, LINE_WINDOW};
use crate::metrics::SimilarityFit;

/// Bounds each glyph's lean against its line to `max_tan`, the tangent of the bound.
pub(crate) struct Lean {
    pub max_tan: f64,
}

impl Lean {
    /// The guard for a bound of `degrees`.
    pub(crate) fn new(degrees: f64) -> Self {
        Lean { max_tan: degrees.to_radians().tan() }
    }
}

impl Guard for Lean {
    fn name(&self) -> &'static str {
        "the lean guard"
    }

    fn phase(&self) -> Phase {
        Phase::Fixed
    }

    fn fix(&self, cx: &GuardCx<'_>, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        upright(&cx.rows, &cx.outline.points, &cx.members, frame, fits, self.max_tan);
    }
}

/// Turns each glyph whose upright leans from its line's normal by more than
/// `max_tan` (the tangent of the bound) back to the bound, about its centre; `fits`
/// follow. Lines of one glyph have no direction to lean from.
pub(crate) fn upright(
    rows: &[Vec<(usize, Point)>],
    rest: &[Point],
    point_parts: &PartPoints,
    frame: &mut [Point],
    fits: &mut [Option<SimilarityFit>],
    max_tan: f64,
) {
    for line in rows {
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

/// The image of a part's rest vertical (0, 1) under its least-squares affine fit from
/// `rest` to `frame`, and the part's centre on `frame`; `None` for a degenerate part.
pub(crate) fn affine_upright(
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
