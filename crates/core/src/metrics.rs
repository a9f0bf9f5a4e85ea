//! Quality measures of an animation (DESIGN.md §4), defined once so that tests,
//! benchmarks and reports agree.

use kurbo::{ParamCurve, ParamCurveArclen, Point, Vec2};

use crate::Outline;

/// Temporal jerk: the RMS over frames and control points of the third difference
/// `C_{f+2} − 3 C_{f+1} + 3 C_f − C_{f−1}` (units per frame³; no wrap-around).
/// 0 with fewer than 4 frames. Frames must have equal lengths (extra points are
/// ignored).
pub fn temporal_jerk(frames: &[Vec<Point>]) -> f64 {
    let m = frames.iter().map(Vec::len).min().unwrap_or(0);
    if frames.len() < 4 || m == 0 {
        return 0.0;
    }
    let mut sum = 0.0;
    let mut count = 0usize;
    for w in frames.windows(4) {
        for (((a, b), c), d) in w[0].iter().zip(&w[1]).zip(&w[2]).zip(&w[3]).take(m) {
            sum += (d.to_vec2() - 3.0 * c.to_vec2() + 3.0 * b.to_vec2() - a.to_vec2()).hypot2();
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

/// How much of the alignment's motion survives: `Σ ‖C'_fj − C⁰_j‖ / Σ ‖C_fj − C⁰_j‖`
/// over frames and points, with `aligned` = C (the alignment) and `frames` = C'.
/// 1 when nothing moves in either.
pub fn motion_ratio(rest: &[Point], frames: &[Vec<Point>], aligned: &[Vec<Point>]) -> f64 {
    let amount = |fs: &[Vec<Point>]| -> f64 {
        fs.iter().map(|f| f.iter().zip(rest).map(|(p, r)| (*p - *r).hypot()).sum::<f64>()).sum()
    };
    let (a, b) = (amount(frames), amount(aligned));
    if b > 0.0 {
        a / b
    } else {
        1.0
    }
}

/// Pearson correlation between the per-frame mean displacements (x and y components
/// pooled) of `frames` and of `aligned`, both from `rest`. 1 when either is constant.
pub fn motion_correlation(rest: &[Point], frames: &[Vec<Point>], aligned: &[Vec<Point>]) -> f64 {
    let mean_disp = |f: &Vec<Point>| -> Vec2 {
        let s = f.iter().zip(rest).fold(Vec2::ZERO, |acc, (p, r)| acc + (*p - *r));
        s / rest.len().max(1) as f64
    };
    let xs: Vec<f64> = frames.iter().map(mean_disp).flat_map(|v| [v.x, v.y]).collect();
    let ys: Vec<f64> = aligned.iter().map(mean_disp).flat_map(|v| [v.x, v.y]).collect();
    let n = xs.len().min(ys.len()) as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in xs.iter().zip(&ys) {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    if sxx > 0.0 && syy > 0.0 {
        sxy / (sxx * syy).sqrt()
    } else {
        1.0
    }
}

/// Shape distortion of one frame: for each glyph, points sampled along its curves
/// (about 64 per glyph size, the same parameters on the rest shape and the frame)
/// are fitted to the rest samples by the best similarity transform; the RMS residual
/// over the RMS radius of the rest samples, averaged over glyphs. 0 = only moved,
/// turned or scaled.
pub fn shape_distortion(outline: &Outline, frame: &[Point]) -> f64 {
    if frame.len() != outline.len() || outline.parts.is_empty() {
        return 0.0;
    }
    let fits: Vec<SimilarityFit> = (0..outline.parts.len()).filter_map(|p| similarity_fit(outline, p, frame)).collect();
    if fits.is_empty() {
        0.0
    } else {
        fits.iter().map(|f| f.residual).sum::<f64>() / fits.len() as f64
    }
}

/// The best similarity transform from a part's rest shape to its shape on a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimilarityFit {
    /// Maps rest coordinates onto the frame (least squares over curve samples).
    pub transform: kurbo::Affine,
    /// RMS residual over the RMS radius of the rest samples: 0 for a pure similarity.
    pub residual: f64,
}

/// Fits [`SimilarityFit`] for `part` on `frame` (positions in outline order), from
/// points sampled along its curves at the same parameters on both shapes. `None` for
/// a part without extent or a frame of the wrong length.
pub fn similarity_fit(outline: &Outline, part: usize, frame: &[Point]) -> Option<SimilarityFit> {
    if frame.len() != outline.len() || part >= outline.parts.len() {
        return None;
    }
    let rest_path = outline.part_path(part, &outline.points);
    let size = {
        let b = kurbo::Shape::bounding_box(&rest_path);
        (b.width().hypot(b.height())).max(1e-12)
    };
    let h = size / 64.0;
    let frame_path = outline.part_path(part, frame);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (r, f) in rest_path.segments().zip(frame_path.segments()) {
        let n = ((r.arclen(1e-3) / h).ceil() as usize).clamp(1, 1000);
        for i in 0..n {
            let t = i as f64 / n as f64;
            xs.push(r.eval(t).to_vec2());
            ys.push(f.eval(t).to_vec2());
        }
    }
    if xs.len() < 2 {
        return None;
    }
    let k = xs.len() as f64;
    let cx = xs.iter().fold(Vec2::ZERO, |a, v| a + *v) / k;
    let cy = ys.iter().fold(Vec2::ZERO, |a, v| a + *v) / k;
    // Best a = s·e^{iθ} in complex form: a = Σ conj(x) y / Σ |x|².
    let (mut re, mut im, mut xx) = (0.0, 0.0, 0.0);
    for (x, y) in xs.iter().zip(&ys) {
        let (x, y) = (*x - cx, *y - cy);
        re += x.x * y.x + x.y * y.y;
        im += x.x * y.y - x.y * y.x;
        xx += x.hypot2();
    }
    if xx <= 0.0 {
        return None;
    }
    let (ar, ai) = (re / xx, im / xx);
    let resid: f64 = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| {
            let (x, y) = (*x - cx, *y - cy);
            (y - Vec2::new(ar * x.x - ai * x.y, ai * x.x + ar * x.y)).hypot2()
        })
        .sum();
    // y ≈ a (x − cx) + cy as an affine map.
    let t = cy - Vec2::new(ar * cx.x - ai * cx.y, ai * cx.x + ar * cx.y);
    Some(SimilarityFit {
        transform: kurbo::Affine::new([ar, ai, -ai, ar, t.x, t.y]),
        residual: (resid / xx).sqrt(),
    })
}

/// Geometry validity of one frame: how many contours turned inside out, i.e. whose
/// signed area (of the curves) changed sign from the rest shape's or fell below a
/// tenth of its size in magnitude (a collapsed counter or stroke). Contours with no
/// rest area are skipped.
pub fn flipped_contours(outline: &Outline, frame: &[Point]) -> usize {
    flipped_contour_list(outline, frame).len()
}

/// The contours [`flipped_contours`] counts, by index.
pub fn flipped_contour_list(outline: &Outline, frame: &[Point]) -> Vec<u32> {
    if frame.len() != outline.len() {
        return Vec::new();
    }
    (0..outline.contours.len())
        .filter(|&c| {
            let a0 = kurbo::Shape::area(&outline.contour_path(c, &outline.points));
            let a1 = kurbo::Shape::area(&outline.contour_path(c, frame));
            a0.abs() > 1e-12 && (a1 * a0.signum() < 0.1 * a0.abs())
        })
        .map(|c| c as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Contour, Part, Rect, Verb};

    #[test]
    fn jerk_of_polynomials() {
        // Quadratic motion has no third difference; a cubic t³ has 6 per frame³.
        let quad: Vec<Vec<Point>> = (0..8).map(|f| vec![Point::new((f * f) as f64, 1.0)]).collect();
        assert!(temporal_jerk(&quad) < 1e-12);
        let cubic: Vec<Vec<Point>> = (0..8).map(|f| vec![Point::new(0.0, (f * f * f) as f64)]).collect();
        assert!((temporal_jerk(&cubic) - 6.0).abs() < 1e-9);
        assert_eq!(temporal_jerk(&cubic[..3]), 0.0);
    }

    #[test]
    fn motion_measures() {
        let rest = vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        let aligned: Vec<Vec<Point>> =
            (0..5).map(|f| rest.iter().map(|p| *p + Vec2::new(f as f64, (f % 2) as f64)).collect()).collect();
        let half: Vec<Vec<Point>> =
            aligned.iter().map(|f| f.iter().zip(&rest).map(|(a, r)| *r + (*a - *r) * 0.5).collect()).collect();
        assert!((motion_ratio(&rest, &half, &aligned) - 0.5).abs() < 1e-12);
        assert!((motion_correlation(&rest, &half, &aligned) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn similarity_has_no_distortion_and_a_shear_has_some() {
        let p = Point::new;
        let outline = Outline {
            points: vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 20.0), p(5.0, 25.0), p(0.0, 20.0)],
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Quad, Verb::Line, Verb::Close],
                first_point: 0,
                point_count: 5,
            }],
            parts: vec![Part { text: "x".into(), ..Part::default() }],
            layout_box: Rect::new(0.0, 0.0, 10.0, 25.0),
        };
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let sim: Vec<Point> =
            outline.points.iter().map(|q| p(2.0 * (c * q.x - s * q.y) + 5.0, 2.0 * (s * q.x + c * q.y))).collect();
        assert!(shape_distortion(&outline, &sim) < 1e-9);
        let fit = similarity_fit(&outline, 0, &sim).unwrap();
        for (q, r) in outline.points.iter().zip(&sim) {
            assert!((fit.transform * *q - *r).hypot() < 1e-9);
        }
        let shear: Vec<Point> = outline.points.iter().map(|q| p(q.x + 0.5 * q.y, q.y)).collect();
        assert!(shape_distortion(&outline, &shear) > 0.05);
        assert_eq!(flipped_contours(&outline, &shear), 0);
        let mirrored: Vec<Point> = outline.points.iter().map(|q| p(-q.x, q.y)).collect();
        assert_eq!(flipped_contours(&outline, &mirrored), 1);
    }
}
