//! SVG → [`Outline`]: every visible path becomes a part with its fill and stroke, so the
//! pipeline deforms an icon or a drawing the way it deforms glyphs.
//!
//! Parsing is usvg's (resvg's parser), which resolves CSS, `<use>`, transforms and the basic
//! shapes (`rect`, `circle`, `ellipse`, `line`, `polyline`, `polygon`) into absolute paths.
//! What an outline cannot carry is simplified with a warning rather than refused: gradients
//! and patterns become one flat colour, group opacity is multiplied into the colours, clip
//! paths, masks, filters, dashes, images and text are dropped.

use kurbo::{Point, Rect};
use usvg::tiny_skia_path::{PathSegment, Transform};
use wakey_core::{Contour, FillRule, LineCap, LineJoin, Outline, Part, Stroke, Verb};

use crate::ShapeError;

/// Limits and scale for [`svg_outline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvgOptions {
    /// The longer side of the drawing's ink box in output units (pixels at scale 1); 0 keeps
    /// the SVG's own user units.
    pub size: f64,
    /// Larger inputs are refused before parsing.
    pub max_bytes: usize,
    /// More control points than this are refused (every point is solved on every frame).
    pub max_points: usize,
}

impl Default for SvgOptions {
    fn default() -> Self {
        SvgOptions { size: 360.0, max_bytes: 8 * 1024 * 1024, max_points: 50_000 }
    }
}

/// A converted SVG: the outline and what was simplified on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct SvgShape {
    /// One part per visible path, in output units, its ink box's top-left at the origin.
    pub outline: Outline,
    /// One line per kind of simplification (gradient flattened, clip path dropped, ...).
    pub warnings: Vec<String>,
    /// The SVG's own width and height (user units).
    pub size: (f64, f64),
}

/// Converts an SVG document into an outline: one [`Part`] per visible path, in paint order,
/// one contour per subpath, coordinates scaled so that the ink box's longer side is
/// `opts.size` and its top-left corner is at the origin.
///
/// External files (images, fonts) are never read.
pub fn svg_outline(bytes: &[u8], opts: &SvgOptions) -> Result<SvgShape, ShapeError> {
    let err = |m: String| Err(ShapeError::Svg(m));
    if bytes.len() > opts.max_bytes {
        return err(format!("the SVG is {} KB; the limit is {} KB", bytes.len().div_ceil(1024), opts.max_bytes / 1024));
    }
    if !(opts.size.is_finite() && opts.size >= 0.0 && opts.size <= 16384.0) {
        return err(format!("the SVG size must be from 0 to 16384, got {}", opts.size));
    }
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return err("compressed SVG (svgz) is not supported; unzip it first".into());
    }
    if let Some(n) = huge_number(bytes) {
        return err(format!(
            "the SVG has a number too large to draw ({n}); numbers must be within ±{MAX_SVG_NUMBER:e}"
        ));
    }
    // No image is decoded or read from disk: images are left out anyway.
    let options = usvg::Options {
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_data(bytes, &options).map_err(|e| ShapeError::Svg(format!("not a valid SVG: {e}")))?;

    let mut b = Builder { outline: Outline::default(), warnings: Warnings::default(), max_points: opts.max_points };
    b.group(tree.root(), 1.0)?;
    // usvg parses <text> only with its text feature (fonts), which this build leaves out.
    if memfind(bytes, b"<text") {
        b.warnings.text = true;
    }
    let mut outline = b.outline;
    if outline.contours.is_empty() {
        return err("the SVG has no visible paths or shapes to animate (text must be converted to paths)".into());
    }
    // Normalise: top-left of the ink box at the origin, longer side `size`.
    let ink = Outline::bounds_of(&outline.points);
    let long = ink.width().max(ink.height());
    let k = if opts.size > 0.0 && long > 1e-9 { opts.size / long } else { 1.0 };
    for p in &mut outline.points {
        *p = Point::new((p.x - ink.x0) * k, (p.y - ink.y0) * k);
    }
    for part in &mut outline.parts {
        if let Some(s) = &mut part.stroke {
            s.width *= k;
        }
    }
    outline.layout_box = Rect::new(0.0, 0.0, ink.width() * k, ink.height() * k);
    outline.validate()?;
    let size = tree.size();
    Ok(SvgShape { outline, warnings: b.warnings.lines(), size: (size.width() as f64, size.height() as f64) })
}

