//! Quality measures of an animation (docs/method.md), defined once so that tests,
//! benchmarks and reports agree.

use kurbo::{ParamCurve, ParamCurveArclen, Point, Vec2};

use crate::{Outline, Verb};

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
/// a part without extent or a frame of the wrong length. To fit many frames, build a
/// [`SimilarityFitter`] once.
pub fn similarity_fit(outline: &Outline, part: usize, frame: &[Point]) -> Option<SimilarityFit> {
    if part >= outline.parts.len() {
        return None;
    }
    let contours = outline.contours.iter().enumerate().filter(|(_, c)| c.part as usize == part).map(|(i, _)| i);
    PartSamples::new(outline, contours.collect()).fit(outline, frame)
}

/// The rest shape moved, turned and scaled like `frame` as a whole: the best
/// similarity (least squares over the control points) from the rest points onto the
/// frame's, applied to the rest points. What the frame would be if the text only moved
/// rigidly, the fair reference for how legible its deformation left it: OCR misreads
/// a tilted word even when it is not deformed at all.
pub fn posed_rest(outline: &Outline, frame: &[Point]) -> Vec<Point> {
    let rest = &outline.points;
    let n = rest.len().min(frame.len());
    if n == 0 {
        return rest.clone();
    }
    let cx = rest[..n].iter().fold(Vec2::ZERO, |a, p| a + p.to_vec2()) / n as f64;
    let cy = frame[..n].iter().fold(Vec2::ZERO, |a, p| a + p.to_vec2()) / n as f64;
    let (mut re, mut im, mut xx) = (0.0, 0.0, 0.0);
    for (x, y) in rest[..n].iter().zip(&frame[..n]) {
        let (x, y) = (x.to_vec2() - cx, y.to_vec2() - cy);
        re += x.x * y.x + x.y * y.y;
        im += x.x * y.y - x.y * y.x;
        xx += x.hypot2();
    }
    let (ar, ai) = if xx > 0.0 { (re / xx, im / xx) } else { (1.0, 0.0) };
    rest.iter()
        .map(|p| {
            let x = p.to_vec2() - cx;
            (cy + Vec2::new(ar * x.x - ai * x.y, ai * x.x + ar * x.y)).to_point()
        })
        .collect()
}

/// [`similarity_fit`] for every part of an outline, with the rest shape's curve samples
/// (arc lengths and all) computed once rather than on every call.
#[derive(Debug, Clone)]
pub struct SimilarityFitter {
    parts: Vec<PartSamples>,
}

impl SimilarityFitter {
    /// Samples every part of `outline` once, for fits against any number of frames.
    pub fn new(outline: &Outline) -> Self {
        let mut contours = vec![Vec::new(); outline.parts.len()];
        for (c, contour) in outline.contours.iter().enumerate() {
            if let Some(list) = contours.get_mut(contour.part as usize) {
                list.push(c);
            }
        }
        SimilarityFitter { parts: contours.into_iter().map(|contours| PartSamples::new(outline, contours)).collect() }
    }

    /// The fit of `part` on `frame`, as [`similarity_fit`] gives it.
    pub fn fit(&self, outline: &Outline, part: usize, frame: &[Point]) -> Option<SimilarityFit> {
        self.parts.get(part)?.fit(outline, frame)
    }

    /// Every part's fit on `frame`.
    pub fn fit_all(&self, outline: &Outline, frame: &[Point]) -> Vec<Option<SimilarityFit>> {
        self.parts.iter().map(|p| p.fit(outline, frame)).collect()
    }
}

/// One part's rest samples: which segment and parameter each comes from, and where it
/// lies on the rest shape (centred on their mean).
#[derive(Debug, Clone)]
struct PartSamples {
    /// The part's contours, in outline order (so its path is [`Outline::part_path`]'s).
    contours: Vec<usize>,
    /// The path's segments by their points ([`PartSamples::segment_points`]).
    segs: Vec<SegPoints>,
    /// The samples: (segment, t).
    at: Vec<(u32, f64)>,
    rest: Vec<Vec2>,
    centre: Vec2,
    /// Σ |x − centre|² over the rest samples.
    spread: f64,
}

