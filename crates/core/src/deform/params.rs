//! The deformation's parameters ([`DeformParams`]), their defaults and their checks.

use serde::{Deserialize, Serialize};

use crate::{align::MotionMode, CoreError};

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
    /// How GIF key points become text key points: relative to frame 1 (the default) or absolute.
    pub mode: MotionMode,
    /// Scales every displacement; 1 moves the text as much as the character moves.
    pub amplitude: f64,
    /// Longest segment before the outline is densified, as a fraction of the line
    /// height (see [`crate::Outline::densified`]; the rest shape is kept exactly), so that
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
    /// Geometry guard: where a frame's contours cross, flip or collapse
    /// ([`crate::geometry`]), raise α on those contours of that frame and solve again,
    /// up to [`GUARD_ROUNDS`] times while each round lowers the count of problems; then
    /// blend what is still wrong towards the glyph's best rigid fit, as little as needed.
    /// Anything left is reported in [`super::Deformed::defects`]. Off in the paper's method.
    pub guard: bool,
    /// Legibility guard (with `guard` on): the most a glyph may differ from a rotated,
    /// scaled and moved copy of itself on any frame, as the similarity residual of
    /// [`crate::metrics::similarity_fit`]. Glyphs above it are stiffened like geometry
    /// defects, then blended towards their rigid fit just enough to meet it; a crushed
    /// "e" whose contours stay valid is still unreadable. 0 = off.
    pub max_distortion: f64,
    /// Legibility guard (with `guard` on): the most a glyph's size may differ from the
    /// word's on a frame, as the ratio of its similarity scale to the median over the
    /// frame's glyphs, and to the size its line predicts (see `max_glyph_offset`). A
    /// glyph outside `[1/r, r]` is scaled about its centre back to the bound, which keeps
    /// its shape, its position and (the clamp being continuous) its motion's smoothness:
    /// a crouch that shrinks an "l" to a tick and swells the "o" next to it leaves both
    /// readable. 0 = off.
    pub max_glyph_scale: f64,
    /// Line guard (with `guard` on): the most a glyph may leave the line its word forms on
    /// a frame, across it (its baseline), in line heights, as
    /// [`crate::deform::line_offsets`] measures it. The line is the similarity transform
    /// the glyphs of a text line follow, fitted robustly and linearly along it, so tilts,
    /// stretches and smooth bends pass; where a glyph drops below its neighbours or rises
    /// above them, its row bends back towards its line as a whole until the worst glyph is
    /// on the bound, on the solved frames, so the bound holds on every frame. Spacing along
    /// the line is the spacing guard's (`min_glyph_gap`). 0 = off.
    pub max_glyph_offset: f64,
    /// Line guard (with `guard` on): the most a glyph may turn against its line (above),
    /// in degrees; it acts on the alignment's targets too, so the solve smooths the turns
    /// it corrects. 0 = off.
    pub max_glyph_turn: f64,
    /// Spacing guard (with `guard` on): the clearance neighbouring glyphs of a line keep
    /// on every frame, in line heights (or their rest clearance, if that is smaller). Where
    /// a motion presses two glyphs closer, the line is opened between them: the glyphs
    /// before the pair move back and those after it forward, half the shortfall each, so
    /// every other gap, every glyph's shape and the word's centre stay. Glyphs that touch
    /// or overlap at rest (joined scripts) are left alone. 0 = off.
    pub min_glyph_gap: f64,
    /// Lean guard (with `guard` on): the most a glyph's upright may lean from the normal
    /// of its line, in degrees. The upright is the image of the rest glyph's vertical under
    /// its best affine fit, so a sheared "l" leans as much as a turned one; the line is the
    /// one its neighbours draw (see `max_glyph_offset`), so a word that tilts as a whole
    /// does not count. A glyph past the bound is sheared back along its line, which keeps
    /// its baseline, area and validity. 0 = off.
    pub max_glyph_lean: f64,
}

