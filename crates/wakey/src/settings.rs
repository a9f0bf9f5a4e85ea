//! The parameter schema: every setting of a job declared once, in [`PARAMS`].
//!
//! Each entry gives a setting's flat name (`alpha`, `max_glyph_lean`, ...), its type,
//! default, valid range, the value that turns it off, a help line, and one getter and one
//! setter on [`Settings`]. Everything else is derived from this table:
//!
//! - validation ([`Settings::set`] refuses a wrong type or a value out of range with a
//!   [`ParamError`] naming the parameter, the value and what was expected);
//! - the CLI flags of `wakey animate` (`--alpha`, `--no-guard`, ...);
//! - the server's `GET /api/params`, from which the web app builds its sliders;
//! - the options object of the wasm build and the browser extension;
//! - the Python binding's keyword arguments.
//!
//! **Adding a parameter** is one entry in [`PARAMS`] (and the field it sets): the CLI
//! flag, the HTTP API, the wasm options and the web app's defaults follow. Give it a
//! `slider` if the web app should show it. The last argument binds the flat name to its
//! field: `field!(params.deform.solve.alpha)` for a plain field, `zero_is_none!(path)` for
//! an `Option<f64>` whose `None` means off (the flat name keeps 0 = off), and
//! `guard_bound!(path)` for such a bound of the guards (`None` when `guard` is off, so a
//! bound then reads as its default and is not kept); a field that moves only changes that
//! path.
//!
//! ```
//! use serde_json::json;
//! use wakey::Settings;
//!
//! let mut s = Settings::default();
//! s.set("alpha", json!(4)).unwrap();
//! s.set_str("mode", "absolute").unwrap();
//! assert_eq!(s.params.deform.solve.alpha, 4.0);
//! let e = s.set("alpha", json!(-1)).unwrap_err();
//! assert_eq!(e.name, "alpha");
//! assert!(e.to_string().contains("from 0 to"), "{e}");
//! // The same settings from a flat JSON object (camelCase names work too):
//! let t = Settings::from_json(&json!({"alpha": 4, "mode": "absolute"})).unwrap();
//! assert_eq!(s, t);
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use wakey_core::{DeformParams, GuardParams};
use wakey_render::preset::Preset;
use wakey_render::timing::Timing;
use wakey_render::{Dither, PaletteMode, Side};
use wakey_text::{Align, LayoutOptions};

/// The settings of one job: text, motion and deformation parameters, style, and how the
/// result is written out. Each field is reachable by name through [`PARAMS`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// How the text is set (its `text` is the source, not a parameter).
    pub text: TextSettings,
    /// Tracker, deformation and guard parameters.
    pub params: Params,
    /// Colours and margin.
    pub style: StyleSettings,
    /// Timing, encoding and sticker options of the export; not saved in a project (each
    /// export of it picks its own).
    pub output: OutputSettings,
}

/// How the text is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TextSettings {
    /// The text; `\n` starts a new line.
    pub text: String,
    /// Font size in pixels per em.
    pub size: f64,
    /// Alignment of the lines.
    pub align: Align,
    /// Extra pixels between characters.
    pub letter_spacing: f64,
    /// Line height as a multiple of the size.
    pub line_height: f64,
}

impl Default for TextSettings {
    fn default() -> Self {
        TextSettings { text: String::new(), size: 96.0, align: Align::Center, letter_spacing: 0.0, line_height: 1.2 }
    }
}

impl TextSettings {
    /// The text crate's layout options.
    pub fn layout_options(&self) -> LayoutOptions {
        LayoutOptions {
            size: self.size,
            line_height: self.line_height,
            align: self.align,
            letter_spacing: self.letter_spacing,
        }
    }
}

/// Every parameter of a job, with the paper's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Params {
    /// Number of motion key points (N) the tracker places.
    pub keypoints: usize,
    /// The alignment, optimisation and guards. Stored by their flat names (0 = off), as
    /// project files always have; the nested form reads too.
    #[serde(flatten, with = "wakey_core::deform::flat_form")]
    pub deform: DeformParams,
    /// Background colour of the GIF for segmentation, when the automatic guess fails.
    pub gif_background: Option<[u8; 3]>,
    /// How far the tracker's key points sit towards the character's rim, 0..=1
    /// (`TrackerParams::rim`).
    pub keypoint_rim: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            keypoints: 10,
            deform: DeformParams::default(),
            gif_background: None,
            keypoint_rim: wakey_motion::DEFAULT_RIM,
        }
    }
}

/// How the animation is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StyleSettings {
    /// Text colour, CSS syntax.
    pub color: String,
    /// Background colour, CSS syntax, or `transparent`.
    pub background: String,
    /// Margin around the animation, in pixels.
    pub margin: f64,
}

impl Default for StyleSettings {
    fn default() -> Self {
        StyleSettings { color: "#1d1d1f".into(), background: "#ffffff".into(), margin: 16.0 }
    }
}

