//! The deformation's parameters ([`DeformParams`]), their defaults and their checks.
//!
//! They are nested: how the motion is solved ([`SolveParams`]) and which guards mend the
//! result ([`GuardParams`], `None` for the paper's unguarded method), the line guard's
//! bounds grouped in [`LineGuard`]. A bound or step that can be off is an `Option`: `None`
//! is off. Users set them by flat names (`alpha`, `max_glyph_offset`, with 0 = off: the
//! facade's parameter schema maps 0 to `None`), and [`DeformParams::validate`] names them
//! so. Serde writes the nested form and reads both it and the flat form that project files
//! stored before (issue #16); [`flat_form`] writes the flat form.
//!
//! ```
//! use wakey_core::deform::{DeformParams, GuardParams};
//!
//! let p = DeformParams::DEFAULT.with_solve(|s| s.alpha = 4.0).with_guards(|g| g.line.max_turn = Some(12.0));
//! assert_eq!(p.solve.alpha, 4.0);
//! assert_eq!(p.guards.unwrap().line.max_turn, Some(12.0));
//! assert_eq!(DeformParams::paper().guards, None);
//! // Old flat JSON reads as before, 0 = off.
//! let old: DeformParams = serde_json::from_str(r#"{"alpha": 4, "max_glyph_turn": 12, "densify": 0}"#).unwrap();
//! assert_eq!(old, p);
//! p.validate().unwrap();
//! # let _ = GuardParams::DEFAULT;
//! ```

use serde::{Deserialize, Deserializer, Serialize};

use crate::{align::MotionMode, CoreError};

/// Parameters of the deformation. The defaults ([`DeformParams::DEFAULT`]) are the
/// paper's (α = 2, e = 2, K = 3) plus structured neighbourhoods, temporal smoothing and
/// the guards; [`DeformParams::paper`] is the paper's method exactly (no densification,
/// couple_glyphs true, frames one by one, no guards).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct DeformParams {
    /// The alignment and the Laplacian optimisation.
    pub solve: SolveParams,
    /// Geometry guard and the legibility guards on top of it: where a frame's contours
    /// cross, flip or collapse ([`crate::geometry`]), raise α on those contours of that
    /// frame and solve again, up to [`GUARD_ROUNDS`] times while each round lowers the
    /// count of problems; then blend what is still wrong towards the glyph's best rigid
    /// fit, as little as needed. Anything left is reported in [`super::Deformed::defects`].
    /// `None` (the flat `guard` false): off, as in the paper's method; the geometry check
    /// still reports its defects.
    pub guards: Option<GuardParams>,
}

/// How the motion is solved: the alignment of the text to the key points and the
/// Laplacian optimisation ([`DeformParams::solve`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct SolveParams {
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
    /// rigid segments. `None` = off (paper, and the default; flat `densify` 0).
    #[serde(deserialize_with = "zero_is_none")]
    pub densify: Option<f64>,
    /// `true`: the paper's neighbourhoods, K nearest over the whole text, so nearby
    /// glyphs pull on each other. `false`: each point's previous and next point on its
    /// contour plus its K nearest within its own glyph.
    pub couple_glyphs: bool,
    /// λ: weight of the temporal smoothness term (second differences of the control
    /// points over frames), solved over all frames at once. `None` = frames one by one
    /// (paper; flat `smoothness` 0). Only acts with α > 0.
    #[serde(deserialize_with = "zero_is_none")]
    pub smoothness: Option<f64>,
    /// Whether the animation loops, so smoothness wraps from the last frame to the
    /// first. `None` decides from the key points: it loops when the last frame's are
    /// about as close to the first's as consecutive frames' are to each other.
    pub looping: Option<bool>,
}

