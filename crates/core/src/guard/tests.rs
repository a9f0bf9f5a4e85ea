//! Tests of each guard on rows of squares.

use kurbo::{Affine, Point};

use super::lean::{affine_upright, upright};
use super::line::{line_offsets, LineClamp};
use super::scale::clamp_glyph_scales;
use super::spacing::Spacing;
use super::*;
use crate::deform::rows::text_rows;
use crate::deform::LineGuard;
use crate::{Contour, Outline, Part, Verb};

/// `n` 20×20 squares in a row, 30 apart, as one line of `n` glyphs.
fn row_of_squares(n: u32) -> Outline {
    let p = Point::new;
    let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
    let mut points = Vec::new();
    let mut contours = Vec::new();
    for g in 0..n {
        let x = 30.0 * g as f64;
        points.extend([p(x, 0.0), p(x + 20.0, 0.0), p(x + 20.0, 20.0), p(x, 20.0)]);
        contours.push(Contour { part: g, verbs: verbs.clone(), first_point: 4 * g, point_count: 4 });
    }
    Outline {
        points,
        contours,
        parts: (0..n).map(|_| Part { text: "x".into(), ..Part::default() }).collect(),
        layout_box: kurbo::Rect::new(0.0, 0.0, 30.0 * (n as f64 - 1.0) + 20.0, 20.0),
    }
}

#[test]
fn glyph_scales_are_clamped_to_the_word() {
    let p = Point::new;
    let outline = row_of_squares(3);
    let scale_of = |f: &[Point], g: usize| {
        let c = crate::metrics::similarity_fit(&outline, g, f).unwrap().transform.as_coeffs();
        c[0].hypot(c[1])
    };
    // Glyph 1 shrunk to 0.4 about its centre (40, 10), glyph 2 grown to 2.
    let mut frame = outline.points.clone();
    for (i, q) in frame.iter_mut().enumerate() {
        let (c, k) = match i / 4 {
            1 => (p(40.0, 10.0), 0.4),
            2 => (p(70.0, 10.0), 2.0),
            _ => continue,
        };
        *q = c + (*q - c) * k;
    }
    let fitter = SimilarityFitter::new(&outline);
    let mut fits = fitter.fit_all(&outline, &frame);
    clamp_glyph_scales(&PartPoints::of(&outline), &mut frame, &mut fits, 1.3);
    // The fits were kept exact.
    for (g, fit) in fits.iter().enumerate() {
        let direct = fitter.fit(&outline, g, &frame).unwrap();
        assert!((fit.unwrap().residual - direct.residual).abs() < 1e-9);
        assert!((super::scale_of(&fit.unwrap().transform) - super::scale_of(&direct.transform)).abs() < 1e-9);
    }
    assert!((scale_of(&frame, 0) - 1.0).abs() < 1e-9);
    // The median is glyph 0's 1: the others go to the bounds 1/1.3 and 1.3.
    let (s1, s2) = (scale_of(&frame, 1), scale_of(&frame, 2));
    assert!((s1 - 1.0 / 1.3).abs() < 1e-9, "{s1}");
    assert!((s2 - 1.3).abs() < 1e-9, "{s2}");
    // Shape and centre kept.
    assert!(crate::metrics::similarity_fit(&outline, 2, &frame).unwrap().residual < 1e-9);
    let centre = frame[8..12].iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / 4.0;
    assert!((centre - kurbo::Vec2::new(70.0, 10.0)).hypot() < 1e-9);
}

