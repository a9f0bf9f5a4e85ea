//! Parts without fill and with strokes (SVG input): every encoder draws what the part asks.

mod common;

use common::{part, polygon, wobble};
use wakey_core::{Animation, LineCap, LineJoin, Outline, Part, Rect, Stroke};
use wakey_render::{encode_lottie, render_frame, svg_frame, Background, Canvas, Style};

/// A 100×100 square outlined by a 10-unit red stroke and not filled.
fn square(filled: bool) -> Animation {
    let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 100.0, 100.0), ..Outline::default() };
    polygon(&mut o, 0, &[(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)]);
    let mut stroke = Stroke::new(Some([255, 0, 0, 255]), 10.0);
    stroke.join = LineJoin::Round;
    stroke.cap = LineCap::Square;
    o.parts.push(Part { filled, stroke: Some(stroke), ..part("", Some([0, 0, 255, 255])) });
    wobble(o, 2)
}

fn style() -> Style {
    Style { color: [0, 0, 0, 255], background: Background::Color([255, 255, 255, 255]) }
}

#[test]
fn raster_strokes_the_edge_and_skips_the_fill() {
    let anim = square(false);
    let canvas = Canvas::fit(&anim, 0.0, 1.0);
    // The canvas holds the stroke's outer half too.
    assert!(canvas.width >= 110 && canvas.height >= 110, "{canvas:?}");
    let img =
        render_frame(&Animation { frames: vec![anim.outline.points.clone()], ..anim.clone() }, 0, &style(), &canvas)
            .unwrap();
    let px = |x: f64, y: f64| {
        let p = canvas.to_pixel(kurbo::Point::new(x, y));
        let i = (p.y as usize * img.width as usize + p.x as usize) * 4;
        [img.data[i], img.data[i + 1], img.data[i + 2]]
    };
    assert_eq!(px(50.0, 50.0), [255, 255, 255], "inside stays background");
    assert_eq!(px(50.0, 1.0), [255, 0, 0], "the top edge is stroked");
    assert_eq!(px(-3.0, 50.0), [255, 0, 0], "the stroke reaches outside the path");

    let filled = square(true);
    let img = render_frame(&Animation { frames: vec![filled.outline.points.clone()], ..filled }, 0, &style(), &canvas)
        .unwrap();
    let i = ((canvas.to_pixel(kurbo::Point::new(50.0, 50.0)).y as usize) * img.width as usize
        + canvas.to_pixel(kurbo::Point::new(50.0, 50.0)).x as usize)
        * 4;
    assert_eq!(&img.data[i..i + 3], &[0, 0, 255], "filled parts still fill");
}

#[test]
fn svg_and_lottie_carry_the_stroke() {
    let anim = square(false);
    let canvas = Canvas::fit(&anim, 0.0, 2.0);
    let svg = svg_frame(&anim, 0, &style(), &canvas, "sq").unwrap();
    assert!(svg.contains("fill=\"none\""), "{svg}");
    assert!(svg.contains("stroke=\"#ff0000\""));
    // Outline units to pixels: 10 × scale 2.
    assert!(svg.contains("stroke-width=\"20\""));
    assert!(svg.contains("stroke-linejoin=\"round\"") && svg.contains("stroke-linecap=\"square\""));

    let lottie: serde_json::Value =
        serde_json::from_str(&encode_lottie(&anim, &style(), &canvas, "sq").unwrap()).unwrap();
    let items = lottie["layers"][0]["shapes"][0]["it"].as_array().unwrap().clone();
    let st = items.iter().find(|i| i["ty"] == "st").expect("a stroke item");
    assert_eq!(st["w"]["k"], serde_json::json!(20));
    assert_eq!(st["lj"], serde_json::json!(2));
    assert_eq!(st["lc"], serde_json::json!(3));
    assert!(!items.iter().any(|i| i["ty"] == "fl"), "no fill item for an unfilled part");
}