/// How an animation is written out: timing, composition with the GIF, encoder settings,
/// smooth vector playback and sticker presets. [`crate::export::export_output`] applies
/// them; the CLI's `animate` and `render`, the server's export and Python's `save` all
/// take them by their schema names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OutputSettings {
    /// Put the driving GIF beside the text or behind it (raster formats).
    pub compose: Option<Side>,
    /// Pixels between the GIF and the text when they are side by side.
    pub compose_gap: u32,
    /// Playback speed factor: 2 plays twice as fast.
    pub speed: f64,
    /// Resample to this constant frame rate.
    pub fps: Option<f64>,
    /// How many times to play: 0 = forever.
    #[serde(rename = "loop")]
    pub loops: u32,
    /// Play forward, then backward.
    pub ping_pong: bool,
    /// Keep only frames `A..B` (0-based, end excluded; `4..`, `..10` and `A..=B` too).
    pub trim: Option<String>,
    /// GIF: a palette per frame or one global palette.
    pub gif_palette: PaletteMode,
    /// GIF: dithering where a frame has more colours than its palette.
    pub dither: Dither,
    /// GIF and MP4: the colour anti-aliased edges are blended onto where the output has no
    /// alpha (default: the background, white when transparent).
    pub matte: Option<String>,
    /// WebP: lossy at this quality, 0–100 (default: lossless).
    pub quality: Option<f64>,
    /// MP4/WebM: the encoder's constant-quality factor (default: the encoder's).
    pub crf: Option<u8>,
    /// Vector formats: move each path linearly from frame to frame.
    pub interpolate: bool,
    /// A sticker for a platform, within all its rules; it picks the format.
    pub preset: Option<Preset>,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            compose: None,
            compose_gap: COMPOSE_GAP,
            speed: 1.0,
            fps: None,
            loops: 0,
            ping_pong: false,
            trim: None,
            gif_palette: PaletteMode::PerFrame,
            dither: Dither::None,
            matte: None,
            quality: None,
            crf: None,
            interpolate: false,
            preset: None,
        }
    }
}

impl OutputSettings {
    /// The timing these settings describe, checked.
    pub fn timing(&self) -> Result<Timing, crate::Error> {
        let trim = match &self.trim {
            Some(t) => Some(parse_trim(t).ok_or_else(|| param_error("trim", t))?),
            None => None,
        };
        let t = Timing { trim, ping_pong: self.ping_pong, speed: self.speed, fps: self.fps, loops: self.loops };
        t.validate()?;
        Ok(t)
    }
}

fn param_error(name: &str, value: &str) -> ParamError {
    let p = param(name).expect("a schema name");
    p.error(&Value::String(value.into()))
}

/// A frame range as `--trim` takes it: `A..B` (end excluded), `A..`, `..B` or `A..=B`;
/// `None` when it is not one or is empty.
pub fn parse_trim(s: &str) -> Option<(usize, usize)> {
    let (a, b) = s.trim().split_once("..")?;
    let num = |t: &str| t.trim().parse::<usize>().ok();
    let start = if a.trim().is_empty() { 0 } else { num(a)? };
    let end = match b.strip_prefix('=') {
        Some(b) => num(b)?.checked_add(1)?,
        None if b.trim().is_empty() => usize::MAX,
        None => num(b)?,
    };
    (start < end).then_some((start, end))
}

/// The default gap between the GIF and the text with `compose` beside, in pixels.
pub const COMPOSE_GAP: u32 = 8;

/// Which part of the pipeline a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum Group {
    /// How the text is set.
    Text,
    /// The model-free tracker's key points.
    Tracker,
    /// The alignment and the Laplacian optimisation.
    Deformation,
    /// The geometry and legibility guards.
    Guards,
    /// Colours and margin.
    Style,
    /// How the result is written out ([`OutputSettings`]).
    Output,
}

/// A parameter's type, with its bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A finite number in `[min, max]`; `off` may lie outside (e.g. densify's 0).
    Float {
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
    },
    /// A whole number in `[min, max]`.
    Int {
        /// Smallest valid value.
        min: u64,
        /// Largest valid value.
        max: u64,
    },
    /// `true` or `false`.
    Bool,
    /// `true`, `false`, or `null` for automatic (`auto`, `yes`, `no` on the command line).
    Auto,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// A CSS colour (`#ff8800`, `tomato`, `transparent` where allowed).
    Color,
    /// An optional RGB colour: `null`, a CSS colour or `[r, g, b]`; stored as `[r, g, b]`.
    OptionalRgb,
    /// A frame range: `"A..B"` (end excluded), `"A.."`, `"..B"` or `"A..=B"`.
    Range,
}

/// How the web app shows a parameter as a slider.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Slider {
    /// The label beside the slider.
    pub label: &'static str,
    /// The slider's range and step (within the valid range).
    pub min: f64,
    /// Upper end of the slider.
    pub max: f64,
    /// Step of the slider.
    pub step: f64,
}

/// One parameter of the schema.
pub struct Param {
    /// The flat name: JSON key, CLI flag (`_` → `-`), wasm option (camelCase), Python keyword.
    pub name: &'static str,
    /// Which stage it tunes.
    pub group: Group,
    /// Type and range.
    pub kind: Kind,
    /// The value that turns the feature off (JSON), if there is one.
    pub off: Option<&'static str>,
    /// One line of help, as the CLI prints it.
    pub help: &'static str,
    /// How the web app shows it, if it does as a slider.
    pub slider: Option<Slider>,
    get: fn(&Settings) -> Value,
    set: fn(&mut Settings, Value) -> Result<(), serde_json::Error>,
}

