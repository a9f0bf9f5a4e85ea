//! Key point sources: the built-in model-free tracker and key points from a file.
//!
//! The tracker spreads N key points over the character on frame 1 by k-means over
//! its foreground pixels; the Voronoi cell of each centre (dilated a little into the
//! background, so the silhouette edge is part of the template) is that key point's
//! "part". Every frame is matched against **frame 1's** appearance (so nothing
//! drifts) with a truncated colour + foreground difference on an image pyramid:
//! 1. the whole character's affine motion, from the previous frame's, the mask
//!    moments' (centroid + spread: survives any jump, zoom or squash) and the
//!    centroid shift, then refined by coordinate search over rotation, scales and
//!    shears;
//! 2. each part's own affine motion about its key point, starting from the whole
//!    character's (coarse-to-fine translation, linear part refined at ½ resolution);
//! 3. parts that match badly lean on their neighbours; jumps are flagged;
//! 4. the built-in key points are then nudged (confidence-weighted) so that the
//!    inverse-distance blend of their displacements reproduces the frame's
//!    silhouette, since that blend is what moves the text.

use wakey_core::{KeypointTracks, Point};

use crate::mask::{estimate_background, foreground_mask_rgba, Mask};
use crate::{DecodedGif, MotionError};

/// Anything that gives key point tracks for a decoded GIF.
pub trait KeypointSource {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError>;
}

/// Parameters of the built-in tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerParams {
    /// Number of key points N, 1..=64 (default 10, as FOMM).
    pub count: usize,
    /// Background colour; estimated from the frame border when `None`.
    pub background: Option<[u8; 3]>,
    /// How far each built-in key point moves from its k-means centre towards its part's
    /// outermost pixel, 0..=1 (default [`DEFAULT_RIM`]). Key points near the rim let the
    /// motion reach the silhouette's extremities (FOMM's sit there too): the motion follows
    /// the character more closely, but legs and ears then pull glyphs apart (docs/motion.md
    /// has both).
    pub rim: f64,
}

/// Default [`TrackerParams::rim`]: a fifth of the way out. On the driving GIFs it follows
/// the silhouette better than the centres (IoU 0.791 against 0.780) and the text read no
/// worse by OCR; further out, legibility fell (docs/motion.md).
pub const DEFAULT_RIM: f64 = 0.2;

impl Default for TrackerParams {
    fn default() -> Self {
        Self { count: 10, background: None, rim: DEFAULT_RIM }
    }
}

/// The built-in model-free tracker.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tracker {
    pub params: TrackerParams,
}

impl Tracker {
    pub fn new(params: TrackerParams) -> Self {
        Self { params }
    }
}

/// Key points read elsewhere (a JSON file, the correction view). The frame count must
/// match the GIF's; coordinates are rescaled when the file's size differs.
#[derive(Debug, Clone, PartialEq)]
pub struct FileKeypoints(pub KeypointTracks);

impl KeypointSource for FileKeypoints {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        let t = &self.0;
        t.validate().map_err(|e| MotionError::KeypointMismatch(e.to_string()))?;
        if t.frames.len() != gif.frames.len() {
            return Err(MotionError::KeypointMismatch(format!(
                "the file has {} frames of key points but the GIF has {} frames",
                t.frames.len(),
                gif.frames.len()
            )));
        }
        if t.width == 0 || t.height == 0 {
            return Err(MotionError::KeypointMismatch(format!("the file's size is {}×{}", t.width, t.height)));
        }
        let sx = f64::from(gif.width) / f64::from(t.width);
        let sy = f64::from(gif.height) / f64::from(t.height);
        let mut out = t.clone();
        out.width = gif.width;
        out.height = gif.height;
        if sx != 1.0 || sy != 1.0 {
            for p in out.frames.iter_mut().flatten() {
                *p = Point::new(p.x * sx, p.y * sy);
            }
            out.subject = t.subject.map(|r| wakey_core::Rect::new(r.x0 * sx, r.y0 * sy, r.x1 * sx, r.y1 * sy));
        }
        Ok(out)
    }
}

/// Pyramid levels: full, ½, ¼ resolution.
const LEVELS: usize = 3;
/// Truncation of the per-sample difference (sum of |Δ| over R, G, B, mask·255).
const TRUNC: f32 = 800.0;
/// Weight of the foreground channel relative to colour.
const MASK_WEIGHT: f32 = 1.0;
/// Samples per part at full resolution (more are thinned out for speed).
const MAX_SAMPLES: usize = 700;
/// A start re-checked at full resolution replaces the coarse-to-fine result only when it
/// costs this much less: that result's linear part was refined, the start's was not.
const START_MARGIN: f32 = 0.95;
/// How much more confident a part's core must be than the whole part for the core's
/// wider search to win: real characters change their looks, and a small gain is noise.
const CORE_MARGIN: f32 = 0.2;
/// The share of a core's pixels off the silhouette that marks a limb's end (a hand's core
/// is about a quarter rim; cores of the built-in k-means key points rarely reach a fifth).
const CORE_RIM: f64 = 0.22;
/// Cost of a key point landing off the character (in truncated-difference units).
const OUTSIDE_PENALTY: f32 = 40.0;

/// One pyramid level of a frame: 4 features per pixel (R, G, B, 255·foreground).
/// They are stored × 16 as integers: level 0 holds integers 0..=255 and each level
/// averages 2×2, so up to level 2 every feature is a multiple of 1/16 and this is
/// exact; the cost's sums are then exact too, in any order.
struct Level {
    w: usize,
    h: usize,
    q: Vec<[u16; 4]>,
    /// What lies outside the image: the background.
    outside: [u16; 4],
    /// Whether a template sample that falls outside the image is left out of the cost
    /// (a frame: the character may go on past the edge) or compared with `outside`.
    unseen_outside: bool,
}

const _: () = assert!(LEVELS <= 3 && MASK_WEIGHT == 1.0, "features must stay multiples of 1/16 below 256");
// ... and the sums of up to MAX_SAMPLES truncated costs below 2^24 / 16, exact in f32.
const _: () = assert!(MAX_SAMPLES * 800 * 16 < 1 << 24 && TRUNC == 800.0);

impl Level {
    /// The features (R, G, B, 255·foreground) at a pixel.
    #[inline]
    fn at(&self, x: i32, y: i32) -> [f32; 4] {
        self.at_q(x, y).map(|v| f32::from(v) / 16.0)
    }

