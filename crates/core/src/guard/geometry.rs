//! The geometry guard: contours that cross, flip, collapse or escape their glyph
//! ([`crate::geometry`]) are defects, which the rounds stiffen and the blend mends.

use kurbo::Point;

use super::{Finding, Frame, Guard, GuardCx, Phase};
use crate::geometry::Defect;

/// Finds the geometry defects of a frame.
pub(crate) struct Geometry;

impl Guard for Geometry {
    fn name(&self) -> &'static str {
        "the geometry guard"
    }

    fn phase(&self) -> Phase {
        Phase::Checked
    }

    fn check(&self, cx: &GuardCx<'_>, frame: &Frame<'_>, parts: Option<&[u32]>, out: &mut Vec<Finding>) {
        let found = match parts {
            None => cx.check.check(frame.points),
            Some(parts) => cx.check.check_parts(frame.points, parts),
        };
        out.extend(found.into_iter().map(Finding::Defect));
    }
}

/// Whether `part` of `frame` is free of geometry defects.
pub(crate) fn part_is_valid(cx: &GuardCx<'_>, frame: &[Point], part: u32) -> bool {
    let d = cx.check.check_parts(frame, &[part]);
    !d.iter().flat_map(Defect::contours).any(|c| cx.part_of(c) == part)
}

/// The order [`crate::geometry::GeometryCheck::check`] reports defects in (flips and
/// collapses by contour, escapes, crossings), for merging checks of some parts into a
/// frame's list.
pub(crate) fn defect_order(d: &Defect) -> (u8, u32, u32) {
    match *d {
        Defect::Flipped { contour } | Defect::Collapsed { contour } => (0, contour, 0),
        Defect::Escaped { contour, of } => (1, contour, of),
        Defect::Crossing { a, b } => (2, a, b),
    }
}