/// One path segment by the indices of its points.
#[derive(Debug, Clone, Copy)]
enum SegPoints {
    Line([u32; 2]),
    Quad([u32; 3]),
    Cubic([u32; 4]),
}

impl SegPoints {
    /// The segment on `pos`.
    #[cfg(test)]
    fn on(self, pos: &[Point]) -> kurbo::PathSeg {
        use kurbo::{CubicBez, Line, PathSeg, QuadBez};
        let p = |i: u32| pos[i as usize];
        match self {
            SegPoints::Line([a, b]) => PathSeg::Line(Line::new(p(a), p(b))),
            SegPoints::Quad([a, b, c]) => PathSeg::Quad(QuadBez::new(p(a), p(b), p(c))),
            SegPoints::Cubic([a, b, c, d]) => PathSeg::Cubic(CubicBez::new(p(a), p(b), p(c), p(d))),
        }
    }

    /// The segment on `pos` at `t`: `self.on(pos).eval(t)`, without the enum between.
    #[inline]
    fn eval(self, pos: &[Point], t: f64) -> Point {
        use kurbo::{CubicBez, Line, ParamCurve, QuadBez};
        let p = |i: u32| pos[i as usize];
        match self {
            SegPoints::Line([a, b]) => Line::new(p(a), p(b)).eval(t),
            SegPoints::Quad([a, b, c]) => QuadBez::new(p(a), p(b), p(c)).eval(t),
            SegPoints::Cubic([a, b, c, d]) => CubicBez::new(p(a), p(b), p(c), p(d)).eval(t),
        }
    }
}

impl PartSamples {
    /// The part's path on `positions`, as [`Outline::part_path`] builds it, at the cost
    /// of its own contours.
    fn path(&self, outline: &Outline, positions: &[Point]) -> kurbo::BezPath {
        let mut path = kurbo::BezPath::new();
        for &c in &self.contours {
            path.extend(outline.contour_path(c, positions));
        }
        path
    }

    /// The part's path segments on `positions`, as [`kurbo::BezPath::segments`] gives them
    /// for [`PartSamples::path`] (a closing line where the rest shape has one).
    #[cfg(test)]
    fn segments(&self, positions: &[Point]) -> Vec<kurbo::PathSeg> {
        self.segs.iter().map(|s| s.on(positions)).collect()
    }

    /// The segments of the part's path by their points' indices, as
    /// [`kurbo::BezPath::segments`] walks [`PartSamples::path`] on `rest`: a frame's
    /// segments are these on its points, with no path built.
    fn segment_points(outline: &Outline, contours: &[usize], rest: &[Point]) -> Vec<SegPoints> {
        let mut segs = Vec::new();
        // (start, last) as the path's segment iterator tracks them across its contours.
        let mut at: Option<(u32, u32)> = None;
        for &c in contours {
            let contour = &outline.contours[c];
            let mut k = contour.first_point;
            for v in &contour.verbs {
                if at.is_none() {
                    // The first element opens the iteration at its end point (a close
                    // cannot open it: it is skipped).
                    let end = match v {
                        Verb::Move | Verb::Line => Some(k),
                        Verb::Quad => Some(k + 1),
                        Verb::Cubic => Some(k + 2),
                        Verb::Close => None,
                    };
                    at = end.map(|e| (e, e));
                }
                if let Some((start, last)) = at.as_mut() {
                    match v {
                        Verb::Move => (*start, *last) = (k, k),
                        Verb::Line => segs.push(SegPoints::Line([std::mem::replace(last, k), k])),
                        Verb::Quad => segs.push(SegPoints::Quad([std::mem::replace(last, k + 1), k, k + 1])),
                        Verb::Cubic => segs.push(SegPoints::Cubic([std::mem::replace(last, k + 2), k, k + 1, k + 2])),
                        Verb::Close => {
                            if rest[*last as usize] != rest[*start as usize] {
                                segs.push(SegPoints::Line([*last, *start]));
                            }
                            *last = *start;
                        }
                    }
                }
                k += v.arity() as u32;
            }
        }
        segs
    }