    #[inline]
    fn at_q(&self, x: i32, y: i32) -> &[u16; 4] {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            &self.outside
        } else {
            &self.q[y as usize * self.w + x as usize]
        }
    }

    fn half(&self) -> Level {
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let mut q = vec![[0u16; 4]; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = [0u16; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = self.at_q((2 * x + dx) as i32, (2 * y + dy) as i32);
                    for c in 0..4 {
                        s[c] += p[c];
                    }
                }
                // Exact: the mean of four multiples of 1/16 that is itself one.
                q[y * w + x] = s.map(|v| v / 4);
            }
        }
        Level { w, h, q, outside: self.outside, unseen_outside: self.unseen_outside }
    }
}

fn pyramid(rgba: &[u8], mask: &Mask, bg: [u8; 3]) -> Vec<Level> {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let bgq = [u16::from(bg[0]) * 16, u16::from(bg[1]) * 16, u16::from(bg[2]) * 16, 0];
    let q = rgba
        .chunks_exact(4)
        .zip(&mask.data)
        .take(w * h)
        .map(|(p, &m)| {
            // Transparent pixels carry arbitrary colours: show them as background.
            let rgb = if p[3] < 128 { [bgq[0], bgq[1], bgq[2]] } else { [p[0], p[1], p[2]].map(|v| u16::from(v) * 16) };
            [rgb[0], rgb[1], rgb[2], if m { 255 * 16 } else { 0 }]
        })
        .collect();
    let mut levels = vec![Level { w, h, q, outside: bgq, unseen_outside: true }];
    for _ in 1..LEVELS {
        let next = levels[levels.len() - 1].half();
        levels.push(next);
    }
    levels
}

/// A 2×2 linear map, row-major: `[a, b, c, d]` sends (x, y) to (a x + b y, c x + d y).
type Lin = [f64; 4];
const IDENTITY: Lin = [1.0, 0.0, 0.0, 1.0];

fn lin_mul(m: &Lin, n: &Lin) -> Lin {
    [m[0] * n[0] + m[1] * n[2], m[0] * n[1] + m[1] * n[3], m[2] * n[0] + m[3] * n[2], m[2] * n[1] + m[3] * n[3]]
}

fn lin_apply(m: &Lin, v: (f64, f64)) -> (f64, f64) {
    (m[0] * v.0 + m[1] * v.1, m[2] * v.0 + m[3] * v.1)
}

/// A part's template at one level: positions (in the level's pixels) and frame-1 features.
struct Template {
    pos: Vec<(f32, f32)>,
    /// Features × 16, as in [`Level`].
    q: Vec<[u16; 4]>,
}

