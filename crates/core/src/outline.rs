//! Vector outlines as a flat list of control points plus the commands that join them.
//!
//! Deformation moves points and never touches commands, so quadratic and cubic segments
//! stay what they are and every frame shares one topology.

use kurbo::{BezPath, Point, Rect};

/// Most pieces one segment is split into by [`Outline::densified`], so that a tiny
/// length cannot blow the point count up.
pub const MAX_SPLIT: usize = 256;
use serde::{Deserialize, Serialize};

/// A path command. Each consumes the next points of its contour in order:
/// `Move` and `Line` one, `Quad` two (control, end), `Cubic` three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verb {
    /// Starts a contour at the next point.
    Move,
    /// A straight segment to the next point.
    Line,
    /// A quadratic Bézier: one control point, then the end point.
    Quad,
    /// A cubic Bézier: two control points, then the end point.
    Cubic,
    /// Closes the contour back to its first point (takes no point).
    Close,
}

impl Verb {
    /// The command's SVG path letter: `M`, `L`, `Q`, `C` or `Z` (how the server's previews
    /// and the wasm engine spell a contour's verbs for the browser).
    pub fn letter(self) -> char {
        match self {
            Verb::Move => 'M',
            Verb::Line => 'L',
            Verb::Quad => 'Q',
            Verb::Cubic => 'C',
            Verb::Close => 'Z',
        }
    }

    /// How many points the command consumes.
    pub fn arity(self) -> usize {
        match self {
            Verb::Move | Verb::Line => 1,
            Verb::Quad => 2,
            Verb::Cubic => 3,
            Verb::Close => 0,
        }
    }
}

/// One closed (or open) contour: a run of verbs and the points they consume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contour {
    /// Index of the [`Part`] (glyph or SVG path) this contour belongs to.
    pub part: u32,
    /// The contour's path commands, in order; each takes its points from `first_point` on.
    pub verbs: Vec<Verb>,
    /// First point of this contour in [`Outline::points`].
    pub first_point: u32,
    /// Number of points this contour consumes.
    pub point_count: u32,
}

/// A unit that is filled as one: a glyph of the text, or a path of an SVG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// The text this glyph shows (its cluster), empty for non-text shapes.
    pub text: String,
    /// Byte offset of the cluster in the input text.
    pub cluster: u32,
    /// Line number, from 0.
    pub line: u32,
    /// Glyph id in its font, when a glyph.
    pub glyph_id: Option<u16>,
    /// Fill colour as RGBA, or `None` for the animation's default colour.
    pub fill: Option<[u8; 4]>,
    /// Whether the part is filled at all: SVG `fill="none"` clears it. Files written before
    /// strokes existed lack the field and are filled.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub filled: bool,
    /// Which points count as inside when filling.
    #[serde(default, skip_serializing_if = "FillRule::is_nonzero")]
    pub fill_rule: FillRule,
    /// An outline drawn over the fill, as SVG paths have.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<Stroke>,
}

impl Default for Part {
    /// A filled part in the default colour with no text and no stroke.
    fn default() -> Self {
        Part {
            text: String::new(),
            cluster: 0,
            line: 0,
            glyph_id: None,
            fill: None,
            filled: true,
            fill_rule: FillRule::NonZero,
            stroke: None,
        }
    }
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// The fill rule of a part (SVG `fill-rule`). Glyphs use nonzero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FillRule {
    /// Nonzero winding (SVG's default, and every glyph's).
    #[default]
    NonZero,
    /// Even-odd.
    EvenOdd,
}

impl FillRule {
    fn is_nonzero(&self) -> bool {
        *self == FillRule::NonZero
    }
}

/// How a stroke's segments meet (SVG `stroke-linejoin`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineJoin {
    /// Sharp corners, bevelled past the miter limit (SVG's default).
    #[default]
    Miter,
    /// Rounded corners.
    Round,
    /// Corners cut off flat.
    Bevel,
}

/// How a stroke's open ends look (SVG `stroke-linecap`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineCap {
    /// Ends flat at the path's end (SVG's default).
    #[default]
    Butt,
    /// Ends with a half circle.
    Round,
    /// Ends with a half square past the path's end.
    Square,
}

/// A part's stroke. The width is in outline units and stays the same on every frame:
/// deformation moves the path, not the pen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stroke {
    /// Colour as RGBA, or `None` for the animation's default colour.
    #[serde(default)]
    pub color: Option<[u8; 4]>,
    /// Pen width in outline units.
    pub width: f64,
    /// How corners are drawn.
    #[serde(default)]
    pub join: LineJoin,
    /// How open ends are drawn.
    #[serde(default)]
    pub cap: LineCap,
    /// SVG's `stroke-miterlimit`: miter joins longer than this many widths are bevelled.
    #[serde(default = "default_miter_limit")]
    pub miter_limit: f64,
}