#[test]
fn old_part_json_loads_as_filled_without_stroke() {
    let old = r#"{"text":"a","cluster":0,"line":0,"glyph_id":3,"fill":null}"#;
    let p: Part = serde_json::from_str(old).unwrap();
    assert!(p.filled && p.stroke.is_none());
    // And a plain part writes no new fields, so older readers still load it.
    let s = serde_json::to_string(&p).unwrap();
    assert!(!s.contains("filled") && !s.contains("stroke"), "{s}");
    let q = Part { filled: false, stroke: Some(Stroke::new(None, 2.0)), ..p };
    let back: Part = serde_json::from_str(&serde_json::to_string(&q).unwrap()).unwrap();
    assert_eq!(back, q);
}

/// A zigzag of four 10-unit-wide segments with sharp corners (about 41°), open, with the
/// default miter joins (limit 4): each corner's miter reaches 2.85 half-widths past the
/// path, beyond the half width a canvas used to add.
fn zigzag(join: LineJoin, cap: LineCap) -> Animation {
    let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 120.0, 80.0), ..Outline::default() };
    let pts = [(0.0, 80.0), (30.0, 0.0), (60.0, 80.0), (90.0, 0.0), (120.0, 80.0)];
    o.points.extend(pts.iter().map(|&(x, y)| kurbo::Point::new(x, y)));
    let mut verbs = vec![wakey_core::Verb::Move];
    verbs.extend(std::iter::repeat_n(wakey_core::Verb::Line, pts.len() - 1));
    o.contours.push(wakey_core::Contour { part: 0, verbs, first_point: 0, point_count: pts.len() as u32 });
    let mut stroke = Stroke::new(Some([255, 0, 0, 255]), 10.0);
    stroke.join = join;
    stroke.cap = cap;
    o.parts.push(Part { filled: false, stroke: Some(stroke), ..part("", None) });
    wobble(o, 3)
}

/// Stroke pixels on the canvas's outermost row or column: where the stroke was cut off.
fn ink_on_edge(anim: &Animation, canvas: &Canvas) -> usize {
    let mut n = 0;
    for f in 0..anim.frames.len() {
        let img = render_frame(anim, f, &style(), canvas).unwrap();
        let (w, h) = (img.width as usize, img.height as usize);
        for y in 0..h {
            for x in 0..w {
                if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                    let i = (y * w + x) * 4;
                    if img.data[i] > 200 && img.data[i + 1] < 150 {
                        n += 1;
                    }
                }
            }
        }
    }
    n
}

#[test]
fn the_canvas_holds_miter_joins_and_square_caps() {
    // Before the miters were counted, the bottom corners' miters ran off the canvas.
    let anim = zigzag(LineJoin::Miter, LineCap::Butt);
    let canvas = Canvas::fit(&anim, 2.0, 1.0);
    assert_eq!(ink_on_edge(&anim, &canvas), 0, "a miter join is cut off at the edge: {canvas:?}");
    let svg = svg_frame(&anim, 0, &style(), &canvas, "zigzag").unwrap();
    assert!(
        svg.contains(&format!("viewBox=\"0 0 {} {}\"", canvas.width, canvas.height)),
        "the SVG shows the same canvas"
    );
    // The miter reach: 2.85 half-widths (of 5) beyond the 80-unit height plus the wobble.
    let round = Canvas::fit(&zigzag(LineJoin::Round, LineCap::Butt), 2.0, 1.0);
    assert!(
        canvas.height as f64 >= round.height as f64 + 2.0 * (2.85 - 1.0) * 5.0 - 2.0,
        "{canvas:?} against {round:?}"
    );
    // Round joins reach half a width only: no larger canvas than that.
    assert_eq!(ink_on_edge(&zigzag(LineJoin::Round, LineCap::Butt), &round), 0);
    let square = zigzag(LineJoin::Round, LineCap::Square);
    let c = Canvas::fit(&square, 2.0, 1.0);
    assert_eq!(ink_on_edge(&square, &c), 0, "a square cap's corner is cut off");
    // Past the miter limit the corner is bevelled: no reach beyond half a width.
    let mut sharp = zigzag(LineJoin::Miter, LineCap::Butt);
    sharp.outline.parts[0].stroke.as_mut().unwrap().miter_limit = 2.0;
    assert_eq!(Canvas::fit(&sharp, 2.0, 1.0).height, round.height);
    assert_eq!(ink_on_edge(&sharp, &Canvas::fit(&sharp, 2.0, 1.0)), 0);
}