impl Template {
    /// Sample positions under p ↦ anchor + lin (p − anchor), rounded; integer shifts
    /// are then added exactly. `w` is the width of the level they will be read from.
    fn warp(&self, lin: &Lin, anchor: (f64, f64), w: usize) -> Warped {
        let m = lin.map(|v| v as f32);
        let (ax, ay) = (anchor.0 as f32, anchor.1 as f32);
        let pts: Vec<(i32, i32)> = self
            .pos
            .iter()
            .map(|&(x, y)| {
                let (u, v) = (x - ax, y - ay);
                (round_i32(ax + m[0] * u + m[1] * v), round_i32(ay + m[2] * u + m[3] * v))
            })
            .collect();
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        for &(x, y) in &pts {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        // Offsets only when they cannot overflow; otherwise every shift takes the
        // bounds-checked path.
        let small = |v: i32| v.unsigned_abs() < 1 << 14;
        let ok = w < 1 << 14 && [lo.0, lo.1, hi.0, hi.1].into_iter().all(small);
        let off = if ok { pts.iter().map(|&(x, y)| y * w as i32 + x).collect() } else { Vec::new() };
        Warped { pts, off, w: if ok { w } else { usize::MAX }, lo, hi }
    }

    fn cost(&self, warped: &Warped, img: &Level, dx: i32, dy: i32) -> f32 {
        self.cost_below(warped, img, dx, dy, f32::MAX)
    }

    /// [`Template::cost`], but gives up (returning at least `bound`) as soon as the
    /// mean can no longer come out below `bound`: most shifts of a search lose early.
    fn cost_below(&self, warped: &Warped, img: &Level, dx: i32, dy: i32, bound: f32) -> f32 {
        if warped.pts.is_empty() {
            return 0.0;
        }
        let len = warped.pts.len() as f32;
        let limit = if bound == f32::MAX { f32::MAX } else { bound * len };
        // The running sum × 16 (see [`Level`]): `isum / 16` is exactly the f32 sum of
        // the per-sample costs, checked against the bound every 32 samples.
        let mut isum = 0u32;
        // When the whole shifted template lies inside the level, read it by offsets
        // without per-sample bounds tests (the same samples in the same order).
        let inside = warped.w == img.w
            && warped.lo.0 + dx >= 0
            && warped.lo.1 + dy >= 0
            && ((warped.hi.0 + dx) as usize) < img.w
            && ((warped.hi.1 + dy) as usize) < img.h;
        if inside {
            let base = dy * img.w as i32 + dx;
            let q = &img.q[..];
            for (chunk, feats) in warped.off.chunks(32).zip(self.q.chunks(32)) {
                for (&o, f) in chunk.iter().zip(feats) {
                    isum += sample_cost(&q[(base + o) as usize], f);
                }
                let sum = isum as f32 / 16.0;
                if sum > limit {
                    return bound.max(sum / len);
                }
            }
        } else {
            // A sample past the image's edge is unseen when the level says so: the
            // character may go on there, so it costs a fixed fraction of a mismatch rather
            // than a comparison with the background (which would push parts off the edge).
            for (chunk, feats) in warped.pts.chunks(32).zip(self.q.chunks(32)) {
                for (&(x, y), f) in chunk.iter().zip(feats) {
                    let (x, y) = (x + dx, y + dy);
                    let inside = x >= 0 && y >= 0 && (x as usize) < img.w && (y as usize) < img.h;
                    isum += if inside || !img.unseen_outside { sample_cost(img.at_q(x, y), f) } else { UNSEEN_Q };
                }
                let sum = isum as f32 / 16.0;
                if sum > limit {
                    return bound.max(sum / len);
                }
            }
        }
        let sum = isum as f32 / 16.0;
        sum / len
    }
}

/// A template's sample positions under one linear part, at one level.
struct Warped {
    pts: Vec<(i32, i32)>,
    /// `y · w + x` of each sample (empty when `w` is `usize::MAX`).
    off: Vec<i32>,
    w: usize,
    /// Bounding box of `pts`, inclusive.
    lo: (i32, i32),
    hi: (i32, i32),
}

/// Cost × 16 of a template sample that falls outside the frame (see `Level::unseen_outside`):
/// 150, less than a fifth of a full mismatch, so a part may follow the character past the
/// edge, but enough that sliding a template off the frame does not pay.
const UNSEEN_Q: u32 = 150 * 16;

/// Truncated difference of one sample, × 16. Features are multiples of 1/16 in
/// 0..=255 and a template has at most 700 samples, so the f32 sums this replaces were
/// exact (below 2^24 / 16) and equal `isum / 16`.
#[inline]
fn sample_cost(g: &[u16; 4], f: &[u16; 4]) -> u32 {
    let d = |a: u16, b: u16| u32::from(a.abs_diff(b));
    (d(g[0], f[0]) + d(g[1], f[1]) + d(g[2], f[2]) + d(g[3], f[3])).min(TRUNC as u32 * 16)
}

/// The next f32 above `v` (`f32::next_up`, which needs a newer Rust than the MSRV).
fn next_up(v: f32) -> f32 {
    if v.is_nan() || v == f32::INFINITY {
        v
    } else if v == 0.0 {
        f32::from_bits(1)
    } else if v > 0.0 {
        f32::from_bits(v.to_bits() + 1)
    } else {
        f32::from_bits(v.to_bits() - 1)
    }
}

/// Rounds to the nearest integer without a libm call (valid for |v| < 2^20).
#[inline]
fn round_i32(v: f32) -> i32 {
    // Truncation is floor for positive values.
    (v + 1_048_576.5) as i32 - 1_048_576
}

/// Spatial k-means over foreground pixels with farthest-point seeding, each centre then
/// moved out towards the rim; returns them snapped to the nearest foreground pixel.
/// Deterministic.
fn place_keypoints(mask: &Mask, n: usize, rim: f64) -> Result<Vec<Point>, MotionError> {
    let w = mask.width as usize;
    let all: Vec<(f64, f64)> =
        mask.data.iter().enumerate().filter(|(_, &b)| b).map(|(i, _)| ((i % w) as f64, (i / w) as f64)).collect();
    if all.len() < n {
        return Err(MotionError::InvalidParams(format!(
            "the character on frame 1 has {} pixels, too few for {n} key points",
            all.len()
        )));
    }
    // Thin out big characters: k-means on ~6,000 pixels is plenty.
    let stride = (all.len() / 6000).max(1);
    let pts: Vec<(f64, f64)> = all.iter().copied().step_by(stride).collect();
    let d2 = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2);
    let mean = pts.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
    let mean = (mean.0 / pts.len() as f64, mean.1 / pts.len() as f64);
    let first = nearest(&pts, mean);
    let mut centres = vec![pts[first]];
    let mut dmin: Vec<f64> = pts.iter().map(|&p| d2(p, centres[0])).collect();
    while centres.len() < n {
        let far = argmax(&dmin);
        centres.push(pts[far]);
        for (d, &p) in dmin.iter_mut().zip(&pts) {
            *d = d.min(d2(p, pts[far]));
        }
    }
    let mut assign = vec![0usize; pts.len()];
    for _ in 0..30 {
        for (a, &p) in assign.iter_mut().zip(&pts) {
            *a = nearest(&centres, p);
        }
        let mut sums = vec![(0.0, 0.0, 0usize); n];
        for (&a, &p) in assign.iter().zip(&pts) {
            sums[a].0 += p.0;
            sums[a].1 += p.1;
            sums[a].2 += 1;
        }
        let mut moved = 0.0f64;
        for (c, s) in centres.iter_mut().zip(&sums) {
            if s.2 > 0 {
                let nc = (s.0 / s.2 as f64, s.1 / s.2 as f64);
                moved = moved.max(d2(nc, *c));
                *c = nc;
            }
        }
        if moved < 0.01 {
            break;
        }
    }
    // Out towards the rim (`TrackerParams::rim`): each centre moves that share of the way
    // to its cluster's pixel farthest from the character's centre. The inverse-distance
    // blend can only stretch the silhouette as far as key points reach.
    if rim > 0.0 {
        for (a, &p) in assign.iter_mut().zip(&pts) {
            *a = nearest(&centres, p);
        }
        let mut far = vec![(f64::MIN, (0.0, 0.0)); n];
        for (&a, &p) in assign.iter().zip(&pts) {
            let d = d2(p, mean);
            if d > far[a].0 {
                far[a] = (d, p);
            }
        }
        for (c, f) in centres.iter_mut().zip(&far) {
            if f.0 > f64::MIN {
                *c = (c.0 + rim * (f.1 .0 - c.0), c.1 + rim * (f.1 .1 - c.1));
            }
        }
    }
    // Snap to the nearest foreground pixel (a centre of a bent part may fall outside);
    // keep snapped points distinct.
    let mut out: Vec<Point> = Vec::with_capacity(n);
    for c in centres {
        let mut best = (f64::MAX, all[0]);
        for &p in &all {
            let d = d2(p, c);
            if d < best.0 && !out.iter().any(|q| q.x == p.0 && q.y == p.1) {
                best = (d, p);
            }
        }
        out.push(Point::new(best.1 .0, best.1 .1));
    }
    Ok(out)
}

