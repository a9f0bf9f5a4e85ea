//! End-to-end tests of the deformation on small hand-made outlines.

use kurbo::Point;

use super::*;
use crate::geometry::{Defect, GeometryCheck};
use crate::{Contour, Outline, Part, Verb};

#[test]
fn old_params_load_with_the_new_defaults() {
    let p: DeformParams = serde_json::from_str(r#"{"alpha": 3.0, "e": 2.0, "neighbors": 3}"#).unwrap();
    assert_eq!(p, DeformParams::default().with_solve(|s| s.alpha = 3.0));
    let paper = DeformParams::paper();
    assert_eq!((paper.solve.densify, paper.solve.couple_glyphs, paper.solve.smoothness), (None, true, None));
    for bad in [
        DeformParams::default().with_solve(|s| s.densify = Some(0.001)),
        DeformParams::default().with_solve(|s| s.densify = Some(f64::NAN)),
        DeformParams::default().with_solve(|s| s.smoothness = Some(-1.0)),
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}

#[test]
fn loop_detection() {
    let f = |x: f64| vec![Point::new(x, 0.0)];
    // Out and back: the last frame is one step from the first.
    assert!(loops(&[f(0.0), f(1.0), f(2.0), f(1.0)]));
    // A one-way drift ends far from where it began.
    assert!(!loops(&[f(0.0), f(1.0), f(2.0), f(3.0), f(4.0)]));
    assert!(!loops(&[f(0.0), f(1.0)]));
}

#[test]
fn closed_contours_stay_closed() {
    // A diamond whose last quadratic ends on its start point, as fonts write them.
    let pts = vec![
        Point::new(0.0, 10.0),
        Point::new(0.0, 0.0),
        Point::new(10.0, 0.0),
        Point::new(20.0, 0.0),
        Point::new(20.0, 10.0),
        Point::new(20.0, 20.0),
        Point::new(10.0, 20.0),
        Point::new(0.0, 20.0),
        Point::new(0.0, 10.0),
    ];
    let outline = Outline {
        points: pts.clone(),
        contours: vec![Contour {
            part: 0,
            verbs: vec![Verb::Move, Verb::Quad, Verb::Quad, Verb::Quad, Verb::Quad, Verb::Close],
            first_point: 0,
            point_count: 9,
        }],
        parts: vec![Part { text: "o".into(), ..Part::default() }],
        layout_box: kurbo::Rect::new(0.0, 0.0, 20.0, 20.0),
    };
    let tracks = KeypointTracks {
        width: 100,
        height: 100,
        frames: vec![
            vec![Point::new(10.0, 10.0), Point::new(90.0, 90.0)],
            vec![Point::new(30.0, 10.0), Point::new(90.0, 60.0)],
        ],
        confidence: None,
        subject: Some(kurbo::Rect::new(0.0, 0.0, 100.0, 100.0)),
    };
    for params in [DeformParams::default(), DeformParams::paper()] {
        let d = deform(&outline, &tracks, &[100, 100], &params, None, &mut |_, _| {}).unwrap();
        let f = &d.animation.frames[1];
        let last = d.animation.outline.len() - 1;
        assert_eq!(d.animation.outline.points[last], pts[8]);
        assert_eq!(f[0], f[last]);
        assert!((f[0] - pts[0]).hypot() > 0.1, "the frame should move");
        assert_eq!(d.flipped, vec![Vec::<u32>::new(); 2]);
    }
}

/// An "o" whose counter is dragged out through its side by one key point.
fn torn_ring() -> (Outline, KeypointTracks) {
    let p = Point::new;
    let square = |x: f64, s: f64, cw: bool| {
        let mut c = vec![p(x, x), p(x + s, x), p(x + s, x + s), p(x, x + s)];
        if !cw {
            c.reverse();
        }
        c.push(c[0]);
        c
    };
    let mut points = square(0.0, 20.0, true);
    points.extend(square(7.0, 6.0, false));
    let verbs = vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Line, Verb::Close];
    let outline = Outline {
        points,
        contours: vec![
            Contour { part: 0, verbs: verbs.clone(), first_point: 0, point_count: 5 },
            Contour { part: 0, verbs, first_point: 5, point_count: 5 },
        ],
        parts: vec![Part { text: "o".into(), ..Part::default() }],
        layout_box: kurbo::Rect::new(0.0, 0.0, 20.0, 20.0),
    };
    let still = [p(0.0, 0.0), p(100.0, 0.0), p(0.0, 100.0), p(100.0, 100.0)];
    let frame = |dx: f64| {
        let mut f = still.to_vec();
        f.push(p(50.0 + dx, 50.0));
        f
    };
    let tracks = KeypointTracks {
        width: 100,
        height: 100,
        frames: vec![frame(0.0), frame(40.0), frame(80.0), frame(40.0)],
        confidence: None,
        subject: Some(kurbo::Rect::new(0.0, 0.0, 100.0, 100.0)),
    };
    (outline, tracks)
}

#[test]
fn the_guard_repairs_a_counter_torn_through_its_glyph() {
    let (outline, tracks) = torn_ring();
    let delays = [100; 4];
    // Amplitude 2 drags the counter through the glyph's side; 3 pulls it right out.
    for (amplitude, smoothness) in [(2.0, 0.0), (2.0, DEFAULT_SMOOTHNESS), (3.0, 0.0), (3.0, DEFAULT_SMOOTHNESS)] {
        let on = DeformParams::default().with_solve(|s| (s.smoothness, s.amplitude) = (Some(smoothness), amplitude));
        let off = on.without_guards();
        let d = deform(&outline, &tracks, &delays, &off, None, &mut |_, _| {}).unwrap();
        let torn = |x: &Defect| {
            matches!(x, Defect::Crossing { .. }) && amplitude == 2.0
                || matches!(x, Defect::Escaped { contour: 1, of: 0 }) && amplitude == 3.0
        };
        assert!(d.defects[2].iter().any(torn), "{amplitude}: {:?}", d.defects);
        assert_eq!(d.guard_rounds, 0);

        let d = deform(&outline, &tracks, &delays, &on, None, &mut |_, _| {}).unwrap();
        assert!(d.defects.iter().all(Vec::is_empty), "{:?}", d.defects);
        assert!(d.guard_rounds > 0);
        let check = GeometryCheck::new(&outline);
        assert!(d.animation.frames.iter().all(|f| check.check(f).is_empty()));
        // Repaired, not frozen: the glyph still moves with the key point.
        let moved = (d.animation.frames[2][5] - outline.points[5]).hypot();
        assert!(moved > 1.0, "{moved}");
    }
}

#[test]
fn the_legibility_guard_caps_glyph_distortion() {
    let (outline, tracks) = torn_ring();
    let delays = [100; 4];
    for smoothness in [0.0, DEFAULT_SMOOTHNESS] {
        // Amplitude 1 squashes the "o" without tearing it: valid, but distorted.
        let smoothed = DeformParams::default().with_solve(|s| s.smoothness = Some(smoothness));
        let uncapped = smoothed.with_guards(|g| g.max_distortion = None);
        let d = deform(&outline, &tracks, &delays, &uncapped, None, &mut |_, _| {}).unwrap();
        let worst = d.distortion.iter().fold(0.0, |a: f64, &b| a.max(b));
        assert!(worst > 0.15, "{:?}", d.distortion);

        let capped = smoothed.with_guards(|g| g.max_distortion = Some(0.1));
        let d = deform(&outline, &tracks, &delays, &capped, None, &mut |_, _| {}).unwrap();
        assert!(d.distortion.iter().all(|&r| r <= 0.1 + 1e-9), "{:?}", d.distortion);
        assert!(d.defects.iter().all(Vec::is_empty), "{:?}", d.defects);
        assert!(d.guard_rounds > 0);
        let moved = (d.animation.frames[2][5] - outline.points[5]).hypot();
        assert!(moved > 1.0, "{moved}");
        for (f, &r) in d.distortion.iter().enumerate() {
            let direct = crate::metrics::similarity_fit(&outline, 0, &d.animation.frames[f]).unwrap().residual;
            assert!((direct - r).abs() < 1e-12);
        }
    }
}

/// Two torn rings side by side (two glyphs, so two blocks), and the largest distance
/// between two deformations' frames.
fn two_rings() -> (Outline, KeypointTracks) {
    let (mut outline, tracks) = torn_ring();
    let n = outline.points.len() as u32;
    let shifted: Vec<Point> = outline.points.iter().map(|p| Point::new(p.x + 30.0, p.y)).collect();
    outline.points.extend(shifted);
    let more: Vec<Contour> =
        outline.contours.iter().map(|c| Contour { part: 1, first_point: c.first_point + n, ..c.clone() }).collect();
    outline.contours.extend(more);
    outline.parts.push(Part { text: "o".into(), ..Part::default() });
    outline.layout_box = kurbo::Rect::new(0.0, 0.0, 50.0, 20.0);
    (outline, tracks)
}

fn largest_distance(a: &Deformed, b: &Deformed) -> f64 {
    assert_eq!(a.animation.frames.len(), b.animation.frames.len());
    a.animation
        .frames
        .iter()
        .flatten()
        .zip(b.animation.frames.iter().flatten())
        .map(|(p, q)| (*p - *q).hypot())
        .fold(0.0, f64::max)
}

fn cached(outline: &Outline, tracks: &KeypointTracks, params: &DeformParams, cache: &mut SolverCache) -> Deformed {
    let delays = vec![100; tracks.frame_count()];
    deform_cached(outline, tracks, &delays, params, None, &mut |_, _| {}, &|| false, cache).unwrap()
}

#[test]
fn a_cached_deformation_after_an_edit_agrees_with_an_uncached_one() {
    let (outline, tracks) = two_rings();
    // Amplitude 2 tears the rings, so that the guard stiffens frames the next deformation
    // must solve again without that stiffness.
    for smoothness in [0.0, DEFAULT_SMOOTHNESS] {
        let params = DeformParams::default().with_solve(|s| (s.smoothness, s.amplitude) = (Some(smoothness), 2.0));
        let mut cache = SolverCache::default();
        let first = cached(&outline, &tracks, &params, &mut cache);
        assert_eq!((cache.len(), cache.hits()), (1, 0));
        let delays = vec![100; tracks.frame_count()];
        let plain = deform(&outline, &tracks, &delays, &params, None, &mut |_, _| {}).unwrap();
        assert_eq!(first.animation, plain.animation, "a cold cache changes nothing");
        assert!(plain.guard_rounds > 0, "the guard should have stiffened some frames");
        // Drags of the moving key point on one frame, then back where it was.
        let mut edited = tracks.clone();
        for dx in [35.0, 30.0, 0.0] {
            edited.frames[1][4] = Point::new(50.0 + dx, 50.0);
            let hits = cache.hits();
            let c = cached(&outline, &edited, &params, &mut cache);
            assert_eq!(cache.hits(), hits + 1, "the same outline and parameters should hit");
            let u = deform(&outline, &edited, &delays, &params, None, &mut |_, _| {}).unwrap();
            let dev = largest_distance(&c, &u);
            assert!(dev < 1e-4, "smoothness {smoothness}, dx {dx}: cached result {dev} units away");
            assert_eq!(c.defects, u.defects);
            assert_eq!(c.guard_rounds, u.guard_rounds);
            // The edit moved the result: the cache did not hand back the last one.
            assert!(largest_distance(&c, &first) > 0.01);
        }
    }
}

#[test]
fn a_changed_outline_or_solve_parameter_misses_the_cache() {
    let (outline, tracks) = two_rings();
    let params = DeformParams::default();
    let mut cache = SolverCache::new(8, usize::MAX);
    cached(&outline, &tracks, &params, &mut cache);
    let delays = vec![100; tracks.frame_count()];
    let mut moved = outline.clone();
    moved.points[2].x += 1.0;
    let mut fewer = tracks.clone();
    fewer.frames.pop();
    let stiffer = params.with_solve(|s| s.alpha *= 2.0);
    let coupled = params.with_solve(|s| s.couple_glyphs = true);
    for (o, t, p) in [
        (&moved, &tracks, &params),
        (&outline, &fewer, &params),
        (&outline, &tracks, &stiffer),
        (&outline, &tracks, &coupled),
    ] {
        let c = cached(o, t, p, &mut cache);
        assert_eq!(cache.hits(), 0, "{p:?}");
        let d = &delays[..t.frame_count()];
        let u = deform(o, t, d, p, None, &mut |_, _| {}).unwrap();
        assert_eq!(c.animation, u.animation);
    }
    // Guard settings are not the solve's: they share its solvers.
    let unguarded = params.without_guards();
    cached(&outline, &tracks, &unguarded, &mut cache);
    assert_eq!(cache.hits(), 1);
}

#[test]
fn the_cache_keeps_within_its_bounds() {
    let (outline, tracks) = two_rings();
    let params = DeformParams::default();
    let shifted = |dx: f64| {
        let mut o = outline.clone();
        o.points.iter_mut().for_each(|p| p.x += dx);
        o
    };
    let outlines: Vec<Outline> = (0..3).map(|i| shifted(i as f64)).collect();
    let mut two = SolverCache::new(2, usize::MAX);
    for o in &outlines {
        cached(o, &tracks, &params, &mut two);
    }
    assert_eq!((two.len(), two.hits()), (2, 0));
    // The oldest went first: the newest two hit, the first misses.
    cached(&outlines[2], &tracks, &params, &mut two);
    cached(&outlines[1], &tracks, &params, &mut two);
    assert_eq!(two.hits(), 2);
    cached(&outlines[0], &tracks, &params, &mut two);
    assert_eq!((two.len(), two.hits()), (2, 2));
    // A deformation larger than the node-frame bound is not kept.
    let mut tiny = SolverCache::new(4, 10);
    cached(&outline, &tracks, &params, &mut tiny);
    assert!(tiny.is_empty());
    // Lent out and merged back, entries and hits are kept.
    let mut lent = two.take_all();
    assert!(two.is_empty());
    cached(&outlines[0], &tracks, &params, &mut lent);
    two.merge(lent);
    assert_eq!((two.len(), two.hits()), (2, 3));
}

/// The torn rings on 16 frames, the key point tearing them on some.
fn two_rings_long() -> (Outline, KeypointTracks) {
    let (outline, mut tracks) = two_rings();
    let frame = tracks.frames[0].clone();
    tracks.frames = (0..16)
        .map(|f| {
            let mut k = frame.clone();
            k[4].x += 80.0 * (std::f64::consts::PI * f as f64 / 16.0).sin().powi(2);
            k
        })
        .collect();
    (outline, tracks)
}

#[test]
fn a_cached_deformation_checks_again_only_the_frames_an_edit_moved() {
    let (outline, tracks) = two_rings_long();
    let params = DeformParams::default().with_solve(|s| s.amplitude = 2.0);
    let delays = vec![100; tracks.frame_count()];
    let mut cache = SolverCache::default();
    let mut last = cached(&outline, &tracks, &params, &mut cache);
    assert!(last.guard_rounds > 0, "the guard should have stiffened some frames");
    let mut edited = tracks.clone();
    for dx in [1.0, 3.0, 2.0] {
        edited.frames[8][4].x = tracks.frames[8][4].x + dx;
        let c = cached(&outline, &edited, &params, &mut cache);
        let u = deform(&outline, &edited, &delays, &params, None, &mut |_, _| {}).unwrap();
        let dev = largest_distance(&c, &u);
        assert!(dev < 1e-4, "dx {dx}: cached result {dev} units away");
        assert_eq!((&c.defects, c.guard_rounds), (&u.defects, u.guard_rounds), "dx {dx}");
        // The frames far from the dragged one moved by less than the tolerance: they keep
        // the last deformation's points (and its checks); those near it moved. (Frame 0
        // is pinned to the rest shape.)
        let frames = || c.animation.frames.iter().zip(&last.animation.frames).skip(1);
        let same = frames().filter(|(a, b)| a == b).count();
        assert!((1..15).contains(&same), "dx {dx}: {same} frames of 15 unchanged");
        assert_ne!(c.animation.frames[8], last.animation.frames[8]);
        last = c;
    }
    // Other guard settings share the solvers but not the checks.
    for p in
        [params.with_guards(|g| g.max_distortion = g.max_distortion.map(|d| d * 0.5)), params.without_guards(), params]
    {
        let hits = cache.hits();
        let c = cached(&outline, &edited, &p, &mut cache);
        assert_eq!(cache.hits(), hits + 1);
        let u = deform(&outline, &edited, &delays, &p, None, &mut |_, _| {}).unwrap();
        assert!(largest_distance(&c, &u) < 1e-4, "{p:?}");
        assert_eq!((&c.defects, c.guard_rounds), (&u.defects, u.guard_rounds), "{p:?}");
        let worst = c.distortion.iter().zip(&u.distortion).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-5, "{p:?}: distortion {worst} apart");
    }
}

