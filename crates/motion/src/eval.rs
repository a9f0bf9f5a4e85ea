//! Evaluation of key point tracks by silhouette reconstruction (pure; no I/O).
//!
//! Frame 1's mask is warped by the motion field the key points induce, with the same
//! inverse-distance blend the text alignment uses, and compared with frame f's mask.

use wakey_core::{KeypointTracks, Point};

use crate::Mask;

/// Forward-splats the set pixels of `mask` by the inverse-distance blend (exponent
/// `e`) of the key point displacements `to[i] − from[i]`, then closes 1-px holes.
pub fn warp_mask_idw(mask: &Mask, from: &[Point], to: &[Point], e: f64) -> Mask {
    let (w, h) = (mask.width as i64, mask.height as i64);
    let mut out = Mask::new(mask.width, mask.height);
    let n = from.len().min(to.len());
    for (i, _) in mask.data.iter().enumerate().filter(|(_, &b)| b) {
        let p = Point::new((i as i64 % w) as f64, (i as i64 / w) as f64);
        let (mut dx, mut dy, mut sw) = (0.0, 0.0, 0.0);
        let mut exact = None;
        for k in 0..n {
            let d2 = (p - from[k]).hypot2();
            if d2 < 1e-12 {
                exact = Some(k);
                break;
            }
            let wk = d2.powf(-e / 2.0);
            dx += wk * (to[k].x - from[k].x);
            dy += wk * (to[k].y - from[k].y);
            sw += wk;
        }
        let (dx, dy) = match exact {
            Some(k) => (to[k].x - from[k].x, to[k].y - from[k].y),
            None if sw > 0.0 => (dx / sw, dy / sw),
            None => (0.0, 0.0),
        };
        let (x, y) = ((p.x + dx).round() as i64, (p.y + dy).round() as i64);
        if (0..w).contains(&x) && (0..h).contains(&y) {
            out.data[(y * w + x) as usize] = true;
        }
    }
    out.close(1)
}

/// Mean reconstruction IoU of one set of tracks, and the "no motion" baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct IouReport {
    /// IoU of the warped frame-1 mask against each frame's mask (frame 1 included).
    pub per_frame: Vec<f64>,
    /// Mean of `per_frame`, in [0, 1] (0 when there are no frames).
    pub mean: f64,
    /// IoU of frame 1's mask as is against each frame's mask, averaged.
    pub no_motion_mean: f64,
}

/// Silhouette reconstruction IoU. `masks[f]` is frame f's foreground; the tracks'
/// coordinates are rescaled to the masks' size. Frames beyond the shorter of the two
/// are ignored.
pub fn silhouette_iou(masks: &[Mask], tracks: &KeypointTracks, e: f64) -> IouReport {
    let Some(m1) = masks.first() else {
        return IouReport { per_frame: Vec::new(), mean: 0.0, no_motion_mean: 0.0 };
    };
    let sx = if tracks.width > 0 { f64::from(m1.width) / f64::from(tracks.width) } else { 1.0 };
    let sy = if tracks.height > 0 { f64::from(m1.height) / f64::from(tracks.height) } else { 1.0 };
    let scale = |v: &Vec<Point>| v.iter().map(|p| Point::new(p.x * sx, p.y * sy)).collect::<Vec<_>>();
    let Some(k1) = tracks.frames.first().map(scale) else {
        return IouReport { per_frame: Vec::new(), mean: 0.0, no_motion_mean: 0.0 };
    };
    let frames = masks.len().min(tracks.frames.len());
    let mut per_frame = Vec::with_capacity(frames);
    let mut none = 0.0;
    for (mask, kps) in masks.iter().zip(&tracks.frames).take(frames) {
        per_frame.push(warp_mask_idw(m1, &k1, &scale(kps), e).iou(mask));
        none += m1.iou(mask);
    }
    let mean = per_frame.iter().sum::<f64>() / frames.max(1) as f64;
    IouReport { per_frame, mean, no_motion_mean: none / frames.max(1) as f64 }
}

/// An affine map `[a, b, c, d, e, f]`: (x, y) ↦ (a x + b y + e, c x + d y + f).
pub type Affine = [f64; 6];

