//! One tracking run as context structs: [`Reference`] holds what frame 1 teaches (key
//! points, templates, scales), [`Carry`] the motion handed from each frame to the next, and
//! [`FrameCtx`] one frame's work in small steps (whole character, each part, a lost part's
//! core, neighbours, jumps). [`track`] strings them together.

use wakey_core::{KeypointTracks, Point, Rect};

use super::fit::SilhouetteFit;
use super::matcher::{lin_apply, pyramid, templates, Found, Level, Lin, Search, Template, IDENTITY};
use super::place::{part_regions, place_keypoints};
use super::tuning::{
    CONFIDENCE_SCALE, CORE, CORE_IN_VIEW, CORE_MARGIN, CORE_RADIUS_MAX, CORE_RADIUS_MIN, CORE_RADIUS_SHARE, CORE_RIM,
    CORE_TURNS, DOUBT_CONF_DROP, DOUBT_CONF_TYPICAL, DOUBT_GAIN, DOUBT_SHARE, DOUBT_SHARE_OF_TYPICAL, DOUBT_SLOPE,
    JUMP_MIN_PX, JUMP_SHARE, LOW_CONFIDENCE, PART, WHOLE,
};
use super::{check_rim, Doubt, TrackReport, TrackerParams};
use crate::mask::{estimate_background, foreground_mask_rgba, Mask};
use crate::{DecodedGif, MotionError};

/// What frame 1 gives every later frame to match against.
pub(super) struct Reference {
    /// Background colour used for transparent pixels and off the image.
    bg: [u8; 3],
    /// The caller's background, if any (`None`: each frame's mask estimates its own).
    bg_given: Option<[u8; 3]>,
    width: u32,
    height: u32,
    /// The character's bounding box on frame 1.
    subject: Rect,
    /// Its size: the larger side of `subject` (px).
    size: f64,
    /// Frame 1's mask moments (centroid x, y and spread along x, y).
    mom1: (f64, f64, f64, f64),
    /// Frame 1's centroid: the anchor of the whole character's linear motion.
    c1: (f64, f64),
    /// The key points on frame 1.
    kps1: Vec<Point>,
    /// Whether each key point lies on the character (only those are kept on it).
    on_char: Vec<bool>,
    /// Each part's templates, one per pyramid level.
    parts: Vec<Vec<Template>>,
    /// Each part's core (empty unless the part ends a limb, see [`CORE_RIM`]).
    cores: Vec<Vec<Template>>,
    /// All parts together: the whole character.
    whole: Vec<Template>,
    /// Each part's (and core's) cost against plain background: the confidence scale.
    part_scale: Vec<f32>,
    core_scale: Vec<f32>,
    /// The silhouette fit of built-in key points (`None` for given points).
    fit: Option<SilhouetteFit>,
    /// Residual motion (px) from which a key point is flagged as a jump.
    jump_px: f64,
}