/// The legibility guards' bounds, with the geometry guard on ([`DeformParams::guards`]).
/// Each `None` turns its guard off (flat 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct GuardParams {
    /// Legibility guard: the most a glyph may differ from a rotated, scaled and moved copy
    /// of itself on any frame, as the similarity residual of
    /// [`crate::metrics::similarity_fit`]. Glyphs above it are stiffened like geometry
    /// defects, then blended towards their rigid fit just enough to meet it; a crushed
    /// "e" whose contours stay valid is still unreadable. Flat name `max_distortion`.
    #[serde(deserialize_with = "zero_is_none")]
    pub max_distortion: Option<f64>,
    /// Legibility guard: the most a glyph's size may differ from the word's on a frame,
    /// as the ratio of its similarity scale to the median over the frame's glyphs, and to
    /// the size its line predicts (see [`LineGuard::max_offset`]). A glyph outside
    /// `[1/r, r]` is scaled about its centre back to the bound, which keeps its shape, its
    /// position and (the clamp being continuous) its motion's smoothness: a crouch that
    /// shrinks an "l" to a tick and swells the "o" next to it leaves both readable. Flat
    /// name `max_glyph_scale`.
    #[serde(deserialize_with = "zero_is_none")]
    pub max_glyph_scale: Option<f64>,
    /// The line guard's bounds.
    pub line: LineGuard,
    /// Spacing guard: the clearance neighbouring glyphs of a line keep on every frame, in
    /// line heights (or their rest clearance, if that is smaller). Where a motion presses
    /// two glyphs closer, the line is opened between them: the glyphs before the pair move
    /// back and those after it forward, half the shortfall each, so every other gap, every
    /// glyph's shape and the word's centre stay. Glyphs that touch or overlap at rest
    /// (joined scripts) are left alone. Flat name `min_glyph_gap`.
    #[serde(deserialize_with = "zero_is_none")]
    pub min_glyph_gap: Option<f64>,
    /// Lean guard: the most a glyph's upright may lean from the normal of its line, in
    /// degrees. The upright is the image of the rest glyph's vertical under its best
    /// affine fit, so a sheared "l" leans as much as a turned one; the line is the one its
    /// neighbours draw (see [`LineGuard::max_offset`]), so a word that tilts as a whole
    /// does not count. A glyph past the bound is sheared back along its line, which keeps
    /// its baseline, area and validity. Flat name `max_glyph_lean`.
    #[serde(deserialize_with = "zero_is_none")]
    pub max_glyph_lean: Option<f64>,
}

/// The line guard ([`GuardParams::line`]): how far a glyph may leave the line its word
/// forms. Off when both bounds are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct LineGuard {
    /// The most a glyph may leave the line its word forms on a frame, across it (its
    /// baseline), in line heights, as [`crate::deform::line_offsets`] measures it. The line
    /// is the similarity transform the glyphs of a text line follow, fitted robustly and
    /// linearly along it, so tilts, stretches and smooth bends pass; where a glyph drops
    /// below its neighbours or rises above them, its row bends back towards its line as a
    /// whole until the worst glyph is on the bound, on the solved frames, so the bound
    /// holds on every frame. Spacing along the line is the spacing guard's
    /// ([`GuardParams::min_glyph_gap`]). Flat name `max_glyph_offset`.
    #[serde(deserialize_with = "zero_is_none")]
    pub max_offset: Option<f64>,
    /// The most a glyph may turn against its line (above), in degrees; it acts on the
    /// alignment's targets too, so the solve smooths the turns it corrects. Flat name
    /// `max_glyph_turn`.
    #[serde(deserialize_with = "zero_is_none")]
    pub max_turn: Option<f64>,
}