impl fmt::Debug for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Param").field("name", &self.name).field("kind", &self.kind).finish_non_exhaustive()
    }
}

/// A parameter was refused: which one, the value given, and what it takes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid value {value} for {name}: expected {expected}")]
pub struct ParamError {
    /// The parameter's flat name (`alpha`); `""` when the name itself is unknown.
    pub name: String,
    /// The value as given.
    pub value: String,
    /// What the parameter accepts.
    pub expected: String,
}

/// One getter and one setter for the field at `$($f).+` of [`Settings`], by serde.
/// This is the only place a parameter is bound to its Rust field.
macro_rules! field {
    ($($f:ident).+) => {
        (
            |s: &Settings| -> Value { serde_json::to_value(&s.$($f).+).expect("a setting serialises") },
            |s: &mut Settings, v: Value| -> Result<(), serde_json::Error> {
                s.$($f).+ = serde_json::from_value(v)?;
                Ok(())
            },
        )
    };
}

/// The accessor pair for an `Option<f64>` field whose `None` is the flat name's "off" value 0
/// (for parameters that the core crate turns off with `None`).
macro_rules! zero_is_none {
    ($($f:ident).+) => {
        (
            |s: &Settings| -> Value { serde_json::json!(s.$($f).+.unwrap_or(0.0)) },
            |s: &mut Settings, v: Value| -> Result<(), serde_json::Error> {
                let x: f64 = serde_json::from_value(v)?;
                s.$($f).+ = (x != 0.0).then_some(x);
                Ok(())
            },
        )
    };
}

/// The accessor pair for the flat `guard`: on is `Some` bounds (the defaults when they were
/// off), off is `None`.
macro_rules! guard_on {
    () => {
        (
            |s: &Settings| -> Value { serde_json::json!(s.params.deform.guards.is_some()) },
            |s: &mut Settings, v: Value| -> Result<(), serde_json::Error> {
                let on: bool = serde_json::from_value(v)?;
                let g = &mut s.params.deform.guards;
                *g = on.then(|| g.unwrap_or(GuardParams::DEFAULT));
                Ok(())
            },
        )
    };
}

/// The accessor pair for an `Option<f64>` bound at `$($f).+` of the guards ([`GuardParams`]),
/// 0 = off as in [`zero_is_none!`]. With the guards off it reads as its default and a value
/// set is not kept (it would do nothing).
macro_rules! guard_bound {
    ($($f:ident).+) => {
        (
            |s: &Settings| -> Value {
                serde_json::json!(s.params.deform.guards.unwrap_or(GuardParams::DEFAULT).$($f).+.unwrap_or(0.0))
            },
            |s: &mut Settings, v: Value| -> Result<(), serde_json::Error> {
                let x: f64 = serde_json::from_value(v)?;
                if let Some(g) = &mut s.params.deform.guards {
                    g.$($f).+ = (x != 0.0).then_some(x);
                }
                Ok(())
            },
        )
    };
}

macro_rules! param {
    ($name:literal, $group:ident, $kind:expr, off: $off:expr, slider: $slider:expr, $help:literal, $acc:expr) => {{
        let (get, set) = $acc;
        Param { name: $name, group: Group::$group, kind: $kind, off: $off, help: $help, slider: $slider, get, set }
    }};
}

const fn float(min: f64, max: f64) -> Kind {
    Kind::Float { min, max }
}

const fn slider(label: &'static str, min: f64, max: f64, step: f64) -> Option<Slider> {
    Some(Slider { label, min, max, step })
}