impl Reference {
    /// Checks the input and learns frame 1: its mask, key points (built-in unless `given`),
    /// parts, cores and their templates.
    pub(super) fn new(gif: &DecodedGif, params: &TrackerParams, given: Option<&[Point]>) -> Result<Self, MotionError> {
        let n = given.map_or(params.count, <[Point]>::len);
        if !(1..=64).contains(&n) {
            return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {n}")));
        }
        check_rim(params.rim)?;
        let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
        let npx = gif.width as usize * gif.height as usize;
        if gif.frames.iter().any(|f| f.rgba.len() != npx * 4) {
            return Err(MotionError::InvalidParams("a frame's pixel buffer does not match the GIF size".into()));
        }
        let bg = params.background.unwrap_or_else(|| estimate_background(&first.rgba, gif.width, gif.height));
        let mask1 = foreground_mask_rgba(&first.rgba, gif.width, gif.height, params.background);
        let subject = mask1.bounds().ok_or(MotionError::NoForeground)?;
        let mom1 = mask1.moments().ok_or(MotionError::NoForeground)?;
        let kps1 = match given {
            Some(p) => p.to_vec(),
            None => place_keypoints(&mask1, n, params.rim)?,
        };
        // Given points may sit on the outline; only points on the character are kept on it.
        let on_char = kps1.iter().map(|p| mask1.get(p.x.round() as i64, p.y.round() as i64)).collect();
        let pyr1 = pyramid(&first.rgba, &mask1, bg);
        let regions = part_regions(&mask1, &kps1);
        let parts: Vec<Vec<Template>> = regions.iter().map(|r| templates(r, &pyr1)).collect();
        let cores: Vec<Vec<Template>> =
            regions.iter().enumerate().map(|(k, r)| core_templates(&mask1, &kps1, k, r, &pyr1)).collect();
        let whole_region: Vec<(i32, i32)> = regions.iter().flatten().copied().collect();
        let whole = templates(&whole_region, &pyr1);
        let outside = pyr1[0].outside;
        let part_scale = parts.iter().map(|t| background_cost(t, outside)).collect();
        let core_scale = cores.iter().map(|t| if t.is_empty() { 1.0 } else { background_cost(t, outside) }).collect();
        let size = subject.width().max(subject.height());
        // The built-in key points exist to drive the inverse-distance blend, so they
        // are nudged to reproduce each frame's silhouette under it; given points are
        // tracked as they are.
        let fit = given.is_none().then(|| SilhouetteFit::new(&mask1, &kps1));
        Ok(Reference {
            bg,
            bg_given: params.background,
            width: gif.width,
            height: gif.height,
            subject,
            size,
            mom1,
            c1: (mom1.0, mom1.1),
            kps1,
            on_char,
            parts,
            cores,
            whole,
            part_scale,
            core_scale,
            fit,
            jump_px: (JUMP_SHARE * size).max(JUMP_MIN_PX),
        })
    }

    fn n(&self) -> usize {
        self.kps1.len()
    }

    /// The displacement of frame-1 point `p` under the whole character's motion: shift `g`
    /// of the centroid and linear part `lin` about it.
    fn carry(&self, g: (f64, f64), lin: &Lin, p: Point) -> (f64, f64) {
        let c1 = self.c1;
        let v = lin_apply(lin, (p.x - c1.0, p.y - c1.1));
        (c1.0 + g.0 + v.0 - p.x, c1.1 + g.1 + v.1 - p.y)
    }

    /// The whole character's motion as `[a, b, c, d, e, f]` (see [`TrackReport::global`]).
    fn global(&self, g: (f64, f64), glin: &Lin) -> [f64; 6] {
        let c1 = self.c1;
        let t = (c1.0 + g.0 - glin[0] * c1.0 - glin[1] * c1.1, c1.1 + g.1 - glin[2] * c1.0 - glin[3] * c1.1);
        [glin[0], glin[1], glin[2], glin[3], t.0, t.1]
    }
}

/// A part's core: its pixels near the key point. A thin limb's part is mostly the body
/// behind it; when the part matches badly, its core alone is searched for over a wider
/// range (a swung arm's hand looks like itself, its part does not). Only a limb's end gets
/// one: inside a flat-coloured body a core would match anywhere. At an end, much of the
/// core is the rim of background around the silhouette ([`CORE_RIM`]).
fn core_templates(mask1: &Mask, kps1: &[Point], k: usize, region: &[(i32, i32)], pyr1: &[Level]) -> Vec<Template> {
    let nn = (0..kps1.len()).filter(|&j| j != k).map(|j| (kps1[j] - kps1[k]).hypot()).fold(f64::MAX, f64::min);
    let rho = (CORE_RADIUS_SHARE * nn).clamp(CORE_RADIUS_MIN, CORE_RADIUS_MAX);
    let (x, y) = (kps1[k].x, kps1[k].y);
    let core: Vec<(i32, i32)> =
        region.iter().copied().filter(|&(px, py)| (f64::from(px) - x).hypot(f64::from(py) - y) <= rho).collect();
    let off = core.iter().filter(|&&(px, py)| !mask1.get(i64::from(px), i64::from(py))).count();
    if (off as f64) < CORE_RIM * core.len() as f64 {
        return Vec::new();
    }
    templates(&core, pyr1)
}

