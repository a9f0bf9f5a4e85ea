//! Regression guards on the synthetic characters of `wakey-synth` (known motion).
//! Thresholds sit a little above the errors measured when they were set (see
//! docs/motion.md); tighten them when the tracker improves.

use wakey_core::Point;
use wakey_motion::eval::{best_affine, point_error, silhouette_iou, warp_mask_affine};
use wakey_motion::{foreground_mask, DecodedGif, Frame, KeypointSource, MotionError, Tracker};

fn gif_of(s: &wakey_synth::SynthGif) -> DecodedGif {
    DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.iter().map(|f| Frame { rgba: f.rgba.clone(), delay_ms: f.delay_ms }).collect(),
    }
}

/// (family, max mean px, max p95 px) for the 8 truth points tracked from frame 1, scored
/// where they can be seen.
const GUARDS: [(&str, f64, f64); 7] = [
    ("translate", 0.4, 1.0),
    ("scale", 0.6, 1.2),
    ("squash", 1.0, 2.5),
    ("bend", 1.0, 3.0),
    ("limbs", 1.6, 7.5),
    ("rotate", 1.2, 3.0),
    ("jump", 1.8, 6.0),
];

#[test]
fn truth_points_are_tracked_within_the_guards() {
    for (name, max_mean, max_p95) in GUARDS {
        let s = wakey_synth::family(name).unwrap();
        let gif = gif_of(&s);
        let init: Vec<Point> = s.truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
        let (t, rep) = Tracker::default().track_points(&gif, &init).unwrap();
        t.validate().unwrap();
        assert_eq!(rep.jumps.len(), gif.frames.len());
        assert!(rep.jumps.iter().all(|j| j.len() == init.len()));
        assert_eq!(t.frames[0], init, "{name}: frame 1 is the given points");
        let (mean, p95) = point_error(&t.frames, &s.truth, Some(&s.visible));
        assert!(mean <= max_mean && p95 <= max_p95, "{name}: mean {mean:.2} px, p95 {p95:.2} px");
    }
}

#[test]
fn smooth_translation_raises_no_jump_flags() {
    let s = wakey_synth::family("translate").unwrap();
    let (_, rep) = Tracker::default().track_with_report(&gif_of(&s)).unwrap();
    assert!(rep.jumps.iter().flatten().all(|&j| !j));
    assert_eq!(rep.global.len(), s.frames.len());
}

#[test]
fn default_key_points_reconstruct_the_scaling_silhouette() {
    let s = wakey_synth::family("scale").unwrap();
    let gif = gif_of(&s);
    let masks: Vec<_> = (0..gif.frames.len()).map(|f| foreground_mask(&gif, f, None).unwrap()).collect();
    let t = Tracker::default().keypoints(&gif).unwrap();
    let r = silhouette_iou(&masks, &t, 2.0);
    // 0.873 before session 5, 0.850 since: better matches raise the confidence, and the
    // silhouette fit then moves the points less; 0.950 with the continuous fit (2026-12-23).
    assert!(r.mean > 0.83 && r.mean > r.no_motion_mean + 0.05, "{r:?}");
}

#[test]
fn track_points_checks_its_input() {
    let gif = gif_of(&wakey_synth::family("translate").unwrap());
    let t = Tracker::default();
    assert!(matches!(t.track_points(&gif, &[]), Err(MotionError::InvalidParams(_))));
    assert!(matches!(t.track_points(&gif, &vec![Point::new(10.0, 10.0); 65]), Err(MotionError::InvalidParams(_))));
    assert!(matches!(t.track_points(&gif, &[Point::new(-1.0, 5.0)]), Err(MotionError::InvalidParams(_))));
    assert!(matches!(t.track_points(&gif, &[Point::new(f64::NAN, 5.0)]), Err(MotionError::InvalidParams(_))));
}

#[test]
fn best_affine_recovers_a_known_affine() {
    let s = wakey_synth::family("translate").unwrap();
    let gif = gif_of(&s);
    let m = foreground_mask(&gif, 0, None).unwrap();
    let truth = [1.1, 0.1, -0.05, 0.9, -6.0, 8.0];
    let target = warp_mask_affine(&m, &truth);
    let (_, iou) = best_affine(&m, &target);
    assert!(iou > 0.93, "IoU {iou}");
}

/// `jump` played five times over (120 frames): every frame is matched against frame 1, so
/// nothing drifts and each loop ends where it began.
#[test]
fn a_long_loop_neither_drifts_nor_opens() {
    let s = wakey_synth::family("jump").unwrap();
    let loops = 5;
    let n = s.frames.len();
    let mut gif = gif_of(&s);
    gif.frames = (0..loops).flat_map(|_| gif.frames.clone()).collect();
    let truth: Vec<_> = (0..loops).flat_map(|_| s.truth.clone()).collect();
    let visible: Vec<_> = (0..loops).flat_map(|_| s.visible.clone()).collect();
    let init: Vec<Point> = s.truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
    let (t, _) = Tracker::default().track_points(&gif, &init).unwrap();
    assert_eq!(t.frames.len(), loops * n);
    // The last loop is tracked as well as the first.
    let (first, _) = point_error(&t.frames[..n], &truth[..n], Some(&visible[..n]));
    let (last, p95) = point_error(&t.frames[(loops - 1) * n..], &truth[(loops - 1) * n..], Some(&visible[..n]));
    assert!(last <= first + 0.3 && p95 <= 6.0, "first loop {first:.2} px, last {last:.2} px (p95 {p95:.2})");
    // Each loop's start is back at frame 1's points.
    for l in 1..loops {
        for (p, q) in t.frames[l * n].iter().zip(&t.frames[0]) {
            assert!(p.distance(*q) < 1.0, "loop {l} starts at {p:?}, not {q:?}");
        }
    }
}

/// `translate` pushed 60 px further each way, so that the character leaves the frame by
/// up to half its width on both sides; points outside the canvas are not scored.
#[test]
fn a_character_crossing_the_frame_edge_is_followed() {
    let mut s = wakey_synth::family("translate").unwrap();
    let n = s.frames.len();
    s.shift_x(|f| (60.0 * (std::f64::consts::TAU * f as f64 / n as f64).sin()).round() as i64);
    let gif = gif_of(&s);
    let (truth, visible) = (s.truth, s.visible);
    assert!(visible.iter().flatten().any(|&v| !v), "the character does leave the frame");
    let init: Vec<Point> = truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
    let (t, _) = Tracker::default().track_points(&gif, &init).unwrap();
    let (mean, p95) = point_error(&t.frames, &truth, Some(&visible));
    assert!(mean <= 3.0 && p95 <= 8.0, "mean {mean:.2} px, p95 {p95:.2} px");
}
