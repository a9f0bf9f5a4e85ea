//! The whole deformation for every frame: alignment, then position optimisation.

use kurbo::Point;
use serde::{Deserialize, Serialize};

use crate::align::{text_keypoints, Aligner, LayoutMap, MotionMode, TextKeypoints};
use crate::laplacian::{LaplacianParams, LaplacianSolver, TemporalParams};
use crate::{neighbors, Animation, CoreError, KeypointTracks, Outline, Verb};

/// Parameters of the deformation. The defaults are the paper's (α = 2, e = 2, K = 3)
/// plus structured neighbourhoods and temporal smoothing; [`DeformParams::paper`] is
/// the paper's method exactly (densify 0, couple_glyphs true, smoothness 0).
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
    /// Longest segment before the outline is densified, as a fraction of the line
    /// height (see [`Outline::densified`]; the rest shape is kept exactly), so that
    /// low-point glyphs ("I", "T") bend with the motion instead of shearing as a few
    /// rigid segments. 0 = off (paper, and the default).
    pub densify: f64,
    /// `true`: the paper's neighbourhoods, K nearest over the whole text, so nearby
    /// glyphs pull on each other. `false`: each point's previous and next point on its
    /// contour plus its K nearest within its own glyph.
    pub couple_glyphs: bool,
    /// λ: weight of the temporal smoothness term (second differences of the control
    /// points over frames), solved over all frames at once. 0 = frames one by one
    /// (paper). Only acts with α > 0.
    pub smoothness: f64,
    /// Whether the animation loops, so smoothness wraps from the last frame to the
    /// first. `None` decides from the key points: it loops when the last frame's are
    /// about as close to the first's as consecutive frames' are to each other.
    pub looping: Option<bool>,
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
        DeformParams {
            alpha: 2.0,
            e: 2.0,
            neighbors: 3,
            mode: Mode::Relative,
            amplitude: 1.0,
            densify: DEFAULT_DENSIFY,
            couple_glyphs: false,
            smoothness: DEFAULT_SMOOTHNESS,
            looping: None,
        }
    }
}

/// Default [`DeformParams::densify`]: off. Measured on the driving GIFs (see
/// docs/deformation.md), densified outlines follow the alignment's bend more closely
/// and end up *further* from their rest shape at α = 2, so it is opt-in.
pub const DEFAULT_DENSIFY: f64 = 0.0;
/// Default [`DeformParams::smoothness`] (λ): about 35 % less temporal jerk than frames
/// solved one by one, for under 5 % less motion (docs/deformation.md).
pub const DEFAULT_SMOOTHNESS: f64 = 0.06;

