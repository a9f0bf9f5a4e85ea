//! The Python module's one way into the pipeline: keyword arguments (as a map of JSON
//! values) become [`Settings`] through the schema ([`Settings::from_json`]), and the
//! facade's one call, [`wakey::generate`], makes the project. Nothing here assembles a
//! stage; nothing Python-specific happens below `lib.rs`.
//!
//! The keyword arguments are the schema's parameters ([`wakey::PARAMS`], by their
//! snake_case names; camelCase works too), plus `text` (the source, not a parameter) and
//! `font` (a bundled font's name or an installed family).

use std::sync::Arc;

use serde_json::{Map, Value};
use wakey::core::{KeypointTracks, Point};
use wakey::motion::DecodedGif;
use wakey::settings::Group;
use wakey::text::{bundled, Font};
use wakey::{
    generate, Budget, FontRef, Format, Limits, Motion, OutputSettings, ParamError, Project, RunOptions, Settings,
    Source,
};

/// What went wrong, for Python: a refused parameter keeps its name, value and what was
/// expected (`wakey.ParameterError`); anything else is a message (`wakey.WakeyError`).
#[derive(Debug)]
pub enum Error {
    /// A parameter the schema refused.
    Param(ParamError),
    /// Any other refusal: the GIF, the font, the key points, a limit.
    Other(String),
}

impl From<ParamError> for Error {
    fn from(e: ParamError) -> Self {
        Error::Param(e)
    }
}

impl From<wakey::Error> for Error {
    fn from(e: wakey::Error) -> Self {
        match e {
            wakey::Error::Param(p) => Error::Param(p),
            e => Error::Other(e.to_string()),
        }
    }
}

impl From<String> for Error {
    fn from(e: String) -> Self {
        Error::Other(e)
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Param(e) => e.fmt(f),
            Error::Other(s) => f.write_str(s),
        }
    }
}

/// Errors reach Python as `wakey.ParameterError` or `wakey.WakeyError`.
pub type Result<T> = std::result::Result<T, Error>;

/// The keyword argument that picks a bundled or installed font by name.
pub const FONT: &str = "font";
/// The keyword argument with the text.
pub const TEXT: &str = "text";

/// A job as Python gives it: the settings, by the schema, and the font's name.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Every parameter, with the text in `settings.text.text`.
    pub settings: Settings,
    /// A bundled font's name or an installed family (`None`: the default, Inter Bold).
    pub font: Option<String>,
}

impl Request {
    /// Reads `text`, `font` and the schema's parameters from `params`; an unknown name or
    /// a bad value is a [`ParamError`] naming it.
    pub fn from_params(params: &Map<String, Value>) -> Result<Request> {
        let mut rest = params.clone();
        let text = match rest.remove(TEXT) {
            None | Some(Value::Null) => String::new(),
            Some(Value::String(s)) => s,
            Some(v) => return Err(typed(TEXT, &v, "a string")),
        };
        let font = match rest.remove(FONT) {
            None | Some(Value::Null) => None,
            Some(Value::String(s)) => Some(s),
            Some(v) => return Err(typed(FONT, &v, "a font's name, a font file's path, or its bytes")),
        };
        let mut settings = Settings::from_json(&Value::Object(rest))?;
        settings.text.text = text;
        Ok(Request { settings, font })
    }

    /// The text in `font_data` or the named font, with the bundled fallbacks.
    pub fn source(&self, font_data: Option<&[u8]>) -> Result<Source> {
        match (font_data, self.font.as_deref()) {
            (Some(bytes), _) => {
                let font = Font::from_bytes(bytes.to_vec(), 0).map_err(|e| format!("cannot use the font file: {e}"))?;
                let reference = FontRef { family: font.family_name(), source: "file".into() };
                Ok(Source::Text { fonts: bundled::with_fallback(font), font: reference })
            }
            (None, None) => Ok(Source::bundled_text(bundled::NAMES[0])?),
            (None, Some(name)) if bundled::by_name(name).is_some() => Ok(Source::bundled_text(name)?),
            (None, Some(name)) => {
                let font = system_font(name)?;
                let reference = FontRef { family: font.family_name(), source: format!("system:{name}") };
                Ok(Source::Text { fonts: bundled::with_fallback(font), font: reference })
            }
        }
    }
}

fn typed(name: &str, v: &Value, expected: &str) -> Error {
    Error::Param(ParamError { name: name.into(), value: v.to_string(), expected: expected.into() })
}

#[cfg(feature = "system-fonts")]
fn system_font(name: &str) -> Result<Font> {
    wakey::text::system_font(name).map_err(|e| {
        Error::Other(format!("'{name}' is not a bundled font ({}) or an installed one: {e}", bundled::NAMES.join(", ")))
    })
}

#[cfg(not(feature = "system-fonts"))]
fn system_font(name: &str) -> Result<Font> {
    Err(Error::Other(format!(
        "'{name}' is not a bundled font ({}), and this build has no system fonts",
        bundled::NAMES.join(", ")
    )))
}