fn nearest(set: &[(f64, f64)], p: (f64, f64)) -> usize {
    let mut best = (f64::MAX, 0);
    for (i, q) in set.iter().enumerate() {
        let d = (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

fn argmax(v: &[f64]) -> usize {
    let mut best = (f64::MIN, 0);
    for (i, &x) in v.iter().enumerate() {
        if x > best.0 {
            best = (x, i);
        }
    }
    best.1
}

/// Each part's region: pixels within a few pixels of the foreground, assigned to the
/// nearest key point (Voronoi), as full-resolution pixel lists.
fn part_regions(mask: &Mask, kps: &[Point]) -> Vec<Vec<(i32, i32)>> {
    let w = mask.width as usize;
    let grown = mask.dilate(3);
    let mut parts = vec![Vec::new(); kps.len()];
    let pts: Vec<(f64, f64)> = kps.iter().map(|k| (k.x, k.y)).collect();
    for (i, _) in grown.data.iter().enumerate().filter(|(_, &b)| b) {
        let p = ((i % w) as f64, (i / w) as f64);
        parts[nearest(&pts, p)].push(((i % w) as i32, (i / w) as i32));
    }
    parts
}

fn templates(region: &[(i32, i32)], levels: &[Level]) -> Vec<Template> {
    let mut out = Vec::with_capacity(levels.len());
    for (l, img) in levels.iter().enumerate() {
        let s = 1i32 << l;
        let mut pos: Vec<(i32, i32)> =
            region.iter().filter(|&&(x, y)| x % s == 0 && y % s == 0).map(|&(x, y)| (x / s, y / s)).collect();
        let cap = MAX_SAMPLES >> l;
        if pos.len() > cap {
            let step = pos.len().div_ceil(cap);
            pos = pos.into_iter().step_by(step).collect();
        }
        let q = pos.iter().map(|&(x, y)| *img.at_q(x, y)).collect();
        out.push(Template { pos: pos.into_iter().map(|(x, y)| (x as f32, y as f32)).collect(), q });
    }
    out
}

/// How one template is searched for on a frame.
#[derive(Clone, Copy)]
struct Search<'a> {
    tpl: &'a [Template],
    /// Full-resolution point the template's linear map is centred on; the tracked
    /// displacement is this point's.
    anchor: (f64, f64),
    /// Radius of the exhaustive shift search at the coarsest level.
    radius: i32,
    /// Displacement the search is pulled towards, and the pull's strength.
    prior: (f64, f64),
    pull: f32,
    /// Linear part the refinement is pulled towards, the pull's strength, and the
    /// first step and the number of rounds; `None` keeps the starting linear part.
    refine: Option<(Lin, f32, f64, usize)>,
    /// Penalise the anchor landing off the character.
    stay_inside: bool,
}

/// Outcome of a [`Search`]: displacement of the anchor (full-res px), linear part, cost.
#[derive(Clone, Copy)]
struct Found {
    d: (f64, f64),
    lin: Lin,
    cost: f32,
}

impl Search<'_> {
    /// Best integer shift within `radius` of `centre` at level `l` for a fixed linear part,
    /// among those that cost less than `bound` (`(centre, bound)` when none does).
    fn shifts(
        &self,
        pyr: &[Level],
        l: usize,
        lin: &Lin,
        centre: (i32, i32),
        radius: i32,
        bound: f32,
    ) -> ((i32, i32), f32) {
        self.shifts_pulled(pyr, l, lin, centre, radius, bound, self.pull / (1u32 << l) as f32)
    }

    /// [`Search::shifts`] with the pull per squared level pixel given.
    #[allow(clippy::too_many_arguments)]
    fn shifts_pulled(
        &self,
        pyr: &[Level],
        l: usize,
        lin: &Lin,
        centre: (i32, i32),
        radius: i32,
        bound: f32,
        pull: f32,
    ) -> ((i32, i32), f32) {
        let s = f64::from(1u32 << l);
        let img = &pyr[l];
        let a = (self.anchor.0 / s, self.anchor.1 / s);
        let warped = self.tpl[l].warp(lin, a, img.w);
        let prior = ((self.prior.0 / s) as f32, (self.prior.1 / s) as f32);
        let mut best = (centre, bound);
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let (x, y) = (centre.0 + dx, centre.1 + dy);
                let pen = pull * ((x as f32 - prior.0).powi(2) + (y as f32 - prior.1).powi(2));
                // The key point itself should stay on the character.
                let off = if self.stay_inside {
                    let m = img.at(round_i32(a.0 as f32 + x as f32), round_i32(a.1 as f32 + y as f32))[3];
                    OUTSIDE_PENALTY * (1.0 - m / (255.0 * MASK_WEIGHT))
                } else {
                    0.0
                };
                let extra = pen + off;
                if extra >= best.1 {
                    continue;
                }
                let c = self.tpl[l].cost_below(&warped, img, x, y, best.1 - extra) + extra;
                if c < best.1 {
                    best = ((x, y), c);
                }
            }
        }
        best
    }

    /// Coarse-to-fine search from candidate starts (displacement, linear part).
    fn run(&self, pyr: &[Level], starts: &[((f64, f64), Lin)]) -> Found {
        let top = LEVELS - 1;
        let s = f64::from(1u32 << top);
        let mut best = ((0, 0), IDENTITY, f32::MAX);
        for (st, lin) in starts {
            let c = ((st.0 / s).round() as i32, (st.1 / s).round() as i32);
            // A start is only taken if it beats the best so far, so that bounds its search.
            let (d, cost) = self.shifts(pyr, top, lin, c, self.radius, best.2);
            if cost < best.2 {
                best = (d, *lin, cost);
            }
        }
        let (mut d, mut lin) = (best.0, best.1);
        for l in (0..top).rev() {
            d = (d.0 * 2, d.1 * 2);
            let (nd, mut cost) = self.shifts(pyr, l, &lin, d, 2, f32::MAX);
            d = nd;
            // Refine the linear part at ½ resolution: enough samples, still cheap.
            if let (Some((target, lambda, step0, rounds)), 1) = (self.refine, l) {
                let reg =
                    |m: &Lin| lambda * m.iter().zip(&target).map(|(a, b)| ((a - b) * (a - b)) as f32).sum::<f32>();
                cost += reg(&lin);
                let mut step = step0;
                for _ in 0..rounds {
                    let mut improved = false;
                    let (c, sn) = (step.cos(), step.sin());
                    let gens: [Lin; 8] = [
                        [c, -sn, sn, c],
                        [c, sn, -sn, c],
                        [1.0 + step, 0.0, 0.0, 1.0],
                        [1.0 - step, 0.0, 0.0, 1.0],
                        [1.0, 0.0, 0.0, 1.0 + step],
                        [1.0, 0.0, 0.0, 1.0 - step],
                        [1.0, step, 0.0, 1.0],
                        [1.0, 0.0, step, 1.0],
                    ];
                    for g in &gens {
                        let cand = lin_mul(&lin, g);
                        let r = reg(&cand);
                        // Only a shift cheaper than `bound` can be accepted below, so the
                        // others may be pruned; the bound is nudged up until any cost at
                        // or above it is certain to fail the test, rounding included.
                        let target = cost - 1e-3;
                        let mut bound = target - r;
                        while bound + r < target {
                            bound = next_up(bound);
                        }
                        let (cd, cc) = self.shifts(pyr, l, &cand, d, 1, bound);
                        if cc >= bound {
                            continue;
                        }
                        let cc = cc + r;
                        if cc < cost - 1e-3 {
                            (d, lin, cost, improved) = (cd, cand, cc, true);
                        }
                    }
                    if !improved {
                        step *= 0.5;
                        if step < 0.01 {
                            break;
                        }
                    }
                }
            }
        }
        // The coarse levels can mislead, most where the match is ambiguous (an arc of
        // a round outline fits anywhere along it): a start that scores better at full
        // resolution, close to where it was, wins. The pull is the coarsest level's, as
        // in the search that chose between the starts.
        let pull = self.pull / (s * s * s) as f32;
        let mut score = self.shifts_pulled(pyr, 0, &lin, d, 0, f32::MAX, pull).1;
        for (st, slin) in starts {
            let c = (st.0.round() as i32, st.1.round() as i32);
            let bound = score * START_MARGIN;
            let (sd, sc) = self.shifts_pulled(pyr, 0, slin, c, 2, bound, pull);
            if sc < bound {
                (d, lin, score) = (sd, *slin, sc);
            }
        }
        // Sub-pixel refinement by a parabola through the neighbours on each axis.
        let warped = self.tpl[0].warp(&lin, self.anchor, pyr[0].w);
        let at = |dx: i32, dy: i32| self.tpl[0].cost(&warped, &pyr[0], d.0 + dx, d.1 + dy);
        let c0 = at(0, 0);
        let sub = |a: f32, b: f32| {
            let den = a - 2.0 * c0 + b;
            if den > 1e-6 {
                f64::from(((a - b) / (2.0 * den)).clamp(-0.5, 0.5))
            } else {
                0.0
            }
        };
        let fx = sub(at(-1, 0), at(1, 0));
        let fy = sub(at(0, -1), at(0, 1));
        Found { d: (f64::from(d.0) + fx, f64::from(d.1) + fy), lin, cost: c0 }
    }
}