#[test]
fn the_spacing_guard_opens_the_line_where_two_glyphs_are_pressed_together() {
    // Four 20-unit squares 10 apart (line height 20); glyph 2 pushed left by 15 and
    // up by 4, into glyph 1.
    let outline = row_of_squares(4);
    let params = DeformParams::default();
    let rows = text_rows(&outline);
    let check = GeometryCheck::new(&outline);
    let gap = params.guards.unwrap().min_glyph_gap.unwrap() * 20.0;
    let spacing = Spacing::with_rows(&rows, &check, &outline.points, gap, 20.0);
    let mut frame = outline.points.clone();
    for q in &mut frame[8..12] {
        *q += kurbo::Vec2::new(-15.0, -4.0);
    }
    let before = frame.clone();
    let fitter = SimilarityFitter::new(&outline);
    let mut fits = fitter.fit_all(&outline, &frame);
    spacing.open(&check, &PartPoints::of(&outline), &mut frame, &mut fits);
    let shapes = check.glyph_shapes(&frame);
    let gap_of = |a: usize, b: usize| {
        crate::geometry::clearance(shapes[a].as_ref().unwrap(), shapes[b].as_ref().unwrap(), 100.0)
    };
    // Opened to the gap, to within the bisection's step, and no more.
    assert!(gap_of(1, 2) >= gap - 1e-9 && gap_of(1, 2) < gap + 0.1, "{}", gap_of(1, 2));
    // The other gaps are as they were (10, and 25 after the push), every glyph moved
    // rigidly, and the word kept its centre.
    assert!((gap_of(0, 1) - 10.0).abs() < 1e-6 && (gap_of(2, 3) - 25.0).abs() < 1e-6);
    for g in 0..4 {
        let d = frame[4 * g] - before[4 * g];
        assert!((4 * g..4 * g + 4).all(|i| (frame[i] - before[i] - d).hypot() < 1e-9));
        assert!(
            (fits[g].unwrap().transform.as_coeffs()[4]
                - fitter.fit(&outline, g, &frame).unwrap().transform.as_coeffs()[4])
                .abs()
                < 1e-9
        );
    }
    let centre = |f: &[Point]| f.iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / f.len() as f64;
    assert!((centre(&frame) - centre(&before)).hypot() < 1e-9);
    // Glyphs that touch at rest are left touching.
    let mut joined = row_of_squares(2);
    for q in &mut joined.points[4..8] {
        q.x -= 10.0;
    }
    let check = GeometryCheck::new(&joined);
    let rows = text_rows(&joined);
    let spacing = Spacing::with_rows(&rows, &check, &joined.points, gap, 20.0);
    let mut frame = joined.points.clone();
    for q in &mut frame[4..8] {
        q.x -= 3.0;
    }
    let pressed = frame.clone();
    let mut fits = SimilarityFitter::new(&joined).fit_all(&joined, &frame);
    spacing.open(&check, &PartPoints::of(&joined), &mut frame, &mut fits);
    assert_eq!(frame, pressed);
}

#[test]
fn a_leaning_glyph_is_turned_upright_and_a_turned_word_is_left_alone() {
    let outline = row_of_squares(5);
    let rows = text_rows(&outline);
    let fitter = SimilarityFitter::new(&outline);
    let parts = PartPoints::of(&outline);
    let max_tan = 8f64.to_radians().tan();
    let lean_of = |f: &[Point], g: usize, along: kurbo::Vec2| {
        let (up, _) = affine_upright(&outline.points, f, &parts, g).unwrap();
        let normal = kurbo::Vec2::new(-along.y, along.x);
        (up.dot(along) / up.dot(normal)).atan().to_degrees()
    };
    // The whole word turned by 25° and scaled: every glyph is upright on its line.
    let word = Affine::translate((5.0, 9.0)) * Affine::rotate(25f64.to_radians()) * Affine::scale(1.2);
    let mut turned: Vec<Point> = outline.points.iter().map(|&q| word * q).collect();
    let before = turned.clone();
    let mut fits = fitter.fit_all(&outline, &turned);
    upright(&rows, &outline.points, &parts, &mut turned, &mut fits, max_tan);
    assert!(turned.iter().zip(&before).all(|(a, b)| (*a - *b).hypot() < 1e-9));
    // Glyph 2 sheared by 30° about its centre (70, 10), and glyph 3 turned by 5°.
    let mut frame = outline.points.clone();
    let c = Point::new(70.0, 10.0);
    for q in &mut frame[8..12] {
        q.x += (q.y - c.y) * 30f64.to_radians().tan();
    }
    let c3 = Point::new(100.0, 10.0);
    let turn3 = Affine::translate(c3.to_vec2()) * Affine::rotate(5f64.to_radians()) * Affine::translate(-c3.to_vec2());
    for q in &mut frame[12..16] {
        *q = turn3 * *q;
    }
    let sheared = frame.clone();
    let x = kurbo::Vec2::new(1.0, 0.0);
    assert!((lean_of(&frame, 2, x) - 30.0).abs() < 1e-6);
    let mut fits = fitter.fit_all(&outline, &frame);
    upright(&rows, &outline.points, &parts, &mut frame, &mut fits, max_tan);
    // Back to the bound, turned about its centre: its shape (so its distortion) and
    // its centre are kept.
    assert!((lean_of(&frame, 2, x) - 8.0).abs() < 0.01, "{}", lean_of(&frame, 2, x));
    let before = fitter.fit(&outline, 2, &sheared).unwrap();
    let after = fitter.fit(&outline, 2, &frame).unwrap();
    assert!((after.residual - before.residual).abs() < 1e-9);
    let centre = |f: &[Point]| f[8..12].iter().fold(kurbo::Vec2::ZERO, |a, q| a + q.to_vec2()) / 4.0;
    assert!((centre(&frame) - centre(&sheared)).hypot() < 1e-9);
    // The fit was kept exact, the small turn and the other glyphs were left alone.
    assert!((fits[2].unwrap().residual - after.residual).abs() < 1e-9);
    let (t, u) = (fits[2].unwrap().transform.as_coeffs(), after.transform.as_coeffs());
    assert!(t.iter().zip(&u).all(|(a, b)| (a - b).abs() < 1e-9));
    assert_eq!(&frame[..8], &sheared[..8]);
    assert_eq!(&frame[12..], &sheared[12..]);
}