/// Every parameter of a job, in the order the CLI's help lists them.
pub static PARAMS: &[Param] = &[
    // ---- text ----
    param!("size", Text, float(4.0, 1000.0), off: None, slider: None,
        "Font size in pixels per em.", field!(text.size)),
    param!("align", Text, Kind::Choice(&["left", "center", "right"]), off: None, slider: None,
        "Alignment of the lines.", field!(text.align)),
    param!("letter_spacing", Text, float(-1000.0, 1000.0), off: None, slider: None,
        "Extra pixels between characters.", field!(text.letter_spacing)),
    param!("line_height", Text, float(0.5, 5.0), off: None, slider: None,
        "Line height as a multiple of the size.", field!(text.line_height)),
    // ---- tracker ----
    param!("keypoints", Tracker, Kind::Int { min: 1, max: 64 }, off: None, slider: None,
        "Number of motion key points (N) the tracker places.", field!(params.keypoints)),
    param!("keypoint_rim", Tracker, float(0.0, 1.0), off: None, slider: None,
        "Move the tracker's key points this share of the way out from their part's centre to the character's rim (0 to 1): further out, the text follows limbs and ears more closely.",
        field!(params.keypoint_rim)),
    param!("gif_background", Tracker, Kind::OptionalRgb, off: Some("null"), slider: None,
        "The GIF's background colour, when the automatic guess is wrong.", field!(params.gif_background)),
    // ---- deformation ----
    param!("alpha", Deformation, float(0.0, 1e4), off: Some("0"), slider: slider("Shape preservation α", 0.0, 10.0, 0.1),
        "Shape preservation against motion (α); 0 turns the optimisation off.", field!(params.deform.solve.alpha)),
    param!("e", Deformation, float(0.01, 16.0), off: None, slider: slider("Weight exponent e", 0.5, 6.0, 0.1),
        "Locality exponent of the key point weights (e).", field!(params.deform.solve.e)),
    param!("neighbors", Deformation, Kind::Int { min: 1, max: 32 }, off: None, slider: slider("Neighbours K", 1.0, 12.0, 1.0),
        "Laplacian neighbours per control point (K).", field!(params.deform.solve.neighbors)),
    param!("mode", Deformation, Kind::Choice(&["relative", "absolute"]), off: None, slider: None,
        "Relative: motion from frame 1 on; absolute: the GIF's key points directly.", field!(params.deform.solve.mode)),
    param!("amplitude", Deformation, float(-10.0, 10.0), off: Some("0"), slider: slider("Amplitude", 0.0, 3.0, 0.05),
        "Scales the motion (1 = as much as the character moves).", field!(params.deform.solve.amplitude)),
    param!("densify", Deformation, float(0.005, 10.0), off: Some("0"), slider: slider("Densification", 0.0, 0.3, 0.005),
        "Longest outline segment, in line heights, before it is split (exactly) into more control points; 0 = off (the paper).",
        zero_is_none!(params.deform.solve.densify)),
    param!("couple_glyphs", Deformation, Kind::Bool, off: Some("false"), slider: None,
        "Let glyphs pull on each other: K nearest over the whole text (the paper), instead of contour neighbours plus K nearest within each glyph.",
        field!(params.deform.solve.couple_glyphs)),
    param!("smoothness", Deformation, float(0.0, 1e6), off: Some("0"), slider: slider("Temporal smoothing λ", 0.0, 1.0, 0.01),
        "Temporal smoothness λ (all frames solved together); 0 = frame by frame (the paper).",
        zero_is_none!(params.deform.solve.smoothness)),
    param!("looping", Deformation, Kind::Auto, off: None, slider: None,
        "Whether the GIF loops, for smoothing across the wrap; auto (null) decides from the key points.",
        field!(params.deform.solve.looping)),
    // ---- guards ----
    param!("guard", Guards, Kind::Bool, off: Some("false"), slider: None,
        "The geometry guard, which stiffens (then rigidifies) glyphs on frames where their contours cross, flip, collapse or lose a counter.",
        guard_on!()),
    param!("max_distortion", Guards, float(0.0, 10.0), off: Some("0"), slider: slider("Distortion cap", 0.0, 0.5, 0.01),
        "Legibility guard: the most a glyph may differ from a moved, turned and scaled copy of itself on any frame; 0 = off. Needs the geometry guard.",
        guard_bound!(max_distortion)),
    param!("max_glyph_scale", Guards, float(1.0, 1e6), off: Some("0"), slider: slider("Glyph size spread", 1.0, 2.0, 0.05),
        "Legibility guard: the most a glyph may grow or shrink against the word's median glyph on any frame (a ratio ≥ 1); 0 = off.",
        guard_bound!(max_glyph_scale)),
    param!("max_glyph_offset", Guards, float(0.0, 10.0), off: Some("0"), slider: None,
        "Legibility guard: the most a glyph may leave the line its word forms on a frame, across it (above or below), in line heights; 0 = off. Spacing along the line is the letter clearance's.",
        guard_bound!(line.max_offset)),
    param!("max_glyph_turn", Guards, float(0.0, 180.0), off: Some("0"), slider: None,
        "Legibility guard: the most a glyph may turn against its word's line, in degrees; 0 = off.",
        guard_bound!(line.max_turn)),
    param!("min_glyph_gap", Guards, float(0.0, 1.0), off: Some("0"), slider: slider("Letter clearance", 0.0, 0.2, 0.01),
        "Spacing guard: the clearance neighbouring glyphs keep on every frame, in line heights; a motion that presses two together opens the line between them. 0 = off.",
        guard_bound!(min_glyph_gap)),
    param!("max_glyph_lean", Guards, float(0.0, 89.0), off: Some("0"), slider: slider("Letter lean", 0.0, 45.0, 1.0),
        "Lean guard: the most a glyph's upright may lean from the normal of its word's line, in degrees; 0 = off.",
        guard_bound!(max_glyph_lean)),
    // ---- style ----
    param!("color", Style, Kind::Color, off: None, slider: None,
        "Text colour (CSS: #ff8800, tomato, rgb(…)).", field!(style.color)),
    param!("background", Style, Kind::Color, off: Some("\"transparent\""), slider: None,
        "Background colour, or `transparent`.", field!(style.background)),
    param!("margin", Style, float(0.0, 2000.0), off: None, slider: None,
        "Margin around the animation in pixels.", field!(style.margin)),
    // ---- output ----
    param!("compose", Output, Kind::Choice(&["left", "right", "top", "bottom", "behind"]), off: Some("null"), slider: None,
        "Put the driving GIF beside the text (left, right, top, bottom) or behind it, frame by frame in step. Raster formats only.",
        field!(output.compose)),
    param!("compose_gap", Output, Kind::Int { min: 0, max: 4096 }, off: None, slider: None,
        "Pixels between the GIF and the text with compose left, right, top or bottom.", field!(output.compose_gap)),
    param!("speed", Output, float(0.01, 100.0), off: None, slider: None,
        "Playback speed factor: 2 plays twice as fast.", field!(output.speed)),
    param!("fps", Output, float(0.1, 120.0), off: Some("null"), slider: None,
        "Resample to this constant frame rate (frames are repeated or dropped); none keeps the GIF's timing.",
        field!(output.fps)),
    param!("loop", Output, Kind::Int { min: 0, max: 65_535 }, off: None, slider: None,
        "How many times to play: 0 = forever. Videos play it this many times over.", field!(output.loops)),
    param!("ping_pong", Output, Kind::Bool, off: Some("false"), slider: None,
        "Play forward, then backward.", field!(output.ping_pong)),
    param!("trim", Output, Kind::Range, off: Some("null"), slider: None,
        "Keep only frames A..B (0-based, end excluded; 4.., ..10 and 2..=5 also work).", field!(output.trim)),
    param!("gif_palette", Output, Kind::Choice(&["frame", "global"]), off: None, slider: None,
        "GIF: a palette per frame, or one global palette for all frames.", field!(output.gif_palette)),
    param!("dither", Output, Kind::Choice(&["none", "ordered", "floyd-steinberg"]), off: Some("\"none\""), slider: None,
        "GIF: dithering where a frame has more colours than its palette.", field!(output.dither)),
    param!("matte", Output, Kind::Color, off: Some("null"), slider: None,
        "GIF and MP4: the colour anti-aliased edges are blended onto where the output is transparent or has no alpha (default: the background, white when transparent). Use the colour of the page the GIF will sit on.",
        field!(output.matte)),
    param!("quality", Output, float(0.0, 100.0), off: Some("null"), slider: None,
        "WebP: lossy at this quality, 0 to 100; none = lossless.", field!(output.quality)),
    param!("crf", Output, Kind::Int { min: 0, max: 63 }, off: Some("null"), slider: None,
        "MP4/WebM: constant-quality factor (H.264 0 to 51, default 18; VP9 0 to 63, default 30).", field!(output.crf)),
    param!("interpolate", Output, Kind::Bool, off: Some("false"), slider: None,
        "SVG, CSS SVG, Lottie, dotLottie and .tgs: move each path linearly from one frame to the next, so players draw it at the display's rate instead of stepping at the GIF's.",
        field!(output.interpolate)),
    param!("preset", Output, Kind::Choice(&["telegram", "telegram-video", "whatsapp", "discord"]), off: Some("null"), slider: None,
        "A sticker for a platform, within all its rules: telegram (.tgs, 512×512, ≤ 3 s, ≤ 64 KB), telegram-video (.webm VP9, 512 px, ≤ 3 s, ≤ 30 fps, ≤ 256 KB, needs ffmpeg), whatsapp (.webp, 512×512, ≤ 500 KB), discord (.apng, 320×320, ≤ 512 KB). The text alone on transparency, cut to the length; frame rate and quality are searched to fit the bytes, and the file is read back and checked. The preset picks the format.",
        field!(output.preset)),
];