/// Per-frame diagnostics of the built-in tracker, next to its [`KeypointTracks`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackReport {
    /// `jumps[f][k]`: between frames f − 1 and f, key point k moved much more than the
    /// whole character's motion explains (frame 0 is never flagged). Worth a look in the
    /// correction view.
    pub jumps: Vec<Vec<bool>>,
    /// The whole character's affine motion per frame, `[a, b, c, d, e, f]`: a frame-1
    /// point (x, y) goes to (a x + b y + e, c x + d y + f).
    pub global: Vec<[f64; 6]>,
}

impl Tracker {
    /// Tracks the built-in key points (see [`initial_keypoints`]) and also returns the
    /// jump flags.
    pub fn track_with_report(&self, gif: &DecodedGif) -> Result<(KeypointTracks, TrackReport), MotionError> {
        self.run(gif, None, &|| false)
    }

    /// [`Tracker::track_with_report`] that asks `stop()` before each frame and gives up
    /// with [`MotionError::Stopped`] when it says yes (a caller's deadline: this crate
    /// reads no clock, so it runs in WebAssembly too).
    pub fn track_until(
        &self,
        gif: &DecodedGif,
        stop: &dyn Fn() -> bool,
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        self.run(gif, None, stop)
    }

    /// Tracks the given frame-1 points instead of the built-in ones (1 to 64 points,
    /// inside the canvas); used for evaluation and by the correction view.
    pub fn track_points(
        &self,
        gif: &DecodedGif,
        initial: &[Point],
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        if !(1..=64).contains(&initial.len()) {
            return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {}", initial.len())));
        }
        let inside = |p: &Point| {
            p.x.is_finite()
                && p.y.is_finite()
                && (0.0..f64::from(gif.width)).contains(&p.x)
                && (0.0..f64::from(gif.height)).contains(&p.y)
        };
        if let Some(p) = initial.iter().find(|p| !inside(p)) {
            return Err(MotionError::InvalidParams(format!("the key point ({}, {}) is off the canvas", p.x, p.y)));
        }
        self.run(gif, Some(initial), &|| false)
    }