/// Most re-solves of the geometry guard; each multiplies the stiffness of the
/// offending contours by [`GUARD_FACTOR`], so α reaches 4⁶ ≈ 4000× locally, where a
/// glyph is all but rigid.
pub const GUARD_ROUNDS: usize = 6;
/// Stiffness multiplier per guard round.
pub const GUARD_FACTOR: f64 = 4.0;
/// Default [`GuardParams::max_distortion`]. On the 69 legibility runs (docs/studies.md),
/// frames whose worst glyph residual is at most 0.12 were read by OCR about as well as
/// the rest text (≥ 0.9 of its accuracy) in 99 % of cases, those above it in 81 %.
pub const DEFAULT_MAX_DISTORTION: f64 = 0.12;
/// Default [`GuardParams::max_glyph_scale`]: a glyph may be at most 1.3× larger or
/// smaller than the word's median glyph on any frame.
pub const DEFAULT_MAX_GLYPH_SCALE: f64 = 1.3;
/// Default [`LineGuard::max_offset`], in line heights: glyphs stay on their line
/// (issue #16). On the 69 study runs it raised the jerk by 0.3 % and kept the motion
/// within 0.1 point of the default without it (docs/deformation.md, "The default line
/// guard").
pub const DEFAULT_MAX_GLYPH_OFFSET: f64 = 0.15;
/// Default [`LineGuard::max_turn`], in degrees: off (at 15° it read no measurably
/// better by OCR on the 69 legibility runs, docs/deformation.md).
pub const DEFAULT_MAX_GLYPH_TURN: Option<f64> = None;
/// Default [`GuardParams::max_glyph_lean`], in degrees. On the 69 legibility runs it
/// read better in 3 runs and worse in 2, and raised the mean worst frame from 0.909 to
/// 0.914 of the rest text's accuracy (docs/deformation.md).
pub const DEFAULT_MAX_GLYPH_LEAN: f64 = 8.0;
/// Default [`GuardParams::min_glyph_gap`], in line heights.
pub const DEFAULT_MIN_GLYPH_GAP: f64 = 0.01;
/// Guard rounds that glyphs over [`GuardParams::max_distortion`] (but geometrically
/// valid) may trigger; past them the blend towards the rigid fit does the rest, which
/// costs nothing, where each round re-solves the whole animation.
pub const DISTORTION_ROUNDS: usize = 2;

/// Default [`SolveParams::densify`]: off. Measured on the driving GIFs (see
/// docs/deformation.md), densified outlines follow the alignment's bend more closely
/// and end up *further* from their rest shape at α = 2, so it is opt-in.
pub const DEFAULT_DENSIFY: Option<f64> = None;
/// Default [`SolveParams::smoothness`] (λ): about 35 % less temporal jerk than frames
/// solved one by one, for under 5 % less motion (docs/deformation.md).
pub const DEFAULT_SMOOTHNESS: f64 = 0.06;

impl SolveParams {
    /// The defaults: α = 2, e = 2, K = 3, relative motion, structured neighbourhoods,
    /// λ = [`DEFAULT_SMOOTHNESS`], looping decided from the key points.
    pub const DEFAULT: SolveParams = SolveParams {
        alpha: 2.0,
        e: 2.0,
        neighbors: 3,
        mode: MotionMode::Relative,
        amplitude: 1.0,
        densify: DEFAULT_DENSIFY,
        couple_glyphs: false,
        smoothness: Some(DEFAULT_SMOOTHNESS),
        looping: None,
    };
    /// The paper's solve exactly: no densification, K nearest over the whole text,
    /// frames solved one by one.
    pub const PAPER: SolveParams =
        SolveParams { densify: None, couple_glyphs: true, smoothness: None, ..SolveParams::DEFAULT };
}

impl GuardParams {
    /// The default bounds (each constant says what it was measured on).
    pub const DEFAULT: GuardParams = GuardParams {
        max_distortion: Some(DEFAULT_MAX_DISTORTION),
        max_glyph_scale: Some(DEFAULT_MAX_GLYPH_SCALE),
        line: LineGuard::DEFAULT,
        min_glyph_gap: Some(DEFAULT_MIN_GLYPH_GAP),
        max_glyph_lean: Some(DEFAULT_MAX_GLYPH_LEAN),
    };
    /// The geometry guard alone: every legibility bound off.
    pub const GEOMETRY_ONLY: GuardParams = GuardParams {
        max_distortion: None,
        max_glyph_scale: None,
        line: LineGuard { max_offset: None, max_turn: None },
        min_glyph_gap: None,
        max_glyph_lean: None,
    };
}

impl LineGuard {
    /// The default line guard: [`DEFAULT_MAX_GLYPH_OFFSET`], no turn bound.
    pub const DEFAULT: LineGuard =
        LineGuard { max_offset: Some(DEFAULT_MAX_GLYPH_OFFSET), max_turn: DEFAULT_MAX_GLYPH_TURN };
}