/// Most re-solves of the geometry guard; each multiplies the stiffness of the
/// offending contours by [`GUARD_FACTOR`], so α reaches 4⁶ ≈ 4000× locally, where a
/// glyph is all but rigid.
pub const GUARD_ROUNDS: usize = 6;
/// Stiffness multiplier per guard round.
pub const GUARD_FACTOR: f64 = 4.0;
/// Default [`DeformParams::max_distortion`]. On the 69 legibility runs (docs/studies.md),
/// frames whose worst glyph residual is at most 0.12 were read by OCR about as well as
/// the rest text (≥ 0.9 of its accuracy) in 99 % of cases, those above it in 81 %.
pub const DEFAULT_MAX_DISTORTION: f64 = 0.12;
/// Default [`DeformParams::max_glyph_scale`]: a glyph may be at most 1.3× larger or
/// smaller than the word's median glyph on any frame.
pub const DEFAULT_MAX_GLYPH_SCALE: f64 = 1.3;
/// Default [`DeformParams::max_glyph_offset`], in line heights: glyphs stay on their line
/// (issue #16). On the 69 study runs it raised the jerk by 0.3 % and kept the motion
/// within 0.1 point of the default without it (docs/deformation.md, "The default line
/// guard").
pub const DEFAULT_MAX_GLYPH_OFFSET: f64 = 0.15;
/// Default [`DeformParams::max_glyph_turn`], in degrees: off (at 15° it read no measurably
/// better by OCR on the 69 legibility runs, docs/deformation.md).
pub const DEFAULT_MAX_GLYPH_TURN: f64 = 0.0;
/// Default [`DeformParams::max_glyph_lean`], in degrees. On the 69 legibility runs it
/// read better in 3 runs and worse in 2, and raised the mean worst frame from 0.909 to
/// 0.914 of the rest text's accuracy (docs/deformation.md).
pub const DEFAULT_MAX_GLYPH_LEAN: f64 = 8.0;
/// Default [`DeformParams::min_glyph_gap`], in line heights.
pub const DEFAULT_MIN_GLYPH_GAP: f64 = 0.01;
/// Guard rounds that glyphs over [`DeformParams::max_distortion`] (but geometrically
/// valid) may trigger; past them the blend towards the rigid fit does the rest, which
/// costs nothing, where each round re-solves the whole animation.
pub const DISTORTION_ROUNDS: usize = 2;

impl Default for DeformParams {
    fn default() -> Self {
        DeformParams {
            alpha: 2.0,
            e: 2.0,
            neighbors: 3,
            mode: MotionMode::Relative,
            amplitude: 1.0,
            densify: DEFAULT_DENSIFY,
            couple_glyphs: false,
            smoothness: DEFAULT_SMOOTHNESS,
            looping: None,
            guard: true,
            max_distortion: DEFAULT_MAX_DISTORTION,
            max_glyph_scale: DEFAULT_MAX_GLYPH_SCALE,
            max_glyph_offset: DEFAULT_MAX_GLYPH_OFFSET,
            max_glyph_turn: DEFAULT_MAX_GLYPH_TURN,
            min_glyph_gap: DEFAULT_MIN_GLYPH_GAP,
            max_glyph_lean: DEFAULT_MAX_GLYPH_LEAN,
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
        DeformParams { densify: 0.0, couple_glyphs: true, smoothness: 0.0, guard: false, ..DeformParams::default() }
    }
}

impl DeformParams {
    /// Checks every parameter's range and their combination; the error names the parameter.
    pub fn validate(&self) -> Result<(), CoreError> {
        let out_of_range =
            |name: &'static str, range: &'static str, value: f64| Err(CoreError::OutOfRange { name, range, value });
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return out_of_range("alpha", "a number ≥ 0", self.alpha);
        }
        if !(self.e.is_finite() && self.e > 0.0 && self.e <= 16.0) {
            return out_of_range("e", "a number in (0, 16]", self.e);
        }
        if !(1..=32).contains(&self.neighbors) {
            return out_of_range("neighbors (K)", "from 1 to 32", self.neighbors as f64);
        }
        if !(self.amplitude.is_finite() && self.amplitude.abs() <= 10.0) {
            return out_of_range("amplitude", "a number in [-10, 10]", self.amplitude);
        }
        if !(self.densify == 0.0 || (self.densify.is_finite() && (0.005..=10.0).contains(&self.densify))) {
            return out_of_range("densify", "0 (off) or from 0.005 to 10 line heights", self.densify);
        }
        if !(self.smoothness.is_finite() && (0.0..=1e6).contains(&self.smoothness)) {
            return out_of_range("smoothness", "a number from 0 to 1e6", self.smoothness);
        }
        if !(self.max_distortion.is_finite() && (0.0..=10.0).contains(&self.max_distortion)) {
            return out_of_range("max_distortion", "0 (off) or a number up to 10", self.max_distortion);
        }
        if !(self.max_glyph_offset.is_finite() && (0.0..=10.0).contains(&self.max_glyph_offset)) {
            return out_of_range("max_glyph_offset", "0 (off) or up to 10 line heights", self.max_glyph_offset);
        }
        if !(self.max_glyph_turn.is_finite() && (0.0..=180.0).contains(&self.max_glyph_turn)) {
            return out_of_range("max_glyph_turn", "0 (off) or up to 180 degrees", self.max_glyph_turn);
        }
        if !(self.max_glyph_lean.is_finite() && (0.0..=89.0).contains(&self.max_glyph_lean)) {
            return out_of_range("max_glyph_lean", "0 (off) or up to 89 degrees", self.max_glyph_lean);
        }
        if !(self.min_glyph_gap.is_finite() && (0.0..=1.0).contains(&self.min_glyph_gap)) {
            return out_of_range("min_glyph_gap", "0 (off) or up to 1 line height", self.min_glyph_gap);
        }
        if !(self.max_glyph_scale == 0.0 || (self.max_glyph_scale.is_finite() && self.max_glyph_scale >= 1.0)) {
            return out_of_range("max_glyph_scale", "0 (off) or a ratio ≥ 1", self.max_glyph_scale);
        }
        Ok(())
    }
}
