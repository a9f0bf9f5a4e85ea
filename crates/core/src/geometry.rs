//! Geometry validity of a deformed outline (docs/method.md): contours that cross
//! themselves or each other, turn inside out, or collapse.
//!
//! Curves are flattened at fixed parameters (the same on the rest shape and on every
//! frame), so a frame's polyline is a fixed linear combination of its control points:
//! cheap to evaluate, and a defect is always measured against the same rest polyline.
//! Only changes from the rest shape count: fonts whose contours overlap at rest (many
//! variable and display fonts) are not flagged for what the designer drew.

use std::collections::HashMap;

use kurbo::{ParamCurveNearest, Point};
use serde::{Deserialize, Serialize};

use crate::{Outline, Verb};

/// Pieces a quadratic or cubic segment is flattened into. Eight keeps a bend's
/// sagitta under 1 % of a glyph-sized curve, which is far below what a fold is.
const CURVE_PIECES: usize = 8;

/// A contour whose area falls below this fraction of its rest area has collapsed
/// (a counter closed up, a stroke squashed flat). Same threshold as
/// [`crate::metrics::flipped_contours`].
pub const COLLAPSE_FRACTION: f64 = 0.1;

/// One thing wrong with a frame's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Defect {
    /// Contour `a` crosses contour `b` (`a == b`: itself), which it did not at rest.
    Crossing {
        /// The crossing contour.
        a: u32,
        /// The contour it crosses.
        b: u32,
    },
    /// The contour's signed area changed sign: it turned inside out.
    Flipped {
        /// The contour.
        contour: u32,
    },
    /// The contour's area fell below [`COLLAPSE_FRACTION`] of its rest area.
    Collapsed {
        /// The contour.
        contour: u32,
    },
    /// The contour lay inside contour `of` at rest (a counter in its glyph) and now
    /// lies outside it without crossing it: the hole escaped.
    Escaped {
        /// The counter that escaped.
        contour: u32,
        /// The contour it lay in at rest.
        of: u32,
    },
}

impl Defect {
    /// The contours involved (one or two).
    pub fn contours(&self) -> impl Iterator<Item = u32> {
        let (a, b) = match *self {
            Defect::Crossing { a, b } => (a, Some(b).filter(|&b| b != a)),
            Defect::Flipped { contour } | Defect::Collapsed { contour } => (contour, None),
            Defect::Escaped { contour, of } => (contour, Some(of)),
        };
        std::iter::once(a).chain(b)
    }
}

/// A flattened vertex: a weighted sum of at most four control points, the first `n`
/// terms of `idx` and `w` (the terms of zero weight left out, the others in order).
#[derive(Debug, Clone, Copy)]
struct Sample {
    idx: [u32; 4],
    w: [f64; 4],
    n: u8,
}

impl Sample {
    /// The sample with its terms of zero weight left out (the others kept in order, so
    /// that its point sums the same products in the same order as all four terms with
    /// the zero ones skipped).
    fn compacted(self) -> Sample {
        let mut out = Sample { idx: [0; 4], w: [0.0; 4], n: 0 };
        for k in 0..4 {
            if self.w[k] != 0.0 {
                out.idx[out.n as usize] = self.idx[k];
                out.w[out.n as usize] = self.w[k];
                out.n += 1;
            }
        }
        out
    }
}

#[derive(Debug, Clone)]
struct FlatContour {
    part: u32,
    closed: bool,
    samples: Vec<Sample>,
    rest_area: f64,
}

/// Checks frames of one outline; built once from the rest shape.
#[derive(Debug, Clone)]
pub struct GeometryCheck {
    contours: Vec<FlatContour>,
    /// Contour pairs (a ≤ b) that already cross at rest, with how many times: a
    /// glyph drawn with overlapping strokes (Inter's "w" is one contour crossing
    /// itself) may still fold, which shows as more crossings than it was drawn with.
    rest_crossings: HashMap<(u32, u32), usize>,
    /// Contours grouped by part, for the crossing tests.
    by_part: Vec<Vec<u32>>,
    /// Per part, its (inner, outer) contour pairs where inner lies inside outer at rest.
    nested_by_part: Vec<Vec<(u32, u32)>>,
    /// The largest control point index the samples read.
    max_index: Option<u32>,
}

impl GeometryCheck {
    /// Prepares the checks for `outline`: its rest contours flattened, their rest areas and nesting.
    pub fn new(outline: &Outline) -> Self {
        let contours: Vec<FlatContour> = (0..outline.contours.len()).map(|c| flatten(outline, c)).collect();
        let parts = outline.parts.len().max(contours.iter().map(|c| c.part as usize + 1).max().unwrap_or(0));
        let mut by_part = vec![Vec::new(); parts];
        for (i, c) in contours.iter().enumerate() {
            by_part[c.part as usize].push(i as u32);
        }
        let max_index = contours.iter().flat_map(|c| &c.samples).flat_map(|s| s.idx).max();
        let mut check =
            GeometryCheck { contours, rest_crossings: HashMap::new(), by_part, nested_by_part: Vec::new(), max_index };
        let rest = check.polylines(&outline.points);
        for (i, c) in check.contours.iter_mut().enumerate() {
            c.rest_area = signed_area(&rest[i]);
        }
        check.rest_crossings = check.crossings(&rest);
        let mut nested_by_part = vec![Vec::new(); check.by_part.len()];
        for (members, nested) in check.by_part.iter().zip(&mut nested_by_part) {
            for &a in members {
                for &b in members {
                    let key = (a.min(b), a.max(b));
                    let closed = check.contours[b as usize].closed && !rest[b as usize].is_empty();
                    if a != b && closed && !check.rest_crossings.contains_key(&key) {
                        if let Some(&p) = rest[a as usize].first() {
                            if winding(&rest[b as usize], p) != 0 {
                                nested.push((a, b));
                            }
                        }
                    }
                }
            }
        }
        check.nested_by_part = nested_by_part;
        check
    }