impl DeformParams {
    /// The defaults: [`SolveParams::DEFAULT`] with the guards on at [`GuardParams::DEFAULT`].
    pub const DEFAULT: DeformParams = DeformParams { solve: SolveParams::DEFAULT, guards: Some(GuardParams::DEFAULT) };
    /// The paper's method exactly: [`SolveParams::PAPER`], no guards.
    pub const PAPER: DeformParams = DeformParams { solve: SolveParams::PAPER, guards: None };

    /// The paper's method exactly: no densification, K nearest over the whole text,
    /// frames solved one by one, no guards ([`DeformParams::PAPER`]).
    pub fn paper() -> Self {
        DeformParams::PAPER
    }

    /// These parameters with the solve changed by `f`.
    #[must_use]
    pub fn with_solve(mut self, f: impl FnOnce(&mut SolveParams)) -> Self {
        f(&mut self.solve);
        self
    }

    /// These parameters with the guard bounds changed by `f`; nothing changes when the
    /// guards are off (see [`DeformParams::with_guards_on`]).
    #[must_use]
    pub fn with_guards(mut self, f: impl FnOnce(&mut GuardParams)) -> Self {
        if let Some(g) = &mut self.guards {
            f(g);
        }
        self
    }

    /// These parameters with the guards on at `guards`.
    #[must_use]
    pub fn with_guards_on(mut self, guards: GuardParams) -> Self {
        self.guards = Some(guards);
        self
    }

    /// These parameters with the guards off.
    #[must_use]
    pub fn without_guards(mut self) -> Self {
        self.guards = None;
        self
    }
}

impl Default for DeformParams {
    fn default() -> Self {
        DeformParams::DEFAULT
    }
}

impl Default for SolveParams {
    fn default() -> Self {
        SolveParams::DEFAULT
    }
}

impl Default for GuardParams {
    fn default() -> Self {
        GuardParams::DEFAULT
    }
}

impl Default for LineGuard {
    fn default() -> Self {
        LineGuard::DEFAULT
    }
}

impl DeformParams {
    /// Checks every parameter's range and their combination; the error names the
    /// parameter by its flat name, as users set it (`max_glyph_offset`), with 0 for off.
    /// `Some(0.0)` where `None` is off reads as off, as the flat 0 does.
    pub fn validate(&self) -> Result<(), CoreError> {
        let out_of_range =
            |name: &'static str, range: &'static str, value: f64| Err(CoreError::OutOfRange { name, range, value });
        let s = &self.solve;
        if !(s.alpha.is_finite() && s.alpha >= 0.0) {
            return out_of_range("alpha", "a number ≥ 0", s.alpha);
        }
        if !(s.e.is_finite() && s.e > 0.0 && s.e <= 16.0) {
            return out_of_range("e", "a number in (0, 16]", s.e);
        }
        if !(1..=32).contains(&s.neighbors) {
            return out_of_range("neighbors (K)", "from 1 to 32", s.neighbors as f64);
        }
        if !(s.amplitude.is_finite() && s.amplitude.abs() <= 10.0) {
            return out_of_range("amplitude", "a number in [-10, 10]", s.amplitude);
        }
        if let Some(d) = s.densify {
            if !(d == 0.0 || (d.is_finite() && (0.005..=10.0).contains(&d))) {
                return out_of_range("densify", "0 (off) or from 0.005 to 10 line heights", d);
            }
        }
        if let Some(l) = s.smoothness {
            if !(l.is_finite() && (0.0..=1e6).contains(&l)) {
                return out_of_range("smoothness", "a number from 0 to 1e6", l);
            }
        }
        let Some(g) = &self.guards else { return Ok(()) };
        let bounded = |name: &'static str, range: &'static str, v: Option<f64>, max: f64| match v {
            Some(x) if !(x.is_finite() && (0.0..=max).contains(&x)) => out_of_range(name, range, x),
            _ => Ok(()),
        };
        bounded("max_distortion", "0 (off) or a number up to 10", g.max_distortion, 10.0)?;
        bounded("max_glyph_offset", "0 (off) or up to 10 line heights", g.line.max_offset, 10.0)?;
        bounded("max_glyph_turn", "0 (off) or up to 180 degrees", g.line.max_turn, 180.0)?;
        bounded("max_glyph_lean", "0 (off) or up to 89 degrees", g.max_glyph_lean, 89.0)?;
        bounded("min_glyph_gap", "0 (off) or up to 1 line height", g.min_glyph_gap, 1.0)?;
        if let Some(r) = g.max_glyph_scale {
            if !(r == 0.0 || (r.is_finite() && r >= 1.0)) {
                return out_of_range("max_glyph_scale", "0 (off) or a ratio ≥ 1", r);
            }
        }
        Ok(())
    }
}

