//! The quality report of an animation (docs/method.md §4), assembled from the measures in
//! `wakey_core::metrics`, `wakey_core::geometry` and `wakey_render::quality`. OCR is a
//! subprocess, so it stays with the caller: this module renders the frames to read and
//! scores what was read ([`char_accuracy`]).

use serde::Serialize;
use wakey_core::geometry::GeometryCheck;
use wakey_core::metrics::{motion_correlation, motion_ratio, temporal_jerk};
use wakey_core::{deform, Animation, Point};
use wakey_render::quality::shape_iou;
use wakey_render::{Background, Canvas, Rgba, Style};

use crate::error::Error;
use crate::project::Project;

/// One frame's measures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameQuality {
    /// Mean and worst glyph IoU against the rest glyph after the best similarity.
    pub shape_iou_mean: f64,
    /// The worst glyph's IoU.
    pub shape_iou_worst: f64,
    /// Geometry defects: crossings, flips and collapses.
    pub defects: usize,
    /// OCR character accuracy, when OCR ran.
    pub ocr: Option<f64>,
    /// What OCR read, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ocr_text: Option<String>,
    /// OCR accuracy on the frame's posed rest ([`wakey_core::metrics::posed_rest`]):
    /// the undeformed text placed, turned and scaled like the frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ocr_posed: Option<f64>,
    /// What OCR read on the posed rest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ocr_posed_text: Option<String>,
}

impl FrameQuality {
    /// The frame's OCR accuracy over its posed rest's, at most 1: how much of the
    /// legibility the rigid motion left did the deformation keep. 1 when the posed rest
    /// was not read at all (nothing to lose).
    pub fn ocr_against_posed(&self) -> Option<f64> {
        let (o, p) = (self.ocr?, self.ocr_posed?);
        Some(if p > 0.0 { (o / p).min(1.0) } else { 1.0 })
    }
}

/// The whole animation's measures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QualityReport {
    /// Each frame's measures.
    pub frames: Vec<FrameQuality>,
    /// Share of the alignment's motion that survives the optimisation (1 = all).
    pub motion_ratio: f64,
    /// Correlation of the text's mean displacement with the alignment's, per frame.
    pub motion_correlation: f64,
    /// RMS third difference of the control points (px per frame³).
    pub jerk: f64,
    /// RMS distance from the last frame back to the first, over the median RMS step
    /// between consecutive frames: about 1 or less for a closed loop.
    pub loop_gap: f64,
    /// OCR accuracy on the rest text, the reference for the frames'.
    pub rest_ocr: Option<f64>,
    /// What OCR read on the rest text, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_ocr_text: Option<String>,
}