/// Decodes a driving animation within the default [`Limits`] (a decompression bomb is an
/// error): GIF, APNG, animated WebP, and MP4, MOV or WebM through the ffmpeg program (the
/// `video` feature), told apart by their first bytes.
pub fn decode(bytes: &[u8]) -> Result<DecodedGif> {
    Limits::default().decode_animation(bytes).map_err(|e| Error::Other(format!("cannot use the animation: {e}")))
}

/// The default limits on the GIF and the text, and no clock: a Python caller interrupts a
/// long job itself.
fn budget() -> Budget<'static> {
    Budget::new(Limits { timeout: None, ..Limits::default() }, None)
}

/// The built-in tracker's key points (`keypoints`, `keypoint_rim` and `gif_background`
/// matter; the other parameters are checked and ignored).
pub fn track(gif: &DecodedGif, params: &Map<String, Value>) -> Result<KeypointTracks> {
    let r = Request::from_params(params)?;
    r.settings.validate()?;
    Ok(wakey::track(gif, &r.settings.params, &budget())?.0)
}

/// GIF + parameters (+ font bytes, + key points in place of the tracker) → project, by
/// the facade's one call.
pub fn run(
    gif: &DecodedGif,
    params: &Map<String, Value>,
    font_data: Option<&[u8]>,
    tracks: Option<KeypointTracks>,
    gif_name: Option<String>,
) -> Result<Project> {
    let r = Request::from_params(params)?;
    let source = r.source(font_data)?;
    let motion = tracks.map_or(Motion::Tracker, Motion::Keypoints);
    let opts = RunOptions { budget: budget(), gif_name, ..RunOptions::default() };
    Ok(generate(&source, motion, &r.settings, gif, opts)?.project)
}

/// The project deformed again, by the same one call, with its key points moved to `frames`
/// (as many frames and points as it has): the text's rest outline, the settings and the
/// font kept. Hand edits of control points are not carried over.
pub fn with_keypoints(project: &Project, gif: &DecodedGif, frames: Vec<Vec<Point>>) -> Result<Project> {
    let mut tracks = project.tracks()?;
    let n = tracks.frames.first().map_or(0, Vec::len);
    if frames.len() != tracks.frames.len() || frames.iter().any(|f| f.len() != n) {
        return Err(Error::Other(format!(
            "the key points must have the shape of anim.keypoints, ({}, {n}, 2)",
            tracks.frames.len()
        )));
    }
    tracks.frames = frames;
    let source =
        Source::Outline { outline: Arc::new(project.animation.outline.clone()), reference: project.font.clone() };
    let opts = RunOptions { budget: budget(), gif_name: project.gif.name.clone(), ..RunOptions::default() };
    Ok(generate(&source, Motion::Keypoints(tracks), &project.settings(), gif, opts)?.project)
}

/// The bundled sample character as GIF bytes (what `wakey sample` writes).
pub fn sample_gif() -> Result<Vec<u8>> {
    wakey::sample::gif().map_err(|e| Error::Other(e.to_string()))
}

/// Every keyword argument with its default, as JSON: `text`, `font`, then the schema's
/// parameters.
pub fn defaults() -> Map<String, Value> {
    let mut m = Map::new();
    m.insert(TEXT.into(), Value::from(""));
    m.insert(FONT.into(), Value::Null);
    for p in wakey::PARAMS {
        m.insert(p.name.into(), p.default_value());
    }
    m
}

/// The schema (`{"params": [...]}`, what the server's `GET /api/params` lists).
pub fn schema() -> Value {
    wakey::settings::schema_json()
}

/// The output settings in `params` (the schema's `Output` group: `speed`, `loop`,
/// `preset`, ...) on top of `base`; any other name is refused, naming it.
pub fn output(base: &OutputSettings, params: &Map<String, Value>) -> Result<OutputSettings> {
    let mut s = Settings { output: base.clone(), ..Settings::default() };
    for (name, v) in params {
        match wakey::settings::param(name) {
            Some(p) if p.group == Group::Output => s.set(name, v.clone())?,
            _ => {
                return Err(typed(
                    name,
                    v,
                    "an output parameter (speed, loop, fps, trim, preset, ...: wakey.schema(), group \"output\")",
                ))
            }
        }
    }
    Ok(s.output)
}

/// The format to write: `format` by name, else the file's extension, else the preset's,
/// else GIF; a preset's own format must agree.
pub fn format(out: &OutputSettings, format: Option<&str>, path: Option<&std::path::Path>) -> Result<Format> {
    let requested = match (format, path) {
        (Some(f), _) => Format::from_name(f)?,
        (None, Some(p)) => Format::from_path(p)?,
        (None, None) => match out.preset {
            Some(p) => wakey::export::preset_format(p),
            None => Format::Gif,
        },
    };
    Ok(out.format(requested)?)
}

/// The project encoded by the facade's one export call, with the output settings (and the
/// GIF, for `compose`); MP4 and WebM through the `ffmpeg` program.
pub fn export(project: &Project, format: Format, out: &OutputSettings, gif: Option<&DecodedGif>) -> Result<Vec<u8>> {
    Ok(wakey::export_output(project, format, out, gif)?.bytes)
}