impl Stroke {
    /// A solid stroke with SVG's default joins and caps (miter, butt, limit 4).
    pub fn new(color: Option<[u8; 4]>, width: f64) -> Self {
        Stroke { color, width, join: LineJoin::Miter, cap: LineCap::Butt, miter_limit: 4.0 }
    }
}

fn default_miter_limit() -> f64 {
    4.0
}

/// Control points and topology of a whole text (or shape), in output units:
/// x right, y down, origin at the top left of the layout box.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Outline {
    /// Every control point at rest, in outline units; contours index into it.
    pub points: Vec<Point>,
    /// The contours, each a run of `points` with its verbs.
    pub contours: Vec<Contour>,
    /// The parts (a glyph or an SVG path each) with their fill and stroke.
    pub parts: Vec<Part>,
    /// The layout box: the advance box of the shaped text (ascender to descender).
    pub layout_box: Rect,
}

impl Outline {
    /// Number of control points M.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the outline has no control points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The part (glyph) each point belongs to.
    pub fn point_parts(&self) -> Vec<u32> {
        let mut out = vec![0; self.points.len()];
        for c in &self.contours {
            let s = c.first_point as usize;
            out[s..s + c.point_count as usize].fill(c.part);
        }
        out
    }

    /// The contour each point belongs to.
    pub fn point_contours(&self) -> Vec<u32> {
        let mut out = vec![0; self.points.len()];
        for (i, c) in self.contours.iter().enumerate() {
            let s = c.first_point as usize;
            out[s..s + c.point_count as usize].fill(i as u32);
        }
        out
    }

    /// Tight bounding box of the given positions (the control polygon's box, which
    /// contains the curves).
    pub fn bounds_of(points: &[Point]) -> Rect {
        let mut it = points.iter();
        let Some(first) = it.next() else {
            return Rect::ZERO;
        };
        let mut r = Rect::from_points(*first, *first);
        for p in it {
            r = r.union_pt(*p);
        }
        r
    }

