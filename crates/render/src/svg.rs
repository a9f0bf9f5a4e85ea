use std::fmt::Write;

use kurbo::PathEl;
use wakey_core::{Animation, Point};

use crate::{check_animation, effective_delays, Background, Canvas, RenderError, Style};

/// One self-contained animated SVG (SMIL): a `<path>` per part whose `d` steps through the
/// frames with `calcMode="discrete"`, timed by the frame delays, looping forever. Path data is
/// in canvas pixels with at most 2 decimals.
pub fn encode_svg(
    anim: &Animation,
    style: &Style,
    canvas: &Canvas,
    title: &str,
) -> Result<String, RenderError> {
    check_animation(anim)?;
    if anim.frames.is_empty() {
        return Err(RenderError::NoFrames);
    }
    let delays = effective_delays(anim);
    let total: u64 = delays.iter().map(|&d| d as u64).sum();
    let mut key_times = String::new();
    let mut t = 0u64;
    for (i, &d) in delays.iter().enumerate() {
        if i > 0 {
            key_times.push(';');
        }
        push_num(&mut key_times, t as f64 / total as f64, 4);
        t += d as u64;
    }
    let mut dur = String::new();
    push_num(&mut dur, total as f64 / 1000.0, 3);

    let mut out = header(style, canvas, title);
    for part in parts_with_contours(anim) {
        let ds: Vec<String> = anim
            .frames
            .iter()
            .map(|f| path_data(anim, part, f, canvas))
            .collect();
        let fill = fill_attrs(anim.outline.parts[part].fill.unwrap_or(style.color));
        if ds.iter().all(|d| *d == ds[0]) {
            let _ = writeln!(out, "<path{fill} d=\"{}\"/>", ds[0]);
            continue;
        }
        let _ = writeln!(
            out,
            "<path{fill} d=\"{}\"><animate attributeName=\"d\" dur=\"{dur}s\" calcMode=\"discrete\" \
             repeatCount=\"indefinite\" keyTimes=\"{key_times}\" values=\"{}\"/></path>",
            ds[0],
            ds.join(";")
        );
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// Frame `frame` as a static SVG.
pub fn svg_frame(
    anim: &Animation,
    frame: usize,
    style: &Style,
    canvas: &Canvas,
    title: &str,
) -> Result<String, RenderError> {
    check_animation(anim)?;
    let positions = anim.frames.get(frame).ok_or(RenderError::FrameOutOfRange {
        index: frame,
        count: anim.frames.len(),
    })?;
    let mut out = header(style, canvas, title);
    for part in parts_with_contours(anim) {
        let fill = fill_attrs(anim.outline.parts[part].fill.unwrap_or(style.color));
        let _ = writeln!(
            out,
            "<path{fill} d=\"{}\"/>",
            path_data(anim, part, positions, canvas)
        );
    }
    out.push_str("</svg>\n");
    Ok(out)
}

fn header(style: &Style, canvas: &Canvas, title: &str) -> String {
    let (w, h) = (canvas.width, canvas.height);
    let title = escape(title);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         role=\"img\" aria-label=\"{title}\">\n<title>{title}</title>\n"
    );
    if let Background::Color(c) = style.background {
        let _ = writeln!(out, "<rect width=\"{w}\" height=\"{h}\"{}/>", fill_attrs(c));
    }
    out
}

fn parts_with_contours(anim: &Animation) -> impl Iterator<Item = usize> + '_ {
    (0..anim.outline.parts.len())
        .filter(|&i| anim.outline.contours.iter().any(|c| c.part as usize == i))
}

fn fill_attrs(c: [u8; 4]) -> String {
    let mut s = format!(" fill=\"#{:02x}{:02x}{:02x}\"", c[0], c[1], c[2]);
    if c[3] < 255 {
        s.push_str(" fill-opacity=\"");
        push_num(&mut s, c[3] as f64 / 255.0, 3);
        s.push('"');
    }
    s
}

fn path_data(anim: &Animation, part: usize, positions: &[Point], canvas: &Canvas) -> String {
    let path = anim.outline.part_path(part, positions);
    let mut d = String::new();
    let pt = |d: &mut String, p: Point| {
        let q = canvas.to_pixel(p);
        push_num(d, q.x, 2);
        d.push(' ');
        push_num(d, q.y, 2);
    };
    for el in path.elements() {
        if !d.is_empty() {
            d.push(' ');
        }
        match *el {
            PathEl::MoveTo(p) => {
                d.push_str("M ");
                pt(&mut d, p);
            }
            PathEl::LineTo(p) => {
                d.push_str("L ");
                pt(&mut d, p);
            }
            PathEl::QuadTo(c, p) => {
                d.push_str("Q ");
                pt(&mut d, c);
                d.push(' ');
                pt(&mut d, p);
            }
            PathEl::CurveTo(c1, c2, p) => {
                d.push_str("C ");
                pt(&mut d, c1);
                d.push(' ');
                pt(&mut d, c2);
                d.push(' ');
                pt(&mut d, p);
            }
            PathEl::ClosePath => d.push('Z'),
        }
    }
    d
}

/// Writes `v` with at most `decimals` decimals, trailing zeros and "-0" dropped.
fn push_num(out: &mut String, v: f64, decimals: usize) {
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        let trimmed = s.trim_end_matches('0').trim_end_matches('.').len();
        s.truncate(trimmed);
    }
    if s == "-0" {
        s = "0".into();
    }
    out.push_str(&s);
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // XML 1.0 forbids most control characters even when escaped.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        let f = |v| {
            let mut s = String::new();
            push_num(&mut s, v, 2);
            s
        };
        assert_eq!(f(1.0), "1");
        assert_eq!(f(1.5), "1.5");
        assert_eq!(f(-0.001), "0");
        assert_eq!(f(2.345_6), "2.35");
    }

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&apos;");
    }
}
