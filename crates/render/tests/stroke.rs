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