    fn new(outline: &Outline, contours: Vec<usize>) -> Self {
        let segs = Self::segment_points(outline, &contours, &outline.points);
        let mut samples =
            PartSamples { contours, segs, at: Vec::new(), rest: Vec::new(), centre: Vec2::ZERO, spread: 0.0 };
        let rest_path = samples.path(outline, &outline.points);
        let size = {
            let b = kurbo::Shape::bounding_box(&rest_path);
            (b.width().hypot(b.height())).max(1e-12)
        };
        let h = size / 64.0;
        let (mut at, mut rest) = (Vec::new(), Vec::new());
        for (i, r) in rest_path.segments().enumerate().take(samples.segs.len()) {
            let n = ((r.arclen(1e-3) / h).ceil() as usize).clamp(1, 1000);
            for k in 0..n {
                let t = k as f64 / n as f64;
                at.push((i as u32, t));
                rest.push(r.eval(t).to_vec2());
            }
        }
        let centre =
            if rest.is_empty() { Vec2::ZERO } else { rest.iter().fold(Vec2::ZERO, |a, v| a + *v) / rest.len() as f64 };
        let spread = rest.iter().map(|x| (*x - centre).hypot2()).sum();
        (samples.at, samples.rest, samples.centre, samples.spread) = (at, rest, centre, spread);
        samples
    }

