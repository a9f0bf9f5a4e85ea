//! The silhouette fit: built-in key points nudged so that the inverse-distance blend of
//! their displacements reproduces the frame's silhouette.
//!
//! The fit is a continuous function of its inputs (issue #19: the same character as GIF and
//! as MP4 must give the same key points): cells carry their share of silhouette pixels, the
//! moved cells are splatted bilinearly, the objective is a fuzzy IoU, and each coordinate
//! takes a clamped Newton step read from the objective at ± a scale. A pixel more or less in
//! a mask, or a slightly lower confidence, moves the result a little, never by a grid step.

use wakey_core::Point;

use crate::mask::Mask;

/// Cell size (px) of the coarse grid the silhouette fit works on.
const FIT_CELL: usize = 4;
/// Confidence at which the silhouette fit leaves a tracked point where it is ...
const FIT_FROZEN: f64 = 0.97;
/// ... its mobility falling from 1 to 0 over this much confidence below it.
const FIT_FREEZE_RAMP: f64 = 0.02;
/// Weight of the squared deviation from the tracked position (in units of the
/// character's size) against the IoU gain.
const FIT_PULL: f64 = 0.3;
/// The pull grows by this factor ...
const FIT_PULL_GAIN: f64 = 10.0;
/// ... from this confidence, over the next `FIT_PULL_RAMP` (up to [`FIT_FROZEN`]; a gentler
/// ramp than 30-fold over 0.1, so that a video's slightly lower confidences move points less).
const FIT_PULL_FROM: f64 = 0.8;
const FIT_PULL_RAMP: f64 = 0.17;
/// A key point moves the cells whose blend weight for it is at least this (the others, by
/// less than 5 % of its move, stay in place: a third of the fit's time for the same IoU).
const FIT_NEAR: f64 = 0.05;
/// How far the fit may move a point from where it was tracked, as a share of the
/// character's size.
const FIT_REACH: f64 = 0.4;
/// The scales (px) at which each coordinate's slope and curvature are read, coarse to
/// fine; a step is at most the scale ...
const FIT_SCALES: [f64; 3] = [12.0, 6.0, 3.0];
/// ... and every point is stepped this many times per scale.
const FIT_SWEEPS: usize = 2;

/// The frame-1 silhouette on a coarse grid, moved by the inverse-distance blend
/// (exponent 2) of key point displacements: the same field the text follows.
pub(super) struct SilhouetteFit {
    gw: usize,
    gh: usize,
    /// Centres of the cells with some of the frame-1 silhouette (full-res px) and the
    /// share of their pixels that are set.
    cells: Vec<(f64, f64, f64)>,
    /// Normalised blend weights, `cells.len() × n`, row-major.
    weights: Vec<f64>,
    /// Per key point, the cells it moves (weight ≥ [`FIT_NEAR`]) with that weight.
    near: Vec<Vec<(u32, f64)>>,
    kps1: Vec<Point>,
}

/// Each coarse cell's share of set pixels.
fn coverage(mask: &Mask) -> (usize, usize, Vec<f64>) {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let (gw, gh) = (w.div_ceil(FIT_CELL), h.div_ceil(FIT_CELL));
    let mut count = vec![0u16; gw * gh];
    for (i, _) in mask.data.iter().enumerate().filter(|(_, &b)| b) {
        count[(i / w / FIT_CELL) * gw + (i % w) / FIT_CELL] += 1;
    }
    let full = (FIT_CELL * FIT_CELL) as f64;
    (gw, gh, count.into_iter().map(|c| f64::from(c) / full).collect())
}

/// `x.floor()`, to the bit, without a call: the baseline x86-64 target has no rounding
/// instruction, and the splat floors two coordinates for every cell it moves. Below 2⁵² in
/// magnitude the truncation to an integer is exact and so is the step down from it; the
/// sign is `x`'s (−0 stays −0); larger values, infinities and NaN take the library's.
#[inline]
fn floor(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = x as i64 as f64;
        (if t > x { t - 1.0 } else { t }).copysign(x)
    } else {
        x.floor()
    }
}

/// A cell's part in the fuzzy IoU: its covered share (density capped at 1) against the
/// target's, as (intersection, union).
#[inline]
fn part(dens: f64, target: f64) -> (f64, f64) {
    let c = dens.min(1.0);
    (c.min(target), c.max(target))
}