#[derive(Default)]
struct Warnings {
    gradient: bool,
    pattern: bool,
    clip: bool,
    filter: bool,
    dash: bool,
    image: bool,
    text: bool,
    paint_order: bool,
}

impl Warnings {
    fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut add = |on: bool, s: &str| {
            if on {
                out.push(s.to_string());
            }
        };
        add(self.gradient, "gradients are drawn in one flat colour (the average of their stops)");
        add(self.pattern, "pattern fills are drawn in the default colour");
        add(self.clip, "clip paths and masks are ignored");
        add(self.filter, "filters (blur, shadows, ...) are ignored");
        add(self.dash, "dashed strokes are drawn solid");
        add(self.image, "embedded images are left out");
        add(self.text, "<text> elements are left out; convert text to paths to animate it");
        add(self.paint_order, "strokes painted under their fill are drawn over it");
        out
    }
}

struct Builder {
    outline: Outline,
    warnings: Warnings,
    max_points: usize,
}

impl Builder {
    fn group(&mut self, g: &usvg::Group, opacity: f32) -> Result<(), ShapeError> {
        if g.clip_path().is_some() || g.mask().is_some() {
            self.warnings.clip = true;
        }
        if !g.filters().is_empty() {
            self.warnings.filter = true;
        }
        let opacity = opacity * g.opacity().get();
        for node in g.children() {
            match node {
                usvg::Node::Group(c) => self.group(c, opacity)?,
                usvg::Node::Path(p) => self.path(p, opacity)?,
                usvg::Node::Image(_) => self.warnings.image = true,
                // Only with usvg's text feature, which is off.
                #[allow(unreachable_patterns, reason = "text nodes exist only with usvg's text feature")]
                _ => self.warnings.text = true,
            }
        }
        Ok(())
    }

    fn path(&mut self, p: &usvg::Path, opacity: f32) -> Result<(), ShapeError> {
        if !p.is_visible() || (p.fill().is_none() && p.stroke().is_none()) {
            return Ok(());
        }
        let t = p.abs_transform();
        let part_index = self.outline.parts.len() as u32;
        let mut part = Part { text: String::new(), ..Part::default() };
        match p.fill() {
            Some(f) => {
                part.fill = Some(self.paint(f.paint(), f.opacity().get() * opacity));
                part.fill_rule = match f.rule() {
                    usvg::FillRule::NonZero => FillRule::NonZero,
                    usvg::FillRule::EvenOdd => FillRule::EvenOdd,
                };
            }
            None => part.filled = false,
        }
        if let Some(s) = p.stroke() {
            if s.dasharray().is_some() {
                self.warnings.dash = true;
            }
            if part.filled && p.paint_order() == usvg::PaintOrder::StrokeAndFill {
                self.warnings.paint_order = true;
            }
            // The transform's mean scale: exact for uniform scales, a fair width otherwise.
            let scale = ((t.sx * t.sy - t.kx * t.ky).abs() as f64).sqrt();
            let mut stroke =
                Stroke::new(Some(self.paint(s.paint(), s.opacity().get() * opacity)), s.width().get() as f64 * scale);
            stroke.miter_limit = (s.miterlimit().get() as f64).max(1.0);
            stroke.join = match s.linejoin() {
                usvg::LineJoin::Round => LineJoin::Round,
                usvg::LineJoin::Bevel => LineJoin::Bevel,
                _ => LineJoin::Miter,
            };
            stroke.cap = match s.linecap() {
                usvg::LineCap::Butt => LineCap::Butt,
                usvg::LineCap::Round => LineCap::Round,
                usvg::LineCap::Square => LineCap::Square,
            };
            part.stroke = Some(stroke);
        }
        let before = self.outline.contours.len();
        self.contours(p.data(), t, part_index)?;
        if self.outline.contours.len() > before {
            self.outline.parts.push(part);
        }
        Ok(())
    }

