//! K nearest neighbours of each control point on the rest shape, found with a kd-tree.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use kurbo::Point;

/// For each point, the indices of its `k` nearest other points (fewer when there are
/// not enough points), nearest first. Ties are broken by index, so the result is
/// deterministic.
///
/// A point is never its own neighbour, but a coincident copy of it (common in fonts,
/// where a contour may repeat a point) is: self is excluded by index, not by distance.
/// Points with a non-finite coordinate have no neighbours and are nobody's neighbour.
/// Distances are compared as `dx² + dy²` in `f64`, as a brute-force search would.
pub fn k_nearest(points: &[Point], k: usize) -> Vec<Vec<u32>> {
    let mut out = vec![Vec::new(); points.len()];
    // Indices into `points` of the points that take part.
    let finite: Vec<usize> = (0..points.len()).filter(|&i| points[i].is_finite()).collect();
    let per_point = k.min(finite.len().saturating_sub(1));
    let Some(query_n) = NonZeroUsize::new(per_point + 1) else { return out };
    if per_point == 0 {
        return out;
    }
    let coords: Vec<[f64; 2]> = finite.iter().map(|&i| [points[i].x, points[i].y]).collect();
    let Ok(tree) = ImmutableKdTree::<f64, 2>::new_from_slice(&coords) else {
        // Only fails when the indices overflow u32; fall back to brute force.
        return brute_force(points, k);
    };

    let mut candidates: Vec<(f64, u32)> = Vec::new();
    for (local, &i) in finite.iter().enumerate() {
        let q = coords[local];
        // The `per_point + 1` nearest (self or a duplicate of it among them) bound the
        // k-th neighbour's distance; a radius query then gathers every point tied with
        // it, whatever order the tree visits them in, so ties go to the lower index.
        let nearest = tree.query(&q).nearest_n::<SquaredEuclidean<f64>>(query_n).execute();
        let bound = nearest.iter().map(|r| r.distance).fold(0.0, f64::max);
        // The tree may round dx² + dy² differently; the margin keeps every tie inside.
        let radius = bound * (1.0 + 1e-12);
        let within = tree.query(&q).within::<SquaredEuclidean<f64>>(radius).unsorted().execute();

        candidates.clear();
        candidates.extend(within.iter().filter(|r| r.item as usize != local).map(|r| {
            let g = finite[r.item as usize];
            (dist2(points[i], points[g]), g as u32)
        }));
        candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out[i] = candidates.iter().take(per_point).map(|&(_, g)| g).collect();
    }
    out
}

fn dist2(a: Point, b: Point) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    dx * dx + dy * dy
}

/// The O(n²) reference with the same contract as [`k_nearest`].
fn brute_force(points: &[Point], k: usize) -> Vec<Vec<u32>> {
    let finite: Vec<usize> = (0..points.len()).filter(|&i| points[i].is_finite()).collect();
    let mut out = vec![Vec::new(); points.len()];
    for &i in &finite {
        let mut c: Vec<(f64, usize)> =
            finite.iter().filter(|&&g| g != i).map(|&g| (dist2(points[i], points[g]), g)).collect();
        c.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out[i] = c.iter().take(k).map(|&(_, g)| g as u32).collect();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*), so tests need no extra crate.
    struct Rng(u64);
    impl Rng {
        fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn matches_brute_force_with_duplicates_and_ties() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for case in 0..20 {
            let n = 5 + case * 37;
            let mut pts: Vec<Point> = Vec::with_capacity(n);
            for i in 0..n {
                let p = match i % 5 {
                    // Exact copies of earlier points, as fonts repeat contour points.
                    0 if i > 0 => pts[(rng.next_f64() * i as f64) as usize],
                    // Points on an integer grid, so many distances tie exactly.
                    1 => Point::new((rng.next_f64() * 6.0).floor(), (rng.next_f64() * 6.0).floor()),
                    _ => Point::new(rng.next_f64() * 100.0, rng.next_f64() * 100.0),
                };
                pts.push(p);
            }
            for k in [1, 3, 4, 8] {
                assert_eq!(k_nearest(&pts, k), brute_force(&pts, k), "n = {n}, k = {k}");
            }
        }
    }

    #[test]
    fn many_coincident_points() {
        // More copies than a kd-tree bucket holds.
        let mut pts = vec![Point::new(1.0, 1.0); 100];
        pts.push(Point::new(2.0, 1.0));
        let nb = k_nearest(&pts, 3);
        assert_eq!(nb, brute_force(&pts, 3));
        assert_eq!(nb[0], vec![1, 2, 3]);
        assert_eq!(nb[5], vec![0, 1, 2]);
        assert_eq!(nb[100], vec![0, 1, 2]);
    }

    #[test]
    fn small_inputs() {
        assert!(k_nearest(&[], 3).is_empty());
        assert_eq!(k_nearest(&[Point::new(0.0, 0.0)], 3), vec![Vec::<u32>::new()]);
        let pts = [Point::new(0.0, 0.0), Point::new(3.0, 0.0), Point::new(1.0, 0.0)];
        // k larger than the number of other points: everyone else, nearest first.
        assert_eq!(k_nearest(&pts, 10), vec![vec![2, 1], vec![2, 0], vec![0, 1]]);
        assert_eq!(k_nearest(&pts, 0), vec![Vec::<u32>::new(); 3]);
    }

    #[test]
    fn non_finite_points_are_left_out() {
        let pts = [Point::new(0.0, 0.0), Point::new(f64::NAN, 0.0), Point::new(1.0, 0.0), Point::new(5.0, 0.0)];
        let nb = k_nearest(&pts, 2);
        assert_eq!(nb, vec![vec![2, 3], vec![], vec![0, 3], vec![2, 0]]);
        assert_eq!(nb, brute_force(&pts, 2));
    }
}
