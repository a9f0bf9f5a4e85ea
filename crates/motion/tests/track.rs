//! Foreground segmentation, key point placement and tracking on made-up images.

use wakey_core::{KeypointTracks, Point, Rect};
use wakey_motion::eval::{silhouette_iou, warp_mask_idw};
use wakey_motion::{
    foreground_mask, foreground_mask_rgba, initial_keypoints, DecodedGif, FileKeypoints, Frame, KeypointSource, Mask,
    MotionError, Tracker, TrackerParams,
};

const W: u32 = 128;
const H: u32 = 128;

struct Rng(u32);
impl Rng {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0
    }
}

/// An off-white canvas with a dark-outlined character: an anti-aliased disc body
/// (orange), a rectangle "arm" (blue) and a small square "eye", offset by (dx, dy).
fn character(dx: f64, dy: f64, noise: Option<&mut Rng>) -> Vec<u8> {
    let mut rgba = vec![0u8; (W * H * 4) as usize];
    let (cx, cy, r) = (50.0 + dx, 60.0 + dy, 22.0);
    for y in 0..H {
        for x in 0..W {
            let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let mut c = [250.0, 250.0, 245.0];
            let d = ((fx - cx).powi(2) + (fy - cy).powi(2)).sqrt();
            // Outline ring then fill, both with 1-px anti-aliasing.
            let cover_outer = (r + 0.5 - d).clamp(0.0, 1.0);
            let cover_fill = (r - 2.0 + 0.5 - d).clamp(0.0, 1.0);
            for k in 0..3 {
                c[k] = c[k] * (1.0 - cover_outer) + 30.0 * cover_outer;
                c[k] = c[k] * (1.0 - cover_fill) + [240.0, 150.0, 40.0][k] * cover_fill;
            }
            let (ax, ay) = (fx - dx, fy - dy);
            if (70.0..100.0).contains(&ax) && (52.0..64.0).contains(&ay) {
                c = [40.0, 60.0, 200.0];
            }
            if (40.0..46.0).contains(&ax) && (50.0..56.0).contains(&ay) {
                c = [10.0, 10.0, 10.0];
            }
            let o = ((y * W + x) * 4) as usize;
            for k in 0..3 {
                rgba[o + k] = c[k].round() as u8;
            }
            rgba[o + 3] = 255;
        }
    }
    if let Some(rng) = noise {
        for px in rgba.chunks_exact_mut(4) {
            for v in &mut px[..3] {
                let n = (rng.next() % 21) as i32 - 10;
                *v = (i32::from(*v) + n).clamp(0, 255) as u8;
            }
        }
        // Isolated dark specks in the background.
        for _ in 0..30 {
            let (x, y) = (rng.next() % W, rng.next() % 20);
            let o = ((y * W + x) * 4) as usize;
            rgba[o..o + 3].copy_from_slice(&[0, 0, 0]);
        }
    }
    rgba
}

fn gif_of(frames: Vec<Vec<u8>>) -> DecodedGif {
    DecodedGif { width: W, height: H, frames: frames.into_iter().map(|rgba| Frame { rgba, delay_ms: 100 }).collect() }
}

fn truth_mask(dx: f64, dy: f64) -> Mask {
    let mut m = Mask::new(W, H);
    for y in 0..H {
        for x in 0..W {
            let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let disc = ((fx - 50.0 - dx).powi(2) + (fy - 60.0 - dy).powi(2)).sqrt() <= 22.0;
            let arm = (70.0..100.0).contains(&(fx - dx)) && (52.0..64.0).contains(&(fy - dy));
            m.data[(y * W + x) as usize] = disc || arm;
        }
    }
    m
}

#[test]
fn segmentation_handles_noise_specks_and_antialiasing() {
    let mut rng = Rng(7);
    let rgba = character(0.0, 0.0, Some(&mut rng));
    let mask = foreground_mask_rgba(&rgba, W, H, None);
    let iou = mask.iou(&truth_mask(0.0, 0.0));
    assert!(iou > 0.95, "IoU {iou}");
    // Specks in the top rows are gone.
    assert!((0..20 * W as usize).all(|i| !mask.data[i]));
    // The background override gives the same answer here.
    let forced = foreground_mask_rgba(&rgba, W, H, Some([250, 250, 245]));
    assert!(forced.iou(&mask) > 0.98);
}