    /// One contour per subpath. A segment right after a close starts a new subpath at the
    /// closed one's start, as SVG says.
    fn contours(&mut self, data: &usvg::tiny_skia_path::Path, t: Transform, part: u32) -> Result<(), ShapeError> {
        let map = |p: usvg::tiny_skia_path::Point| {
            Point::new((t.sx * p.x + t.kx * p.y + t.tx) as f64, (t.ky * p.x + t.sy * p.y + t.ty) as f64)
        };
        let pts = &mut self.outline.points;
        let contours = &mut self.outline.contours;
        let mut current: Option<Contour> = None;
        let mut start = Point::ZERO;
        let mut closed = false;
        let finish = |c: Option<Contour>, contours: &mut Vec<Contour>| {
            // A lone move draws nothing.
            if let Some(c) = c.filter(|c| c.verbs.len() > 1) {
                contours.push(c);
            }
        };
        for seg in data.segments() {
            let (verb, new): (Verb, Vec<Point>) = match seg {
                PathSegment::MoveTo(p) => (Verb::Move, vec![map(p)]),
                PathSegment::LineTo(p) => (Verb::Line, vec![map(p)]),
                PathSegment::QuadTo(c, p) => (Verb::Quad, vec![map(c), map(p)]),
                PathSegment::CubicTo(c1, c2, p) => (Verb::Cubic, vec![map(c1), map(c2), map(p)]),
                PathSegment::Close => (Verb::Close, vec![]),
            };
            if verb == Verb::Move || (closed && verb != Verb::Close) || current.is_none() {
                if let Some(c) = current.take() {
                    // Drop the trailing point count mismatch a lone move would leave.
                    if c.verbs.len() == 1 {
                        pts.truncate(c.first_point as usize);
                    }
                    finish(Some(c), contours);
                }
                let first = pts.len() as u32;
                if verb != Verb::Move {
                    pts.push(start);
                } else {
                    start = new[0];
                }
                current = Some(Contour { part, verbs: vec![Verb::Move], first_point: first, point_count: 1 });
                closed = false;
                if verb == Verb::Move {
                    pts.push(new[0]);
                    continue;
                }
            }
            let c = current.as_mut().expect("a contour is open here");
            if verb == Verb::Close {
                if !closed {
                    c.verbs.push(Verb::Close);
                    closed = true;
                }
                continue;
            }
            c.verbs.push(verb);
            c.point_count += new.len() as u32;
            pts.extend_from_slice(&new);
            if pts.len() > self.max_points {
                return Err(ShapeError::Svg(format!(
                    "the SVG has more than {} control points; simplify it first",
                    self.max_points
                )));
            }
        }
        if let Some(c) = current.take() {
            if c.verbs.len() == 1 {
                pts.truncate(c.first_point as usize);
            }
            finish(Some(c), contours);
        }
        Ok(())
    }

    /// A flat RGBA colour for a paint: gradients give the mean of their stops.
    fn paint(&mut self, paint: &usvg::Paint, opacity: f32) -> [u8; 4] {
        let alpha = |o: f32| (o.clamp(0.0, 1.0) * 255.0).round() as u8;
        match paint {
            usvg::Paint::Color(c) => [c.red, c.green, c.blue, alpha(opacity)],
            usvg::Paint::LinearGradient(g) => {
                self.warnings.gradient = true;
                mean_stop(g.stops(), opacity)
            }
            usvg::Paint::RadialGradient(g) => {
                self.warnings.gradient = true;
                mean_stop(g.stops(), opacity)
            }
            usvg::Paint::Pattern(_) => {
                self.warnings.pattern = true;
                [128, 128, 128, alpha(opacity)]
            }
        }
    }
}

fn mean_stop(stops: &[usvg::Stop], opacity: f32) -> [u8; 4] {
    if stops.is_empty() {
        return [0, 0, 0, 0];
    }
    let n = stops.len() as f32;
    let mut acc = [0f32; 4];
    for s in stops {
        let c = s.color();
        acc[0] += c.red as f32;
        acc[1] += c.green as f32;
        acc[2] += c.blue as f32;
        acc[3] += s.opacity().get();
    }
    [
        (acc[0] / n).round() as u8,
        (acc[1] / n).round() as u8,
        (acc[2] / n).round() as u8,
        ((acc[3] / n) * opacity * 255.0).clamp(0.0, 255.0).round() as u8,
    ]
}

/// Largest magnitude of any number in an SVG. Arcs and curves with coordinates near 1e38
/// make the SVG parser subdivide without end (found by fuzzing: out of memory, or minutes).
pub const MAX_SVG_NUMBER: f64 = 1e7;

