//! K nearest neighbours of each control point on the rest shape, found with a kd-tree.

use kurbo::Point;

/// For each point, the indices of its `k` nearest other points (fewer when there are
/// not enough points), nearest first. Ties are broken by index, so the result is
/// deterministic.
pub fn k_nearest(points: &[Point], k: usize) -> Vec<Vec<u32>> {
    let _ = (points, k);
    todo!("kd-tree neighbours")
}