/// Reads an optional bound, 0 being off as in the flat form.
fn zero_is_none<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.filter(|&x| x != 0.0))
}

/// Reads a field that is present (even as `null`) as `Some`.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// The flat form: the parameters as project files stored them before they were nested,
/// by the names users set them by, with 0 (or `guard` false) for off.
#[derive(Serialize, Deserialize)]
#[serde(default)]
struct Flat {
    alpha: f64,
    e: f64,
    neighbors: usize,
    mode: MotionMode,
    amplitude: f64,
    densify: f64,
    couple_glyphs: bool,
    smoothness: f64,
    looping: Option<bool>,
    guard: bool,
    max_distortion: f64,
    max_glyph_scale: f64,
    max_glyph_offset: f64,
    max_glyph_turn: f64,
    min_glyph_gap: f64,
    max_glyph_lean: f64,
}

impl Default for Flat {
    fn default() -> Self {
        Flat::from(DeformParams::DEFAULT)
    }
}

impl From<DeformParams> for Flat {
    /// With the guards off, the bounds are written as [`GuardParams::DEFAULT`]'s.
    fn from(p: DeformParams) -> Self {
        let s = p.solve;
        let g = p.guards.unwrap_or(GuardParams::DEFAULT);
        let off = |v: Option<f64>| v.unwrap_or(0.0);
        Flat {
            alpha: s.alpha,
            e: s.e,
            neighbors: s.neighbors,
            mode: s.mode,
            amplitude: s.amplitude,
            densify: off(s.densify),
            couple_glyphs: s.couple_glyphs,
            smoothness: off(s.smoothness),
            looping: s.looping,
            guard: p.guards.is_some(),
            max_distortion: off(g.max_distortion),
            max_glyph_scale: off(g.max_glyph_scale),
            max_glyph_offset: off(g.line.max_offset),
            max_glyph_turn: off(g.line.max_turn),
            min_glyph_gap: off(g.min_glyph_gap),
            max_glyph_lean: off(g.max_glyph_lean),
        }
    }
}

impl From<Flat> for DeformParams {
    /// With `guard` false, the bounds (which then do nothing) are not kept.
    fn from(f: Flat) -> Self {
        let on = |x: f64| (x != 0.0).then_some(x);
        DeformParams {
            solve: SolveParams {
                alpha: f.alpha,
                e: f.e,
                neighbors: f.neighbors,
                mode: f.mode,
                amplitude: f.amplitude,
                densify: on(f.densify),
                couple_glyphs: f.couple_glyphs,
                smoothness: on(f.smoothness),
                looping: f.looping,
            },
            guards: f.guard.then_some(GuardParams {
                max_distortion: on(f.max_distortion),
                max_glyph_scale: on(f.max_glyph_scale),
                line: LineGuard { max_offset: on(f.max_glyph_offset), max_turn: on(f.max_glyph_turn) },
                min_glyph_gap: on(f.min_glyph_gap),
                max_glyph_lean: on(f.max_glyph_lean),
            }),
        }
    }
}

impl<'de> Deserialize<'de> for DeformParams {
    /// Reads the nested form (`{"solve": {...}, "guards": {...}}`, `"guards": null` for
    /// off) or, when neither key is there, the flat form of older files. Missing values
    /// take their defaults; unknown keys are ignored.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Either {
            #[serde(default, deserialize_with = "present")]
            solve: Option<SolveParams>,
            #[serde(default, deserialize_with = "present")]
            guards: Option<Option<GuardParams>>,
            #[serde(flatten)]
            flat: Flat,
        }
        let e = Either::deserialize(d)?;
        Ok(match (e.solve, e.guards) {
            (None, None) => e.flat.into(),
            (solve, guards) => DeformParams {
                solve: solve.unwrap_or(SolveParams::DEFAULT),
                guards: guards.unwrap_or(DeformParams::DEFAULT.guards),
            },
        })
    }
}

