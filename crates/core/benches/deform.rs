//! Per-frame cost of the deformation: alignment plus Laplacian position optimisation.
//! Goal: both together ≤ 1 ms per frame at M = 2,000 control points; the whole
//! `deform()` of a 5-letter word with densify, structured neighbours and temporal
//! smoothing ≤ 3 ms per frame (the "word" cases time 20 frames).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use wakey_core::align::Aligner;
use wakey_core::laplacian::{LaplacianParams, LaplacianSolver};
use wakey_core::{deform, Contour, DeformParams, KeypointTracks, Outline, Part, Point, Rect, Vec2, Verb};

/// A 5-glyph word at 96 px: each glyph an outer contour of quadratics and lines and
/// an inner one, about 40 font points a glyph as in Inter's "Hello".
fn word() -> Outline {
    let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 300.0, 116.0), ..Outline::default() };
    for g in 0..5 {
        let cx = 30.0 + 60.0 * g as f64;
        for (ring, (r, n)) in [(26.0, 24usize), (12.0, 12usize)].into_iter().enumerate() {
            let first = o.points.len() as u32;
            let mut verbs = vec![Verb::Move];
            o.points.push(Point::new(cx + r, 60.0));
            let mut i = 1;
            while i < n {
                let t = |i: usize| std::f64::consts::TAU * i as f64 / n as f64;
                if i % 3 == 0 {
                    o.points.push(Point::new(cx + r * t(i).cos(), 60.0 + 1.6 * r * t(i).sin()));
                    verbs.push(Verb::Line);
                    i += 1;
                } else {
                    for k in [i, (i + 1) % n] {
                        o.points.push(Point::new(cx + r * t(k).cos(), 60.0 + 1.6 * r * t(k).sin()));
                    }
                    verbs.push(Verb::Quad);
                    i += 2;
                }
            }
            verbs.push(Verb::Close);
            let _ = ring;
            let point_count = o.points.len() as u32 - first;
            o.contours.push(Contour { part: g, verbs, first_point: first, point_count });
        }
        o.parts.push(Part { text: "o".into(), cluster: g, ..Part::default() });
    }
    o
}

fn word_tracks(frames: usize) -> KeypointTracks {
    let frames = (0..frames)
        .map(|f| {
            let ph = std::f64::consts::TAU * f as f64 / frames as f64;
            (0..10)
                .map(|i| {
                    let a = i as f64 * 0.7;
                    Point::new(
                        128.0 + 80.0 * a.cos() + 10.0 * (ph + a).sin(),
                        128.0 + 60.0 * a.sin() + 8.0 * (ph * 2.0).cos(),
                    )
                })
                .collect()
        })
        .collect();
    KeypointTracks {
        width: 256,
        height: 256,
        frames,
        confidence: None,
        subject: Some(Rect::new(40.0, 60.0, 216.0, 196.0)),
    }
}

/// Glyph-like control points: many small closed contours of 20 points each, laid out
/// in lines like text, with a repeated start point per contour as fonts have.
fn glyph_points(m: usize) -> Vec<Point> {
    let per = 20;
    let mut pts = Vec::with_capacity(m);
    let mut c = 0usize;
    while pts.len() < m {
        let centre = Point::new(40.0 * (c % 50) as f64, 60.0 * (c / 50) as f64);
        let r = 8.0 + (c % 7) as f64;
        for i in 0..per {
            let t = std::f64::consts::TAU * i as f64 / per as f64;
            pts.push(centre + Vec2::new(r * t.cos(), 1.4 * r * t.sin()));
        }
        pts.push(pts[pts.len() - per]);
        c += 1;
    }
    pts.truncate(m);
    pts
}

fn keypoints(rest: &[Point], n: usize) -> (Vec<Point>, Vec<Point>) {
    let (x1, y1) = rest.iter().fold((0.0f64, 0.0f64), |(x, y), p| (x.max(p.x), y.max(p.y)));
    let anchors: Vec<Point> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            Point::new(x1 * t, y1 * (0.5 + 0.4 * (7.0 * t).sin()))
        })
        .collect();
    let frame = anchors
        .iter()
        .enumerate()
        .map(|(i, a)| *a + Vec2::new(5.0 * (i as f64).sin(), 8.0 * (i as f64).cos()))
        .collect();
    (anchors, frame)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("deform");
    for m in [2_000, 5_000] {
        let rest = glyph_points(m);
        let (anchors, frame) = keypoints(&rest, 10);
        let aligner = Aligner::new(&rest, &anchors, 2.0).unwrap();
        let aligned = aligner.apply(&rest, &frame).unwrap();
        let mut solver = LaplacianSolver::new(&rest, LaplacianParams::default()).unwrap();
        let mut out = Vec::new();

        group.bench_with_input(BenchmarkId::new("align", m), &m, |b, _| {
            b.iter(|| aligner.apply(black_box(&rest), black_box(&frame)).unwrap());
        });
        group.bench_with_input(BenchmarkId::new("laplacian_e2", m), &m, |b, _| {
            b.iter(|| solver.solve_frame_into(black_box(&aligned), &mut out).unwrap());
        });
        group.bench_with_input(BenchmarkId::new("align+laplacian_e2", m), &m, |b, _| {
            b.iter(|| {
                let aligned = aligner.apply(black_box(&rest), black_box(&frame)).unwrap();
                solver.solve_frame_into(&aligned, &mut out).unwrap();
            });
        });
        let mut irls =
            LaplacianSolver::new(&rest, LaplacianParams { exponent: 1.5, ..LaplacianParams::default() }).unwrap();
        group.bench_with_input(BenchmarkId::new("laplacian_e1.5", m), &m, |b, _| {
            b.iter(|| irls.solve_frame_into(black_box(&aligned), &mut out).unwrap());
        });
        group.bench_with_input(BenchmarkId::new("solver_new", m), &m, |b, _| {
            b.iter(|| LaplacianSolver::new(black_box(&rest), LaplacianParams::default()).unwrap());
        });
    }
    let (outline, tracks) = (word(), word_tracks(20));
    let delays = vec![100; 20];
    for (name, params) in [("word_paper", DeformParams::paper()), ("word_default", DeformParams::default())] {
        group.bench_function(name, |b| {
            b.iter(|| deform(black_box(&outline), &tracks, &delays, &params, None, &mut |_, _| {}).unwrap());
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