#[test]
fn words_stacked_in_one_layout_line_are_separate_rows_and_shapes_are_not_letters() {
    // Two rows of three squares, all on layout line 0 (as a word cloud's words are),
    // the lower row shifted so that the rows interleave in x.
    let mut outline = row_of_squares(3);
    let lower = row_of_squares(3);
    let n = outline.points.len() as u32;
    outline.points.extend(lower.points.iter().map(|q| *q + kurbo::Vec2::new(12.0, 40.0)));
    for mut c in lower.contours {
        c.part += 3;
        c.first_point += n;
        outline.contours.push(c);
    }
    outline.parts.extend(lower.parts);
    outline.layout_box = kurbo::Rect::new(0.0, 0.0, 100.0, 60.0);
    let rows: Vec<Vec<usize>> = text_rows(&outline).iter().map(|l| l.iter().map(|&(p, _)| p).collect()).collect();
    assert_eq!(rows, vec![vec![0, 1, 2], vec![3, 4, 5]]);
    // Parts without text (an SVG's paths) are on no line.
    for part in &mut outline.parts {
        part.text.clear();
    }
    assert!(text_rows(&outline).is_empty());
}

#[test]
fn line_offsets_measure_a_dropped_glyph() {
    let outline = row_of_squares(5);
    let mut frame = outline.points.clone();
    for q in &mut frame[8..12] {
        q.y += 8.0; // 0.4 line heights
    }
    let off = line_offsets(&outline, &frame);
    assert!((off[2].unwrap() - 0.4).abs() < 1e-6, "{off:?}");
    assert!([0, 1, 3, 4].iter().all(|&g| off[g].unwrap() < 1e-6), "{off:?}");
    assert!(line_offsets(&row_of_squares(2), &row_of_squares(2).points).iter().all(Option::is_none));
}