/// The parameter called `name` (snake_case, kebab-case or camelCase).
pub fn param(name: &str) -> Option<&'static Param> {
    let n = normalize(name);
    PARAMS.iter().find(|p| p.name == n)
}

/// `letterSpacing`, `letter-spacing`, `--letter-spacing` → `letter_spacing`.
fn normalize(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    for c in name.trim().trim_start_matches("--").chars() {
        match c {
            '-' => out.push('_'),
            c if c.is_ascii_uppercase() => {
                out.push('_');
                out.push(c.to_ascii_lowercase());
            }
            c => out.push(c),
        }
    }
    out
}

impl Param {
    /// The CLI flag: `--max-glyph-lean`.
    pub fn flag(&self) -> String {
        format!("--{}", self.name.replace('_', "-"))
    }

    /// The name in the wasm options object: `maxGlyphLean`.
    pub fn camel(&self) -> String {
        let mut out = String::new();
        let mut up = false;
        for c in self.name.chars() {
            if c == '_' {
                up = true;
            } else if up {
                out.push(c.to_ascii_uppercase());
                up = false;
            } else {
                out.push(c);
            }
        }
        out
    }

    /// The value in `s`.
    pub fn get(&self, s: &Settings) -> Value {
        (self.get)(s)
    }

    /// The default value.
    pub fn default_value(&self) -> Value {
        (self.get)(&Settings::default())
    }

    /// What the parameter accepts, in words (for errors and help).
    pub fn expected(&self) -> String {
        let range = match self.kind {
            Kind::Float { min, max } => format!("a number from {min} to {max}"),
            Kind::Int { min, max } => format!("a whole number from {min} to {max}"),
            Kind::Bool => "true or false".into(),
            Kind::Auto => "auto (null), yes (true) or no (false)".into(),
            Kind::Choice(c) => format!("one of {}", c.join(", ")),
            Kind::Color => "a CSS colour such as #ff8800 or tomato".into(),
            Kind::OptionalRgb => "a CSS colour or [r, g, b], or none".into(),
            Kind::Range => "a frame range with its start before its end, such as 4..16, 4.., ..16 or 2..=5".into(),
        };
        match self.off {
            Some("null") if !matches!(self.kind, Kind::OptionalRgb) => format!("{range}, or none"),
            Some(off) if !matches!(self.kind, Kind::Bool | Kind::OptionalRgb) && !self.accepts_range(off) => {
                format!("{range}, or {off} (off)")
            }
            _ => range,
        }
    }