    fn fit(&self, outline: &Outline, frame: &[Point]) -> Option<SimilarityFit> {
        if frame.len() != outline.len() || self.rest.len() < 2 || self.spread <= 0.0 {
            return None;
        }
        let ys: Vec<Vec2> = self.at.iter().map(|&(i, t)| self.segs[i as usize].eval(frame, t).to_vec2()).collect();
        let (cx, k) = (self.centre, ys.len() as f64);
        let cy = ys.iter().fold(Vec2::ZERO, |a, v| a + *v) / k;
        // Best a = s·e^{iθ} in complex form: a = Σ conj(x) y / Σ |x|².
        let (mut re, mut im) = (0.0, 0.0);
        for (x, y) in self.rest.iter().zip(&ys) {
            let (x, y) = (*x - cx, *y - cy);
            re += x.x * y.x + x.y * y.y;
            im += x.x * y.y - x.y * y.x;
        }
        let xx = self.spread;
        let (ar, ai) = (re / xx, im / xx);
        let resid: f64 = self
            .rest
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
    flipped_against(outline, &rest_areas(outline), frame)
}

/// [`flipped_contour_list`] of every frame, with the rest areas measured once.
pub fn flipped_contour_lists(outline: &Outline, frames: &[Vec<Point>]) -> Vec<Vec<u32>> {
    let rest = rest_areas(outline);
    frames.iter().map(|frame| flipped_against(outline, &rest, frame)).collect()
}

fn rest_areas(outline: &Outline) -> Vec<f64> {
    (0..outline.contours.len()).map(|c| kurbo::Shape::area(&outline.contour_path(c, &outline.points))).collect()
}

/// The flipped contours of `frame`, given each contour's rest area.
fn flipped_against(outline: &Outline, rest: &[f64], frame: &[Point]) -> Vec<u32> {
    if frame.len() != outline.len() {
        return Vec::new();
    }
    (0..outline.contours.len())
        .filter(|&c| {
            let a0 = rest[c];
            // A contour without rest area is skipped before its frame area is measured.
            a0.abs() > 1e-12 && {
                let a1 = kurbo::Shape::area(&outline.contour_path(c, frame));
                a1 * a0.signum() < 0.1 * a0.abs()
            }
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
    fn part_segments_are_the_paths() {
        // Two contours of one part: lines, quads and cubics, one closed on its start
        // point and one not, on random frames that move coincident points alike (as the
        // deformation's nodes do; a frame that moves them apart keeps the rest's segments,
        // `a_frame_that_closes_a_contour_onto_its_start_is_fitted`).
        let p = Point::new;
        let mut rng = crate::test_rng::Rng(0x2545_F491_4F6C_DD1D);
        let outline = Outline {
            points: vec![
                p(0.0, 0.0),
                p(10.0, 0.0),
                p(12.0, 5.0),
                p(10.0, 10.0),
                p(8.0, 14.0),
                p(3.0, 14.0),
                p(0.0, 10.0),
                p(0.0, 0.0),
                p(3.0, 3.0),
                p(6.0, 3.0),
                p(6.0, 6.0),
                p(4.0, 7.0),
            ],
            contours: vec![
                Contour {
                    part: 0,
                    verbs: vec![Verb::Move, Verb::Line, Verb::Quad, Verb::Cubic, Verb::Line, Verb::Close],
                    first_point: 0,
                    point_count: 8,
                },
                Contour {
                    part: 0,
                    verbs: vec![Verb::Move, Verb::Line, Verb::Quad, Verb::Close],
                    first_point: 8,
                    point_count: 4,
                },
            ],
            parts: vec![Part { text: "x".into(), ..Part::default() }],
            layout_box: Rect::new(0.0, 0.0, 12.0, 14.0),
        };
        let samples = PartSamples::new(&outline, vec![0, 1]);
        for round in 0..20 {
            let frame: Vec<Point> = if round == 0 {
                outline.points.clone()
            } else {
                // Coincident points move alike (as nodes do): a point's move is its rest
                // position's.
                let moves: Vec<(Point, Point)> =
                    outline.points.iter().map(|&q| (q, p(rng.next_f64() - 0.5, rng.next_f64() - 0.5))).collect();
                let move_of = |q: Point| moves.iter().find(|(r, _)| *r == q).map_or(Point::ZERO, |m| m.1);
                outline.points.iter().map(|&q| q + move_of(q).to_vec2()).collect()
            };
            let want: Vec<kurbo::PathSeg> = samples.path(&outline, &frame).segments().collect();
            assert_eq!(samples.segments(&frame), want, "round {round}");
        }
    }

    /// One glyph, a house of five points: lines, a quad, and a close back to its start.
    fn house() -> Outline {
        let p = Point::new;
        Outline {
            points: vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 20.0), p(5.0, 25.0), p(0.0, 20.0)],
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Quad, Verb::Line, Verb::Close],
                first_point: 0,
                point_count: 5,
            }],
            parts: vec![Part { text: "x".into(), ..Part::default() }],
            layout_box: Rect::new(0.0, 0.0, 10.0, 25.0),
        }
    }

    /// A frame that moves a contour's last point onto its start keeps the rest shape's
    /// closing line (of length 0 there): the samples stay on their segments, and the fit
    /// does not run past the frame's segments.
    #[test]
    fn a_frame_that_closes_a_contour_onto_its_start_is_fitted() {
        let outline = house();
        let mut frame = outline.points.clone();
        frame[4] = frame[0];
        let fit = SimilarityFitter::new(&outline).fit(&outline, 0, &frame).expect("a fit");
        assert!(fit.residual.is_finite() && fit.residual > 0.0, "{fit:?}");
        let samples = PartSamples::new(&outline, vec![0]);
        assert_eq!(samples.segments(&frame).len(), samples.segments(&outline.points).len());
    }

    #[test]
    fn similarity_has_no_distortion_and_a_shear_has_some() {
        let p = Point::new;
        let outline = house();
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
