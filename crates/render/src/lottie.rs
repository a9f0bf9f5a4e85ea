use serde_json::{json, Map, Value};
use wakey_core::{Animation, Point, Verb};

use crate::frames::Zipper;
use crate::{check_animated, effective_delays, Background, Canvas, RenderError, Style};

/// Encodes a Lottie (Bodymovin 5.x) animation: one shape layer per part (glyph), holding one
/// path per contour, a fill in the part's colour (when filled) and its stroke (if any), over a solid background layer
/// (none when transparent). No text layers, so no fonts are needed to play it.
///
/// Each path is animated with one hold keyframe per frame and has the same vertex count in
/// every keyframe (a vertex per segment end, topology from the outline, never from the
/// positions). Quadratic segments become the exactly equal cubic
/// (`c1 = p0 + 2/3 (q − p0)`, `c2 = p1 + 2/3 (q − p1)`), lines cubics with zero tangents.
///
/// Timing: the frame rate is `1000 / g` where `g` is the gcd of the frame delays (in ms) and
/// 1000, so that every delay is a whole number of Lottie frames and `fr` is an integer:
/// 100 ms frames give `fr = 10`, 80 ms frames `fr = 25`. Coordinates are canvas pixels with
/// 3 decimals.
pub fn encode_lottie(
    anim: &Animation,
    style: &Style,
    canvas: &Canvas,
    title: &str,
) -> Result<String, RenderError> {
    check_animated(anim)?;
    let delays = effective_delays(anim);
    let g = delays.iter().fold(1000u64, |g, &d| gcd(g, d as u64));
    let fr = 1000 / g;
    // Start of each frame, in Lottie frames.
    let mut starts = Vec::with_capacity(delays.len());
    let mut t = 0u64;
    for &d in &delays {
        starts.push(t);
        t += d as u64 / g;
    }
    let op = t;
    let (w, h) = (canvas.width, canvas.height);

    let mut layers = Vec::new();
    // Lottie draws the first layer on top; parts paint in order, so the last part comes first.
    let parts: Vec<usize> = (0..anim.outline.parts.len())
        .filter(|&i| anim.outline.contours.iter().any(|c| c.part as usize == i))
        .collect();
    for &part in parts.iter().rev() {
        let mut items: Vec<Value> = anim
            .outline
            .contours
            .iter()
            .enumerate()
            .filter(|(_, c)| c.part as usize == part)
            .flat_map(|(ci, _)| contour_shapes(anim, ci, canvas, &starts))
            .collect();
        let p = &anim.outline.parts[part];
        // Earlier items paint on top, so the stroke comes before the fill.
        if let Some(st) = p.stroke.filter(|st| st.width > 0.0) {
            use wakey_core::{LineCap, LineJoin};
            let [r, gr, b, a] = st.color.unwrap_or(style.color);
            let lc = match st.cap {
                LineCap::Butt => 1,
                LineCap::Round => 2,
                LineCap::Square => 3,
            };
            let lj = match st.join {
                LineJoin::Miter => 1,
                LineJoin::Round => 2,
                LineJoin::Bevel => 3,
            };
            items.push(json!({
                "ty": "st", "nm": "Stroke", "lc": lc, "lj": lj, "ml": round(st.miter_limit, 3),
                "c": {"a": 0, "k": [unit(r), unit(gr), unit(b), 1]},
                "o": {"a": 0, "k": round(a as f64 * 100.0 / 255.0, 2)},
                "w": {"a": 0, "k": round(st.width * canvas.scale, 3)},
            }));
        }
        if p.filled {
            let [r, gr, b, a] = p.fill.unwrap_or(style.color);
            let rule = if p.fill_rule == wakey_core::FillRule::EvenOdd { 2 } else { 1 };
            items.push(json!({
                "ty": "fl", "nm": "Fill", "r": rule,
                "c": {"a": 0, "k": [unit(r), unit(gr), unit(b), 1]},
                "o": {"a": 0, "k": round(a as f64 * 100.0 / 255.0, 2)},
            }));
        }
        items.push(group_transform());
        let name = match anim.outline.parts[part].text.as_str() {
            "" => format!("part {part}"),
            t => t.to_string(),
        };
        layers.push(json!({
            "ddd": 0, "ind": layers.len() + 1, "ty": 4, "nm": name, "sr": 1,
            "ks": layer_transform(json!(100)), "ao": 0,
            "shapes": [{"ty": "gr", "nm": "Glyph", "it": items}],
            "ip": 0, "op": op, "st": 0, "bm": 0,
        }));
    }
    if let Background::Color([r, gr, b, a]) = style.background {
        layers.push(json!({
            "ddd": 0, "ind": layers.len() + 1, "ty": 1, "nm": "Background", "sr": 1,
            "ks": layer_transform(round(a as f64 * 100.0 / 255.0, 2)), "ao": 0,
            "sc": format!("#{r:02x}{gr:02x}{b:02x}"), "sw": w, "sh": h,
            "ip": 0, "op": op, "st": 0, "bm": 0,
        }));
    }
    let doc = json!({
        "v": "5.7.0", "fr": fr, "ip": 0, "op": op, "w": w, "h": h, "nm": title,
        "ddd": 0, "assets": [], "layers": layers,
    });
    serde_json::to_string(&doc).map_err(|e| RenderError::InvalidAnimation(e.to_string()))
}