/// The moving state of one fit: the moved cells' density on the grid and the fuzzy IoU's
/// sums.
struct State<'a> {
    gw: usize,
    gh: usize,
    target: &'a [f64],
    dens: Vec<f64>,
    inter: f64,
    union: f64,
    /// Cells touched by a trial move, their density before it, and a stamp per cell that
    /// keeps each listed once.
    touched: Vec<(usize, f64)>,
    stamp: Vec<u32>,
    now: u32,
}

impl State<'_> {
    /// The four grid cells (index, bilinear weight) a cell moved to (x, y) lands on; cells
    /// off the grid get index `usize::MAX`.
    #[inline]
    fn corners(&self, x: f64, y: f64) -> [(usize, f64); 4] {
        let c = FIT_CELL as f64;
        let (u, v) = ((x - (c - 1.0) / 2.0) / c, (y - (c - 1.0) / 2.0) / c);
        let (u0, v0) = (floor(u), floor(v));
        let (fx, fy) = (u - u0, v - v0);
        let (i0, j0) = (u0 as i64, v0 as i64);
        let at = |i: i64, j: i64| {
            if i >= 0 && j >= 0 && (i as usize) < self.gw && (j as usize) < self.gh {
                j as usize * self.gw + i as usize
            } else {
                usize::MAX
            }
        };
        [
            (at(i0, j0), (1.0 - fx) * (1.0 - fy)),
            (at(i0 + 1, j0), fx * (1.0 - fy)),
            (at(i0, j0 + 1), (1.0 - fx) * fy),
            (at(i0 + 1, j0 + 1), fx * fy),
        ]
    }

    /// Adds `a` splatted at (x, y), noting the cells it changes when `note`.
    #[inline]
    fn splat(&mut self, x: f64, y: f64, a: f64, note: bool) {
        for (c, w) in self.corners(x, y) {
            if c == usize::MAX || w == 0.0 {
                continue;
            }
            if note && self.stamp[c] != self.now {
                self.stamp[c] = self.now;
                self.touched.push((c, self.dens[c]));
            }
            self.dens[c] += a * w;
        }
    }

    fn sums(&mut self) {
        (self.inter, self.union) = self
            .dens
            .iter()
            .zip(self.target)
            .map(|(&d, &t)| part(d, t))
            .fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
    }

    /// The sums after the moves noted since the last [`Self::begin`].
    fn moved_sums(&self) -> (f64, f64) {
        self.touched.iter().fold((self.inter, self.union), |s, &(c, old)| {
            let (i0, u0) = part(old, self.target[c]);
            let (i1, u1) = part(self.dens[c], self.target[c]);
            (s.0 + i1 - i0, s.1 + u1 - u0)
        })
    }

    fn begin(&mut self) {
        self.touched.clear();
        self.now = self.now.wrapping_add(1);
        if self.now == 0 {
            self.stamp.fill(0);
            self.now = 1;
        }
    }

    fn undo(&mut self) {
        for &(c, old) in &self.touched {
            self.dens[c] = old;
        }
    }
}

