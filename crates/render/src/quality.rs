//! Quality measures that need pixels (docs/method.md §4); the geometric ones live in
//! `wakey_core::metrics` and `wakey_core::geometry`.

use kurbo::{Affine, BezPath, PathEl, Shape};
use tiny_skia::{FillRule, Mask, PathBuilder, Transform};
use wakey_core::metrics::similarity_fit;
use wakey_core::{Outline, Point};

/// Pixels on the longer side of a glyph's raster for [`shape_iou`]: fine enough that
/// anti-aliasing noise stays under 1 % IoU for glyphs, coarse enough to be cheap.
pub const IOU_RESOLUTION: f64 = 96.0;

/// Shape fidelity of one frame, per part: the IoU of the part's raster against its
/// rest raster after the best similarity transform (fitted on curve samples, see
/// [`similarity_fit`]) maps the frame's shape back onto the rest shape. 1 means the
/// glyph only moved, turned or scaled. Parts without area score 1.
pub fn shape_iou(outline: &Outline, frame: &[Point]) -> Vec<f64> {
    (0..outline.parts.len())
        .map(|part| {
            let Some(fit) = similarity_fit(outline, part, frame) else { return 1.0 };
            if fit.transform.determinant().abs() < 1e-12 {
                return 0.0;
            }
            let rest = outline.part_path(part, &outline.points);
            let back = fit.transform.inverse() * outline.part_path(part, frame);
            let b = rest.bounding_box();
            let side = b.width().max(b.height());
            if side <= 0.0 || !side.is_finite() {
                return 1.0;
            }
            // Room around the glyph for whatever a fold pushes outside its rest box.
            let scale = IOU_RESOLUTION / side;
            let pad = 0.25 * IOU_RESOLUTION;
            let to_px = Affine::translate((pad, pad)) * Affine::scale(scale) * Affine::translate((-b.x0, -b.y0));
            let size = (IOU_RESOLUTION + 2.0 * pad).ceil() as u32;
            match (mask(&(to_px * rest), size), mask(&(to_px * back), size)) {
                (Some(a), Some(b)) => iou(a.data(), b.data()),
                _ => 1.0,
            }
        })
        .collect()
}

fn mask(path: &BezPath, size: u32) -> Option<Mask> {
    let mut pb = PathBuilder::new();
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => pb.move_to(p.x as f32, p.y as f32),
            PathEl::LineTo(p) => pb.line_to(p.x as f32, p.y as f32),
            PathEl::QuadTo(a, p) => pb.quad_to(a.x as f32, a.y as f32, p.x as f32, p.y as f32),
            PathEl::CurveTo(a, b, p) => {
                pb.cubic_to(a.x as f32, a.y as f32, b.x as f32, b.y as f32, p.x as f32, p.y as f32);
            }
            PathEl::ClosePath => pb.close(),
        }
    }
    let path = pb.finish()?;
    let mut m = Mask::new(size, size)?;
    m.fill_path(&path, FillRule::Winding, true, Transform::identity());
    Some(m)
}

/// Soft IoU of two coverage masks: Σ min / Σ max.
fn iou(a: &[u8], b: &[u8]) -> f64 {
    let (mut inter, mut union) = (0u64, 0u64);
    for (&x, &y) in a.iter().zip(b) {
        inter += x.min(y) as u64;
        union += x.max(y) as u64;
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wakey_core::{Contour, Part, Rect, Verb};

    fn glyph() -> Outline {
        let p = Point::new;
        Outline {
            points: vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 20.0), p(5.0, 25.0), p(0.0, 20.0)],
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Quad, Verb::Close],
                first_point: 0,
                point_count: 5,
            }],
            parts: vec![Part { text: "x".into(), ..Default::default() }],
            layout_box: Rect::new(0.0, 0.0, 10.0, 25.0),
        }
    }

    #[test]
    fn similarity_keeps_iou_one_and_a_shear_lowers_it() {
        let o = glyph();
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let sim: Vec<Point> =
            o.points.iter().map(|q| Point::new(3.0 * (c * q.x - s * q.y) + 7.0, 3.0 * (s * q.x + c * q.y))).collect();
        assert!(shape_iou(&o, &sim)[0] > 0.99, "{:?}", shape_iou(&o, &sim));
        let shear: Vec<Point> = o.points.iter().map(|q| Point::new(q.x + 0.6 * q.y, q.y)).collect();
        let v = shape_iou(&o, &shear)[0];
        assert!(v < 0.9 && v > 0.3, "{v}");
        let mut squashed = o.points.clone();
        squashed[3] = Point::new(5.0, 0.0); // the cap folds down into the body
        let v = shape_iou(&o, &squashed)[0];
        assert!(v < 0.8, "{v}");
    }
}