    /// The defects of one frame (control points in outline order), each reported once.
    /// A frame of the wrong length is reported as having none.
    pub fn check(&self, frame: &[Point]) -> Vec<Defect> {
        let all: Vec<u32> = (0..self.by_part.len() as u32).collect();
        self.check_where(frame, &all)
    }

    /// The defects of the parts `parts` of one frame: what [`check`](Self::check) reports
    /// about their contours (every defect lies within one part), at the cost of those
    /// parts alone. A guard that changed a few glyphs re-checks just them.
    pub fn check_parts(&self, frame: &[Point], parts: &[u32]) -> Vec<Defect> {
        let mut want: Vec<u32> = parts.iter().copied().filter(|&p| (p as usize) < self.by_part.len()).collect();
        want.sort_unstable();
        want.dedup();
        self.check_where(frame, &want)
    }

    /// The defects of the parts `parts` (ascending, distinct, in range), at their cost.
    fn check_where(&self, frame: &[Point], parts: &[u32]) -> Vec<Defect> {
        if self.max_index.is_some_and(|n| n as usize >= frame.len()) {
            return Vec::new();
        }
        // The contours looked at, ascending (parts own runs of contours, in any order).
        let mut contours: Vec<u32> = parts.iter().flat_map(|&p| self.by_part[p as usize].iter().copied()).collect();
        contours.sort_unstable();
        let lines: Vec<Vec<Point>> =
            contours.iter().map(|&c| self.polyline(&self.contours[c as usize], frame)).collect();
        let line = |c: u32| contours.binary_search(&c).map_or(&[][..], |k| &lines[k][..]);
        let mut out = Vec::new();
        for (&i, l) in contours.iter().zip(&lines) {
            let c = &self.contours[i as usize];
            if !c.closed || c.rest_area.abs() < 1e-12 {
                continue;
            }
            let a = signed_area(l) * c.rest_area.signum();
            if a < 0.0 {
                out.push(Defect::Flipped { contour: i });
            } else if a < COLLAPSE_FRACTION * c.rest_area.abs() {
                out.push(Defect::Collapsed { contour: i });
            }
        }
        let crossing = self.crossings_where(&line, parts);
        for &p in parts {
            for &(a, b) in &self.nested_by_part[p as usize] {
                let key = (a.min(b), a.max(b));
                if crossing.contains_key(&key) {
                    continue;
                }
                if let Some(&q) = line(a).first() {
                    if winding(line(b), q) == 0 {
                        out.push(Defect::Escaped { contour: a, of: b });
                    }
                }
            }
        }
        let mut pairs: Vec<(u32, u32)> = crossing
            .into_iter()
            .filter(|(p, n)| *n > self.rest_crossings.get(p).copied().unwrap_or(0))
            .map(|(p, _)| p)
            .collect();
        pairs.sort_unstable();
        out.extend(pairs.into_iter().map(|(a, b)| Defect::Crossing { a, b }));
        out
    }

    /// Each part's flattened contours on `frame`, `None` for parts without contours.
    pub fn glyph_shapes(&self, frame: &[Point]) -> Vec<Option<GlyphShape>> {
        let mut lines = self.polylines(frame);
        self.by_part
            .iter()
            .map(|members| {
                // Each contour belongs to one part: its polyline moves, not copies.
                let lines: Vec<Vec<Point>> = members.iter().map(|&c| std::mem::take(&mut lines[c as usize])).collect();
                let mut pts = lines.iter().flatten();
                let first = *pts.next()?;
                let bounds = pts.fold(kurbo::Rect::from_points(first, first), |r, &p| r.union_pt(p));
                Some(GlyphShape { lines, bounds })
            })
            .collect()
    }

    /// One part's flattened contours on `frame` (as [`glyph_shapes`](Self::glyph_shapes)
    /// gives them), `None` for a part without contours or out of range.
    pub fn glyph_shape(&self, frame: &[Point], part: usize) -> Option<GlyphShape> {
        let members = self.by_part.get(part)?;
        let lines: Vec<Vec<Point>> =
            members.iter().map(|&c| self.polyline(&self.contours[c as usize], frame)).collect();
        let mut pts = lines.iter().flatten();
        let first = *pts.next()?;
        let bounds = pts.fold(kurbo::Rect::from_points(first, first), |r, &p| r.union_pt(p));
        Some(GlyphShape { lines, bounds })
    }

    fn polylines(&self, points: &[Point]) -> Vec<Vec<Point>> {
        self.polylines_where(points, &|_| true)
    }

    fn polylines_where(&self, points: &[Point], wanted: &dyn Fn(&FlatContour) -> bool) -> Vec<Vec<Point>> {
        self.contours.iter().map(|c| if wanted(c) { self.polyline(c, points) } else { Vec::new() }).collect()
    }