/// Cost of a template against background only (at least 1): the scale for confidence.
fn background_cost(t: &[Template], outside: [u16; 4]) -> f32 {
    let empty = Level { w: 0, h: 0, q: Vec::new(), outside, unseen_outside: false };
    let w = t[0].warp(&IDENTITY, (0.0, 0.0), 0);
    t[0].cost(&w, &empty, 0, 0).max(1.0)
}

/// Confidence of a match of cost `cost` against a template whose background cost is `scale`.
fn confidence(cost: f32, scale: f32) -> f32 {
    (1.0 - cost / (CONFIDENCE_SCALE * scale)).clamp(0.0, 1.0)
}

/// The motion one frame hands to the next.
pub(super) struct Carry {
    /// Each key point's displacement from frame 1 (after leaning on neighbours).
    d: Vec<(f64, f64)>,
    /// Each part's linear part.
    lin: Vec<Lin>,
    /// The whole character's centroid shift and linear part.
    g: (f64, f64),
    glin: Lin,
}

impl Carry {
    /// Frame 1: nothing has moved.
    fn still(n: usize) -> Self {
        Carry { d: vec![(0.0, 0.0); n], lin: vec![IDENTITY; n], g: (0.0, 0.0), glin: IDENTITY }
    }
}

/// One frame being tracked against the [`Reference`], given the previous frame's [`Carry`].
struct FrameCtx<'a> {
    r: &'a Reference,
    prev: &'a Carry,
    mask: Mask,
    pyr: Vec<Level>,
    /// The whole character's motion on this frame (set by [`FrameCtx::whole_motion`]).
    g: (f64, f64),
    glin: Lin,
}

/// What tracking one frame gives.
struct FrameOut {
    points: Vec<Point>,
    conf: Vec<f32>,
    jumps: Vec<bool>,
    evidence: Vec<Evidence>,
    carry: Carry,
}

impl<'a> FrameCtx<'a> {
    fn new(r: &'a Reference, prev: &'a Carry, rgba: &[u8]) -> Self {
        let mask = foreground_mask_rgba(rgba, r.width, r.height, r.bg_given);
        let pyr = pyramid(rgba, &mask, r.bg);
        FrameCtx { r, prev, mask, pyr, g: prev.g, glin: prev.glin }
    }

    /// Whole-character affine motion first: it carries every part through big jumps, zooms
    /// and squashes. Starts: the previous frame's motion, and the mask's moments (a cheap
    /// guess that survives any jump) with and without their scaling.
    fn whole_motion(&mut self) {
        let (r, prev) = (self.r, self.prev);
        let (shift, mlin) = match self.mask.moments() {
            Some(m) => ((m.0 - r.c1.0, m.1 - r.c1.1), [m.2 / r.mom1.2, 0.0, 0.0, m.3 / r.mom1.3]),
            None => ((0.0, 0.0), IDENTITY),
        };
        let search = Search {
            tpl: &r.whole,
            anchor: r.c1,
            radius: WHOLE.radius,
            prior: prev.g,
            pull: WHOLE.pull,
            refine: Some((prev.glin, WHOLE.refine)),
            stay_inside: false,
        };
        let found = search.run(&self.pyr, &[(prev.g, prev.glin), (shift, mlin), (shift, IDENTITY)]);
        (self.g, self.glin) = (found.d, found.lin);
    }