fn iou(inter: f64, union: f64) -> f64 {
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

impl SilhouetteFit {
    pub(super) fn new(mask1: &Mask, kps1: &[Point]) -> Self {
        let (gw, gh, cover) = coverage(mask1);
        let c = FIT_CELL as f64;
        let cells: Vec<(f64, f64, f64)> = cover
            .iter()
            .enumerate()
            .filter(|(_, &a)| a > 0.0)
            .map(|(i, &a)| ((i % gw) as f64 * c + (c - 1.0) / 2.0, (i / gw) as f64 * c + (c - 1.0) / 2.0, a))
            .collect();
        let n = kps1.len();
        let mut weights = Vec::with_capacity(cells.len() * n);
        for &(x, y, _) in &cells {
            let w: Vec<f64> = kps1.iter().map(|k| 1.0 / ((k.x - x).powi(2) + (k.y - y).powi(2)).max(1e-6)).collect();
            let s: f64 = w.iter().sum();
            weights.extend(w.iter().map(|v| v / s));
        }
        let near = (0..n)
            .map(|k| {
                (0..cells.len())
                    .filter(|&i| weights[i * n + k] >= FIT_NEAR)
                    .map(|i| (i as u32, weights[i * n + k]))
                    .collect()
            })
            .collect();
        Self { gw, gh, cells, weights, near, kps1: kps1.to_vec() }
    }

    /// Moves the tracked points (at most 40 % of the character's size) where the blend
    /// best reproduces `mask`'s silhouette, against a pull towards where they were tracked
    /// that grows with their confidence.
    pub(super) fn fit(&self, mask: &Mask, tracked: &[Point], conf: &[f32], size: f64) -> Vec<Point> {
        let n = self.kps1.len();
        let (gw, gh, target) = coverage(mask);
        if self.cells.is_empty() || (gw, gh) != (self.gw, self.gh) || !target.iter().any(|&t| t > 0.0) {
            return tracked.to_vec();
        }
        let d0: Vec<(f64, f64)> = tracked.iter().zip(&self.kps1).map(|(p, k)| (p.x - k.x, p.y - k.y)).collect();
        let mut d = d0.clone();
        let mut pos: Vec<(f64, f64)> = self
            .cells
            .iter()
            .enumerate()
            .map(|(i, &(x, y, _))| {
                let w = &self.weights[i * n..(i + 1) * n];
                let (dx, dy) = w.iter().zip(&d).fold((0.0, 0.0), |s, (wk, dk)| (s.0 + wk * dk.0, s.1 + wk * dk.1));
                (x + dx, y + dy)
            })
            .collect();
        let mut st = State {
            gw,
            gh,
            target: &target,
            dens: vec![0.0; gw * gh],
            inter: 0.0,
            union: 0.0,
            touched: Vec::new(),
            stamp: vec![0; gw * gh],
            now: 0,
        };
        for (&(x, y), &(_, _, a)) in pos.iter().zip(&self.cells) {
            st.splat(x, y, a, false);
        }
        let size2 = size.max(1.0).powi(2);
        // Points that match their frame-1 appearance well are trusted: the pull grows
        // 10-fold from confidence 0.8 to 0.97, and from 0.95 to 0.97 the point's steps
        // shrink to nothing, so clean tracks are left alone.
        let pull: Vec<f64> = conf
            .iter()
            .map(|&c| {
                FIT_PULL * FIT_PULL_GAIN.powf(((f64::from(c) - FIT_PULL_FROM) / FIT_PULL_RAMP).clamp(0.0, 1.0)) / size2
            })
            .collect();
        let mobile: Vec<f64> =
            conf.iter().map(|&c| ((FIT_FROZEN - f64::from(c)) / FIT_FREEZE_RAMP).clamp(0.0, 1.0)).collect();
        // The least curvature a step assumes: the base pull's.
        let kappa = 2.0 * FIT_PULL / size2;
        let reach = FIT_REACH * size;
        let dev = |d: (f64, f64), k: usize| pull[k] * ((d.0 - d0[k].0).powi(2) + (d.1 - d0[k].1).powi(2));
        // Moves key point k's cells by (sx, sy), noting the cells changed.
        let shift = |st: &mut State<'_>, pos: &mut [(f64, f64)], k: usize, sx: f64, sy: f64, keep: bool| {
            st.begin();
            for &(i, w) in &self.near[k] {
                let i = i as usize;
                let (x, y) = pos[i];
                let a = self.cells[i].2;
                st.splat(x, y, -a, true);
                let (nx, ny) = (x + w * sx, y + w * sy);
                st.splat(nx, ny, a, true);
                if keep {
                    pos[i] = (nx, ny);
                }
            }
        };
        for h in FIT_SCALES {
            for _ in 0..FIT_SWEEPS {
                // Fresh sums, so that rounding does not build up over the moves.
                st.sums();
                for k in (0..n).filter(|&k| mobile[k] > 0.0) {
                    for (ex, ey) in [(1.0, 0.0), (0.0, 1.0)] {
                        let j0 = iou(st.inter, st.union) - dev(d[k], k);
                        let mut trial = |s: f64| {
                            shift(&mut st, &mut pos, k, s * ex, s * ey, false);
                            let (i, u) = st.moved_sums();
                            st.undo();
                            iou(i, u) - dev((d[k].0 + s * ex, d[k].1 + s * ey), k)
                        };
                        let (jp, jm) = (trial(h), trial(-h));
                        let slope = (jp - jm) / (2.0 * h);
                        let curv = (jp - 2.0 * j0 + jm) / (h * h);
                        let step = (slope / (-curv).max(kappa)).clamp(-h, h) * mobile[k];
                        let (mut sx, mut sy) = (step * ex, step * ey);
                        // Within reach of the tracked position.
                        let (ox, oy) = (d[k].0 + sx - d0[k].0, d[k].1 + sy - d0[k].1);
                        let r = ox.hypot(oy);
                        if r > reach {
                            sx = d0[k].0 + ox * reach / r - d[k].0;
                            sy = d0[k].1 + oy * reach / r - d[k].1;
                        }
                        shift(&mut st, &mut pos, k, sx, sy, true);
                        (st.inter, st.union) = st.moved_sums();
                        d[k] = (d[k].0 + sx, d[k].1 + sy);
                    }
                }
            }
        }
        self.kps1.iter().zip(&d).map(|(k, dk)| Point::new(k.x + dk.0, k.y + dk.1)).collect()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn floor_is_the_library_floor_to_the_bit() {
        let mut values = vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.5, -2.5, 1e-300, -1e-300, 4503599627370495.5];
        values.extend([-4503599627370495.5, 4503599627370496.0, -4503599627370497.0, 1e300, -1e300]);
        values.extend([f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE, -f64::MIN_POSITIVE]);
        values.extend([f64::from_bits(1), -f64::from_bits(1), 0.999_999_999_999_999_9, -0.999_999_999_999_999_9]);
        let mut x = 0.123_456_789_f64;
        for _ in 0..10_000 {
            // A spread of magnitudes and both signs.
            x = (x * 7919.0 + 0.317).fract();
            values.push((x - 0.5) * 10f64.powf(x * 40.0 - 10.0));
        }
        for v in values {
            assert_eq!(floor(v).to_bits(), v.floor().to_bits(), "floor({v:e})");
        }
    }

    use super::*;

    /// A disc of radius `r` about (cx, cy), plus the pixels in `extra`.
    fn disc(cx: f64, cy: f64, r: f64, extra: &[(usize, usize)]) -> Mask {
        let mut m = Mask::new(96, 96);
        for y in 0..96 {
            for x in 0..96 {
                m.data[y * 96 + x] = (x as f64 - cx).hypot(y as f64 - cy) <= r;
            }
        }
        for &(x, y) in extra {
            m.data[y * 96 + x] = true;
        }
        m
    }

    fn ring(cx: f64, cy: f64, r: f64) -> Vec<Point> {
        (0..6)
            .map(|i| f64::from(i) * std::f64::consts::TAU / 6.0)
            .map(|a| Point::new(cx + r * a.cos(), cy + r * a.sin()))
            .collect()
    }

    fn largest_gap(a: &[Point], b: &[Point]) -> f64 {
        a.iter().zip(b).map(|(p, q)| (*p - *q).hypot()).fold(0.0, f64::max)
    }

    #[test]
    fn the_fit_follows_the_silhouette_and_changes_little_for_a_little_change() {
        let kps1 = ring(40.0, 40.0, 12.0);
        let fit = SilhouetteFit::new(&disc(40.0, 40.0, 20.0, &[]), &kps1);
        // Frame f: the disc moved 8 px right, the points tracked where they were, with a
        // middling confidence (in the pull's ramp): the fit moves them most of the way.
        let target = disc(48.0, 40.0, 20.0, &[]);
        let low = vec![0.85f32; 6];
        let out = fit.fit(&target, &kps1, &low, 40.0);
        let dx: f64 = out.iter().zip(&kps1).map(|(p, k)| p.x - k.x).sum::<f64>() / 6.0;
        assert!(dx > 5.0, "mean move {dx} px of the 8");
        // A few pixels more on the rim move them a little ...
        let speck = disc(48.0, 40.0, 20.0, &[(69, 40), (69, 41), (70, 40)]);
        let near = largest_gap(&out, &fit.fit(&speck, &kps1, &low, 40.0));
        assert!(near < 0.5, "three pixels moved a point {near} px");
        // ... and so does a slightly lower confidence: 0.01 less moves a point 0.43 px here
        // (2.3 px with a pull ramped 30-fold over 0.1), 0.001 less 0.10 px.
        for (c, most) in [(0.84, 1.0), (0.849, 0.2)] {
            let lower = largest_gap(&out, &fit.fit(&target, &kps1, &[c; 6], 40.0));
            assert!(lower < most, "confidence {c} moved a point {lower} px");
        }
        // Points matched almost exactly are left where they were tracked.
        assert_eq!(fit.fit(&target, &kps1, &[0.98; 6], 40.0), kps1);
    }
}