    fn accepts_range(&self, off: &str) -> bool {
        let Ok(v) = serde_json::from_str::<Value>(off) else { return false };
        match (self.kind, v.as_f64()) {
            (Kind::Float { min, max }, Some(x)) => (min..=max).contains(&x),
            _ => true,
        }
    }

    fn error(&self, value: &Value) -> ParamError {
        let value = match value {
            Value::String(s) => format!("'{s}'"),
            v => v.to_string(),
        };
        ParamError { name: self.name.into(), value, expected: self.expected() }
    }

    /// Checks a JSON value against the type and range, and brings it to its stored form
    /// (a colour for `gif_background` becomes `[r, g, b]`).
    pub fn check(&self, v: &Value) -> Result<Value, ParamError> {
        let bad = || self.error(v);
        let is_off = self
            .off
            .and_then(|o| serde_json::from_str::<Value>(o).ok())
            .is_some_and(|o| o == *v || matches!((o.as_f64(), v.as_f64()), (Some(a), Some(b)) if a == b));
        // `null` is a value only where it is the "off" value (none, automatic).
        if v.is_null() && self.off == Some("null") {
            return Ok(Value::Null);
        }
        match self.kind {
            Kind::Float { min, max } => {
                let x = v.as_f64().ok_or_else(bad)?;
                if !(x.is_finite() && ((min..=max).contains(&x) || is_off)) {
                    return Err(bad());
                }
                Ok(json!(x))
            }
            Kind::Int { min, max } => {
                let x = v.as_u64().or_else(|| v.as_f64().filter(|f| f.fract() == 0.0 && *f >= 0.0).map(|f| f as u64));
                let x = x.ok_or_else(bad)?;
                if !(min..=max).contains(&x) {
                    return Err(bad());
                }
                Ok(json!(x))
            }
            Kind::Bool => v.as_bool().map(Value::Bool).ok_or_else(bad),
            Kind::Auto => match v {
                Value::Null | Value::Bool(_) => Ok(v.clone()),
                _ => Err(bad()),
            },
            Kind::Choice(c) => {
                let s = v.as_str().ok_or_else(bad)?.trim().to_ascii_lowercase();
                if !c.contains(&s.as_str()) {
                    return Err(bad());
                }
                Ok(Value::String(s))
            }
            Kind::Color => {
                let s = v.as_str().ok_or_else(bad)?;
                crate::color::parse_color(s).map_err(|_| bad())?;
                Ok(Value::String(s.to_string()))
            }
            Kind::OptionalRgb => match v {
                Value::Null => Ok(Value::Null),
                Value::String(s) => {
                    let c = crate::color::parse_color(s).map_err(|_| bad())?;
                    Ok(json!([c[0], c[1], c[2]]))
                }
                Value::Array(a) if a.len() == 3 && a.iter().all(|x| x.as_u64().is_some_and(|x| x <= 255)) => {
                    Ok(v.clone())
                }
                _ => Err(bad()),
            },
            Kind::Range => {
                let s = v.as_str().ok_or_else(bad)?;
                parse_trim(s).ok_or_else(bad)?;
                Ok(Value::String(s.trim().to_string()))
            }
        }
    }

    /// Parses a value as the command line gives it (`4`, `absolute`, `auto`, `tomato`).
    pub fn parse_str(&self, s: &str) -> Result<Value, ParamError> {
        let t = s.trim();
        if self.off == Some("null") && (t.is_empty() || t.eq_ignore_ascii_case("none")) {
            return Ok(Value::Null);
        }
        let v = match self.kind {
            Kind::Float { .. } | Kind::Int { .. } => match serde_json::from_str::<Value>(t) {
                Ok(v @ Value::Number(_)) => v,
                _ => Value::String(s.into()),
            },
            Kind::Bool => match t.to_ascii_lowercase().as_str() {
                "true" | "yes" | "on" | "1" => Value::Bool(true),
                "false" | "no" | "off" | "0" => Value::Bool(false),
                _ => Value::String(s.into()),
            },
            Kind::Auto => match t.to_ascii_lowercase().as_str() {
                "auto" | "null" => Value::Null,
                "yes" | "true" => Value::Bool(true),
                "no" | "false" => Value::Bool(false),
                _ => Value::String(s.into()),
            },
            _ => Value::String(s.into()),
        };
        self.check(&v)
    }