    /// Part `k`'s displacement predicted by the whole character's motion: `(carried, pred)`,
    /// the previous displacement moved on by this frame's change of the whole motion, and
    /// the whole motion's own displacement of the key point.
    fn predict(&self, k: usize) -> ((f64, f64), (f64, f64)) {
        let (r, prev) = (self.r, self.prev);
        let pred = r.carry(self.g, &self.glin, r.kps1[k]);
        let pred_prev = r.carry(prev.g, &prev.glin, r.kps1[k]);
        ((prev.d[k].0 + pred.0 - pred_prev.0, prev.d[k].1 + pred.1 - pred_prev.1), pred)
    }

    /// Part `k`'s own affine motion about its key point, starting from the whole
    /// character's; a badly matched limb's end then gets its core's wider search.
    fn track_part(&self, k: usize) -> (Found, f32) {
        let r = self.r;
        let (carried, pred) = self.predict(k);
        let search = Search {
            tpl: &r.parts[k],
            anchor: (r.kps1[k].x, r.kps1[k].y),
            radius: PART.radius,
            prior: carried,
            pull: PART.pull,
            refine: Some((self.glin, PART.refine)),
            stay_inside: r.on_char[k],
        };
        let found = search.run(&self.pyr, &[(carried, self.prev.lin[k]), (pred, self.glin)]);
        let c = confidence(found.cost, r.part_scale[k]);
        if c < LOW_CONFIDENCE && !r.cores[k].is_empty() {
            self.track_core(k, search, (carried, pred), (found, c))
        } else {
            (found, c)
        }
    }

    /// A hand or a foot keeps its shape while the body squashes: the core moves rigidly,
    /// and since a limb swings about its joint it is tried turned, too. It replaces the
    /// part's match `part` only when it is in view and clearly more confident.
    fn track_core(
        &self,
        k: usize,
        part_search: Search<'_>,
        (carried, pred): ((f64, f64), (f64, f64)),
        part: (Found, f32),
    ) -> (Found, f32) {
        let r = self.r;
        let wide = Search {
            tpl: &r.cores[k],
            radius: CORE.radius,
            pull: CORE.pull,
            refine: Some((IDENTITY, CORE.refine)),
            ..part_search
        };
        let mut starts = vec![(carried, self.prev.lin[k]), (carried, IDENTITY), (pred, IDENTITY)];
        for turn in CORE_TURNS {
            let (sn, cs) = turn.sin_cos();
            starts.push((pred, [cs, -sn, sn, cs]));
        }
        let found = wide.run(&self.pyr, &starts);
        let cc = confidence(found.cost, r.core_scale[k]);
        if self.core_in_view(k, &found) && cc > LOW_CONFIDENCE && cc >= part.1 + CORE_MARGIN {
            (found, cc)
        } else {
            part
        }
    }

    /// Whether most of core `k`'s samples land inside the frame at `found` ([`CORE_IN_VIEW`]):
    /// a core found mostly past the frame's edge is no evidence.
    fn core_in_view(&self, k: usize, found: &Found) -> bool {
        let r = self.r;
        let w = r.cores[k][0].warp(&found.lin, (r.kps1[k].x, r.kps1[k].y), self.pyr[0].w);
        let (dx, dy) = (found.d.0.round() as i32, found.d.1.round() as i32);
        let (fw, fh) = (self.pyr[0].w as i32, self.pyr[0].h as i32);
        let seen = w.pts.iter().filter(|&&(x, y)| (0..fw).contains(&(x + dx)) && (0..fh).contains(&(y + dy))).count();
        // `seen / len ≥ 3/4`, in integers.
        const _: () = assert!(CORE_IN_VIEW == 0.75);
        seen * 4 >= w.pts.len() * 3
    }