    /// Checks that every contour's verbs consume exactly its points and that indices
    /// are in range.
    pub fn validate(&self) -> Result<(), crate::CoreError> {
        use crate::error::OutlineError;
        let err = |e: OutlineError| Err(crate::CoreError::InvalidOutline(e));
        for (i, c) in self.contours.iter().enumerate() {
            let need: usize = c.verbs.iter().map(|v| v.arity()).sum();
            if need != c.point_count as usize {
                return err(OutlineError::VerbArity { contour: i, points: c.point_count as usize, needed: need });
            }
            if c.first_point as usize + c.point_count as usize > self.points.len() {
                return err(OutlineError::PastPoints { contour: i });
            }
            if c.part as usize >= self.parts.len() {
                return err(OutlineError::MissingPart { contour: i, part: c.part as usize, parts: self.parts.len() });
            }
            if c.verbs.first().is_some_and(|v| *v != Verb::Move) {
                return err(OutlineError::NoMove { contour: i });
            }
        }
        for (i, p) in self.parts.iter().enumerate() {
            if let Some(s) = &p.stroke {
                if !(s.width.is_finite() && s.width >= 0.0 && s.miter_limit.is_finite() && s.miter_limit >= 1.0) {
                    return err(OutlineError::Stroke { part: i, width: s.width, miter_limit: s.miter_limit });
                }
            }
        }
        if self.points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
            return err(OutlineError::NotFinite);
        }
        Ok(())
    }

    /// The path of one contour with the given point positions (same length as `points`).
    pub fn contour_path(&self, contour: usize, positions: &[Point]) -> BezPath {
        let c = &self.contours[contour];
        let mut path = BezPath::new();
        let mut k = c.first_point as usize;
        for v in &c.verbs {
            match v {
                Verb::Move => path.move_to(positions[k]),
                Verb::Line => path.line_to(positions[k]),
                Verb::Quad => path.quad_to(positions[k], positions[k + 1]),
                Verb::Cubic => path.curve_to(positions[k], positions[k + 1], positions[k + 2]),
                Verb::Close => path.close_path(),
            }
            k += v.arity();
        }
        path
    }

    /// The path of one part (all its contours) with the given positions.
    pub fn part_path(&self, part: usize, positions: &[Point]) -> BezPath {
        let mut path = BezPath::new();
        for (i, c) in self.contours.iter().enumerate() {
            if c.part as usize == part {
                path.extend(self.contour_path(i, positions));
            }
        }
        path
    }

    /// The whole outline as one path with the given positions.
    pub fn path(&self, positions: &[Point]) -> BezPath {
        let mut path = BezPath::new();
        for i in 0..self.contours.len() {
            path.extend(self.contour_path(i, positions));
        }
        path
    }

    /// The height of one line of text: the layout box's height per line (the last
    /// part's line number + 1), or the points' box height without a layout box.
    pub fn line_height(&self) -> f64 {
        let lines = self.parts.iter().map(|p| p.line).max().map_or(1, |l| l as usize + 1);
        let h = self.layout_box.height() / lines as f64;
        if h.is_normal() {
            h
        } else {
            Outline::bounds_of(&self.points).height()
        }
    }

    /// The same outline with extra points, so that no segment's control polygon is
    /// longer than `max_len` (up to [`MAX_SPLIT`] pieces a segment).
    ///
    /// Segments are split exactly, by de Casteljau at uniform parameter steps: a line
    /// becomes lines, a quadratic quadratics and a cubic cubics, so the rest shape is
    /// unchanged. A long implicit closing line gets explicit lines before its `Close`.
    /// Contours keep their part and order. `max_len` ≤ 0 or not finite returns a copy.
    pub fn densified(&self, max_len: f64) -> Outline {
        if !(max_len.is_finite() && max_len > 0.0) {
            return self.clone();
        }
        let mut out = Outline {
            points: Vec::with_capacity(self.points.len() * 2),
            contours: Vec::new(),
            parts: self.parts.clone(),
            layout_box: self.layout_box,
        };
        for c in &self.contours {
            let first_point = out.points.len() as u32;
            let mut verbs = Vec::with_capacity(c.verbs.len());
            let mut k = c.first_point as usize;
            let (mut start, mut cur) = (Point::ZERO, Point::ZERO);
            for &v in &c.verbs {
                let pts = &self.points[k..k + v.arity()];
                k += v.arity();
                match v {
                    Verb::Move => {
                        start = pts[0];
                        cur = pts[0];
                        out.points.push(pts[0]);
                        verbs.push(Verb::Move);
                    }
                    Verb::Close => {
                        // The closing line runs from the last point back to the start.
                        let n = split_count(&[cur, start], max_len);
                        for i in 1..n {
                            out.points.push(cur.lerp(start, i as f64 / n as f64));
                            verbs.push(Verb::Line);
                        }
                        cur = start;
                        verbs.push(Verb::Close);
                    }
                    _ => {
                        let mut ctrl = [cur; 4];
                        ctrl[1..=pts.len()].copy_from_slice(pts);
                        let ctrl = &ctrl[..=pts.len()];
                        let n = split_count(ctrl, max_len);
                        for i in 0..n {
                            let (t0, t1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                            let piece = sub_bezier(ctrl, t0, t1);
                            let d = ctrl.len() - 1;
                            out.points.extend_from_slice(&piece[1..d]);
                            // The last piece ends exactly on the original end point.
                            out.points.push(if i + 1 == n { ctrl[d] } else { piece[d] });
                            verbs.push(v);
                        }
                        cur = ctrl[ctrl.len() - 1];
                    }
                }
            }
            let point_count = out.points.len() as u32 - first_point;
            out.contours.push(Contour { part: c.part, verbs, first_point, point_count });
        }
        out
    }

    /// Moves every point by `d`, layout box included.
    pub fn translate(&mut self, d: kurbo::Vec2) {
        for p in &mut self.points {
            *p += d;
        }
        self.layout_box = self.layout_box + d;
    }
}

/// Length of a control polygon.
fn polygon_len(ctrl: &[Point]) -> f64 {
    ctrl.windows(2).map(|w| (w[1] - w[0]).hypot()).sum()
}

/// The Bézier `ctrl` restricted to `[t0, t1]`, by de Casteljau on the blossom:
/// control point q of the piece is the blossom at (t0 × (d − q), t1 × q).
fn sub_bezier(ctrl: &[Point], t0: f64, t1: f64) -> [Point; 4] {
    let d = ctrl.len() - 1;
    let mut out = [Point::ZERO; 4];
    for (q, o) in out.iter_mut().enumerate().take(d + 1) {
        let mut work = [Point::ZERO; 4];
        work[..=d].copy_from_slice(ctrl);
        for level in 0..d {
            let t = if level < d - q { t0 } else { t1 };
            for i in 0..d - level {
                work[i] = work[i].lerp(work[i + 1], t);
            }
        }
        *o = work[0];
    }
    out
}