    /// The schema entry as JSON (what `GET /api/params` lists).
    pub fn to_json(&self) -> Value {
        let (ty, extra) = match self.kind {
            Kind::Float { min, max } => ("float", json!({"min": min, "max": max})),
            Kind::Int { min, max } => ("int", json!({"min": min, "max": max})),
            Kind::Bool => ("bool", json!({})),
            Kind::Auto => ("auto", json!({})),
            Kind::Choice(c) => ("choice", json!({"choices": c})),
            Kind::Color => ("color", json!({})),
            Kind::OptionalRgb => ("rgb", json!({})),
            Kind::Range => ("range", json!({})),
        };
        let mut v = json!({
            "name": self.name,
            "flag": self.flag(),
            "option": self.camel(),
            "group": self.group,
            "type": ty,
            "default": self.default_value(),
            "off": self.off.map(|o| serde_json::from_str::<Value>(o).expect("off values are JSON")),
            "help": self.help,
            "slider": self.slider,
        });
        if let (Value::Object(m), Value::Object(e)) = (&mut v, extra) {
            m.extend(e);
        }
        v
    }
}

/// The whole schema as JSON: `{"params": [...]}`.
pub fn schema_json() -> Value {
    json!({ "params": PARAMS.iter().map(Param::to_json).collect::<Vec<_>>() })
}

impl Settings {
    /// Sets the parameter `name` (any spelling [`param`] takes) from JSON, checked.
    pub fn set(&mut self, name: &str, value: Value) -> Result<(), ParamError> {
        let p = param(name).ok_or_else(|| unknown(name))?;
        let v = p.check(&value)?;
        (p.set)(self, v).map_err(|_| p.error(&value))
    }

    /// Sets the parameter `name` from its command-line spelling.
    pub fn set_str(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let p = param(name).ok_or_else(|| unknown(name))?;
        let v = p.parse_str(value)?;
        (p.set)(self, v).map_err(|_| p.error(&Value::String(value.into())))
    }

    /// The parameter `name`'s value.
    pub fn get(&self, name: &str) -> Option<Value> {
        param(name).map(|p| p.get(self))
    }

    /// Settings from a flat JSON object of parameters (`{"alpha": 4, "maxGlyphLean": 10}`);
    /// missing ones keep their defaults, unknown names are refused.
    pub fn from_json(v: &Value) -> Result<Settings, ParamError> {
        let mut s = Settings::default();
        s.update(v)?;
        Ok(s)
    }

    /// Applies a flat JSON object of parameters on top of these settings.
    pub fn update(&mut self, v: &Value) -> Result<(), ParamError> {
        match v {
            Value::Null => Ok(()),
            Value::Object(m) => {
                // `guard` first: the guards' bounds are kept only while it is on.
                let guard_first = |k: &&String| param(k).map_or(1, |p| u8::from(p.name != "guard"));
                let mut keys: Vec<_> = m.keys().collect();
                keys.sort_by_key(guard_first);
                for k in keys {
                    self.set(k, m[k].clone())?;
                }
                Ok(())
            }
            _ => Err(ParamError {
                name: String::new(),
                value: v.to_string(),
                expected: "an object of parameters such as {\"alpha\": 4}".into(),
            }),
        }
    }

    /// Every parameter as a flat JSON object, by name.
    pub fn to_json(&self) -> Value {
        Value::Object(PARAMS.iter().map(|p| (p.name.to_string(), p.get(self))).collect())
    }

    /// Checks every parameter against the schema (settings read from a project or a
    /// request by serde skip [`Settings::set`]), then their combination.
    pub fn validate(&self) -> Result<(), crate::error::Error> {
        for p in PARAMS {
            p.check(&p.get(self))?;
        }
        self.params.deform.validate()?;
        Ok(())
    }
}

