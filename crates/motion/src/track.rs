//! Key point sources: the built-in model-free tracker and key points from a file.
//!
//! The tracker spreads N key points over the character on frame 1 by k-means over
//! its foreground pixels; the Voronoi cell of each centre (dilated a little into the
//! background, so the silhouette edge is part of the template) is that key point's
//! "part". On every frame each part's translation is found by coarse-to-fine search
//! on an image pyramid, minimising a truncated colour + foreground difference
//! against **frame 1's** appearance (so nothing drifts), starting from the previous
//! frame's estimate shifted by the whole character's motion (so big jumps are
//! followed). Parts that match badly lean on their neighbours.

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
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self { count: 10, background: None }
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
/// Cost of a key point landing off the character (in truncated-difference units).
const OUTSIDE_PENALTY: f32 = 40.0;

/// One pyramid level of a frame: 4 features per pixel (R, G, B, 255·foreground).
struct Level {
    w: usize,
    h: usize,
    feat: Vec<[f32; 4]>,
    /// What lies outside the image: the background.
    outside: [f32; 4],
}

impl Level {
    #[inline]
    fn at(&self, x: i32, y: i32) -> &[f32; 4] {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            &self.outside
        } else {
            &self.feat[y as usize * self.w + x as usize]
        }
    }

    fn half(&self) -> Level {
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let mut feat = vec![[0.0; 4]; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = [0.0f32; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = self.at((2 * x + dx) as i32, (2 * y + dy) as i32);
                    for c in 0..4 {
                        s[c] += p[c];
                    }
                }
                feat[y * w + x] = s.map(|v| v * 0.25);
            }
        }
        Level { w, h, feat, outside: self.outside }
    }
}

fn pyramid(rgba: &[u8], mask: &Mask, bg: [u8; 3]) -> Vec<Level> {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let bgf = [f32::from(bg[0]), f32::from(bg[1]), f32::from(bg[2]), 0.0];
    let feat = (0..w * h)
        .map(|i| {
            let p = &rgba[i * 4..i * 4 + 4];
            // Transparent pixels carry arbitrary colours: show them as background.
            let rgb =
                if p[3] < 128 { [bgf[0], bgf[1], bgf[2]] } else { [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])] };
            let m = if mask.data[i] { 255.0 * MASK_WEIGHT } else { 0.0 };
            [rgb[0], rgb[1], rgb[2], m]
        })
        .collect();
    let mut levels = vec![Level { w, h, feat, outside: bgf }];
    for _ in 1..LEVELS {
        let next = levels[levels.len() - 1].half();
        levels.push(next);
    }
    levels
}

/// A part's template at one level: positions and frame-1 features.
struct Template {
    pos: Vec<(i32, i32)>,
    feat: Vec<[f32; 4]>,
}

impl Template {
    fn cost(&self, img: &Level, dx: i32, dy: i32) -> f32 {
        if self.pos.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0;
        for (&(x, y), f) in self.pos.iter().zip(&self.feat) {
            let g = img.at(x + dx, y + dy);
            let d = (g[0] - f[0]).abs() + (g[1] - f[1]).abs() + (g[2] - f[2]).abs() + (g[3] - f[3]).abs();
            sum += d.min(TRUNC);
        }
        sum / self.pos.len() as f32
    }
}

/// Spatial k-means over foreground pixels with farthest-point seeding; returns the
/// centres snapped to the nearest foreground pixel. Deterministic.
fn place_keypoints(mask: &Mask, n: usize) -> Result<Vec<Point>, MotionError> {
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

fn centroid(mask: &Mask) -> Option<(f64, f64)> {
    let w = mask.width as usize;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (i, _) in mask.data.iter().enumerate().filter(|(_, &b)| b) {
        sx += (i % w) as f64;
        sy += (i / w) as f64;
        n += 1;
    }
    (n > 0).then(|| (sx / n as f64, sy / n as f64))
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
        let feat = pos.iter().map(|&(x, y)| *img.at(x, y)).collect();
        out.push(Template { pos, feat });
    }
    out
}

/// Best integer shift within `radius` of `centre`, with a small pull towards `prior`
/// (both in the level's pixels).
fn search(
    t: &Template,
    img: &Level,
    centre: (i32, i32),
    radius: i32,
    prior: (f32, f32),
    pull: f32,
    kp: Option<(f32, f32)>,
) -> ((i32, i32), f32) {
    let mut best = ((centre.0, centre.1), f32::MAX);
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            let (x, y) = (centre.0 + dx, centre.1 + dy);
            let pen = pull * ((x as f32 - prior.0).powi(2) + (y as f32 - prior.1).powi(2));
            // The key point itself should stay on the character.
            let off = kp.map_or(0.0, |kp| {
                let m = img.at((kp.0 + x as f32).round() as i32, (kp.1 + y as f32).round() as i32)[3];
                OUTSIDE_PENALTY * (1.0 - m / (255.0 * MASK_WEIGHT))
            });
            let c = t.cost(img, x, y) + pen + off;
            if c < best.1 {
                best = ((x, y), c);
            }
        }
    }
    best
}

