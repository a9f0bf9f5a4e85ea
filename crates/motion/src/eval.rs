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
