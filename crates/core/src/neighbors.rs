//! Neighbourhoods of the control points on the rest shape: the paper's K nearest
//! (found with a kd-tree), and neighbourhoods that follow contours and glyphs.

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

/// Neighbourhoods that respect an outline's structure: for each point, first its
/// neighbours along `edges` (its previous and next point on its contour), then its `k`
/// nearest points of the same group (glyph) that are not among them yet, nearest
/// first. With `couple_groups` the nearest are searched over all points instead.
///
/// `group_of` gives each point's group; edges name point pairs in either order
/// (self-loops, repeats and out-of-range indices are ignored). Without contour
/// adjacency the intra-glyph terms alone cannot keep a stroke's two sides apart from
/// the other glyphs, and the paper's K nearest over the whole text tie letters that
/// merely sit close together (the "r" and "n" of "rn").
pub fn structured(
    points: &[Point],
    group_of: &[u32],
    edges: &[(u32, u32)],
    k: usize,
    couple_groups: bool,
) -> Vec<Vec<u32>> {
    let n = points.len();
    let mut out: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &(a, b) in edges {
        let (ua, ub) = (a as usize, b as usize);
        if a == b || ua >= n || ub >= n || !points[ua].is_finite() || !points[ub].is_finite() {
            continue;
        }
        if !out[ua].contains(&b) {
            out[ua].push(b);
        }
        if !out[ub].contains(&a) {
            out[ub].push(a);
        }
    }
    let degree = out.iter().map(Vec::len).max().unwrap_or(0);
    // Enough nearest to still have k after dropping the contour neighbours.
    let want = k + degree;
    let add_nearest = |members: &[usize], out: &mut Vec<Vec<u32>>| {
        let sub: Vec<Point> = members.iter().map(|&i| points[i]).collect();
        for (local, nb) in k_nearest(&sub, want).into_iter().enumerate() {
            let i = members[local];
            let mut added = 0;
            for l in nb {
                if added == k {
                    break;
                }
                let g = members[l as usize] as u32;
                if !out[i].contains(&g) {
                    out[i].push(g);
                    added += 1;
                }
            }
        }
    };
    if couple_groups || group_of.len() != n {
        let all: Vec<usize> = (0..n).collect();
        add_nearest(&all, &mut out);
    } else {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| (group_of[i], i));
        for members in order.chunk_by(|&a, &b| group_of[a] == group_of[b]) {
            add_nearest(members, &mut out);
        }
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
    use crate::test_rng::Rng;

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

    #[test]
    fn structured_neighbours_follow_contours_and_stay_in_their_glyph() {
        // Two tall thin glyphs side by side: the nearest points of a stroke's left side
        // are the other glyph's, closer than the same glyph's right side.
        let mut pts = Vec::new();
        let mut group = Vec::new();
        let mut edges = Vec::new();
        for (g, x0) in [(0u32, 0.0), (1u32, 11.0)] {
            let start = pts.len() as u32;
            let ring = [(x0, 0.0), (x0 + 10.0, 0.0), (x0 + 10.0, 50.0), (x0 + 10.0, 100.0), (x0, 100.0), (x0, 50.0)];
            for (i, &(x, y)) in ring.iter().enumerate() {
                pts.push(Point::new(x, y));
                group.push(g);
                let next = start + ((i + 1) % ring.len()) as u32;
                edges.push((start + i as u32, next));
            }
        }
        edges.push((0, 0)); // ignored
        edges.push((0, 99)); // ignored
        let paper = k_nearest(&pts, 3);
        // The paper's neighbourhoods do cross: point 2 (right side of glyph 0, at
        // x = 10) is nearest to glyph 1's left side (x = 11).
        assert!(paper[2].iter().any(|&j| group[j as usize] != group[2]), "{:?}", paper[2]);
        for k in [1, 3, 8] {
            let nb = structured(&pts, &group, &edges, k, false);
            for (i, n) in nb.iter().enumerate() {
                assert!(n.iter().all(|&j| group[j as usize] == group[i]), "point {i} crosses glyphs: {n:?}");
                assert!(!n.contains(&(i as u32)));
                let ring = i / 6 * 6;
                let (prev, next) = (ring + (i + 5) % 6, ring + (i + 1) % 6);
                let mut pair = [n[0], n[1]];
                pair.sort_unstable();
                assert_eq!(pair, [prev.min(next) as u32, prev.max(next) as u32], "point {i}: {n:?}");
                // No repeats, and at most k beyond the contour pair (5 others per glyph).
                let mut sorted = n.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), n.len());
                assert_eq!(n.len(), (2 + k).min(5));
            }
            let coupled = structured(&pts, &group, &edges, k, true);
            assert!(coupled[2].iter().any(|&j| group[j as usize] != 0), "{:?}", coupled[2]);
        }
        // Without edges and coupled, it is the paper's K nearest.
        assert_eq!(structured(&pts, &group, &[], 3, true), paper);
    }
}