    /// One contour's polyline on `points`.
    fn polyline(&self, c: &FlatContour, points: &[Point]) -> Vec<Point> {
        c.samples
            .iter()
            .map(|s| {
                let mut p = Point::ZERO;
                for k in 0..s.n as usize {
                    let q = points[s.idx[k] as usize];
                    p.x += s.w[k] * q.x;
                    p.y += s.w[k] * q.y;
                }
                p
            })
            .collect()
    }

    /// Contour pairs (a ≤ b) of one part whose polylines properly cross, with the
    /// number of crossing segment pairs, found by a sweep over the segments' x extents.
    fn crossings(&self, lines: &[Vec<Point>]) -> HashMap<(u32, u32), usize> {
        let all: Vec<u32> = (0..self.by_part.len() as u32).collect();
        self.crossings_where(&|c: u32| &lines[c as usize][..], &all)
    }

    /// [`crossings`](Self::crossings) within the parts `parts`, each contour's polyline
    /// given by `line`.
    fn crossings_where<'a>(&self, line: &dyn Fn(u32) -> &'a [Point], parts: &[u32]) -> HashMap<(u32, u32), usize> {
        let mut found = HashMap::new();
        let mut chains = Chains::default();
        for &part in parts {
            chains.clear();
            for &c in &self.by_part[part as usize] {
                let line = line(c);
                let closed = self.contours[c as usize].closed;
                let count = if closed { line.len() } else { line.len().saturating_sub(1) };
                if line.len() < 2 {
                    continue;
                }
                for i in 0..count {
                    let (p, q) = (line[i], line[if i + 1 == line.len() { 0 } else { i + 1 }]);
                    if p == q {
                        continue;
                    }
                    chains.push(Seg {
                        contour: c,
                        index: i as u32,
                        len: count as u32,
                        closed,
                        p,
                        q,
                        y0: p.y.min(q.y),
                        y1: p.y.max(q.y),
                    });
                }
            }
            chains.pairs(|s, t| {
                // Most pairs met in x lie apart in y: the cheapest test first.
                if s.y1 < t.y0 || t.y1 < s.y0 {
                    return;
                }
                if s.contour == t.contour {
                    // Neighbouring segments share an end point; that is no crossing.
                    let d = s.index.abs_diff(t.index);
                    if d <= 1 || (s.closed && d == s.len - 1) {
                        return;
                    }
                }
                if crosses_properly(s.p, s.q, t.p, t.q) {
                    let key = (s.contour.min(t.contour), s.contour.max(t.contour));
                    *found.entry(key).or_insert(0) += 1;
                }
            });
        }
        found
    }
}

/// One glyph's segments cut into x-monotone chains: runs of consecutive segments of a
/// contour along which x never turns back. Two segments of one such chain cannot cross
/// properly (the chain is the graph of a function of x, and segments that share only an
/// x coordinate meet at most at an end), so only pairs from different chains are tested.
/// Each chain is cut into blocks of [`BLOCK`] consecutive segments with their boxes: for
/// two chains whose boxes meet, only the blocks that meet the other chain's box, and of
/// those the pairs of blocks whose boxes meet, have their segments paired. The cost is
/// about linear in the segments, where pairs of segments met in a grid's cells grow with
/// how many segments share a cell; the blocks skip the runs of a chain that lie beside the
/// other in y (a rough outline's chains are long and meet mostly near their ends).
#[derive(Default)]
struct Chains {
    /// Segments, each with p.x ≤ q.x, chain by chain, each chain's in increasing x.
    segs: Vec<Seg>,
    /// Per chain: its range in `segs`, its box (x0, y0, x1, y1) and its first block.
    chains: Vec<(std::ops::Range<usize>, [f64; 4], usize)>,
    /// Per block of [`BLOCK`] segments of a chain (the last one of a chain maybe fewer),
    /// chain by chain: its box (x0, y0, x1, y1). A chain's blocks have non-decreasing x0
    /// and x1, as its segments have.
    blocks: Vec<[f64; 4]>,
    /// The open chain: its first segment in `segs`, its contour and direction in x.
    open: Option<(usize, u32, f64)>,
    /// The index the next segment of the open chain must have.
    next_index: u32,
    /// Chain indices, sorted by their boxes' left edge for the sweep.
    order: Vec<u32>,
}

/// Segments per block of a chain ([`Chains`]).
const BLOCK: usize = 8;