impl QualityReport {
    /// Mean glyph IoU over the frames.
    pub fn shape_iou_mean(&self) -> f64 {
        mean(self.frames.iter().map(|f| f.shape_iou_mean))
    }
    /// Worst glyph IoU over the frames.
    pub fn shape_iou_worst(&self) -> f64 {
        self.frames.iter().map(|f| f.shape_iou_worst).fold(1.0, f64::min)
    }
    /// Frames with geometry defects.
    pub fn invalid_frames(&self) -> usize {
        self.frames.iter().filter(|f| f.defects > 0).count()
    }
    /// Mean and worst of [`FrameQuality::ocr_against_posed`] over the frames.
    pub fn ocr_posed_mean_worst(&self) -> Option<(f64, f64)> {
        let v: Vec<f64> = self.frames.iter().filter_map(FrameQuality::ocr_against_posed).collect();
        (!v.is_empty()).then(|| (mean(v.iter().copied()), v.iter().copied().fold(1.0, f64::min)))
    }
    /// Mean and worst OCR accuracy over the frames that were read.
    pub fn ocr_mean_worst(&self) -> Option<(f64, f64)> {
        let v: Vec<f64> = self.frames.iter().filter_map(|f| f.ocr).collect();
        (!v.is_empty()).then(|| (mean(v.iter().copied()), v.iter().copied().fold(1.0, f64::min)))
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// Measures a project's animation. Motion fidelity is against the alignment that the
/// project's own key points and parameters give (its deformation at α = 0).
pub fn evaluate(project: &Project) -> Result<QualityReport, Error> {
    let anim = &project.animation;
    let tracks = project.tracks()?;
    let params = project.params.deform.without_guards().with_solve(|s| {
        s.alpha = 0.0;
        s.smoothness = None;
        s.densify = None;
    });
    let aligned = if tracks.frame_count() == anim.frames.len() {
        Some(deform(&anim.outline, &tracks, &anim.delays_ms, &params, None, &mut |_, _| {})?.animation.frames)
    } else {
        None
    };
    Ok(evaluate_animation(anim, aligned.as_deref()))
}

/// Measures an animation; `aligned` is the alignment it was optimised from, when known
/// (otherwise the motion measures compare the animation with itself and read 1).
pub fn evaluate_animation(anim: &Animation, aligned: Option<&[Vec<Point>]>) -> QualityReport {
    let outline = &anim.outline;
    let check = GeometryCheck::new(outline);
    let frames = anim
        .frames
        .iter()
        .map(|f| {
            let ious = shape_iou(outline, f);
            FrameQuality {
                shape_iou_mean: mean(ious.iter().copied()),
                shape_iou_worst: ious.iter().copied().fold(1.0, f64::min),
                defects: check.check(f).len(),
                ocr: None,
                ocr_text: None,
                ocr_posed: None,
                ocr_posed_text: None,
            }
        })
        .collect();
    let aligned = aligned.unwrap_or(&anim.frames);
    QualityReport {
        frames,
        motion_ratio: motion_ratio(&outline.points, &anim.frames, aligned),
        motion_correlation: motion_correlation(&outline.points, &anim.frames, aligned),
        jerk: temporal_jerk(&anim.frames),
        loop_gap: loop_gap(&anim.frames),
        rest_ocr: None,
        rest_ocr_text: None,
    }
}

fn loop_gap(frames: &[Vec<Point>]) -> f64 {
    let rms = |a: &[Point], b: &[Point]| {
        let s: f64 = a.iter().zip(b).map(|(p, q)| (*p - *q).hypot2()).sum();
        (s / a.len().max(1) as f64).sqrt()
    };
    if frames.len() < 2 {
        return 0.0;
    }
    let mut steps: Vec<f64> = frames.windows(2).map(|w| rms(&w[0], &w[1])).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let gap = rms(&frames[frames.len() - 1], &frames[0]);
    if median > 0.0 {
        gap / median
    } else if gap > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Line height in pixels of the frames rendered for OCR: Tesseract reads best with
/// capitals about 30–40 px tall.
pub const OCR_LINE_PX: f64 = 64.0;

/// What OCR reads, black on white at [`OCR_LINE_PX`] per line, all on one canvas: the
/// rest text first, then every frame, then (with `posed`) every frame's posed rest
/// ([`wakey_core::metrics::posed_rest`]) in the same order.
pub fn ocr_images(anim: &Animation, posed: bool) -> Result<Vec<Rgba>, Error> {
    let scale = OCR_LINE_PX / anim.outline.line_height().max(1e-9);
    let mut all = anim.clone();
    all.frames.insert(0, anim.outline.points.clone());
    if posed {
        all.frames.extend(anim.frames.iter().map(|f| wakey_core::metrics::posed_rest(&anim.outline, f)));
    }
    all.delays_ms = vec![0; all.frames.len()];
    let canvas = Canvas::fit(&all, 24.0, scale.clamp(0.01, 100.0));
    let style = Style { color: [0, 0, 0, 255], background: Background::Color([255, 255, 255, 255]) };
    Ok(wakey_render::render_all(&all, &style, &canvas)?)
}

/// Character accuracy of `got` against `expected`: 1 − edit distance / length of the
/// expected text, floored at 0. Whitespace runs count as one space and case is kept
/// (a legible "Hello" read as "hello" did lose something).
pub fn char_accuracy(expected: &str, got: &str) -> f64 {
    let norm = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ").chars().collect::<Vec<char>>();
    let (a, b) = (norm(expected), norm(got));
    if a.is_empty() {
        return if b.is_empty() { 1.0 } else { 0.0 };
    }
    // Levenshtein with one row.
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    (1.0 - row[b.len()] as f64 / a.len() as f64).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn character_accuracy() {
        assert_eq!(char_accuracy("Hello", "Hello"), 1.0);
        assert_eq!(char_accuracy("Hello", "Hel1o"), 0.8);
        assert_eq!(char_accuracy("Hello", "Helo"), 0.8);
        assert_eq!(char_accuracy("Hello", ""), 0.0);
        assert_eq!(char_accuracy("a  b\n", "a b"), 1.0);
        assert_eq!(char_accuracy("ab", "xxxxxxxx"), 0.0);
        assert_eq!(char_accuracy("", ""), 1.0);
    }

    #[test]
    fn loop_gap_of_a_closed_and_an_open_motion() {
        let f = |x: f64| vec![Point::new(x, 0.0)];
        assert!(loop_gap(&[f(0.0), f(1.0), f(2.0), f(1.0)]) <= 1.0);
        assert!(loop_gap(&[f(0.0), f(1.0), f(2.0), f(3.0), f(4.0)]) >= 4.0);
    }
}