/// Warps `mask` by the affine map `m` (backward mapping, nearest pixel centre), so the
/// result has no holes. A singular map gives an empty mask.
pub fn warp_mask_affine(mask: &Mask, m: &Affine) -> Mask {
    let mut out = Mask::new(mask.width, mask.height);
    let det = m[0] * m[3] - m[1] * m[2];
    if det.abs() < 1e-9 || !det.is_finite() {
        return out;
    }
    let inv = [m[3] / det, -m[1] / det, -m[2] / det, m[0] / det];
    let w = mask.width as usize;
    for (i, o) in out.data.iter_mut().enumerate() {
        let (x, y) = ((i % w) as f64 - m[4], (i / w) as f64 - m[5]);
        let (u, v) = (inv[0] * x + inv[1] * y, inv[2] * x + inv[3] * y);
        *o = mask.get(u.round() as i64, v.round() as i64);
    }
    out
}

/// The pure translation taking `from`'s centroid onto `to`'s.
pub fn centroid_shift(from: &Mask, to: &Mask) -> Affine {
    match (from.moments(), to.moments()) {
        (Some(a), Some(b)) => [1.0, 0.0, 0.0, 1.0, b.0 - a.0, b.1 - a.1],
        _ => [1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    }
}

/// The single affine map that best carries `from` onto `to` by IoU, and that IoU.
///
/// Starts from the better of the centroid shift and the moment match (centroid plus
/// per-axis spread), then climbs the IoU by coordinate search over the six parameters
/// (steps halving from 4 px / 0.08), pivoting the linear part on `to`'s centroid.
pub fn best_affine(from: &Mask, to: &Mask) -> (Affine, f64) {
    let (Some(a), Some(b)) = (from.moments(), to.moments()) else {
        return ([1.0, 0.0, 0.0, 1.0, 0.0, 0.0], from.iou(to));
    };
    // Parametrise as q = cb + L (p − ca) + t: then L and t are decoupled.
    let build = |p: &[f64; 6]| -> Affine {
        let (l, t) = ([p[0], p[1], p[2], p[3]], (p[4], p[5]));
        [l[0], l[1], l[2], l[3], b.0 + t.0 - l[0] * a.0 - l[1] * a.1, b.1 + t.1 - l[2] * a.0 - l[3] * a.1]
    };
    let score = |p: &[f64; 6]| warp_mask_affine(from, &build(p)).iou(to);
    let starts = [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0], [b.2 / a.2, 0.0, 0.0, b.3 / a.3, 0.0, 0.0]];
    let mut best = (starts[0], score(&starts[0]));
    for s in &starts[1..] {
        let v = score(s);
        if v > best.1 {
            best = (*s, v);
        }
    }
    let (mut lin_step, mut t_step) = (0.08, 4.0);
    while t_step >= 0.5 {
        let mut improved = false;
        for k in 0..6 {
            let step = if k < 4 { lin_step } else { t_step };
            for sign in [-1.0, 1.0] {
                let mut p = best.0;
                p[k] += sign * step;
                let v = score(&p);
                if v > best.1 + 1e-9 {
                    best = (p, v);
                    improved = true;
                }
            }
        }
        if !improved {
            lin_step *= 0.5;
            t_step *= 0.5;
        }
    }
    (build(&best.0), best.1)
}

/// Mean and 95th percentile of the distances between tracked points and the truth,
/// over every frame and point both have, skipping those `visible` marks hidden (a
/// point behind another part can't be tracked by its looks; TAP-Vid scores alike).
pub fn point_error(tracked: &[Vec<Point>], truth: &[Vec<(f64, f64)>], visible: Option<&[Vec<bool>]>) -> (f64, f64) {
    let seen = |f: usize, k: usize| visible.is_none_or(|v| v.get(f).and_then(|r| r.get(k)).copied().unwrap_or(true));
    let mut e: Vec<f64> = tracked
        .iter()
        .zip(truth)
        .enumerate()
        .flat_map(|(f, (a, b))| {
            a.iter()
                .zip(b)
                .enumerate()
                .filter(move |&(k, _)| seen(f, k))
                .map(|(_, (p, q))| (p.x - q.0).hypot(p.y - q.1))
        })
        .collect();
    if e.is_empty() {
        return (0.0, 0.0);
    }
    e.sort_by(f64::total_cmp);
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    let i = ((e.len() as f64 * 0.95).ceil() as usize).clamp(1, e.len()) - 1;
    (mean, e[i])
}
