//! The solve's nodes: control points that coincide at rest merged into one, with the
//! contour structure the neighbourhoods and the guards read.

use kurbo::Point;

use crate::{Outline, Verb};

/// The nodes of one deformation: distinct rest positions (within a glyph, unless glyphs
/// are coupled), each solved once for all the control points on it.
pub(crate) struct Nodes {
    /// The first control point of each node.
    pub first: Vec<usize>,
    /// Per control point, its node.
    pub of_point: Vec<usize>,
    /// Per node, its rest position.
    pub rest: Vec<Point>,
    /// Per node, its part (glyph).
    pub parts: Vec<u32>,
}

impl Nodes {
    /// Fonts close most contours on their start point. Coincident rest points get equal
    /// alignment, so they are solved as one node: no infinite weights, no opened seams.
    /// Without coupling, points are merged only within a glyph so that no node (and so
    /// no neighbourhood) spans two glyphs.
    pub(crate) fn of(outline: &Outline, couple_glyphs: bool) -> Self {
        let point_parts = outline.point_parts();
        let rest = &outline.points;
        let (first, of_point) =
            if couple_glyphs { merge_coincident(rest, None) } else { merge_coincident(rest, Some(&point_parts)) };
        Nodes {
            rest: first.iter().map(|&j| rest[j]).collect(),
            parts: first.iter().map(|&j| point_parts[j]).collect(),
            first,
            of_point,
        }
    }

    /// How many nodes there are.
    pub(crate) fn len(&self) -> usize {
        self.first.len()
    }

    /// The nodes' values of a frame of control points.
    pub(crate) fn gather(&self, frame: &[Point]) -> Vec<Point> {
        self.first.iter().map(|&j| frame[j]).collect()
    }

    /// The control points' values of a frame of nodes.
    pub(crate) fn scatter(&self, nodes: &[Point]) -> Vec<Point> {
        self.of_point.iter().map(|&n| nodes[n]).collect()
    }
}

/// Each part's control points, in outline order, so that a guard touching one glyph
/// costs that glyph's points, not the whole text's.
pub(crate) struct PartPoints(Vec<Vec<usize>>);

impl PartPoints {
    pub(crate) fn of(outline: &Outline) -> Self {
        let mut v = vec![Vec::new(); outline.parts.len()];
        for (j, &p) in outline.point_parts().iter().enumerate() {
            if p as usize >= v.len() {
                v.resize(p as usize + 1, Vec::new());
            }
            v[p as usize].push(j);
        }
        PartPoints(v)
    }

    /// How many parts there are.
    pub(crate) fn len(&self) -> usize {
        self.0.len()
    }

    /// The points of `part` (none for a part out of range).
    pub(crate) fn of_part(&self, part: usize) -> &[usize] {
        self.0.get(part).map_or(&[], |v| &v[..])
    }
}

/// The distinct nodes of each contour.
pub(crate) fn contour_nodes(outline: &Outline, node_of: &[usize]) -> Vec<Vec<usize>> {
    outline
        .contours
        .iter()
        .map(|c| {
            let s = c.first_point as usize;
            let mut v: Vec<usize> = node_of[s..s + c.point_count as usize].to_vec();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect()
}

/// Node pairs that follow each other on a contour (wrapping at `Close`), skipping
/// pairs that merged into one node.
pub(crate) fn contour_edges(outline: &Outline, node_of: &[usize]) -> Vec<(u32, u32)> {
    let mut edges = Vec::with_capacity(outline.len());
    for c in &outline.contours {
        let s = c.first_point as usize;
        let run = &node_of[s..s + c.point_count as usize];
        for w in run.windows(2) {
            if w[0] != w[1] {
                edges.push((w[0] as u32, w[1] as u32));
            }
        }
        if let (Some(&first), Some(&last), true) = (run.first(), run.last(), c.verbs.last() == Some(&Verb::Close)) {
            if first != last {
                edges.push((last as u32, first as u32));
            }
        }
    }
    edges
}

/// Groups exactly coincident points (of one group, when `groups` is given): the first
/// index of each distinct position, and for every point the group it belongs to.
pub(crate) fn merge_coincident(points: &[Point], groups: Option<&[u32]>) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let key = |j: usize| (groups.map_or(0, |g| g[j]), points[j].x.to_bits(), points[j].y.to_bits());
    order.sort_by_key(|&j| (key(j), j));
    let mut first_of_group = Vec::new();
    let mut node_of = vec![0; points.len()];
    let mut group_first: Vec<usize> = Vec::new();
    for (pos, &j) in order.iter().enumerate() {
        if pos == 0 || key(order[pos - 1]) != key(j) {
            group_first.push(j);
        }
        node_of[j] = group_first.len() - 1;
    }
    // Number the nodes in point order so the solve is laid out like the outline.
    let mut renumber = vec![usize::MAX; group_first.len()];
    for (j, node) in node_of.iter_mut().enumerate() {
        let g = *node;
        if renumber[g] == usize::MAX {
            renumber[g] = first_of_group.len();
            first_of_group.push(j);
        }
        *node = renumber[g];
    }
    (first_of_group, node_of)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coincident_points_merge_into_one_node() {
        let p = |x: f64, y: f64| Point::new(x, y);
        let (nodes, node_of) =
            merge_coincident(&[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 0.0), p(2.0, 2.0), p(1.0, 0.0)], None);
        assert_eq!(nodes, vec![0, 1, 3]);
        assert_eq!(node_of, vec![0, 1, 0, 2, 1]);
    }
}
