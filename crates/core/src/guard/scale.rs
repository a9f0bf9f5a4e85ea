//! The glyph scale guard ([`crate::deform::GuardParams::max_glyph_scale`]): a glyph much larger
//! or smaller than the word's median glyph on a frame is scaled about its centre back to
//! the bound.

use kurbo::{Affine, Point};

use super::{apply_to_part, part_centre, scale_of, Guard, GuardCx, Phase};
use crate::deform::nodes::PartPoints;
use crate::metrics::SimilarityFit;

/// Keeps every glyph's similarity scale within `[m / ratio, m · ratio]` of the median m.
pub(crate) struct GlyphScale {
    pub ratio: f64,
}

impl Guard for GlyphScale {
    fn name(&self) -> &'static str {
        "the glyph scale guard"
    }

    fn phase(&self) -> Phase {
        Phase::Fixed
    }

    fn fix(&self, cx: &GuardCx<'_>, frame: &mut [Point], fits: &mut [Option<SimilarityFit>]) {
        clamp_glyph_scales(&cx.members, frame, fits, self.ratio);
    }
}

/// Scales each glyph of `frame` about its centre so that its similarity scale is within
/// `[m / r, m · r]`, where m is the median over the frame's glyphs; `fits` (one per
/// glyph) follow.
pub(crate) fn clamp_glyph_scales(
    point_parts: &PartPoints,
    frame: &mut [Point],
    fits: &mut [Option<SimilarityFit>],
    r: f64,
) {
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