    /// Parts that match badly follow their confident neighbours (inverse squared distance,
    /// weighted by confidence), the more the less confident they are.
    fn lean_on_neighbours(&self, d: &[(f64, f64)], conf: &[f32]) -> Vec<(f64, f64)> {
        let (kps1, n) = (&self.r.kps1, self.r.n());
        let low = f64::from(LOW_CONFIDENCE);
        (0..n)
            .map(|k| {
                let ck = f64::from(conf[k]);
                if ck >= low || n == 1 {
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
                let a = ck / low;
                (a * d[k].0 + (1.0 - a) * sx / sw, a * d[k].1 + (1.0 - a) * sy / sw)
            })
            .collect()
    }

    /// Key points that moved since the previous frame much more than the whole
    /// character's motion explains.
    fn jumps(&self, d: &[(f64, f64)]) -> Vec<bool> {
        let (r, prev) = (self.r, self.prev);
        (0..r.n())
            .map(|k| {
                let pred = r.carry(self.g, &self.glin, r.kps1[k]);
                let pred_prev = r.carry(prev.g, &prev.glin, r.kps1[k]);
                let rx = (d[k].0 - prev.d[k].0) - (pred.0 - pred_prev.0);
                let ry = (d[k].1 - prev.d[k].1) - (pred.1 - pred_prev.1);
                rx.hypot(ry) > r.jump_px
            })
            .collect()
    }

    /// How much worse part `k` fits where the whole character's motion puts it (`pred`, with
    /// the whole motion's linear part) than where it was found, in units of its cost against
    /// plain background: near 0 when the two places look alike (an arc of a round outline).
    fn gain_over_prediction(&self, k: usize, found: &Found, pred: (f64, f64)) -> f64 {
        let r = self.r;
        let (tpl, anchor, w) = (&r.parts[k][0], (r.kps1[k].x, r.kps1[k].y), self.pyr[0].w);
        let at = |lin: &Lin, d: (f64, f64)| {
            tpl.cost(&tpl.warp(lin, anchor, w), &self.pyr[0], d.0.round() as i32, d.1.round() as i32)
        };
        f64::from((at(&self.glin, pred) - at(&found.lin, found.d)) / r.part_scale[k])
    }

    /// Each key point's evidence for its doubt flag ([`doubts_of_run`]): its confidence, how
    /// far (px) it lies from where the whole character's motion puts it, and how much worse its
    /// part fits there. `d`: the displacements after leaning on neighbours; `gain`: each
    /// part's [`FrameCtx::gain_over_prediction`].
    fn evidence(&self, d: &[(f64, f64)], conf: &[f32], gain: &[f64]) -> Vec<Evidence> {
        let r = self.r;
        (0..r.n())
            .map(|k| {
                let pred = r.carry(self.g, &self.glin, r.kps1[k]);
                Evidence { conf: conf[k], px: (d[k].0 - pred.0).hypot(d[k].1 - pred.1), gain: gain[k] }
            })
            .collect()
    }

    /// All steps of one frame.
    fn track(mut self) -> FrameOut {
        let r = self.r;
        self.whole_motion();
        let n = r.n();
        let (mut d, mut lins, mut conf) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let mut gain = Vec::with_capacity(n);
        for k in 0..n {
            let (found, c) = self.track_part(k);
            gain.push(self.gain_over_prediction(k, &found, self.predict(k).1));
            d.push(found.d);
            lins.push(found.lin);
            conf.push(c);
        }
        let d = self.lean_on_neighbours(&d, &conf);
        let jumps = self.jumps(&d);
        let evidence = self.evidence(&d, &conf, &gain);
        let mut points: Vec<Point> = r.kps1.iter().zip(&d).map(|(p, dk)| Point::new(p.x + dk.0, p.y + dk.1)).collect();
        if let Some(fit) = &r.fit {
            points = fit.fit(&self.mask, &points, &conf, r.size);
        }
        FrameOut { points, conf, jumps, evidence, carry: Carry { d, lin: lins, g: self.g, glin: self.glin } }
    }
}

/// What one key point's match on one frame says about its doubt ([`doubts_of_run`]).
struct Evidence {
    conf: f32,
    /// Distance (px) from where the whole character's motion puts the key point ...
    px: f64,
    /// ... and how much worse its part fits there, in units of its cost against background.
    gain: f64,
}

/// The median of `v` (the upper one of an even count), 0 for none.
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Each key point's doubt on the frames after the first (`ev[f − 1]`), judged against what is
/// typical of this run: a real character changes its looks and bends far more than the
/// synthetic ones the thresholds were set on, so the whole run's median confidence and
/// median distance from the whole character's motion set the bars.
///
/// **Low confidence**: below [`LOW_CONFIDENCE`], scaled down by the run's median confidence
/// over [`DOUBT_CONF_TYPICAL`] (when that is lower), and at least [`DOUBT_CONF_DROP`] below
/// the key point's own median confidence: a part that always matches poorly (a face that
/// turns) is not flagged on every frame, a part that loses its match is. Else **ambiguous**:
/// further from the whole character's motion than [`DOUBT_SHARE`] of the character's size
/// and [`DOUBT_SHARE_OF_TYPICAL`] times the run's median distance, while fitting there worse
/// by less than `DOUBT_GAIN + DOUBT_SLOPE × distance / size`.
fn doubts_of_run(ev: &[Vec<Evidence>], size: f64) -> Vec<Vec<Option<Doubt>>> {
    let size = size.max(1.0);
    let typical_conf = median(ev.iter().flatten().map(|e| f64::from(e.conf)).collect());
    let typical_share = median(ev.iter().flatten().map(|e| e.px / size).collect());
    let low = f64::from(LOW_CONFIDENCE) * (typical_conf / DOUBT_CONF_TYPICAL).min(1.0);
    let share_min = DOUBT_SHARE.max(DOUBT_SHARE_OF_TYPICAL * typical_share);
    let n = ev.first().map_or(0, Vec::len);
    let own: Vec<f64> = (0..n).map(|k| median(ev.iter().map(|f| f64::from(f[k].conf)).collect())).collect();
    ev.iter()
        .map(|f| {
            f.iter()
                .zip(&own)
                .map(|(e, &own)| {
                    let c = f64::from(e.conf);
                    if c < low && c < own - DOUBT_CONF_DROP {
                        return Some(Doubt::LowConfidence { confidence: e.conf });
                    }
                    let share = e.px / size;
                    (share > share_min && e.gain < DOUBT_GAIN + DOUBT_SLOPE * share)
                        .then_some(Doubt::Ambiguous { px: e.px })
                })
                .collect()
        })
        .collect()
}

/// Tracks every frame against frame 1, asking `stop()` before each.
pub(super) fn track(
    gif: &DecodedGif,
    params: &TrackerParams,
    given: Option<&[Point]>,
    stop: &dyn Fn() -> bool,
) -> Result<(KeypointTracks, TrackReport), MotionError> {
    let r = Reference::new(gif, params, given)?;
    let n = r.n();
    let mut frames = vec![r.kps1.clone()];
    let mut confidence = vec![vec![1.0f32; n]];
    let mut jumps = vec![vec![false; n]];
    let mut evidence = Vec::with_capacity(gif.frames.len());
    let mut global = vec![[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]];
    let mut carry = Carry::still(n);
    for (i, f) in gif.frames[1..].iter().enumerate() {
        if stop() {
            return Err(MotionError::Stopped { frame: i + 2 });
        }
        let out = FrameCtx::new(&r, &carry, &f.rgba).track();
        global.push(r.global(out.carry.g, &out.carry.glin));
        frames.push(out.points);
        confidence.push(out.conf);
        jumps.push(out.jumps);
        evidence.push(out.evidence);
        carry = out.carry;
    }
    let tracks = KeypointTracks {
        width: r.width,
        height: r.height,
        frames,
        confidence: Some(confidence),
        subject: Some(r.subject),
    };
    let mut doubts = vec![vec![None; n]];
    doubts.extend(doubts_of_run(&evidence, r.size));
    Ok((tracks, TrackReport { jumps, doubts, global }))
}