/// Whether boxes (x0, y0, x1, y1) meet (touching included).
fn boxes_meet(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

impl Chains {
    fn clear(&mut self) {
        self.segs.clear();
        self.chains.clear();
        self.blocks.clear();
        self.open = None;
    }

    /// Adds the next segment of a contour (segments of a contour come in order).
    fn push(&mut self, mut s: Seg) {
        let dx = s.q.x - s.p.x;
        // The chain goes on unless x turns back: dir is −1, 0 (not yet known) or 1, so
        // dir · dx < 0 is (dir > 0 and dx < 0) or (dir < 0 and dx > 0), without branches.
        let extends = self.open.is_some_and(|(_, c, dir)| {
            let turns_back = dir * dx < 0.0;
            c == s.contour && s.index == self.next_index && !turns_back
        });
        if !extends {
            self.close();
            self.open = Some((self.segs.len(), s.contour, 0.0));
        }
        if let Some((_, _, dir)) = &mut self.open {
            if *dir == 0.0 && dx != 0.0 {
                *dir = dx.signum();
            }
        }
        self.next_index = s.index + 1;
        if s.p.x > s.q.x {
            std::mem::swap(&mut s.p, &mut s.q);
        }
        self.segs.push(s);
    }

    /// Ends the open chain: in increasing x, with its blocks and box.
    fn close(&mut self) {
        let Some((start, _, dir)) = self.open.take() else { return };
        let range = start..self.segs.len();
        if dir < 0.0 {
            self.segs[range.clone()].reverse();
        }
        let first_block = self.blocks.len();
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for run in self.segs[range.clone()].chunks(BLOCK) {
            let mut k = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
            for s in run {
                k = [k[0].min(s.p.x), k[1].min(s.y0), k[2].max(s.q.x), k[3].max(s.y1)];
            }
            self.blocks.push(k);
            b = [b[0].min(k[0]), b[1].min(k[1]), b[2].max(k[2]), b[3].max(k[3])];
        }
        self.chains.push((range, b, first_block));
    }

    /// Calls `f` once for every pair of segments from different chains whose x extents
    /// meet (touching included) and whose y extents meet, in either order: every pair
    /// that may cross properly. `f` must not depend on the order of its two segments.
    fn pairs(&mut self, mut f: impl FnMut(&Seg, &Seg)) {
        self.close();
        // The chains by their boxes' left edge, so that each chain meets only those that
        // start before it ends (a rough outline is many short chains, and testing every
        // pair of boxes grew with their square).
        self.order.clear();
        self.order.extend(0..self.chains.len() as u32);
        let chains = &self.chains;
        self.order
            .sort_unstable_by(|&i, &j| chains[i as usize].1[0].total_cmp(&chains[j as usize].1[0]).then(i.cmp(&j)));
        let blocks_of = |k: usize| {
            let (r, _, first) = &chains[k];
            &self.blocks[*first..*first + r.len().div_ceil(BLOCK)]
        };
        for (pos, &k) in self.order.iter().enumerate() {
            let bk = chains[k as usize].1;
            for &m in &self.order[pos + 1..] {
                if chains[m as usize].1[0] > bk[2] {
                    break;
                }
                // Each pair in the order the chains were made, as before the sweep.
                let (k, m) = (k.min(m) as usize, k.max(m) as usize);
                let ((ra, ba, _), (rb, bb, _)) = (&chains[k], &chains[m]);
                if !boxes_meet(ba, bb) {
                    continue;
                }
                let (a, b) = (&self.segs[ra.clone()], &self.segs[rb.clone()]);
                let (blocks_a, blocks_b) = (blocks_of(k), blocks_of(m));
                // A's blocks that meet B's box, each against B's blocks that meet it:
                // blocks' x extents do not decrease along a chain, so each run is found
                // by a binary search and ends at the first block past the other's right.
                for (i, ka) in blocks_a.iter().enumerate().skip(blocks_a.partition_point(|x| x[2] < bb[0])) {
                    if ka[0] > bb[2] {
                        break;
                    }
                    if ka[1] > bb[3] || bb[1] > ka[3] {
                        continue;
                    }
                    let sa = &a[i * BLOCK..((i + 1) * BLOCK).min(a.len())];
                    for (j, kb) in blocks_b.iter().enumerate().skip(blocks_b.partition_point(|x| x[2] < ka[0])) {
                        if kb[0] > ka[2] {
                            break;
                        }
                        if kb[1] > ka[3] || ka[1] > kb[3] {
                            continue;
                        }
                        let sb = &b[j * BLOCK..((j + 1) * BLOCK).min(b.len())];
                        for s in sa {
                            if s.q.x < kb[0] || s.p.x > kb[2] || s.y1 < kb[1] || s.y0 > kb[3] {
                                continue;
                            }
                            for t in sb {
                                if t.p.x <= s.q.x && s.p.x <= t.q.x {
                                    f(s, t);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A segment of a flattened contour, for the crossing tests.
struct Seg {
    contour: u32,
    index: u32,
    /// Segments of its contour.
    len: u32,
    closed: bool,
    p: Point,
    q: Point,
    /// The segment's extent in y.
    y0: f64,
    y1: f64,
}

/// One glyph's flattened contours on a frame, for spacing tests between glyphs.
#[derive(Debug, Clone)]
pub struct GlyphShape {
    lines: Vec<Vec<Point>>,
    bounds: kurbo::Rect,
}

impl GlyphShape {
    /// The glyph moved by `d`.
    pub fn translated(&self, d: kurbo::Vec2) -> GlyphShape {
        GlyphShape {
            lines: self.lines.iter().map(|l| l.iter().map(|&p| p + d).collect()).collect(),
            bounds: self.bounds + d,
        }
    }

    /// The box around the glyph's flattened contours.
    pub fn bounds(&self) -> kurbo::Rect {
        self.bounds
    }

    fn segments(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        self.lines.iter().filter(|l| l.len() >= 2).flat_map(|l| closed_segments(l))
    }

    /// Whether `p` is in the ink of the glyph moved by `d` (non-zero winding over all its
    /// contours, so counters are not ink).
    fn covers_at(&self, p: Point, d: kurbo::Vec2) -> bool {
        (self.bounds + d).contains(p) && self.lines.iter().map(|l| winding_at(l, d, p)).sum::<i32>() != 0
    }
}

/// Distance between two glyphs' ink, 0 when they touch or overlap. Only distances below
/// `limit` are measured exactly; farther apart, some value ≥ `limit` is returned (the
/// gap between their bounding boxes), which keeps the common case cheap.
pub fn clearance(a: &GlyphShape, b: &GlyphShape, limit: f64) -> f64 {
    clearance_at(a, b, kurbo::Vec2::ZERO, limit)
}

/// [`clearance`] between `a` and `b` moved by `d`: the same value as with
/// `b.translated(d)` (each point moved by the same addition), without the copy.
pub fn clearance_at(a: &GlyphShape, b: &GlyphShape, d: kurbo::Vec2, limit: f64) -> f64 {
    match near_segments(a, b, d, limit) {
        Near::Far(gap) => gap,
        Near::Touching => 0.0,
        Near::Segments(sa, sb) => {
            // Without crossings, the closest points of two polylines include a vertex. A
            // segment whose box is `best` or more from the vertex is as far: skipped.
            let mut best = limit;
            for (from, to) in [(&sa, &sb), (&sb, &sa)] {
                for &(p, _) in &from.segs {
                    for &(r, s) in to.within_x(p.x - limit, p.x + limit) {
                        if box_distance_at_least(p, r, s, best) {
                            continue;
                        }
                        best = best.min(kurbo::Line::new(r, s).nearest(p, 0.0).distance_sq.sqrt());
                    }
                }
            }
            best
        }
    }
}

/// Whether the glyphs `a` and `b` moved by `d` are at least `limit` (> 0) apart:
/// `clearance_at(a, b, d, limit) >= limit`, decided without measuring every distance
/// (it stops at the first pair closer than `limit`).
pub fn apart_at(a: &GlyphShape, b: &GlyphShape, d: kurbo::Vec2, limit: f64) -> bool {
    match near_segments(a, b, d, limit) {
        Near::Far(gap) => gap >= limit,
        Near::Touching => 0.0 >= limit,
        Near::Segments(sa, sb) => {
            for (from, to) in [(&sa, &sb), (&sb, &sa)] {
                for &(p, _) in &from.segs {
                    for &(r, s) in to.within_x(p.x - limit, p.x + limit) {
                        if box_distance_at_least(p, r, s, limit) {
                            continue;
                        }
                        if kurbo::Line::new(r, s).nearest(p, 0.0).distance_sq.sqrt() < limit {
                            return false;
                        }
                    }
                }
            }
            true
        }
    }
}

/// Whether `p` lies `dist` or more from the box of segment rs along an axis (and so at
/// least as far from the segment).
fn box_distance_at_least(p: Point, r: Point, s: Point, dist: f64) -> bool {
    p.x - r.x.max(s.x) >= dist || r.x.min(s.x) - p.x >= dist || p.y - r.y.max(s.y) >= dist || r.y.min(s.y) - p.y >= dist
}

/// What [`clearance_at`] learns before measuring distances.
enum Near {
    /// The boxes are this far apart, at least the limit.
    Far(f64),
    /// The glyphs cross or one lies in the other's ink.
    Touching,
    /// The segments of each glyph near the other's box, which neither cross nor nest.
    Segments(SortedSegments, SortedSegments),
}

/// Segments sorted by their left end, with the widest one's width, so that those whose x
/// extent meets a range are found by a binary search.
struct SortedSegments {
    segs: Vec<(Point, Point)>,
    width: f64,
}

impl SortedSegments {
    fn new(mut segs: Vec<(Point, Point)>) -> Self {
        segs.sort_unstable_by(|a, b| a.0.x.min(a.1.x).total_cmp(&b.0.x.min(b.1.x)));
        let width = segs.iter().map(|(p, q)| (p.x - q.x).abs()).fold(0.0, f64::max);
        SortedSegments { segs, width }
    }

    /// A run of the segments that holds every one whose x extent meets `[x0, x1]`
    /// (touching included), and maybe a few more.
    fn within_x(&self, x0: f64, x1: f64) -> &[(Point, Point)] {
        let left = |s: &(Point, Point)| s.0.x.min(s.1.x);
        // A margin far above rounding, so that no segment at the edge is left out.
        let margin = 1e-9 * (x0.abs() + x1.abs() + self.width) + f64::MIN_POSITIVE;
        let lo = self.segs.partition_point(|s| left(s) < x0 - self.width - margin);
        let hi = self.segs.partition_point(|s| left(s) <= x1 + margin);
        &self.segs[lo..hi.max(lo)]
    }
}

fn near_segments(a: &GlyphShape, b: &GlyphShape, d: kurbo::Vec2, limit: f64) -> Near {
    let (ra, rb) = (a.bounds, b.bounds + d);
    let gap_x = (rb.x0 - ra.x1).max(ra.x0 - rb.x1).max(0.0);
    let gap_y = (rb.y0 - ra.y1).max(ra.y0 - rb.y1).max(0.0);
    let box_gap = gap_x.hypot(gap_y);
    if box_gap >= limit {
        return Near::Far(box_gap);
    }
    let near = |r: kurbo::Rect| r.inflate(limit, limit);
    let (na, nb) = (near(ra), near(rb));
    let seg_box = |p: Point, q: Point| kurbo::Rect::from_points(p, q);
    let sa = SortedSegments::new(a.segments().filter(|&(p, q)| seg_box(p, q).overlaps(nb)).collect());
    let sb = SortedSegments::new(
        b.segments().map(|(p, q)| (p + d, q + d)).filter(|&(p, q)| seg_box(p, q).overlaps(na)).collect(),
    );
    // Segments whose x extents do not meet cannot cross.
    for &(p, q) in &sa.segs {
        for &(r, s) in sb.within_x(p.x.min(q.x), p.x.max(q.x)) {
            if segments_cross(p, q, r, s) {
                return Near::Touching;
            }
        }
    }
    // No crossing: each contour lies wholly inside or outside the other glyph's ink.
    let zero = kurbo::Vec2::ZERO;
    let first =
        |g: &GlyphShape, d: kurbo::Vec2| g.lines.iter().filter_map(|l| l.first().map(|&p| p + d)).collect::<Vec<_>>();
    if first(a, zero).into_iter().any(|p| b.covers_at(p, d)) || first(b, d).into_iter().any(|p| a.covers_at(p, zero)) {
        return Near::Touching;
    }
    Near::Segments(sa, sb)
}

fn flatten(outline: &Outline, contour: usize) -> FlatContour {
    let c = &outline.contours[contour];
    let mut samples = Vec::new();
    let one = |i: usize| Sample { idx: [i as u32, 0, 0, 0], w: [1.0, 0.0, 0.0, 0.0], n: 4 };
    let mut k = c.first_point as usize;
    let mut current: Option<usize> = None;
    let mut start: Option<usize> = None;
    let mut closed = false;
    for v in &c.verbs {
        match v {
            Verb::Move => {
                samples.push(one(k));
                current = Some(k);
                start = Some(k);
            }
            Verb::Line => {
                samples.push(one(k));
                current = Some(k);
            }
            Verb::Quad | Verb::Cubic => {
                let p0 = current.unwrap_or(k);
                let cubic = *v == Verb::Cubic;
                for piece in 1..=CURVE_PIECES {
                    let t = piece as f64 / CURVE_PIECES as f64;
                    let u = 1.0 - t;
                    samples.push(if cubic {
                        Sample {
                            idx: [p0 as u32, k as u32, (k + 1) as u32, (k + 2) as u32],
                            w: [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t],
                            n: 4,
                        }
                    } else {
                        Sample {
                            idx: [p0 as u32, k as u32, (k + 1) as u32, 0],
                            w: [u * u, 2.0 * u * t, t * t, 0.0],
                            n: 4,
                        }
                    });
                }
                current = Some(k + v.arity() - 1);
            }
            Verb::Close => closed = true,
        }
        k += v.arity();
    }
    // A closed contour that ends on its start point repeats it; drop the repeat so the
    // wrap-around segment is not a zero-length one.
    if closed && samples.len() > 1 {
        if let (Some(s), Some(&last)) = (start, samples.last()) {
            if last.w == [1.0, 0.0, 0.0, 0.0] && outline.points[last.idx[0] as usize] == outline.points[s] {
                samples.pop();
            }
        }
    }
    let samples = samples.into_iter().map(Sample::compacted).collect();
    FlatContour { part: c.part, closed, samples, rest_area: 0.0 }
}

fn signed_area(line: &[Point]) -> f64 {
    if line.len() < 3 {
        return 0.0;
    }
    let mut a = 0.0;
    for (p, q) in closed_segments(line) {
        a += p.x * q.y - q.x * p.y;
    }
    0.5 * a
}

/// The segments of the closed polyline `line`, in order, the one from its last point
/// back to its first at the end (a single point is one segment of no length).
fn closed_segments(line: &[Point]) -> impl Iterator<Item = (Point, Point)> + '_ {
    let wrap = line.last().zip(line.first()).map(|(&p, &q)| (p, q));
    line.windows(2).map(|w| (w[0], w[1])).chain(wrap)
}

/// Winding number of the closed polyline around `p` (0 = outside).
fn winding(line: &[Point], p: Point) -> i32 {
    winding_at(line, kurbo::Vec2::ZERO, p)
}

/// [`winding`] of the polyline moved by `d` (each point moved by the same addition).
fn winding_at(line: &[Point], d: kurbo::Vec2, p: Point) -> i32 {
    let mut w = 0;
    for (a, b) in closed_segments(line) {
        let (a, b) = (a + d, b + d);
        let side = (b - a).cross(p - a);
        if a.y <= p.y {
            if b.y > p.y && side > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && side < 0.0 {
            w -= 1;
        }
    }
    w
}

/// Whether segments pq and rs cross at a point inside both (touching and collinear
/// overlaps do not count: they are not folds).
fn segments_cross(p: Point, q: Point, r: Point, s: Point) -> bool {
    if p.y.max(q.y) < r.y.min(s.y) || r.y.max(s.y) < p.y.min(q.y) {
        return false;
    }
    crosses_properly(p, q, r, s)
}

/// [`segments_cross`] for segments whose y extents are known to meet.
fn crosses_properly(p: Point, q: Point, r: Point, s: Point) -> bool {
    let orient = |a: Point, b: Point, c: Point| (b - a).cross(c - a);
    let (d1, d2) = (orient(r, s, p), orient(r, s, q));
    let (d3, d4) = (orient(p, q, r), orient(p, q, s));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Contour, Part, Rect};

    fn square(points: &mut Vec<Point>, x: f64, y: f64, size: f64, clockwise: bool) -> (u32, u32) {
        let first = points.len() as u32;
        let mut corners = [(x, y), (x + size, y), (x + size, y + size), (x, y + size)];
        if !clockwise {
            corners.reverse();
        }
        points.extend(corners.iter().map(|&(a, b)| Point::new(a, b)));
        points.push(Point::new(corners[0].0, corners[0].1));
        (first, 5)
    }

    /// An "o": an outer square and a counter wound the other way, in one part.
    fn ring() -> Outline {
        let mut points = Vec::new();
        let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
        let (a, na) = square(&mut points, 0.0, 0.0, 10.0, true);
        let (b, nb) = square(&mut points, 3.0, 3.0, 4.0, false);
        Outline {
            points,
            contours: vec![
                Contour { part: 0, verbs: verbs.clone(), first_point: a, point_count: na },
                Contour { part: 0, verbs, first_point: b, point_count: nb },
            ],
            parts: vec![Part { text: "o".into(), ..Default::default() }],
            layout_box: Rect::new(0.0, 0.0, 10.0, 10.0),
        }
    }

    /// A ring (part 0) and a square (part 1) of side `side` at (`x`, `y`).
    fn ring_and_square(x: f64, y: f64, side: f64) -> Outline {
        let mut o = ring();
        let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
        let (c, n) = square(&mut o.points, x, y, side, true);
        o.contours.push(Contour { part: 1, verbs, first_point: c, point_count: n });
        o.parts.push(Part { text: "x".into(), ..Default::default() });
        o
    }

    fn clearance_of(o: &Outline, limit: f64) -> f64 {
        let shapes = GeometryCheck::new(o).glyph_shapes(&o.points);
        clearance(shapes[0].as_ref().unwrap(), shapes[1].as_ref().unwrap(), limit)
    }

    #[test]
    fn clearance_between_glyphs() {
        // Beside the ring, 2.5 away; farther than the limit only a lower bound is promised.
        assert!((clearance_of(&ring_and_square(12.5, 2.0, 4.0), 5.0) - 2.5).abs() < 1e-9);
        assert!(clearance_of(&ring_and_square(12.5, 2.0, 4.0), 1.0) >= 1.0);
        // Diagonal from the corner (10, 10): 3-4-5.
        assert!((clearance_of(&ring_and_square(13.0, 14.0, 2.0), 10.0) - 5.0).abs() < 1e-9);
        // Crossing the ring's edge, and wholly inside its ink (no crossing): touching.
        assert_eq!(clearance_of(&ring_and_square(8.0, 4.0, 4.0), 5.0), 0.0);
        assert_eq!(clearance_of(&ring_and_square(0.5, 0.5, 1.5), 5.0), 0.0);
        // Inside the counter (3..7) is not ink: 1 from the counter's walls.
        assert!((clearance_of(&ring_and_square(4.0, 4.0, 2.0), 5.0) - 1.0).abs() < 1e-9);
        // Moved shapes measure as moved.
        let o = ring_and_square(12.5, 2.0, 4.0);
        let shapes = GeometryCheck::new(&o).glyph_shapes(&o.points);
        let b = shapes[1].as_ref().unwrap().translated(kurbo::Vec2::new(-1.5, 0.0));
        assert!((clearance(shapes[0].as_ref().unwrap(), &b, 5.0) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn crossings_by_chains_are_every_crossing_pair() {
        // Random jagged contours on a coarse lattice (many equal x: vertical segments, and
        // runs that turn back at once), one part, against all pairs of segments.
        let mut rng = crate::test_rng::Rng(0x9E37_79B9_7F4A_7C15);
        for round in 0..40 {
            let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 10.0, 10.0), ..Outline::default() };
            o.parts.push(Part::default());
            for c in 0..3u32 {
                let first = o.points.len() as u32;
                let n = 4 + (rng.next_f64() * 40.0) as u32;
                for _ in 0..n {
                    let q = |v: f64| (v * 20.0).round() / 2.0;
                    o.points.push(Point::new(q(rng.next_f64()), q(rng.next_f64())));
                }
                let mut verbs = vec![Verb::Move];
                verbs.extend((1..n).map(|_| Verb::Line));
                if round % 2 == 0 || c > 0 {
                    verbs.push(Verb::Close);
                }
                o.contours.push(Contour { part: 0, verbs, first_point: first, point_count: n });
            }
            let check = GeometryCheck::new(&o);
            let lines = check.polylines(&o.points);
            let mut segs = Vec::new();
            for (c, line) in lines.iter().enumerate() {
                let closed = check.contours[c].closed;
                let count = if closed { line.len() } else { line.len().saturating_sub(1) };
                for i in 0..count {
                    let (p, q) = (line[i], line[(i + 1) % line.len()]);
                    if p != q {
                        segs.push((c as u32, i, count, closed, p, q));
                    }
                }
            }
            let mut brute: HashMap<(u32, u32), usize> = HashMap::new();
            for (k, s) in segs.iter().enumerate() {
                for t in &segs[k + 1..] {
                    let d = s.1.abs_diff(t.1);
                    if s.0 == t.0 && (d <= 1 || (s.3 && d == s.2 - 1)) {
                        continue;
                    }
                    if segments_cross(s.4, s.5, t.4, t.5) {
                        *brute.entry((s.0.min(t.0), s.0.max(t.0))).or_insert(0) += 1;
                    }
                }
            }
            assert!(!brute.is_empty(), "round {round}: the test needs crossings");
            assert_eq!(check.crossings(&lines), brute, "round {round}");
        }
    }

    #[test]
    fn the_rest_shape_and_a_similarity_are_valid() {
        let o = ring();
        let check = GeometryCheck::new(&o);
        assert!(check.check(&o.points).is_empty());
        let moved: Vec<Point> = o.points.iter().map(|p| Point::new(2.0 * p.y + 5.0, -2.0 * p.x)).collect();
        assert!(check.check(&moved).is_empty(), "{:?}", check.check(&moved));
    }

    #[test]
    fn a_counter_pushed_through_the_outer_contour_crosses_it() {
        let o = ring();
        let mut f = o.points.clone();
        for p in &mut f[5..] {
            p.x += 5.0; // the counter now pokes out of the right side
        }
        assert_eq!(GeometryCheck::new(&o).check(&f), vec![Defect::Crossing { a: 0, b: 1 }]);
    }

    #[test]
    fn checking_some_parts_reports_their_defects_only() {
        // Two rings as two parts; the first one's counter pokes out, the second is intact.
        let a = ring();
        let mut o = a.clone();
        let n = o.points.len() as u32;
        o.points.extend(a.points.iter().map(|p| Point::new(p.x + 100.0, p.y)));
        for c in &a.contours {
            o.contours.push(Contour { part: 1, first_point: c.first_point + n, ..c.clone() });
        }
        o.parts.push(o.parts[0].clone());
        let mut f = o.points.clone();
        for p in &mut f[5..10] {
            p.x += 5.0;
        }
        let check = GeometryCheck::new(&o);
        let all = check.check(&f);
        assert_eq!(all, vec![Defect::Crossing { a: 0, b: 1 }]);
        assert_eq!(check.check_parts(&f, &[0, 1]), all);
        assert_eq!(check.check_parts(&f, &[0]), all);
        assert!(check.check_parts(&f, &[1]).is_empty());
        assert!(check.check_parts(&f, &[7]).is_empty());
    }

    #[test]
    fn a_bow_tie_crosses_itself_and_a_mirror_flips() {
        let o = ring();
        let check = GeometryCheck::new(&o);
        let mut f = o.points.clone();
        f.swap(1, 2); // outer square becomes a bow tie (area ~0)
        let d = check.check(&f);
        assert!(d.contains(&Defect::Crossing { a: 0, b: 0 }), "{d:?}");
        let mirrored: Vec<Point> = o.points.iter().map(|p| Point::new(-p.x, p.y)).collect();
        let d = check.check(&mirrored);
        assert!(d.contains(&Defect::Flipped { contour: 0 }) && d.contains(&Defect::Flipped { contour: 1 }), "{d:?}");
    }

    #[test]
    fn a_counter_moved_out_of_its_glyph_escapes() {
        let o = ring();
        let mut f = o.points.clone();
        for p in &mut f[5..] {
            p.x += 20.0;
        }
        assert_eq!(GeometryCheck::new(&o).check(&f), vec![Defect::Escaped { contour: 1, of: 0 }]);
    }

    #[test]
    fn a_squashed_counter_collapses() {
        let o = ring();
        let mut f = o.points.clone();
        for p in &mut f[5..] {
            p.y = 5.0 + (p.y - 5.0) * 0.05;
        }
        assert_eq!(GeometryCheck::new(&o).check(&f), vec![Defect::Collapsed { contour: 1 }]);
    }

    #[test]
    fn a_contour_drawn_crossing_itself_may_still_fold() {
        // One contour that crosses itself once at rest, as Inter draws its "w".
        let pts = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (50.0, 100.0), (50.0, -50.0), (0.0, -50.0), (0.0, 0.0)];
        let o = Outline {
            points: pts.iter().map(|&(x, y)| Point::new(x, y)).collect(),
            contours: vec![Contour {
                part: 0,
                verbs: vec![
                    Verb::Move,
                    Verb::Line,
                    Verb::Line,
                    Verb::Line,
                    Verb::Line,
                    Verb::Line,
                    Verb::Line,
                    Verb::Close,
                ],
                first_point: 0,
                point_count: 7,
            }],
            parts: vec![Part { text: "w".into(), ..Default::default() }],
            layout_box: Rect::new(0.0, -50.0, 100.0, 100.0),
        };
        let check = GeometryCheck::new(&o);
        assert!(check.check(&o.points).is_empty());
        let turned: Vec<Point> = o.points.iter().map(|p| Point::new(-p.y, p.x)).collect();
        assert!(check.check(&turned).is_empty());
        // A fold elsewhere on it adds a second crossing.
        let mut f = o.points.clone();
        f[2] = Point::new(-20.0, 50.0);
        let d = check.check(&f);
        assert!(d.contains(&Defect::Crossing { a: 0, b: 0 }), "{d:?}");
    }

    #[test]
    fn overlaps_drawn_at_rest_are_not_defects() {
        // Two overlapping squares in one glyph, as variable fonts draw them.
        let mut o = ring();
        for p in &mut o.points[5..] {
            p.x += 5.0;
        }
        let check = GeometryCheck::new(&o);
        assert!(check.check(&o.points).is_empty());
    }

    #[test]
    fn curves_are_flattened() {
        // A quad bulging across a line of the same contour: only the curve crosses.
        let p = Point::new;
        let o = Outline {
            points: vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 10.0), p(5.0, 4.0), p(0.0, 10.0)],
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Quad, Verb::Close],
                first_point: 0,
                point_count: 5,
            }],
            parts: vec![Part { text: "x".into(), ..Default::default() }],
            layout_box: Rect::new(0.0, 0.0, 10.0, 10.0),
        };
        let check = GeometryCheck::new(&o);
        assert!(check.check(&o.points).is_empty());
        let mut f = o.points.clone();
        f[3] = p(5.0, -12.0); // the control point pulls the curve through the bottom edge
        assert!(check.check(&f).contains(&Defect::Crossing { a: 0, b: 0 }), "{:?}", check.check(&f));
    }
}