#[test]
fn segmentation_uses_alpha_when_transparent() {
    let mut rgba = vec![0u8; (W * H * 4) as usize];
    for y in 30..60 {
        for x in 20..90 {
            let o = ((y * W + x) * 4) as usize;
            rgba[o..o + 4].copy_from_slice(&[255, 255, 255, 255]); // white on transparent
        }
    }
    let mask = foreground_mask_rgba(&rgba, W, H, None);
    assert_eq!(mask.count(), 30 * 70);
    assert_eq!(mask.bounds(), Some(Rect::new(20.0, 30.0, 90.0, 60.0)));
}

#[test]
fn white_character_drawn_by_outline_is_filled() {
    // A 1-px black ring on white: the mask is the whole disc.
    let mut rgba = vec![255u8; (W * H * 4) as usize];
    for y in 0..H {
        for x in 0..W {
            let d = ((f64::from(x) - 64.0).powi(2) + (f64::from(y) - 64.0).powi(2)).sqrt();
            // A 6-px gap in the outline on the right must not stop the filling.
            if (d - 30.0).abs() < 0.7 && !(x > 90 && (61..67).contains(&y)) {
                let o = ((y * W + x) * 4) as usize;
                rgba[o..o + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
    }
    let mask = foreground_mask_rgba(&rgba, W, H, None);
    let area = mask.count() as f64;
    let disc = std::f64::consts::PI * 30.0 * 30.0;
    assert!((area - disc).abs() / disc < 0.08, "area {area} vs {disc}");
}

#[test]
fn keypoints_are_inside_and_spread() {
    let gif = gif_of(vec![character(0.0, 0.0, None)]);
    let mask = foreground_mask(&gif, 0, None).unwrap();
    let kps = initial_keypoints(&gif, &TrackerParams::default()).unwrap();
    assert_eq!(kps.len(), 10);
    for p in &kps {
        assert!(mask.get(p.x as i64, p.y as i64), "{p:?} outside the mask");
    }
    let b = mask.bounds().unwrap();
    let size = b.width().max(b.height());
    let mut min = f64::MAX;
    for i in 0..kps.len() {
        for j in 0..i {
            min = min.min(kps[i].distance(kps[j]));
        }
    }
    assert!(min > 0.1 * size, "min pairwise distance {min} for size {size}");
    // Some point reaches the arm's end and some the far side of the body.
    assert!(kps.iter().any(|p| p.x > 88.0));
    assert!(kps.iter().any(|p| p.x < 38.0));
}

#[test]
fn tracker_follows_a_known_translation() {
    let shifts: Vec<(f64, f64)> =
        vec![(0.0, 0.0), (3.0, 1.0), (7.0, 2.0), (12.0, -3.0), (-4.0, 6.0), (20.0, 10.0), (-15.0, -12.0), (0.0, 0.0)];
    let gif = gif_of(shifts.iter().map(|&(dx, dy)| character(dx, dy, None)).collect());
    let t = Tracker::default().keypoints(&gif).unwrap();
    t.validate().unwrap();
    assert_eq!(t.frames.len(), shifts.len());
    assert_eq!(t.count(), 10);
    let conf = t.confidence.as_ref().unwrap();
    for (f, &(dx, dy)) in shifts.iter().enumerate() {
        for (i, p) in t.frames[f].iter().enumerate() {
            let expect = t.frames[0][i] + wakey_core::Vec2::new(dx, dy);
            let err = p.distance(expect);
            assert!(err < 2.0, "frame {f} point {i}: {p:?} vs {expect:?} ({err:.2} px)");
            assert!(conf[f][i] > 0.5, "frame {f} point {i} confidence {}", conf[f][i]);
        }
    }
    let s = t.subject.unwrap();
    assert!((s.x0 - 28.0).abs() <= 1.0 && (s.x1 - 100.0).abs() <= 1.0, "{s:?}");
}

#[test]
fn tracker_is_deterministic() {
    let mut rng = Rng(3);
    let frames = (0..5).map(|i| character(f64::from(i) * 2.5, f64::from(i), Some(&mut rng))).collect();
    let gif = gif_of(frames);
    let a = Tracker::default().keypoints(&gif).unwrap();
    let b = Tracker::default().keypoints(&gif).unwrap();
    assert_eq!(a, b);
}

#[test]
fn tracker_rejects_bad_counts_and_empty_frames() {
    let gif = gif_of(vec![character(0.0, 0.0, None)]);
    for count in [0, 65] {
        let t = Tracker::new(TrackerParams { count, ..TrackerParams::default() });
        assert!(matches!(t.keypoints(&gif), Err(MotionError::InvalidParams(_))));
    }
    let t = Tracker::new(TrackerParams { count: 64, ..TrackerParams::default() });
    assert_eq!(t.keypoints(&gif).unwrap().count(), 64);
    let blank = gif_of(vec![vec![255u8; (W * H * 4) as usize]]);
    assert_eq!(Tracker::default().keypoints(&blank).unwrap_err(), MotionError::NoForeground);
    let none = DecodedGif { width: W, height: H, frames: vec![] };
    assert_eq!(Tracker::default().keypoints(&none).unwrap_err(), MotionError::NoFrames);
}

#[test]
fn file_keypoints_check_frames_and_rescale() {
    let gif = gif_of(vec![character(0.0, 0.0, None), character(1.0, 0.0, None)]);
    let tracks = KeypointTracks {
        width: 256,
        height: 64,
        frames: vec![vec![Point::new(100.0, 32.0)], vec![Point::new(102.0, 30.0)]],
        confidence: None,
        subject: Some(Rect::new(0.0, 0.0, 256.0, 64.0)),
    };
    let out = FileKeypoints(tracks.clone()).keypoints(&gif).unwrap();
    assert_eq!((out.width, out.height), (W, H));
    assert_eq!(out.frames[1][0], Point::new(51.0, 60.0));
    assert_eq!(out.subject, Some(Rect::new(0.0, 0.0, 128.0, 128.0)));
    let short = KeypointTracks { frames: vec![tracks.frames[0].clone()], ..tracks };
    let e = FileKeypoints(short).keypoints(&gif).unwrap_err();
    assert!(matches!(&e, MotionError::KeypointMismatch(m) if m.contains("1 frames") && m.contains("2 frames")), "{e}");
}

#[test]
fn idw_warp_of_a_pure_translation_is_exact_and_iou_scores_it() {
    let m0 = truth_mask(0.0, 0.0);
    let from = vec![Point::new(40.0, 60.0), Point::new(90.0, 58.0)];
    let to: Vec<Point> = from.iter().map(|p| Point::new(p.x + 5.0, p.y - 3.0)).collect();
    let warped = warp_mask_idw(&m0, &from, &to, 2.0);
    assert!(warped.iou(&truth_mask(5.0, -3.0)) > 0.97);
    let tracks = KeypointTracks { width: W, height: H, frames: vec![from, to], confidence: None, subject: None };
    let r = silhouette_iou(&[m0, truth_mask(5.0, -3.0)], &tracks, 2.0);
    assert!(r.mean > 0.98 && r.no_motion_mean < 0.9, "{r:?}");
}

#[test]
fn rim_placement_moves_key_points_out_and_keeps_them_on_the_character() {
    let gif = gif_of(vec![character(0.0, 0.0, None)]);
    let mask = foreground_mask(&gif, 0, None).unwrap();
    let (cx, cy, _, _) = mask.moments().unwrap();
    let spread = |rim: f64| {
        let kps = initial_keypoints(&gif, &TrackerParams { rim, ..TrackerParams::default() }).unwrap();
        assert!(kps.iter().all(|p| mask.get(p.x as i64, p.y as i64)), "rim {rim}: a point off the character");
        kps.iter().map(|p| (p.x - cx).hypot(p.y - cy)).sum::<f64>() / kps.len() as f64
    };
    let (inner, outer) = (spread(0.0), spread(1.0));
    assert!(outer > inner + 3.0, "mean distance from the centre: {inner:.1} px at rim 0, {outer:.1} px at rim 1");
    for bad in [-0.1, 1.5, f64::NAN] {
        let p = TrackerParams { rim: bad, ..TrackerParams::default() };
        assert!(initial_keypoints(&gif, &p).is_err());
        assert!(Tracker::new(p).keypoints(&gif).is_err());
    }
}