/// The first number in `bytes` beyond [`MAX_SVG_NUMBER`], as written. Digits inside words
/// (ids, base64) and after `#` (colours) are not numbers and are skipped.
fn huge_number(bytes: &[u8]) -> Option<String> {
    let mut i = 0;
    while i < bytes.len() {
        let prev = |k: usize| if i >= k { bytes[i - k] } else { b' ' };
        // After a letter only when it is a lone path command ("h999", "10c1e9"), not part of
        // a word ("path123", base64, a hex id such as "wk67c1e11d").
        let after_command =
            b"MmLlHhVvCcSsQqTtAaZz".contains(&prev(1)) && !prev(2).is_ascii_alphabetic() && !in_word(bytes, i);
        let starts = (bytes[i].is_ascii_digit() || bytes[i] == b'.')
            && !(prev(1).is_ascii_digit() || prev(1) == b'#' || prev(1) == b'.')
            && (!prev(1).is_ascii_alphabetic() || after_command);
        if !starts {
            i += 1;
            continue;
        }
        let start = i;
        while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
            i += 1;
        }
        let mant_end = i;
        if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
            let mut j = i + 1;
            if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                j += 1;
            }
            if j < bytes.len() && bytes[j].is_ascii_digit() {
                while j < bytes.len() && bytes[j].is_ascii_digit() {
                    j += 1;
                }
                i = j;
            }
        }
        // "1.2.3" is two numbers in path data: only the part up to a second dot counts.
        let text = &bytes[start..i];
        let first_dot = text.iter().position(|&b| b == b'.');
        let second_dot = first_dot.and_then(|d| text[d + 1..].iter().position(|&b| b == b'.').map(|p| d + 1 + p));
        let text = match second_dot {
            Some(d) if d < mant_end - start => {
                i = start + d;
                &bytes[start..start + d]
            }
            _ => text,
        };
        if let Ok(v) = std::str::from_utf8(text).unwrap_or("").parse::<f64>() {
            if v.is_nan() || v.abs() > MAX_SVG_NUMBER {
                return Some(String::from_utf8_lossy(&text[..text.len().min(40)]).into_owned());
            }
        }
    }
    None
}

/// Whether the run of letters, digits and dots around `i` has a letter that path data
/// cannot hold there (anything but a path command or an exponent's `e`): then it is a word.
fn in_word(bytes: &[u8], i: usize) -> bool {
    let part = |b: &u8| b.is_ascii_alphanumeric() || *b == b'.';
    let start = bytes[..i].iter().rposition(|b| !part(b)).map_or(0, |p| p + 1);
    let end = bytes[i..].iter().position(|b| !part(b)).map_or(bytes.len(), |p| i + p);
    bytes[start..end].iter().any(|b| b.is_ascii_alphabetic() && !b"MmLlHhVvCcSsQqTtAaZzEe".contains(b))
}