    fn run(
        &self,
        gif: &DecodedGif,
        given: Option<&[Point]>,
        stop: &dyn Fn() -> bool,
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        let n = given.map_or(self.params.count, <[Point]>::len);
        if !(1..=64).contains(&n) {
            return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {n}")));
        }
        check_rim(self.params.rim)?;
        let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
        let npx = gif.width as usize * gif.height as usize;
        if gif.frames.iter().any(|f| f.rgba.len() != npx * 4) {
            return Err(MotionError::InvalidParams("a frame's pixel buffer does not match the GIF size".into()));
        }
        let bg = self.params.background.unwrap_or_else(|| estimate_background(&first.rgba, gif.width, gif.height));
        let bg_opt = self.params.background;
        let mask1 = foreground_mask_rgba(&first.rgba, gif.width, gif.height, bg_opt);
        let subject = mask1.bounds().ok_or(MotionError::NoForeground)?;
        let mom1 = mask1.moments().ok_or(MotionError::NoForeground)?;
        let c1 = (mom1.0, mom1.1);
        let kps1 = match given {
            Some(p) => p.to_vec(),
            None => place_keypoints(&mask1, n, self.params.rim)?,
        };
        // Given points may sit on the outline; only points on the character are kept on it.
        let on_char: Vec<bool> = kps1.iter().map(|p| mask1.get(p.x.round() as i64, p.y.round() as i64)).collect();
        let pyr1 = pyramid(&first.rgba, &mask1, bg);
        let regions = part_regions(&mask1, &kps1);
        let tpls: Vec<Vec<Template>> = regions.iter().map(|r| templates(r, &pyr1)).collect();
        // Each part's core: its pixels near the key point. A thin limb's part is mostly
        // the body behind it; when the part matches badly, its core alone is searched
        // for over a wider range (a swung arm's hand looks like itself, its part does not).
        let cores: Vec<Vec<Template>> = regions
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let nn = (0..n).filter(|&j| j != k).map(|j| (kps1[j] - kps1[k]).hypot()).fold(f64::MAX, f64::min);
                let rho = (0.6 * nn).clamp(6.0, 40.0);
                let (x, y) = (kps1[k].x, kps1[k].y);
                let core: Vec<(i32, i32)> = r
                    .iter()
                    .copied()
                    .filter(|&(px, py)| (f64::from(px) - x).hypot(f64::from(py) - y) <= rho)
                    .collect();
                // Only a limb's end is searched for this way: inside a flat-coloured body a
                // core would match anywhere. At an end, much of the core is the 3-px rim of
                // background around the silhouette.
                let off = core.iter().filter(|&&(px, py)| !mask1.get(i64::from(px), i64::from(py))).count();
                if (off as f64) < CORE_RIM * core.len() as f64 {
                    return Vec::new();
                }
                templates(&core, &pyr1)
            })
            .collect();
        let whole: Vec<(i32, i32)> = regions.iter().flatten().copied().collect();
        let whole_tpl = templates(&whole, &pyr1);
        // Cost of a part against background only: the scale for confidence.
        let empty = Level { w: 0, h: 0, q: Vec::new(), outside: pyr1[0].outside, unseen_outside: false };
        let background_cost = |t: &[Template]| {
            let w = t[0].warp(&IDENTITY, (0.0, 0.0), 0);
            t[0].cost(&w, &empty, 0, 0).max(1.0)
        };
        let scale: Vec<f32> = tpls.iter().map(|t| background_cost(t)).collect();
        let core_scale: Vec<f32> =
            cores.iter().map(|t| if t.is_empty() { 1.0 } else { background_cost(t) }).collect();
        let size = subject.width().max(subject.height());
        // The built-in key points exist to drive the inverse-distance blend, so they
        // are nudged to reproduce each frame's silhouette under it; given points are
        // tracked as they are.
        let fit = given.is_none().then(|| SilhouetteFit::new(&mask1, &kps1));
        let jump_px = (0.12 * size).max(6.0);

        let mut frames = vec![kps1.clone()];
        let mut confidence = vec![vec![1.0f32; n]];
        let mut jumps = vec![vec![false; n]];
        let mut global = vec![[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]];
        let mut d_prev = vec![(0.0f64, 0.0f64); n];
        let mut lin_prev = vec![IDENTITY; n];
        let (mut g_prev, mut glin_prev) = ((0.0f64, 0.0f64), IDENTITY);
        let gmap = |g: (f64, f64), lin: &Lin, p: Point| {
            let v = lin_apply(lin, (p.x - c1.0, p.y - c1.1));
            (c1.0 + g.0 + v.0 - p.x, c1.1 + g.1 + v.1 - p.y)
        };
        for (i, f) in gif.frames[1..].iter().enumerate() {
            if stop() {
                return Err(MotionError::Stopped { frame: i + 2 });
            }
            let mask = foreground_mask_rgba(&f.rgba, gif.width, gif.height, bg_opt);
            let pyr = pyramid(&f.rgba, &mask, bg);
            // Whole-character affine motion first: it carries every part through big
            // jumps, zooms and squashes. The mask's moments are a cheap guess that
            // survives any jump.
            let (shift, mlin) = match mask.moments() {
                Some(m) => ((m.0 - c1.0, m.1 - c1.1), [m.2 / mom1.2, 0.0, 0.0, m.3 / mom1.3]),
                None => ((0.0, 0.0), IDENTITY),
            };
            let whole_search = Search {
                tpl: &whole_tpl,
                anchor: c1,
                radius: 10,
                prior: g_prev,
                pull: 0.3,
                refine: Some((glin_prev, 2.0, 0.12, 6)),
                stay_inside: false,
            };
            let gf = whole_search.run(&pyr, &[(g_prev, glin_prev), (shift, mlin), (shift, IDENTITY)]);
            let (g, glin) = (gf.d, gf.lin);
            let mut d = Vec::with_capacity(n);
            let mut lins = Vec::with_capacity(n);
            let mut conf = Vec::with_capacity(n);
            for (k, t) in tpls.iter().enumerate() {
                let pred = gmap(g, &glin, kps1[k]);
                let pred_prev = gmap(g_prev, &glin_prev, kps1[k]);
                let carried = (d_prev[k].0 + pred.0 - pred_prev.0, d_prev[k].1 + pred.1 - pred_prev.1);
                let search = Search {
                    tpl: t,
                    anchor: (kps1[k].x, kps1[k].y),
                    radius: 6,
                    prior: carried,
                    pull: 0.3,
                    refine: Some((glin, 6.0, 0.08, 3)),
                    stay_inside: on_char[k],
                };
                let r = search.run(&pyr, &[(carried, lin_prev[k]), (pred, glin)]);
                let c = (1.0 - r.cost / (0.6 * scale[k])).clamp(0.0, 1.0);
                let (r, c) = if c < 0.5 && !cores[k].is_empty() {
                    // A hand or a foot keeps its shape while the body squashes: the core
                    // moves rigidly, and since a limb swings about its joint it is tried
                    // turned, too.
                    let wide = Search { tpl: &cores[k], radius: 14, refine: Some((IDENTITY, 1.0, 0.15, 4)), ..search };
                    let mut starts = vec![(carried, lin_prev[k]), (carried, IDENTITY), (pred, IDENTITY)];
                    for turn in [-1.2f64, -0.6, 0.6, 1.2] {
                        let (sn, cs) = turn.sin_cos();
                        starts.push((pred, [cs, -sn, sn, cs]));
                    }
                    let rc = wide.run(&pyr, &starts);
                    let cc = (1.0 - rc.cost / (0.6 * core_scale[k])).clamp(0.0, 1.0);
                    // A core found mostly past the frame's edge is no evidence.
                    let in_view = {
                        let w = cores[k][0].warp(&rc.lin, (kps1[k].x, kps1[k].y), pyr[0].w);
                        let (dx, dy) = (rc.d.0.round() as i32, rc.d.1.round() as i32);
                        let (fw, fh) = (pyr[0].w as i32, pyr[0].h as i32);
                        let seen = w.pts.iter().filter(|&&(x, y)| (0..fw).contains(&(x + dx)) && (0..fh).contains(&(y + dy))).count();
                        seen * 4 >= w.pts.len() * 3
                    };
                    if in_view && cc > 0.5 && cc >= c + CORE_MARGIN { (rc, cc) } else { (r, c) }
                } else {
                    (r, c)
                };
                d.push(r.d);
                lins.push(r.lin);
                conf.push(c);
            }
            // Parts that match badly follow their confident neighbours (inverse distance).
            let d_fixed: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    let ck = f64::from(conf[k]);
                    if ck >= 0.5 || n == 1 {
                        return d[k];
                    }
                    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
                    for j in (0..n).filter(|&j| j != k) {
                        let dist2 = (kps1[j] - kps1[k]).hypot2().max(1.0);
                        let wj = f64::from(conf[j]) / dist2;
                        sx += wj * d[j].0;
                        sy += wj * d[j].1;
                        sw += wj;
                    }
                    if sw <= 0.0 {
                        return d[k];
                    }
                    let a = ck / 0.5;
                    (a * d[k].0 + (1.0 - a) * sx / sw, a * d[k].1 + (1.0 - a) * sy / sw)
                })
                .collect();
            let jump: Vec<bool> = (0..n)
                .map(|k| {
                    let pred = gmap(g, &glin, kps1[k]);
                    let pred_prev = gmap(g_prev, &glin_prev, kps1[k]);
                    let rx = (d_fixed[k].0 - d_prev[k].0) - (pred.0 - pred_prev.0);
                    let ry = (d_fixed[k].1 - d_prev[k].1) - (pred.1 - pred_prev.1);
                    rx.hypot(ry) > jump_px
                })
                .collect();
            let mut pts: Vec<Point> =
                kps1.iter().zip(&d_fixed).map(|(p, dk)| Point::new(p.x + dk.0, p.y + dk.1)).collect();
            if let Some(fit) = &fit {
                pts = fit.fit(&mask, &pts, &conf, size);
            }
            frames.push(pts);
            confidence.push(conf);
            jumps.push(jump);
            let t = (c1.0 + g.0 - glin[0] * c1.0 - glin[1] * c1.1, c1.1 + g.1 - glin[2] * c1.0 - glin[3] * c1.1);
            global.push([glin[0], glin[1], glin[2], glin[3], t.0, t.1]);
            d_prev = d_fixed;
            lin_prev = lins;
            (g_prev, glin_prev) = (g, glin);
        }
        let tracks = KeypointTracks {
            width: gif.width,
            height: gif.height,
            frames,
            confidence: Some(confidence),
            subject: Some(subject),
        };
        Ok((tracks, TrackReport { jumps, global }))
    }
}