/// [`encode_lottie`] packaged as dotLottie (`.lottie`): a zip of `manifest.json` (version 1
/// layout, which current players still read, asking for autoplay and looping) and
/// `animations/wakey.json`, deflated (Lottie JSON shrinks about 3×).
pub fn encode_dotlottie(
    anim: &Animation,
    style: &Style,
    canvas: &Canvas,
    title: &str,
) -> Result<Vec<u8>, RenderError> {
    let lottie = encode_lottie(anim, style, canvas, title)?;
    let manifest = json!({
        "version": "1.0",
        "generator": "wakey",
        "author": "",
        "revision": 1,
        "animations": [{
            "id": "wakey", "speed": 1, "loop": true, "autoplay": true,
            "direction": 1, "playMode": "normal",
        }],
    });
    let mut zip = Zipper::new();
    zip.add("manifest.json", manifest.to_string().as_bytes(), true)?;
    zip.add("animations/wakey.json", lottie.as_bytes(), true)?;
    zip.finish()
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// `v` rounded to `decimals`, as an integer when whole (shorter JSON).
fn round(v: f64, decimals: i32) -> Value {
    let m = 10f64.powi(decimals);
    let r = (v * m).round() / m;
    if r == r.trunc() && r.abs() < 1e15 {
        json!(r as i64)
    } else {
        json!(r)
    }
}

fn unit(c: u8) -> Value {
    round(c as f64 / 255.0, 4)
}

fn xy(p: Point) -> Value {
    json!([round(p.x, 3), round(p.y, 3)])
}

fn static_value(k: Value) -> Value {
    json!({"a": 0, "k": k})
}

fn layer_transform(opacity: Value) -> Value {
    json!({
        "o": static_value(opacity), "r": static_value(json!(0)),
        "p": static_value(json!([0, 0, 0])), "a": static_value(json!([0, 0, 0])),
        "s": static_value(json!([100, 100, 100])),
    })
}

fn group_transform() -> Value {
    json!({
        "ty": "tr", "nm": "Transform",
        "p": static_value(json!([0, 0])), "a": static_value(json!([0, 0])),
        "s": static_value(json!([100, 100])), "r": static_value(json!(0)),
        "o": static_value(json!(100)), "sk": static_value(json!(0)), "sa": static_value(json!(0)),
    })
}

/// One Lottie path: vertices and their in/out tangents relative to the vertex.
#[derive(Default)]
struct LPath {
    closed: bool,
    v: Vec<Point>,
    i: Vec<Point>,
    o: Vec<Point>,
}

impl LPath {
    fn to_json(&self) -> Value {
        let pts = |ps: &[Point]| Value::Array(ps.iter().map(|&p| xy(p)).collect());
        json!({"c": self.closed, "v": pts(&self.v), "i": pts(&self.i), "o": pts(&self.o)})
    }
}

/// The subpaths of contour `ci` at `positions`, in pixels. Which verbs make vertices depends
/// only on the contour, so the count is the same for every frame.
fn contour_paths(anim: &Animation, ci: usize, positions: &[Point], canvas: &Canvas) -> Vec<LPath> {
    let c = &anim.outline.contours[ci];
    let px = |k: usize| canvas.to_pixel(positions[k]);
    let zero = Point::ZERO;
    let mut out: Vec<LPath> = Vec::new();
    let mut k = c.first_point as usize;
    for verb in &c.verbs {
        match verb {
            Verb::Move => out.push(LPath {
                v: vec![px(k)],
                i: vec![zero],
                o: vec![zero],
                closed: false,
            }),
            Verb::Close => {
                if let Some(p) = out.last_mut() {
                    p.closed = true;
                }
            }
            // Validation makes every contour start with a move, so a path is always open here.
            seg => {
                if let Some(path) = out.last_mut() {
                    let p0 = path.v.last().copied().unwrap_or(zero);
                    let (o, i, p1) = match seg {
                        Verb::Line => (zero, zero, px(k)),
                        Verb::Quad => {
                            let (q, p1) = (px(k), px(k + 1));
                            (lerp_rel(p0, q), lerp_rel(p1, q), p1)
                        }
                        _ => {
                            let (c1, c2, p1) = (px(k), px(k + 1), px(k + 2));
                            (rel(p0, c1), rel(p1, c2), p1)
                        }
                    };
                    if let Some(last) = path.o.last_mut() {
                        *last = o;
                    }
                    path.v.push(p1);
                    path.i.push(i);
                    path.o.push(zero);
                }
            }
        }
        k += verb.arity();
    }
    out.retain(|p| !p.v.is_empty());
    out
}

/// `b − a` as a point (a tangent relative to its vertex).
fn rel(a: Point, b: Point) -> Point {
    Point::new(b.x - a.x, b.y - a.y)
}

/// The tangent of an exact quadratic-to-cubic conversion: 2/3 of the way from `p` to `q`.
fn lerp_rel(p: Point, q: Point) -> Point {
    Point::new((q.x - p.x) * 2.0 / 3.0, (q.y - p.y) * 2.0 / 3.0)
}

/// The `sh` shape items of contour `ci`: static when it never moves, else one hold keyframe
/// per frame.
fn contour_shapes(anim: &Animation, ci: usize, canvas: &Canvas, starts: &[u64]) -> Vec<Value> {
    // frames × subpaths, as JSON.
    let per_frame: Vec<Vec<Value>> = anim
        .frames
        .iter()
        .map(|f| {
            contour_paths(anim, ci, f, canvas)
                .iter()
                .map(LPath::to_json)
                .collect()
        })
        .collect();
    let subpaths = per_frame.first().map_or(0, Vec::len);
    (0..subpaths)
        .map(|s| {
            let values: Vec<&Value> = per_frame.iter().map(|f| &f[s]).collect();
            let ks = if values.iter().all(|v| *v == values[0]) {
                static_value(values[0].clone())
            } else {
                let keys: Vec<Value> = values
                    .iter()
                    .zip(starts)
                    .map(|(v, t)| json!({"t": t, "s": [v], "h": 1}))
                    .collect();
                json!({"a": 1, "k": keys})
            };
            let mut m = Map::new();
            m.insert("ty".into(), json!("sh"));
            m.insert("nm".into(), json!(format!("Contour {ci}")));
            m.insert("ks".into(), ks);
            Value::Object(m)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_and_rate() {
        assert_eq!(round(1.0, 3), json!(1));
        assert_eq!(round(1.23456, 3), json!(1.235));
        assert_eq!(gcd(1000, 80), 40);
        assert_eq!([100u64, 100].iter().fold(1000, |g, &d| gcd(g, d)), 100);
    }

    #[test]
    fn quadratic_to_cubic_is_exact() {
        use kurbo::{CubicBez, ParamCurve, QuadBez};
        let (p0, q, p1) = (
            Point::new(1.0, 2.0),
            Point::new(7.5, -3.0),
            Point::new(10.0, 4.0),
        );
        let (o, i) = (lerp_rel(p0, q), lerp_rel(p1, q));
        let c = CubicBez::new(p0, p0 + o.to_vec2(), p1 + i.to_vec2(), p1);
        let quad = QuadBez::new(p0, q, p1);
        for t in [0.0, 0.1, 0.5, 0.9, 1.0] {
            assert!(c.eval(t).distance(quad.eval(t)) < 1e-12, "t = {t}");
        }
    }
}
