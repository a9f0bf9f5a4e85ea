//! Hand-built outlines that look like text, shared by the tests and the benchmark.
#![allow(dead_code, reason = "each test file and the benchmark use their own subset")]

use wakey_core::{Animation, Contour, Outline, Part, Point, Rect, Verb};

/// Appends an ellipse of 8 quadratic segments as a contour; `clockwise = false` makes a hole.
pub fn ellipse(o: &mut Outline, part: u32, c: Point, rx: f64, ry: f64, clockwise: bool) {
    let first = o.points.len() as u32;
    let step = std::f64::consts::FRAC_PI_4 * if clockwise { 1.0 } else { -1.0 };
    let k = 1.0 / (std::f64::consts::FRAC_PI_8).cos();
    let at = |a: f64, s: f64| Point::new(c.x + rx * s * a.cos(), c.y + ry * s * a.sin());
    let mut verbs = vec![Verb::Move];
    o.points.push(at(0.0, 1.0));
    for i in 0..8 {
        let a = i as f64 * step;
        o.points.push(at(a + step / 2.0, k));
        o.points.push(at(a + step, 1.0));
        verbs.push(Verb::Quad);
    }
    verbs.push(Verb::Close);
    o.contours.push(Contour { part, verbs, first_point: first, point_count: 17 });
}

/// Appends a polygon contour.
pub fn polygon(o: &mut Outline, part: u32, pts: &[(f64, f64)]) {
    let first = o.points.len() as u32;
    o.points.extend(pts.iter().map(|&(x, y)| Point::new(x, y)));
    let mut verbs = vec![Verb::Move];
    verbs.extend(std::iter::repeat_n(Verb::Line, pts.len() - 1));
    verbs.push(Verb::Close);
    o.contours.push(Contour { part, verbs, first_point: first, point_count: pts.len() as u32 });
}

pub fn part(text: &str, fill: Option<[u8; 4]>) -> Part {
    Part { text: text.into(), cluster: 0, line: 0, glyph_id: None, fill, ..Part::default() }
}

/// "OIO·" in a 480×200 box: rings (with holes), a bar and a dot; glyph-like quads.
pub fn text_outline(colors: bool) -> Outline {
    let mut o = Outline::default();
    let fills: [Option<[u8; 4]>; 4] = if colors {
        [Some([220, 40, 60, 255]), Some([30, 120, 200, 255]), Some([250, 170, 20, 255]), None]
    } else {
        [None; 4]
    };
    for (i, f) in fills.iter().enumerate() {
        o.parts.push(part(["O", "I", "O", "."][i], *f));
    }
    ellipse(&mut o, 0, Point::new(80.0, 100.0), 70.0, 90.0, true);
    ellipse(&mut o, 0, Point::new(80.0, 100.0), 40.0, 60.0, false);
    polygon(&mut o, 1, &[(180.0, 10.0), (220.0, 10.0), (220.0, 190.0), (180.0, 190.0)]);
    ellipse(&mut o, 2, Point::new(320.0, 100.0), 70.0, 90.0, true);
    ellipse(&mut o, 2, Point::new(320.0, 100.0), 40.0, 60.0, false);
    ellipse(&mut o, 3, Point::new(440.0, 170.0), 20.0, 20.0, true);
    o.layout_box = Rect::new(0.0, 0.0, 480.0, 200.0);
    o
}

/// `frames` frames of a wobble: each point moves on a small circle, phase by x.
pub fn wobble(outline: Outline, frames: usize) -> Animation {
    let fs = (0..frames)
        .map(|f| {
            let t = f as f64 / frames.max(1) as f64 * std::f64::consts::TAU;
            outline
                .points
                .iter()
                .map(|p| Point::new(p.x + 8.0 * (t + p.x / 60.0).sin(), p.y + 10.0 * (t + p.x / 80.0).cos()))
                .collect()
        })
        .collect();
    Animation { outline, frames: fs, delays_ms: vec![80; frames] }
}