impl KeypointSource for Tracker {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        self.run(gif, None, &|| false).map(|r| r.0)
    }
}

fn check_rim(rim: f64) -> Result<(), MotionError> {
    if (0.0..=1.0).contains(&rim) {
        Ok(())
    } else {
        Err(MotionError::InvalidParams(format!("the key points' rim share must be 0 to 1, not {rim}")))
    }
}

/// The key points the tracker places on frame 1 (exposed for tests and the UI).
pub fn initial_keypoints(gif: &DecodedGif, params: &TrackerParams) -> Result<Vec<Point>, MotionError> {
    if !(1..=64).contains(&params.count) {
        return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {}", params.count)));
    }
    check_rim(params.rim)?;
    let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
    let mask = foreground_mask_rgba(&first.rgba, gif.width, gif.height, params.background);
    if mask.count() == 0 {
        return Err(MotionError::NoForeground);
    }
    place_keypoints(&mask, params.count, params.rim)
}

/// Cell size (px) of the coarse grid the silhouette fit works on.
const FIT_CELL: usize = 4;
/// Confidence from which the silhouette fit leaves a tracked point where it is.
const FIT_FROZEN: f32 = 0.97;
/// A grid index off the silhouette fit's grid.
const NO_CELL: u32 = u32::MAX;
/// Weight of the squared deviation from the tracked position (in units of the
/// character's size) against the IoU gain.
const FIT_PULL: f64 = 0.3;

/// The frame-1 silhouette on a coarse grid, moved by the inverse-distance blend
/// (exponent 2) of key point displacements: the same field the text follows.
struct SilhouetteFit {
    gw: usize,
    gh: usize,
    /// Centres of the frame-1 silhouette's cells, full-res px.
    cells: Vec<(f64, f64)>,
    /// Normalised blend weights, `cells.len() × n`, row-major.
    weights: Vec<f64>,
    /// Per key point, the cells it moves noticeably (weight ≥ 2%) with that weight;
    /// the others are left in place when only that key point moves.
    near: Vec<Vec<(u32, f64)>>,
    kps1: Vec<Point>,
}

/// A mask on the coarse grid: a cell is set when most of its pixels are.
fn coarse(mask: &Mask) -> (usize, usize, Vec<bool>) {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let (gw, gh) = (w.div_ceil(FIT_CELL), h.div_ceil(FIT_CELL));
    let mut count = vec![0u16; gw * gh];
    for (i, _) in mask.data.iter().enumerate().filter(|(_, &b)| b) {
        count[(i / w / FIT_CELL) * gw + (i % w) / FIT_CELL] += 1;
    }
    let half = (FIT_CELL * FIT_CELL / 2) as u16;
    (gw, gh, count.into_iter().map(|c| c >= half).collect())
}

impl SilhouetteFit {
    fn new(mask1: &Mask, kps1: &[Point]) -> Self {
        let (gw, gh, grid) = coarse(mask1);
        let c = FIT_CELL as f64;
        let cells: Vec<(f64, f64)> = grid
            .iter()
            .enumerate()
            .filter(|(_, &b)| b)
            .map(|(i, _)| ((i % gw) as f64 * c + (c - 1.0) / 2.0, (i / gw) as f64 * c + (c - 1.0) / 2.0))
            .collect();
        let n = kps1.len();
        let mut weights = Vec::with_capacity(cells.len() * n);
        for &(x, y) in &cells {
            let w: Vec<f64> = kps1.iter().map(|k| 1.0 / ((k.x - x).powi(2) + (k.y - y).powi(2)).max(1e-6)).collect();
            let s: f64 = w.iter().sum();
            weights.extend(w.iter().map(|v| v / s));
        }
        let near = (0..n)
            .map(|k| {
                (0..cells.len())
                    .filter(|&i| weights[i * n + k] >= 0.02)
                    .map(|i| (i as u32, weights[i * n + k]))
                    .collect()
            })
            .collect();
        Self { gw, gh, cells, weights, near, kps1: kps1.to_vec() }
    }

    /// Cell column (or row, with `g = gh`) of a coordinate, or [`NO_CELL`] off the grid.
    #[inline]
    fn axis(v: f64, g: usize) -> u32 {
        if v < -0.5 {
            return NO_CELL;
        }
        // Truncation is floor here (non-negative), and avoids a libm call.
        let i = ((v + 0.5) / FIT_CELL as f64) as usize;
        if i < g {
            i as u32
        } else {
            NO_CELL
        }
    }

