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
    let mut solver = LaplacianSolver::new(
        rest,
        LaplacianParams { alpha: params.alpha, exponent: params.e, neighbors: params.neighbors },
    )?;
    let total = tk.frames.len();
    let mut frames = Vec::with_capacity(total);
    let mut aligned_all = Vec::with_capacity(total);
    for (f, kps) in tk.frames.iter().enumerate() {
        let aligned = aligner.apply(rest, kps)?;
        frames.push(solver.solve_frame(&aligned)?);
        aligned_all.push(aligned);
        progress(f + 1, total);
    }
    Ok(Deformed {
        animation: Animation { outline: outline.clone(), frames, delays_ms: delays_ms.to_vec() },
        text_keypoints: tk,
        aligned: aligned_all,
    })
}