impl DeformParams {
    /// The paper's method exactly: no densification, K nearest over the whole text,
    /// frames solved one by one.
    pub fn paper() -> Self {
        DeformParams { densify: 0.0, couple_glyphs: true, smoothness: 0.0, ..DeformParams::default() }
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
        if !(self.densify == 0.0 || (self.densify.is_finite() && (0.005..=10.0).contains(&self.densify))) {
            return bad(format!("densify must be 0 (off) or from 0.005 to 10 line heights, got {}", self.densify));
        }
        if !(self.smoothness.is_finite() && (0.0..=1e6).contains(&self.smoothness)) {
            return bad(format!("smoothness must be a number from 0 to 1e6, got {}", self.smoothness));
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
    /// Per frame, the contours of `animation.outline` that turned inside out or
    /// collapsed ([`crate::metrics::flipped_contours`]): where a user should look.
    pub flipped: Vec<Vec<u32>>,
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
    // Densify before everything else, so that the new points are aligned and solved
    // like the font's own, and the animation carries the densified outline.
    let dense;
    let outline = if params.densify > 0.0 {
        dense = outline.densified(params.densify * outline.line_height());
        &dense
    } else {
        outline
    };
    let rest = &outline.points;
    let text_box = Outline::bounds_of(rest);
    let map = LayoutMap::fit(tracks.reference_box(), text_box);
    let tk = text_keypoints(tracks, &map, params.mode.into(), params.amplitude, text_anchors)?;
    let aligner = Aligner::new(rest, &tk.anchors, params.e)?;
    // Fonts close most contours on their start point. Coincident rest points get equal
    // alignment, so they are solved as one node: no infinite weights, no opened seams.
    // Without coupling, points are merged only within a glyph so that no node (and
    // so no neighbourhood) spans two glyphs.
    let point_parts = outline.point_parts();
    let (nodes, node_of) =
        if params.couple_glyphs { merge_coincident(rest, None) } else { merge_coincident(rest, Some(&point_parts)) };
    let node_rest: Vec<Point> = nodes.iter().map(|&j| rest[j]).collect();
    let lap_params = LaplacianParams { alpha: params.alpha, exponent: params.e, neighbors: params.neighbors };
    let mut solver = if params.couple_glyphs {
        LaplacianSolver::new(&node_rest, lap_params)?
    } else {
        let node_parts: Vec<u32> = nodes.iter().map(|&j| point_parts[j]).collect();
        let edges = contour_edges(outline, &node_of);
        let nb = neighbors::structured(&node_rest, &node_parts, &edges, params.neighbors, false);
        LaplacianSolver::with_neighbors(&node_rest, nb, lap_params)?
    };
    let total = tk.frames.len();
    let mut frames = Vec::with_capacity(total);
    let mut aligned_all = Vec::with_capacity(total);
    if params.smoothness == 0.0 || params.alpha == 0.0 {
        for (f, kps) in tk.frames.iter().enumerate() {
            let aligned = aligner.apply(rest, kps)?;
            let node_aligned: Vec<Point> = nodes.iter().map(|&j| aligned[j]).collect();
            let solved = solver.solve_frame(&node_aligned)?;
            frames.push(node_of.iter().map(|&n| solved[n]).collect());
            aligned_all.push(aligned);
            progress(f + 1, total);
        }
    } else {
        let mut node_aligned = Vec::with_capacity(total);
        for kps in &tk.frames {
            let aligned = aligner.apply(rest, kps)?;
            node_aligned.push(nodes.iter().map(|&j| aligned[j]).collect::<Vec<Point>>());
            aligned_all.push(aligned);
        }
        let temporal = TemporalParams {
            smoothness: params.smoothness,
            looping: params.looping.unwrap_or_else(|| loops(&tk.frames)),
            // Relative mode promises that frame 1 is the rest shape.
            pin_first: params.mode == Mode::Relative,
        };
        let solved = solver.solve_sequence(&node_aligned, &temporal)?;
        for s in &solved {
            frames.push(node_of.iter().map(|&n| s[n]).collect());
        }
        progress(total, total);
    }
    let flipped = frames.iter().map(|f: &Vec<Point>| crate::metrics::flipped_contour_list(outline, f)).collect();
    Ok(Deformed {
        animation: Animation { outline: outline.clone(), frames, delays_ms: delays_ms.to_vec() },
        text_keypoints: tk,
        aligned: aligned_all,
        flipped,
    })
}

/// Whether key point frames loop: the jump from the last frame back to the first is
/// no bigger than twice the median step between consecutive frames (RMS over key
/// points). A GIF that ends where it starts is made to be played in a loop.
pub fn loops(frames: &[Vec<Point>]) -> bool {
    let rms = |a: &[Point], b: &[Point]| {
        let s: f64 = a.iter().zip(b).map(|(p, q)| (*p - *q).hypot2()).sum();
        (s / a.len().max(1) as f64).sqrt()
    };
    if frames.len() < 3 {
        return false;
    }
    let mut steps: Vec<f64> = frames.windows(2).map(|w| rms(&w[0], &w[1])).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    rms(&frames[frames.len() - 1], &frames[0]) <= 2.0 * median
}

/// Node pairs that follow each other on a contour (wrapping at `Close`), skipping
/// pairs that merged into one node.
fn contour_edges(outline: &Outline, node_of: &[usize]) -> Vec<(u32, u32)> {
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
fn merge_coincident(points: &[Point], groups: Option<&[u32]>) -> (Vec<usize>, Vec<usize>) {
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
    use crate::{Contour, Part};

    #[test]
    fn coincident_points_merge_into_one_node() {
        let p = |x: f64, y: f64| Point::new(x, y);
        let (nodes, node_of) =
            merge_coincident(&[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 0.0), p(2.0, 2.0), p(1.0, 0.0)], None);
        assert_eq!(nodes, vec![0, 1, 3]);
        assert_eq!(node_of, vec![0, 1, 0, 2, 1]);
    }

    #[test]
    fn old_params_load_with_the_new_defaults() {
        let p: DeformParams = serde_json::from_str(r#"{"alpha": 3.0, "e": 2.0, "neighbors": 3}"#).unwrap();
        assert_eq!(p, DeformParams { alpha: 3.0, ..DeformParams::default() });
        let paper = DeformParams::paper();
        assert_eq!((paper.densify, paper.couple_glyphs, paper.smoothness), (0.0, true, 0.0));
        for bad in [
            DeformParams { densify: 0.001, ..DeformParams::default() },
            DeformParams { densify: f64::NAN, ..DeformParams::default() },
            DeformParams { smoothness: -1.0, ..DeformParams::default() },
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
}
