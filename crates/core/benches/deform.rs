//! Per-frame cost of the deformation: alignment plus Laplacian position optimisation.
//! Goal: both together ≤ 1 ms per frame at M = 2,000 control points.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use wakey_core::align::Aligner;
use wakey_core::laplacian::{LaplacianParams, LaplacianSolver};
use wakey_core::{Point, Vec2};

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
    let frame = anchors.iter().enumerate().map(|(i, a)| *a + Vec2::new(5.0 * (i as f64).sin(), 8.0 * (i as f64).cos())).collect();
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
            b.iter(|| aligner.apply(black_box(&rest), black_box(&frame)).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("laplacian_e2", m), &m, |b, _| {
            b.iter(|| solver.solve_frame_into(black_box(&aligned), &mut out).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("align+laplacian_e2", m), &m, |b, _| {
            b.iter(|| {
                let aligned = aligner.apply(black_box(&rest), black_box(&frame)).unwrap();
                solver.solve_frame_into(&aligned, &mut out).unwrap();
            })
        });
        let mut irls =
            LaplacianSolver::new(&rest, LaplacianParams { exponent: 1.5, ..LaplacianParams::default() }).unwrap();
        group.bench_with_input(BenchmarkId::new("laplacian_e1.5", m), &m, |b, _| {
            b.iter(|| irls.solve_frame_into(black_box(&aligned), &mut out).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("solver_new", m), &m, |b, _| {
            b.iter(|| LaplacianSolver::new(black_box(&rest), LaplacianParams::default()).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