    /// Moves the tracked points (by coordinate search, at most 40 % of the
    /// character's size) where the blend best reproduces `mask`'s silhouette.
    fn fit(&self, mask: &Mask, tracked: &[Point], conf: &[f32], size: f64) -> Vec<Point> {
        let n = self.kps1.len();
        let (gw, gh, target) = coarse(mask);
        if self.cells.is_empty() || (gw, gh) != (self.gw, self.gh) || !target.contains(&true) {
            return tracked.to_vec();
        }
        let d0: Vec<(f64, f64)> = tracked.iter().zip(&self.kps1).map(|(p, k)| (p.x - k.x, p.y - k.y)).collect();
        let mut d = d0.clone();
        let pos: Vec<(f64, f64)> = self
            .cells
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                let w = &self.weights[i * n..(i + 1) * n];
                let (dx, dy) = w.iter().zip(&d).fold((0.0, 0.0), |s, (wk, dk)| (s.0 + wk * dk.0, s.1 + wk * dk.1));
                (x + dx, y + dy)
            })
            .collect();
        let mut count = vec![0u16; gw * gh];
        let n_target = target.iter().filter(|&&b| b).count() as i64;
        // Cells covered: in the target, and outside it.
        let (mut hit, mut spill) = (0i64, 0i64);
        let bump = |count: &mut [u16], c: usize, up: bool, hit: &mut i64, spill: &mut i64| {
            let was = count[c] > 0;
            if up {
                count[c] += 1;
            } else {
                count[c] -= 1;
            }
            let now = count[c] > 0;
            if was != now {
                let s = if now { 1 } else { -1 };
                if target[c] {
                    *hit += s;
                } else {
                    *spill += s;
                }
            }
        };
        // Each sample's position and grid column and row, kept apart: a move along x
        // leaves the row alone (y + w·0 = y), so only one coordinate is recomputed.
        let (mut px, mut py): (Vec<f64>, Vec<f64>) = pos.iter().copied().unzip();
        let mut ax: Vec<u32> = px.iter().map(|&x| Self::axis(x, gw)).collect();
        let mut ay: Vec<u32> = py.iter().map(|&y| Self::axis(y, gh)).collect();
        for (&x, &y) in ax.iter().zip(&ay) {
            if x != NO_CELL && y != NO_CELL {
                bump(&mut count, y as usize * gw + x as usize, true, &mut hit, &mut spill);
            }
        }
        let size2 = size.max(1.0).powi(2);
        // Points that match their frame-1 appearance well are trusted: the pull grows
        // 30-fold from confidence 0.8 to 0.9, so clean tracks are left alone.
        let pull: Vec<f64> =
            conf.iter().map(|&c| FIT_PULL * 30f64.powf(((f64::from(c) - 0.8) / 0.1).clamp(0.0, 1.0)) / size2).collect();
        let score = |hit: i64, spill: i64, d: &[(f64, f64)]| {
            let iou = hit as f64 / (n_target + spill).max(1) as f64;
            let dev: f64 =
                d.iter().zip(&d0).zip(&pull).map(|((a, b), m)| m * ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2))).sum();
            iou - dev
        };
        let mut best = score(hit, spill, &d);
        let mut changed: Vec<(Option<usize>, Option<usize>)> = Vec::new();
        let limit2 = (0.4 * size).powi(2);
        for step in [12.0, 6.0, 3.0, 1.5] {
            for _ in 0..3 {
                let mut improved = false;
                // A point that matches its frame-1 looks almost exactly stays put: on the
                // coarse grid, nudging a point on the rim can gain a few cells of IoU that
                // are not really there.
                for k in (0..n).filter(|&k| conf[k] < FIT_FROZEN) {
                    for (sx, sy) in [(step, 0.0), (-step, 0.0), (0.0, step), (0.0, -step)] {
                        let nd = (d[k].0 + sx, d[k].1 + sy);
                        if (nd.0 - d0[k].0).powi(2) + (nd.1 - d0[k].1).powi(2) > limit2 {
                            continue;
                        }
                        let (h0, s0) = (hit, spill);
                        // The moving coordinate, its grid index, the fixed index, and
                        // the cell index strides of both.
                        let (v, a, fixed, sm, sf, g, st) = if sy == 0.0 {
                            (&mut px, &mut ax, &ay, 1, gw, gw, sx)
                        } else {
                            (&mut py, &mut ay, &ax, gw, 1, gh, sy)
                        };
                        // Cells that changed, as (old cell, new cell), to undo
                        // a rejected move without another pass.
                        changed.clear();
                        for &(i, w) in &self.near[k] {
                            let i = i as usize;
                            let nb = Self::axis(v[i] + w * st, g);
                            // Each sample's cell is cached: one lookup per move.
                            if nb != a[i] && fixed[i] != NO_CELL {
                                let f = fixed[i] as usize * sf;
                                let old = (a[i] != NO_CELL).then(|| f + a[i] as usize * sm);
                                let new = (nb != NO_CELL).then(|| f + nb as usize * sm);
                                if let Some(c) = old {
                                    bump(&mut count, c, false, &mut hit, &mut spill);
                                }
                                if let Some(c) = new {
                                    bump(&mut count, c, true, &mut hit, &mut spill);
                                }
                                changed.push((old, new));
                            }
                        }
                        let old = d[k];
                        d[k] = nd;
                        let s = score(hit, spill, &d);
                        if s > best + 1e-9 {
                            best = s;
                            improved = true;
                            // The same sums as in the trial, so the same positions.
                            for &(i, w) in &self.near[k] {
                                let i = i as usize;
                                v[i] += w * st;
                                a[i] = Self::axis(v[i], g);
                            }
                        } else {
                            d[k] = old;
                            for &(old, new) in &changed {
                                if let Some(c) = new {
                                    bump(&mut count, c, false, &mut hit, &mut spill);
                                }
                                if let Some(c) = old {
                                    bump(&mut count, c, true, &mut hit, &mut spill);
                                }
                            }
                            debug_assert_eq!((hit, spill), (h0, s0));
                        }
                    }
                }
                if !improved {
                    break;
                }
            }
        }
        self.kps1.iter().zip(&d).map(|(k, dk)| Point::new(k.x + dk.0, k.y + dk.1)).collect()
    }
}