/// Coarse-to-fine translation of one template from candidate starts (full-res pixels).
fn track_part(
    tpl: &[Template],
    pyr: &[Level],
    starts: &[(f64, f64)],
    radius: i32,
    prior: (f64, f64),
    kp: Option<Point>,
) -> ((f64, f64), f32) {
    let top = LEVELS - 1;
    let s = f64::from(1u32 << top);
    let mut best = ((0, 0), f32::MAX);
    for &st in starts {
        let c = ((st.0 / s).round() as i32, (st.1 / s).round() as i32);
        let r = search(
            &tpl[top],
            &pyr[top],
            c,
            radius,
            ((prior.0 / s) as f32, (prior.1 / s) as f32),
            0.3,
            kp.map(|kp| ((kp.x / s) as f32, (kp.y / s) as f32)),
        );
        if r.1 < best.1 {
            best = r;
        }
    }
    let mut d = best.0;
    let mut cost = best.1;
    for l in (0..top).rev() {
        let s = f64::from(1u32 << l);
        let kpl = kp.map(|kp| ((kp.x / s) as f32, (kp.y / s) as f32));
        let r = search(
            &tpl[l],
            &pyr[l],
            (d.0 * 2, d.1 * 2),
            2,
            ((prior.0 / s) as f32, (prior.1 / s) as f32),
            0.3 / s as f32,
            kpl,
        );
        d = r.0;
        cost = r.1;
    }
    // Sub-pixel refinement by a parabola through the neighbours on each axis.
    let c0 = tpl[0].cost(&pyr[0], d.0, d.1);
    let sub = |a: f32, b: f32| {
        let den = a - 2.0 * c0 + b;
        if den > 1e-6 {
            f64::from(((a - b) / (2.0 * den)).clamp(-0.5, 0.5))
        } else {
            0.0
        }
    };
    let fx = sub(tpl[0].cost(&pyr[0], d.0 - 1, d.1), tpl[0].cost(&pyr[0], d.0 + 1, d.1));
    let fy = sub(tpl[0].cost(&pyr[0], d.0, d.1 - 1), tpl[0].cost(&pyr[0], d.0, d.1 + 1));
    ((f64::from(d.0) + fx, f64::from(d.1) + fy), cost.min(c0))
}

impl KeypointSource for Tracker {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        let n = self.params.count;
        if !(1..=64).contains(&n) {
            return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {n}")));
        }
        let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
        let npx = gif.width as usize * gif.height as usize;
        if gif.frames.iter().any(|f| f.rgba.len() != npx * 4) {
            return Err(MotionError::InvalidParams("a frame's pixel buffer does not match the GIF size".into()));
        }
        let bg = self.params.background.unwrap_or_else(|| estimate_background(&first.rgba, gif.width, gif.height));
        let bg_opt = self.params.background;
        let mask1 = foreground_mask_rgba(&first.rgba, gif.width, gif.height, bg_opt);
        let subject = mask1.bounds().ok_or(MotionError::NoForeground)?;
        let kps1 = place_keypoints(&mask1, n)?;
        let pyr1 = pyramid(&first.rgba, &mask1, bg);
        let regions = part_regions(&mask1, &kps1);
        let tpls: Vec<Vec<Template>> = regions.iter().map(|r| templates(r, &pyr1)).collect();
        let whole: Vec<(i32, i32)> = regions.iter().flatten().copied().collect();
        let whole_tpl = templates(&whole, &pyr1);
        // Cost of a part against background only: the scale for confidence.
        let empty = Level { w: 0, h: 0, feat: Vec::new(), outside: pyr1[0].outside };
        let scale: Vec<f32> = tpls.iter().map(|t| t[0].cost(&empty, 0, 0).max(1.0)).collect();

        let mut frames = vec![kps1.clone()];
        let mut confidence = vec![vec![1.0f32; n]];
        let mut d_prev = vec![(0.0f64, 0.0f64); n];
        let mut g_prev = (0.0f64, 0.0f64);
        for f in &gif.frames[1..] {
            let mask = foreground_mask_rgba(&f.rgba, gif.width, gif.height, bg_opt);
            let pyr = pyramid(&f.rgba, &mask, bg);
            // Whole-character shift first: it carries every part through big jumps.
            // The mask's centroid shift is a cheap guess that survives any jump.
            let shift = match (centroid(&mask1), centroid(&mask)) {
                (Some(a), Some(b)) => (b.0 - a.0, b.1 - a.1),
                _ => (0.0, 0.0),
            };
            let (g, _) = track_part(&whole_tpl, &pyr, &[g_prev, shift, (0.0, 0.0)], 10, g_prev, None);
            let mut d = Vec::with_capacity(n);
            let mut conf = Vec::with_capacity(n);
            for (k, t) in tpls.iter().enumerate() {
                let carried = (d_prev[k].0 + g.0 - g_prev.0, d_prev[k].1 + g.1 - g_prev.1);
                let (dk, cost) = track_part(t, &pyr, &[carried, d_prev[k], g], 6, carried, Some(kps1[k]));
                d.push(dk);
                conf.push((1.0 - cost / (0.6 * scale[k])).clamp(0.0, 1.0));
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
            frames.push(kps1.iter().zip(&d_fixed).map(|(p, dk)| Point::new(p.x + dk.0, p.y + dk.1)).collect());
            confidence.push(conf);
            d_prev = d_fixed;
            g_prev = g;
        }
        Ok(KeypointTracks {
            width: gif.width,
            height: gif.height,
            frames,
            confidence: Some(confidence),
            subject: Some(subject),
        })
    }
}

/// The key points the tracker places on frame 1 (exposed for tests and the UI).
pub fn initial_keypoints(gif: &DecodedGif, params: &TrackerParams) -> Result<Vec<Point>, MotionError> {
    if !(1..=64).contains(&params.count) {
        return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {}", params.count)));
    }
    let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
    let mask = foreground_mask_rgba(&first.rgba, gif.width, gif.height, params.background);
    if mask.count() == 0 {
        return Err(MotionError::NoForeground);
    }
    place_keypoints(&mask, params.count)
}
