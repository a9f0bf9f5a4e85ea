//! Template matching on image pyramids: a frame's features, the parts' frame-1 templates and
//! their coarse-to-fine search for a shift and linear part.

use crate::mask::Mask;

use super::tuning::{
    Refine, FINE_RADIUS, LEVELS, MASK_WEIGHT, MAX_SAMPLES, OUTSIDE_PENALTY, REFINE_GAIN, REFINE_MIN_STEP,
    REFINE_RADIUS, START_MARGIN, TRUNC, UNSEEN_Q,
};

/// One pyramid level of a frame: 4 features per pixel (R, G, B, 255·foreground).
/// They are stored × 16 as integers: level 0 holds integers 0..=255 and each level
/// averages 2×2, so up to level 2 every feature is a multiple of 1/16 and this is
/// exact; the cost's sums are then exact too, in any order.
pub(super) struct Level {
    pub(super) w: usize,
    pub(super) h: usize,
    pub(super) q: Vec<[u16; 4]>,
    /// What lies outside the image: the background.
    pub(super) outside: [u16; 4],
    /// Whether a template sample that falls outside the image is left out of the cost
    /// (a frame: the character may go on past the edge) or compared with `outside`.
    pub(super) unseen_outside: bool,
}

impl Level {
    /// The features (R, G, B, 255·foreground) at a pixel.
    #[inline]
    pub(super) fn at(&self, x: i32, y: i32) -> [f32; 4] {
        self.at_q(x, y).map(|v| f32::from(v) / 16.0)
    }

    #[inline]
    pub(super) fn at_q(&self, x: i32, y: i32) -> &[u16; 4] {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            &self.outside
        } else {
            &self.q[y as usize * self.w + x as usize]
        }
    }

    pub(super) fn half(&self) -> Level {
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

pub(super) fn pyramid(rgba: &[u8], mask: &Mask, bg: [u8; 3]) -> Vec<Level> {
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
pub(super) type Lin = [f64; 4];
pub(super) const IDENTITY: Lin = [1.0, 0.0, 0.0, 1.0];

pub(super) fn lin_mul(m: &Lin, n: &Lin) -> Lin {
    [m[0] * n[0] + m[1] * n[2], m[0] * n[1] + m[1] * n[3], m[2] * n[0] + m[3] * n[2], m[2] * n[1] + m[3] * n[3]]
}

pub(super) fn lin_apply(m: &Lin, v: (f64, f64)) -> (f64, f64) {
    (m[0] * v.0 + m[1] * v.1, m[2] * v.0 + m[3] * v.1)
}

/// A part's template at one level: positions (in the level's pixels) and frame-1 features.
pub(super) struct Template {
    pub(super) pos: Vec<(f32, f32)>,
    /// Features × 16, as in [`Level`].
    pub(super) q: Vec<[u16; 4]>,
}

impl Template {
    /// Sample positions under p ↦ anchor + lin (p − anchor), rounded; integer shifts
    /// are then added exactly. `w` is the width of the level they will be read from.
    pub(super) fn warp(&self, lin: &Lin, anchor: (f64, f64), w: usize) -> Warped {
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

    pub(super) fn cost(&self, warped: &Warped, img: &Level, dx: i32, dy: i32) -> f32 {
        self.cost_below(warped, img, dx, dy, f32::MAX)
    }

    /// [`Template::cost`], but gives up (returning at least `bound`) as soon as the
    /// mean can no longer come out below `bound`: most shifts of a search lose early.
    pub(super) fn cost_below(&self, warped: &Warped, img: &Level, dx: i32, dy: i32, bound: f32) -> f32 {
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
pub(super) struct Warped {
    pub(super) pts: Vec<(i32, i32)>,
    /// `y · w + x` of each sample (empty when `w` is `usize::MAX`).
    pub(super) off: Vec<i32>,
    pub(super) w: usize,
    /// Bounding box of `pts`, inclusive.
    pub(super) lo: (i32, i32),
    pub(super) hi: (i32, i32),
}

/// Truncated difference of one sample, × 16. Features are multiples of 1/16 in
/// 0..=255 and a template has at most 700 samples, so the f32 sums this replaces were
/// exact (below 2^24 / 16) and equal `isum / 16`.
#[inline]
pub(super) fn sample_cost(g: &[u16; 4], f: &[u16; 4]) -> u32 {
    let d = |a: u16, b: u16| u32::from(a.abs_diff(b));
    (d(g[0], f[0]) + d(g[1], f[1]) + d(g[2], f[2]) + d(g[3], f[3])).min(TRUNC as u32 * 16)
}

/// The next f32 above `v` (`f32::next_up`, which needs a newer Rust than the MSRV).
pub(super) fn next_up(v: f32) -> f32 {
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
pub(super) fn round_i32(v: f32) -> i32 {
    // Truncation is floor for positive values.
    (v + 1_048_576.5) as i32 - 1_048_576
}

pub(super) fn templates(region: &[(i32, i32)], levels: &[Level]) -> Vec<Template> {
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
pub(super) struct Search<'a> {
    pub(super) tpl: &'a [Template],
    /// Full-resolution point the template's linear map is centred on; the tracked
    /// displacement is this point's.
    pub(super) anchor: (f64, f64),
    /// Radius of the exhaustive shift search at the coarsest level.
    pub(super) radius: i32,
    /// Displacement the search is pulled towards, and the pull's strength.
    pub(super) prior: (f64, f64),
    pub(super) pull: f32,
    /// Linear part the refinement is pulled towards, and how it is refined; `None` keeps
    /// the starting linear part.
    pub(super) refine: Option<(Lin, Refine)>,
    /// Penalise the anchor landing off the character.
    pub(super) stay_inside: bool,
}

/// Outcome of a [`Search`]: displacement of the anchor (full-res px), linear part, cost.
#[derive(Clone, Copy)]
pub(super) struct Found {
    pub(super) d: (f64, f64),
    pub(super) lin: Lin,
    pub(super) cost: f32,
}

impl Search<'_> {
    /// Best integer shift within `radius` of `centre` at level `l` for a fixed linear part,
    /// among those that cost less than `bound` (`(centre, bound)` when none does).
    pub(super) fn shifts(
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
    #[allow(clippy::too_many_arguments, reason = "the search window and its pull, as in `shifts`")]
    pub(super) fn shifts_pulled(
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
    pub(super) fn run(&self, pyr: &[Level], starts: &[((f64, f64), Lin)]) -> Found {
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
            let (nd, mut cost) = self.shifts(pyr, l, &lin, d, FINE_RADIUS, f32::MAX);
            d = nd;
            // Refine the linear part at ½ resolution: enough samples, still cheap.
            if let (Some((target, Refine { lambda, step: step0, rounds })), 1) = (self.refine, l) {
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
                        let target = cost - REFINE_GAIN;
                        let mut bound = target - r;
                        while bound + r < target {
                            bound = next_up(bound);
                        }
                        let (cd, cc) = self.shifts(pyr, l, &cand, d, REFINE_RADIUS, bound);
                        if cc >= bound {
                            continue;
                        }
                        let cc = cc + r;
                        if cc < cost - REFINE_GAIN {
                            (d, lin, cost, improved) = (cd, cand, cc, true);
                        }
                    }
                    if !improved {
                        step *= 0.5;
                        if step < REFINE_MIN_STEP {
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
            let (sd, sc) = self.shifts_pulled(pyr, 0, slin, c, FINE_RADIUS, bound, pull);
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