/// Serde functions for the flat form (`#[serde(flatten, with = "flat_form")]`), which the
/// facade's project files and settings keep: the parameters by their flat names, 0 (or
/// `guard` false) for off. Reading takes the nested form too.
pub mod flat_form {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::{DeformParams, Flat};

    /// Writes `p` in the flat form.
    pub fn serialize<S: Serializer>(p: &DeformParams, s: S) -> Result<S::Ok, S::Error> {
        Flat::from(*p).serialize(s)
    }

    /// Reads the flat or the nested form.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DeformParams, D::Error> {
        DeformParams::deserialize(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_read_and_the_nested_one_is_written() {
        let flat = r#"{"alpha": 3, "densify": 0.1, "smoothness": 0, "guard": true, "max_glyph_turn": 12,
            "max_distortion": 0, "min_glyph_gap": 0.02, "unknown": 1}"#;
        let p: DeformParams = serde_json::from_str(flat).unwrap();
        let want = DeformParams::DEFAULT
            .with_solve(|s| {
                s.alpha = 3.0;
                s.densify = Some(0.1);
                s.smoothness = None;
            })
            .with_guards(|g| {
                g.line.max_turn = Some(12.0);
                g.max_distortion = None;
                g.min_glyph_gap = Some(0.02);
            });
        assert_eq!(p, want);
        let nested = serde_json::to_value(p).unwrap();
        assert_eq!(nested["solve"]["alpha"], 3.0);
        assert_eq!(nested["solve"]["smoothness"], serde_json::Value::Null);
        assert_eq!(nested["guards"]["line"]["max_turn"], 12.0);
        assert!(nested.get("alpha").is_none(), "{nested}");
        assert_eq!(serde_json::from_value::<DeformParams>(nested).unwrap(), p);
        // The flat form writes what it read (the unknown key aside).
        let mut out = serde_json::to_value(Flat::from(p)).unwrap();
        assert_eq!(out["max_glyph_turn"], 12.0);
        assert_eq!(out["max_distortion"], 0.0);
        assert_eq!(out["guard"], true);
        out["guard"] = false.into();
        let off: DeformParams = serde_json::from_value(out).unwrap();
        assert_eq!(off, p.without_guards());
        // Guards off in the nested form; a 0 there is off too; partial objects take defaults.
        let q: DeformParams = serde_json::from_str(r#"{"guards": null, "solve": {"densify": 0}}"#).unwrap();
        assert_eq!(q, DeformParams::DEFAULT.without_guards());
        let q: DeformParams = serde_json::from_str(r#"{"guards": {"line": {"max_turn": 5}}}"#).unwrap();
        assert_eq!(q, DeformParams::DEFAULT.with_guards(|g| g.line.max_turn = Some(5.0)));
        let q: DeformParams = serde_json::from_str("{}").unwrap();
        assert_eq!(q, DeformParams::DEFAULT);
        let paper: DeformParams =
            serde_json::from_str(r#"{"densify": 0, "couple_glyphs": true, "smoothness": 0, "guard": false}"#).unwrap();
        assert_eq!(paper, DeformParams::paper());
    }

    #[test]
    fn validate_names_the_flat_parameter() {
        let e = DeformParams::DEFAULT.with_guards(|g| g.line.max_offset = Some(11.0)).validate().unwrap_err();
        assert_eq!(
            e,
            CoreError::OutOfRange { name: "max_glyph_offset", range: "0 (off) or up to 10 line heights", value: 11.0 }
        );
        let e = DeformParams::DEFAULT.with_solve(|s| s.densify = Some(0.001)).validate().unwrap_err();
        assert!(matches!(e, CoreError::OutOfRange { name: "densify", .. }), "{e}");
        let e = DeformParams::DEFAULT.with_guards(|g| g.max_glyph_scale = Some(0.5)).validate().unwrap_err();
        assert!(matches!(e, CoreError::OutOfRange { name: "max_glyph_scale", .. }), "{e}");
        // Bounds are not checked with the guards off: they are not there.
        DeformParams::DEFAULT.without_guards().validate().unwrap();
        DeformParams::paper().validate().unwrap();
    }
}