/// How many uniform parameter pieces keep every piece's control polygon within
/// `max_len`: a first guess from the whole polygon, raised until every piece fits
/// (a piece's polygon shrinks towards its arc length as pieces get shorter).
fn split_count(ctrl: &[Point], max_len: f64) -> usize {
    let total = polygon_len(ctrl);
    if !total.is_finite() || total <= max_len {
        return 1;
    }
    let fits = |n: usize| {
        (0..n).all(|i| {
            let piece = sub_bezier(ctrl, i as f64 / n as f64, (i + 1) as f64 / n as f64);
            polygon_len(&piece[..ctrl.len()]) <= max_len
        })
    };
    let mut n = ((total / max_len).ceil() as usize).clamp(1, MAX_SPLIT);
    while n < MAX_SPLIT && !fits(n) {
        n = (n + n.div_ceil(8)).min(MAX_SPLIT);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{ParamCurve, PathSeg};

    fn part(text: &str) -> Part {
        Part { text: text.into(), ..Default::default() }
    }

    /// Two parts: an "I"-like box of four lines (closed by `Close` alone), and a
    /// contour of a quadratic and a cubic that closes on its start point, plus an
    /// open contour.
    fn sample() -> Outline {
        let p = Point::new;
        let points = vec![
            p(0.0, 0.0),
            p(20.0, 0.0),
            p(20.0, 100.0),
            p(0.0, 100.0),
            p(40.0, 50.0),
            p(60.0, -10.0),
            p(90.0, 50.0),
            p(95.0, 80.0),
            p(50.0, 120.0),
            p(40.0, 50.0),
            p(100.0, 0.0),
            p(130.0, 45.0),
        ];
        let contours = vec![
            Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Close],
                first_point: 0,
                point_count: 4,
            },
            Contour {
                part: 1,
                verbs: vec![Verb::Move, Verb::Quad, Verb::Cubic, Verb::Close],
                first_point: 4,
                point_count: 6,
            },
            Contour { part: 1, verbs: vec![Verb::Move, Verb::Line], first_point: 10, point_count: 2 },
        ];
        Outline { points, contours, parts: vec![part("I"), part("o")], layout_box: Rect::new(0.0, 0.0, 130.0, 120.0) }
    }

    fn segs(o: &Outline, c: usize) -> Vec<PathSeg> {
        o.contour_path(c, &o.points).segments().collect()
    }

    fn ctrl_len(s: &PathSeg) -> f64 {
        match *s {
            PathSeg::Line(l) => (l.p1 - l.p0).hypot(),
            PathSeg::Quad(q) => (q.p1 - q.p0).hypot() + (q.p2 - q.p1).hypot(),
            PathSeg::Cubic(c) => (c.p1 - c.p0).hypot() + (c.p2 - c.p1).hypot() + (c.p3 - c.p2).hypot(),
        }
    }

    #[test]
    fn densified_keeps_the_shape_exactly() {
        let o = sample();
        for max_len in [7.5, 13.0, 40.0, 1000.0] {
            let d = o.densified(max_len);
            d.validate().unwrap();
            assert_eq!(d.contours.len(), o.contours.len());
            assert_eq!(d.parts, o.parts);
            for (c, (a, b)) in o.contours.iter().zip(&d.contours).enumerate() {
                assert_eq!(a.part, b.part);
                assert_eq!(a.verbs.last(), b.verbs.last());
                // Every densified segment lies on one original segment at a uniform
                // parameter step: walk both in order and sample both at many t.
                let (orig, dense) = (segs(&o, c), segs(&d, c));
                assert!(dense.iter().all(|s| ctrl_len(s) <= max_len), "max_len {max_len}, contour {c}");
                let mut k = 0;
                for s in &orig {
                    let mut n = 0;
                    while (dense[k + n].end() - s.end()).hypot() > 1e-9 {
                        n += 1;
                    }
                    n += 1;
                    for i in 0..n {
                        let piece = &dense[k + i];
                        assert_eq!(std::mem::discriminant(piece), std::mem::discriminant(s), "same kind of curve");
                        for step in 0..=64 {
                            let u = step as f64 / 64.0;
                            let err = (piece.eval(u) - s.eval((i as f64 + u) / n as f64)).hypot();
                            assert!(err < 1e-9, "max_len {max_len}, contour {c}: {err}");
                        }
                    }
                    k += n;
                }
                assert_eq!(k, dense.len());
            }
            if max_len < 100.0 {
                assert!(d.len() > o.len());
            }
        }
        // Off, and nonsense lengths, give a copy.
        for off in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(o.densified(off), o);
        }
    }

    #[test]
    fn densified_point_count_is_bounded() {
        let o = sample();
        let d = o.densified(1e-9);
        d.validate().unwrap();
        // Each of the 8 drawn segments (closing lines included) at most MAX_SPLIT pieces.
        assert!(d.len() <= o.len() + 8 * MAX_SPLIT * 3, "{}", d.len());
    }

    #[test]
    fn line_height_is_the_layout_box_per_line() {
        let mut o = sample();
        assert_eq!(o.line_height(), 120.0);
        o.parts[1].line = 1;
        assert_eq!(o.line_height(), 60.0);
    }
}
