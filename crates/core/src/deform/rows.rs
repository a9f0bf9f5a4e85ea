//! Text rows: the glyphs a reader sees side by side, in reading order, and the line they
//! draw on a frame. The line guards (offset, turn, lean) and the spacing guard read them.

use kurbo::{Affine, Point};

use crate::metrics::SimilarityFit;
use crate::Outline;

/// Per text row: (part, rest centre) from left to right, parts with contours only.
pub(crate) type Rows = Vec<Vec<(usize, Point)>>;

/// The rows of `outline`'s text: each layout line split by [`rows_of`]. Parts without
/// text (an SVG's paths) are shapes, not letters on a line.
pub(crate) fn text_rows(outline: &Outline) -> Rows {
    let mut boxes: Vec<Option<kurbo::Rect>> = vec![None; outline.parts.len()];
    for c in &outline.contours {
        let s = c.first_point as usize;
        for &q in &outline.points[s..s + c.point_count as usize] {
            let b = &mut boxes[c.part as usize];
            *b = Some(b.map_or(kurbo::Rect::from_points(q, q), |b| b.union_pt(q)));
        }
    }
    let line_count = outline.parts.iter().map(|p| p.line as usize + 1).max().unwrap_or(0);
    let mut by_line: Vec<Vec<(usize, kurbo::Rect)>> = vec![Vec::new(); line_count];
    for (p, part) in outline.parts.iter().enumerate() {
        // Parts without text (an SVG's paths) are shapes, not letters on a line.
        if let (Some(b), false) = (boxes[p], part.text.trim().is_empty()) {
            by_line[part.line as usize].push((p, b));
        }
    }
    let mut lines = Vec::new();
    for mut line in by_line {
        line.sort_by(|a, b| a.1.center().x.total_cmp(&b.1.center().x));
        lines.extend(rows_of(&line));
    }
    lines
}

/// A row's glyphs that have a fit: (part, rest centre, fit), in reading order.
pub(crate) fn fitted(line: &[(usize, Point)], fits: &[Option<SimilarityFit>]) -> Vec<(usize, Point, Affine)> {
    line.iter().filter_map(|&(p, c)| fits[p].map(|f| (p, c, f.transform))).collect()
}

/// Splits one text line's glyphs (sorted by rest x) into the rows a reader sees: a glyph
/// joins the row whose last glyph it overlaps vertically and follows within a glyph's
/// height, else starts a row. A text line is one row; a word cloud, whose words all come
/// from one-line layouts, is one row per run of words side by side, so no guard reads a
/// line through words stacked above each other.
pub(crate) fn rows_of(line: &[(usize, kurbo::Rect)]) -> Vec<Vec<(usize, Point)>> {
    /// A row's glyphs, the union of their boxes (so an apostrophe does not end a row: the
    /// next letter overlaps the row, not the apostrophe), and its last glyph's box.
    struct Row {
        glyphs: Vec<(usize, Point)>,
        all: kurbo::Rect,
        last: kurbo::Rect,
    }
    let mut rows: Vec<Row> = Vec::new();
    for &(p, b) in line {
        let joins = rows.iter_mut().find(|r| {
            let overlap = b.y1.min(r.all.y1) - b.y0.max(r.all.y0);
            overlap > 0.0 && b.x0 - r.last.x1 <= b.height().max(r.last.height())
        });
        match joins {
            Some(r) => {
                r.glyphs.push((p, b.center()));
                r.all = r.all.union(b);
                r.last = b;
            }
            None => rows.push(Row { glyphs: vec![(p, b.center())], all: b, last: b }),
        }
    }
    rows.into_iter().map(|r| r.glyphs).collect()
}

/// Glyphs on each side of a glyph that draw its line (so a line bends over a long text).
pub(crate) const LINE_WINDOW: usize = 3;

/// For each glyph (rest centre, fit, in reading order), the similarity its line
/// predicts for it: per coefficient (a, b, tx, ty of z ↦ (a + ib) z + t), a Theil–Sen
/// line against rest x through the glyphs of its window: the median of the pairwise
/// slopes, then the median intercept. Robust, so that a glyph that left the line drags
/// neither its own line nor its neighbours' along.
pub(crate) fn robust_lines(glyphs: &[(usize, Point, Affine)]) -> Vec<Affine> {
    /// Glyphs in a window, and pairs of them.
    const WIDTH: usize = 2 * LINE_WINDOW + 1;
    const PAIRS: usize = WIDTH * (WIDTH - 1) / 2;
    let coeffs = |t: &Affine| {
        let c = t.as_coeffs();
        [c[0], c[1], c[4], c[5]]
    };
    let values: Vec<[f64; 4]> = glyphs.iter().map(|g| coeffs(&g.2)).collect();
    let n = glyphs.len();
    let width = WIDTH.min(n);
    // The median of a window's values (a sort of at most PAIRS values on the stack: the
    // same order as a stable sort, as values equal under total_cmp are the same value).
    let median = |v: &mut [f64]| {
        v.sort_unstable_by(f64::total_cmp);
        let m = v.len() / 2;
        if v.len() % 2 == 1 {
            v[m]
        } else {
            0.5 * (v[m - 1] + v[m])
        }
    };
    // Per coefficient, the median pairwise slope of the window starting at `start`. The
    // glyphs near a row's ends share their window (all of a short row's do): its slopes
    // are computed once.
    let slopes_of = |start: usize| -> [f64; 4] {
        std::array::from_fn(|k| {
            let mut slopes = [0.0; PAIRS];
            let mut count = 0;
            for i in start..start + width {
                for j in i + 1..start + width {
                    let dx = glyphs[j].1.x - glyphs[i].1.x;
                    if dx.abs() > 1e-9 {
                        slopes[count] = (values[j][k] - values[i][k]) / dx;
                        count += 1;
                    }
                }
            }
            if count == 0 {
                0.0
            } else {
                median(&mut slopes[..count])
            }
        })
    };
    let mut window: Option<(usize, [f64; 4])> = None;
    (0..n)
        .map(|g| {
            let start = g.saturating_sub(LINE_WINDOW).min(n - width);
            let slopes = match window {
                Some((s, slopes)) if s == start => slopes,
                _ => {
                    let slopes = slopes_of(start);
                    window = Some((start, slopes));
                    slopes
                }
            };
            let x = glyphs[g].1.x;
            let at = |k: usize| {
                let mut icepts = [0.0; WIDTH];
                for (v, i) in icepts.iter_mut().zip(start..start + width) {
                    *v = values[i][k] - slopes[k] * (glyphs[i].1.x - x);
                }
                median(&mut icepts[..width])
            };
            let (a, b) = (at(0), at(1));
            Affine::new([a, b, -b, a, at(2), at(3)])
        })
        .collect()
}
