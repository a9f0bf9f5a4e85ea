//! The distortion guard ([`crate::deform::GuardParams::max_distortion`]): a glyph further from
//! a rotated, scaled and moved copy of itself than the cap is stiffened like a geometry
//! defect, then blended towards its rigid fit just enough to meet the cap.

use super::{Finding, Frame, Guard, GuardCx, Phase};
use crate::metrics::SimilarityFit;

/// Glyphs whose similarity residual is over `cap`.
pub(crate) struct Distortion {
    pub cap: f64,
}

impl Guard for Distortion {
    fn name(&self) -> &'static str {
        "the distortion guard"
    }

    fn phase(&self) -> Phase {
        Phase::Checked
    }

    fn check(&self, cx: &GuardCx<'_>, frame: &Frame<'_>, parts: Option<&[u32]>, out: &mut Vec<Finding>) {
        let all: Vec<u32>;
        let parts = match parts {
            Some(p) => p,
            None => {
                all = (0..cx.outline.parts.len() as u32).collect();
                &all
            }
        };
        let over = |&p: &u32| frame.fits[p as usize].is_some_and(|s| s.residual > self.cap);
        out.extend(parts.iter().filter(|p| over(p)).map(|&p| Finding::Glyph(p)));
    }

    /// The blend scales the residual by (1 − t) at most, so t = 1 − cap / residual meets
    /// the cap.
    fn blend_floor(&self, fit: &SimilarityFit) -> f64 {
        if fit.residual > self.cap {
            1.0 - self.cap / fit.residual
        } else {
            0.0
        }
    }
}