fn memfind(hay: &[u8], needle: &[u8]) -> bool {
    hay.windows(needle.len()).any(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(svg: &str) -> SvgShape {
        svg_outline(svg.as_bytes(), &SvgOptions { size: 0.0, ..Default::default() }).unwrap()
    }

    #[test]
    fn rect_circle_and_path_become_parts_with_paint() {
        let s = parse(
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="50">
              <rect x="10" y="10" width="30" height="20" fill="#ff0000"/>
              <circle cx="70" cy="25" r="10" fill="none" stroke="blue" stroke-width="4" stroke-linejoin="round"/>
              <path d="M0 0 L10 0 L10 10 Z M20 20 L30 20 L30 30 Z" fill="lime" fill-rule="evenodd" opacity="0.5"/>
            </svg>"##,
        );
        let o = &s.outline;
        assert_eq!(o.parts.len(), 3);
        assert_eq!(o.parts[0].fill, Some([255, 0, 0, 255]));
        assert!(o.parts[0].filled && o.parts[0].stroke.is_none());
        assert!(!o.parts[1].filled);
        let st = o.parts[1].stroke.unwrap();
        assert_eq!(st.color, Some([0, 0, 255, 255]));
        assert_eq!(st.width, 4.0);
        assert_eq!(st.join, LineJoin::Round);
        assert_eq!(o.parts[2].fill_rule, FillRule::EvenOdd);
        assert_eq!(o.parts[2].fill.unwrap()[3], 128);
        // Two subpaths, two contours.
        assert_eq!(o.contours.iter().filter(|c| c.part == 2).count(), 2);
        o.validate().unwrap();
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }

    #[test]
    fn transforms_are_applied_and_size_normalises() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">
              <g transform="translate(50 20) scale(2)"><rect width="10" height="5" stroke="black" stroke-width="1"/></g>
            </svg>"#;
        let raw = parse(svg);
        let b = Outline::bounds_of(&raw.outline.points);
        assert!((b.width() - 20.0).abs() < 1e-4 && (b.height() - 10.0).abs() < 1e-4, "{b:?}");
        // The stroke scales with the transform.
        assert!((raw.outline.parts[0].stroke.unwrap().width - 2.0).abs() < 1e-4);
        let sized = svg_outline(svg.as_bytes(), &SvgOptions { size: 200.0, ..Default::default() }).unwrap();
        let b = Outline::bounds_of(&sized.outline.points);
        assert!((b.x0).abs() < 1e-9 && (b.y0).abs() < 1e-9);
        assert!((b.width() - 200.0).abs() < 1e-3 && (b.height() - 100.0).abs() < 1e-3, "{b:?}");
        assert!((sized.outline.parts[0].stroke.unwrap().width - 20.0).abs() < 1e-3);
    }

    #[test]
    fn gradients_flatten_with_a_warning() {
        let s = parse(
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">
              <defs><linearGradient id="g"><stop offset="0" stop-color="#000000"/><stop offset="1" stop-color="#ffffff"/></linearGradient></defs>
              <rect width="10" height="10" fill="url(#g)"/>
            </svg>"##,
        );
        let c = s.outline.parts[0].fill.unwrap();
        assert!((126..=129).contains(&c[0]), "{c:?}");
        assert_eq!(s.warnings.len(), 1);
        assert!(s.warnings[0].contains("gradient"));
    }

    #[test]
    fn huge_numbers_are_refused_and_names_colours_and_fractions_are_not() {
        assert_eq!(huge_number(b"M10 10 h9999999999999999999 Z").as_deref(), Some("9999999999999999999"));
        assert_eq!(huge_number(b"A10 1e38 30 1 0 20 40").as_deref(), Some("1e38"));
        assert_eq!(huge_number(b"M.5.5L10000001 0").as_deref(), Some("10000001"));
        assert!(huge_number(b"<path id=\"p123456789012\" fill=\"#99999999\" d=\"M0.123456789012 1e3 L-2.5e6 3\"/>")
            .is_none());
        assert!(huge_number(b"data:image/png;base64,iVBOR12345678901234w0KG").is_none());
        // A hex id (the CSS exporter's class names) is a word, even where "c1e11" in it reads
        // like a curve command and a number; the same in path data still counts.
        assert!(huge_number(b".wk67c1e11d-0{animation:wk67c1e11d-0 1.92s}").is_none());
        assert_eq!(huge_number(b"M10 10c1e11 0 0 0 1 1").as_deref(), Some("1e11"));
        assert_eq!(huge_number(b"M10,10c1e11,0").as_deref(), Some("1e11"));
        let svg = br#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path d="M10 10 A10 1e38 30 1 0 20 40 Z"/></svg>"#;
        let e = svg_outline(svg, &SvgOptions::default()).unwrap_err().to_string();
        assert!(e.contains("too large") && e.contains("1e38"), "{e}");
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let e = |b: &[u8]| svg_outline(b, &SvgOptions::default()).unwrap_err().to_string();
        assert!(e(b"not svg at all").contains("not a valid SVG"));
        assert!(e(b"<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\"><text>hi</text></svg>")
            .contains("no visible paths"));
        assert!(e(&[0x1f, 0x8b, 0, 0]).contains("svgz"));
        let big = vec![b' '; SvgOptions::default().max_bytes + 1];
        assert!(e(&big).contains("limit"));
        let many: String = (0..2000).map(|i| format!("<rect x=\"{i}\" width=\"1\" height=\"1\"/>")).collect();
        let doc = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\">{many}</svg>");
        let small = SvgOptions { max_points: 1000, ..Default::default() };
        assert!(svg_outline(doc.as_bytes(), &small).unwrap_err().to_string().contains("control points"));
    }

    #[test]
    fn open_polyline_keeps_its_stroke() {
        let s = parse(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">
              <polyline points="0,0 5,5 10,0" fill="none" stroke="red" stroke-linecap="round"/>
            </svg>"#,
        );
        let c = &s.outline.contours[0];
        assert!(!c.verbs.contains(&Verb::Close));
        assert_eq!(s.outline.parts[0].stroke.unwrap().cap, LineCap::Round);
    }
}