#[test]
fn a_glyph_that_leaves_its_line_is_brought_back_and_a_tilted_word_is_not() {
    let outline = row_of_squares(5);
    let params =
        DeformParams::default().with_guards(|g| g.line = LineGuard { max_offset: Some(0.05), max_turn: Some(5.0) });
    let layout = LineClamp::new(&outline, &params.guards.unwrap(), Phase::Targets);
    let fitter = SimilarityFitter::new(&outline);
    let parts = PartPoints::of(&outline);
    // The whole word turned by 20°, scaled by 1.5 and moved: a line, left alone.
    let word = Affine::translate((7.0, -3.0)) * Affine::rotate(0.35) * Affine::scale(1.5);
    let mut tilted: Vec<Point> = outline.points.iter().map(|&q| word * q).collect();
    let before = tilted.clone();
    let mut fits = fitter.fit_all(&outline, &tilted);
    layout.clamp(&parts, &mut tilted, &mut fits);
    assert!(tilted.iter().zip(&before).all(|(a, b)| (*a - *b).hypot() < 1e-9));
    // Glyph 2 dropped by 8 (0.4 line heights) and turned by 30° about its centre.
    let c = Point::new(70.0, 10.0);
    let off = Affine::translate((0.0, 8.0))
        * Affine::translate(c.to_vec2())
        * Affine::rotate(0.52)
        * Affine::translate(-c.to_vec2());
    let mut frame = outline.points.clone();
    for q in &mut frame[8..12] {
        *q = off * *q;
    }
    let mut fits = fitter.fit_all(&outline, &frame);
    layout.clamp(&parts, &mut frame, &mut fits);
    let fit2 = fitter.fit(&outline, 2, &frame).unwrap();
    let k = fit2.transform.as_coeffs();
    let turn = k[1].atan2(k[0]).to_degrees();
    assert!(turn.abs() <= 5.0 + 0.5, "turned {turn}°");
    let drop = (fit2.transform * c).y - c.y;
    assert!(drop.abs() <= 0.05 * 20.0 + 0.3, "dropped {drop}");
    assert!(drop > 0.3, "still a little low, not snapped: {drop}");
    // The fits were kept exact, and the glyph's shape too.
    assert!((fits[2].unwrap().transform.as_coeffs()[5] - k[5]).abs() < 1e-9);
    assert!(fit2.residual < 1e-9);
    // Its neighbours hardly moved (they follow the line the dropped glyph pulled).
    let moved = (0..8).map(|i| (frame[i] - outline.points[i]).hypot()).fold(0.0, f64::max);
    assert!(moved < 1.5, "{moved}");
}

#[test]
fn a_bent_row_is_brought_within_the_bound_of_its_own_line() {
    // Seven squares on an arc (line height 20): glyph g lifted by (g − 3)², up to 9,
    // so the arc's ends are 0.25 line heights off the line the row draws. A clamp of the
    // offending glyphs alone drags the line after them; the row's departures shrink as one.
    let outline = row_of_squares(7);
    let params = DeformParams::default().with_guards(|g| g.line.max_offset = Some(0.1));
    let clamp = LineClamp::new(&outline, &params.guards.unwrap(), Phase::Targets);
    let fitter = SimilarityFitter::new(&outline);
    let parts = PartPoints::of(&outline);
    let arc = |lift: f64| {
        let mut frame = outline.points.clone();
        for (i, q) in frame.iter_mut().enumerate() {
            let g = (i / 4) as f64;
            q.y -= lift * (g - 3.0).powi(2);
        }
        frame
    };
    let mut frame = arc(1.0);
    let worst = |f: &[Point]| line_offsets(&outline, f).into_iter().flatten().fold(0.0, f64::max);
    assert!(worst(&frame) > 0.2, "{}", worst(&frame));
    let mut fits = fitter.fit_all(&outline, &frame);
    clamp.clamp(&parts, &mut frame, &mut fits);
    let after = worst(&frame);
    assert!(after <= 0.1 + 1e-6, "{after}");
    assert!(after > 0.1 - 1e-3, "to the bound, not flattened further: {after}");
    // Shapes kept, glyphs in order, the fits kept exact.
    for (g, fit) in fits.iter().enumerate() {
        let direct = fitter.fit(&outline, g, &frame).unwrap();
        assert!(direct.residual < 1e-9);
        let (a, b) = (fit.unwrap().transform.as_coeffs(), direct.transform.as_coeffs());
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9));
    }
    let xs: Vec<f64> = (0..7).map(|g| frame[4 * g].x).collect();
    assert!(xs.windows(2).all(|w| w[1] > w[0] + 20.0), "{xs:?}");
    // Continuous in the motion: a slightly larger arc ends slightly elsewhere, no jump.
    let mut frame2 = arc(1.002);
    let mut fits2 = fitter.fit_all(&outline, &frame2);
    clamp.clamp(&parts, &mut frame2, &mut fits2);
    let moved = frame.iter().zip(&frame2).map(|(a, b)| (*a - *b).hypot()).fold(0.0, f64::max);
    assert!(moved < 0.05, "{moved}");
    // A bend within the bound is left alone.
    let mut small = arc(0.3);
    let before = small.clone();
    let mut fits = fitter.fit_all(&outline, &small);
    clamp.clamp(&parts, &mut small, &mut fits);
    assert_eq!(small, before);
}