/// Factors freed after each block's first solve (as a large deformation does) and
/// factorised again where a guard round reaches: the same deformation, to the bit.
#[test]
fn freeing_the_factors_after_the_first_solve_changes_nothing() {
    let (outline, tracks) = two_rings_long();
    let delays = vec![100; tracks.frame_count()];
    let params = DeformParams::default();
    let run = |release: bool| {
        solve::RELEASE_ALWAYS.set(release);
        let d = deform(&outline, &tracks, &delays, &params, None, &mut |_, _| {});
        solve::RELEASE_ALWAYS.set(false);
        d.unwrap()
    };
    let (kept, freed) = (run(false), run(true));
    assert!(kept.guard_rounds > 0, "the guard should have solved some blocks again");
    let bits = |d: &Deformed| -> Vec<(u64, u64)> {
        d.animation.frames.iter().flatten().map(|p| (p.x.to_bits(), p.y.to_bits())).collect()
    };
    assert_eq!(bits(&kept), bits(&freed));
    assert_eq!((&kept.defects, kept.guard_rounds), (&freed.defects, freed.guard_rounds));
}

#[test]
fn a_stop_names_the_stage_it_came_at() {
    let (outline, tracks) = two_rings_long();
    let delays = vec![100; tracks.frame_count()];
    let params = DeformParams::default();
    let stop_after = |calls: usize| {
        let n = std::cell::Cell::new(0);
        move || {
            n.set(n.get() + 1);
            n.get() > calls
        }
    };
    let run = |calls: usize| {
        deform_until(&outline, &tracks, &delays, &params, None, &mut |_, _| {}, &stop_after(calls)).unwrap_err()
    };
    assert_eq!(run(0), CoreError::Stopped(Stage::Aligning { frame: 1 }));
    assert_eq!(run(3), CoreError::Stopped(Stage::Aligning { frame: 4 }));
    let frames = tracks.frame_count();
    assert_eq!(run(frames), CoreError::Stopped(Stage::JointSolve));
    // Later stops name a later stage, and never panic; a check that never says yes finishes.
    for calls in frames + 1..frames + 40 {
        match deform_until(&outline, &tracks, &delays, &params, None, &mut |_, _| {}, &stop_after(calls)) {
            Err(CoreError::Stopped(stage)) => {
                assert!(!matches!(stage, Stage::Aligning { .. }), "{calls}: {stage}");
            }
            Err(e) => panic!("{calls}: {e}"),
            Ok(_) => break,
        }
    }
}
