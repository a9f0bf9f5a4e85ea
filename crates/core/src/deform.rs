//! The whole deformation for every frame: alignment, then position optimisation.

use kurbo::Point;
use serde::{Deserialize, Serialize};

use crate::align::{text_keypoints, Aligner, LayoutMap, MotionMode, TextKeypoints};
use crate::laplacian::{LaplacianParams, LaplacianSolver};
use crate::{Animation, CoreError, KeypointTracks, Outline};

/// Parameters of the deformation, with the paper's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeformParams {
    /// Shape preservation against motion (α). 0 turns the optimisation off.
    pub alpha: f64,
    /// Exponent e of the inverse-distance weights and of the optimisation's norms.
    pub e: f64,
    /// Laplacian neighbours per control point (K).
    pub neighbors: usize,
    pub mode: Mode,
    /// Scales every displacement; 1 moves the text as much as the character moves.
    pub amplitude: f64,
}

/// Serialisable twin of [`MotionMode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    #[default]
    Relative,
    Absolute,
}

impl From<Mode> for MotionMode {
    fn from(m: Mode) -> Self {
        match m {
            Mode::Relative => MotionMode::Relative,
            Mode::Absolute => MotionMode::Absolute,
        }
    }
}

impl Default for DeformParams {
    fn default() -> Self {
        DeformParams { alpha: 2.0, e: 2.0, neighbors: 3, mode: Mode::Relative, amplitude: 1.0 }
    }
}

impl DeformParams {
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |m: String| Err(CoreError::InvalidParameter(m));
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return bad(format!("alpha must be a number ≥ 0, got {}", self.alpha));
        }
        if !(self.e.is_finite() && self.e > 0.0 && self.e <= 16.0) {
            return bad(format!("e must be a number in (0, 16], got {}", self.e));
        }
        if !(1..=32).contains(&self.neighbors) {
            return bad(format!("neighbors (K) must be from 1 to 32, got {}", self.neighbors));
        }
        if !(self.amplitude.is_finite() && self.amplitude.abs() <= 10.0) {
            return bad(format!("amplitude must be a number in [-10, 10], got {}", self.amplitude));
        }
        Ok(())
    }
}

/// What the deformation produced, with the intermediate key points the views show.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformed {
    pub animation: Animation,
    /// Key points in text units (anchors and per frame) that drove the control points.
    pub text_keypoints: TextKeypoints,
    /// Control points after alignment, before optimisation (C^f).
    pub aligned: Vec<Vec<Point>>,
}

/// Deforms `outline` on every frame of `tracks`.
///
/// `delays_ms` gives each frame's delay (one per track frame); `text_anchors` are key
/// points found on the text, if any. `progress(done, total)` is called after each frame.
pub fn deform(
    outline: &Outline,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    params: &DeformParams,
    text_anchors: Option<&[Point]>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Deformed, CoreError> {
    params.validate()?;
    outline.validate()?;
    tracks.validate()?;
    if delays_ms.len() != tracks.frame_count() {
        return Err(CoreError::InvalidKeypoints(format!(
            "the key points have {} frames but the GIF has {}",
            tracks.frame_count(),
            delays_ms.len()
        )));
    }
    let rest = &outline.points;
    let text_box = Outline::bounds_of(rest);
    let map = LayoutMap::fit(tracks.reference_box(), text_box);
    let tk = text_keypoints(tracks, &map, params.mode.into(), params.amplitude, text_anchors)?;
    let aligner = Aligner::new(rest, &tk.anchors, params.e)?;
    // Fonts close most contours on their start point. Coincident rest points get equal
    // alignment, so they are solved as one node: no infinite weights, no opened seams.
    let (nodes, node_of) = merge_coincident(rest);
    let node_rest: Vec<Point> = nodes.iter().map(|&j| rest[j]).collect();
    let mut solver = LaplacianSolver::new(
        &node_rest,
        LaplacianParams { alpha: params.alpha, exponent: params.e, neighbors: params.neighbors },
    )?;
    let total = tk.frames.len();
    let mut frames = Vec::with_capacity(total);
    let mut aligned_all = Vec::with_capacity(total);
    for (f, kps) in tk.frames.iter().enumerate() {
        let aligned = aligner.apply(rest, kps)?;
        let node_aligned: Vec<Point> = nodes.iter().map(|&j| aligned[j]).collect();
        let solved = solver.solve_frame(&node_aligned)?;
        frames.push(node_of.iter().map(|&n| solved[n]).collect());
        aligned_all.push(aligned);
        progress(f + 1, total);
    }
    Ok(Deformed {
        animation: Animation { outline: outline.clone(), frames, delays_ms: delays_ms.to_vec() },
        text_keypoints: tk,
        aligned: aligned_all,
    })
}

/// Groups exactly coincident points: the first index of each distinct position, and for
/// every point the group it belongs to.
fn merge_coincident(points: &[Point]) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let key = |p: &Point| (p.x.to_bits(), p.y.to_bits());
    order.sort_by_key(|&j| (key(&points[j]), j));
    let mut first_of_group = Vec::new();
    let mut node_of = vec![0; points.len()];
    let mut group_first: Vec<usize> = Vec::new();
    for (pos, &j) in order.iter().enumerate() {
        if pos == 0 || key(&points[order[pos - 1]]) != key(&points[j]) {
            group_first.push(j);
        }
        node_of[j] = group_first.len() - 1;
    }
    // Number the nodes in point order so the solve is laid out like the outline.
    let mut renumber = vec![usize::MAX; group_first.len()];
    for j in 0..points.len() {
        let g = node_of[j];
        if renumber[g] == usize::MAX {
            renumber[g] = first_of_group.len();
            first_of_group.push(j);
        }
        node_of[j] = renumber[g];
    }
    (first_of_group, node_of)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Contour, Part, Verb};

    #[test]
    fn coincident_points_merge_into_one_node() {
        let p = |x: f64, y: f64| Point::new(x, y);
        let (nodes, node_of) = merge_coincident(&[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 0.0), p(2.0, 2.0), p(1.0, 0.0)]);
        assert_eq!(nodes, vec![0, 1, 3]);
        assert_eq!(node_of, vec![0, 1, 0, 2, 1]);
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
            parts: vec![Part { text: "o".into(), cluster: 0, line: 0, glyph_id: None, fill: None }],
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
        let d = deform(&outline, &tracks, &[100, 100], &DeformParams::default(), None, &mut |_, _| {}).unwrap();
        let f = &d.animation.frames[1];
        assert_eq!(f[0], f[8]);
        assert!((f[0] - pts[0]).hypot() > 0.1, "the frame should move");
    }
}