fn unknown(name: &str) -> ParamError {
    ParamError {
        name: name.to_string(),
        value: String::new(),
        expected: format!(
            "a known parameter; there is no '{name}' (the parameters are {})",
            PARAMS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_passes_its_own_check() {
        for p in PARAMS {
            let d = p.default_value();
            assert_eq!(p.check(&d).map_err(|e| e.to_string()), Ok(d.clone()), "{}", p.name);
            let mut s = Settings::default();
            s.set(p.name, d).unwrap();
            assert_eq!(s, Settings::default(), "{}", p.name);
            if let Some(off) = p.off {
                Settings::default().set(p.name, serde_json::from_str(off).unwrap()).unwrap();
            }
        }
        Settings::default().validate().unwrap();
    }

    #[test]
    fn names_are_unique_and_every_field_is_reached() {
        let mut names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), PARAMS.len());
        // Every leaf of the serialised settings (but the text itself) has a parameter.
        let v = serde_json::to_value(Settings::default()).unwrap();
        let mut leaves = 0;
        for group in ["text", "params", "style", "output"] {
            for k in v[group].as_object().unwrap().keys() {
                if k == "text" {
                    continue;
                }
                assert!(param(k).is_some(), "{group}.{k} has no schema entry");
                leaves += 1;
            }
        }
        assert_eq!(leaves, PARAMS.len());
    }

    #[test]
    fn errors_name_parameter_value_and_range() {
        let mut s = Settings::default();
        let e = s.set_str("neighbors", "0").unwrap_err();
        assert_eq!((e.name.as_str(), e.value.as_str()), ("neighbors", "0"));
        assert!(e.expected.contains("1 to 32"), "{e}");
        assert!(s.set_str("densify", "0.001").is_err());
        s.set_str("densify", "0").unwrap();
        s.set_str("looping", "no").unwrap();
        assert_eq!(s.params.deform.solve.looping, Some(false));
        s.set_str("gif_background", "white").unwrap();
        assert_eq!(s.params.gif_background, Some([255, 255, 255]));
        assert!(s.set("mode", json!(3)).is_err());
        assert!(s.set("colour", json!("red")).unwrap_err().expected.contains("color"));
        assert!(s.set_str("alpha", "NaN").is_err());
        assert!(s.set("color", json!("nope")).is_err());
        s.set("maxGlyphLean", json!(12)).unwrap();
        s.set("--letter-spacing", json!(-3)).unwrap();
        assert_eq!((s.params.deform.guards.unwrap().max_glyph_lean, s.text.letter_spacing), (Some(12.0), -3.0));
        assert_eq!(Settings::from_json(&s.to_json()).unwrap(), s);
    }

    #[test]
    fn flat_names_map_zero_to_none_and_guard_to_the_guards() {
        let mut s = Settings::default();
        s.set("densify", json!(0.05)).unwrap();
        s.set("max_glyph_turn", json!(12)).unwrap();
        s.set("max_distortion", json!(0)).unwrap();
        let d = s.params.deform;
        assert_eq!(d.solve.densify, Some(0.05));
        let g = d.guards.unwrap();
        assert_eq!((g.line.max_turn, g.max_distortion), (Some(12.0), None));
        assert_eq!(s.get("max_distortion"), Some(json!(0.0)));
        // Project files keep the flat names, 0 for off.
        let v = serde_json::to_value(&s.params).unwrap();
        assert_eq!((v["max_glyph_turn"].as_f64(), v["max_distortion"].as_f64()), (Some(12.0), Some(0.0)));
        assert!(v.get("guards").is_none(), "{v}");
        assert_eq!(serde_json::from_value::<Params>(v).unwrap(), s.params);
        // The nested form reads too.
        let mut nested = serde_json::to_value(s.params.deform).unwrap();
        nested["keypoints"] = json!(7);
        let p: Params = serde_json::from_value(nested).unwrap();
        assert_eq!((p.deform, p.keypoints), (s.params.deform, 7));
        // Guard off: no bounds; they read as their defaults and setting one keeps it off.
        s.set_str("guard", "off").unwrap();
        assert_eq!(s.params.deform.guards, None);
        s.set("max_glyph_lean", json!(20)).unwrap();
        assert_eq!(s.params.deform.guards, None);
        assert_eq!(s.get("max_glyph_lean"), param("max_glyph_lean").map(Param::default_value));
        assert_eq!(Settings::from_json(&s.to_json()).unwrap(), s);
        // Turned on again, in one object in any order: the bounds given hold.
        s.update(&json!({"maxGlyphLean": 20, "guard": true})).unwrap();
        assert_eq!(s.params.deform.guards.unwrap().max_glyph_lean, Some(20.0));
        assert_eq!(s.params.deform.guards.unwrap().max_glyph_scale, GuardParams::DEFAULT.max_glyph_scale);
    }

    #[test]
    fn trim_ranges() {
        assert_eq!(parse_trim("4..16"), Some((4, 16)));
        assert_eq!(parse_trim(" 4.. "), Some((4, usize::MAX)));
        assert_eq!(parse_trim("..3"), Some((0, 3)));
        assert_eq!(parse_trim("2..=2"), Some((2, 3)));
        for bad in ["4", "a..b", "5..5", "6..2", "-1..3", "1..=x", ""] {
            assert_eq!(parse_trim(bad), None, "{bad}");
        }
        let mut s = Settings::default();
        s.set_str("trim", "1..3").unwrap();
        assert_eq!(s.output.timing().unwrap().trim, Some((1, 3)));
        let e = s.set_str("trim", "3..1").unwrap_err();
        assert_eq!(e.name, "trim");
        assert!(e.expected.contains("frame range"), "{e}");
    }

    #[test]
    fn output_settings_take_none_for_off_and_name_what_a_format_lacks() {
        let mut s = Settings::default();
        s.set_str("fps", "24").unwrap();
        s.set_str("preset", "telegram-video").unwrap();
        s.set_str("gif_palette", "global").unwrap();
        s.set_str("dither", "floyd-steinberg").unwrap();
        s.set("loop", json!(2)).unwrap();
        assert_eq!(s.output.fps, Some(24.0));
        assert_eq!(s.output.preset, Some(Preset::TelegramVideo));
        assert_eq!((s.output.gif_palette, s.output.dither), (PaletteMode::Global, Dither::FloydSteinberg));
        assert_eq!(s.output.loops, 2);
        s.set_str("fps", "none").unwrap();
        s.set("preset", Value::Null).unwrap();
        assert_eq!((s.output.fps, s.output.preset), (None, None));
        // "none" is a dither, not its absence.
        s.set_str("dither", "none").unwrap();
        assert_eq!(s.output.dither, Dither::None);
        assert!(s.set_str("fps", "0").is_err() && s.set_str("speed", "none").is_err());
        assert!(param("fps").unwrap().expected().ends_with("or none"), "{}", param("fps").unwrap().expected());
        // Every output value round-trips through the flat JSON.
        assert_eq!(Settings::from_json(&s.to_json()).unwrap(), s);
    }
}
