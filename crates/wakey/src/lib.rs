//! Wakey: animate text by mimicking a character in a GIF.
//!
//! This crate owns the pipeline: a [`Source`] (text, a word cloud, an SVG) and a
//! [`Motion`] (the built-in tracker, a key point file, FOMM's detector) go through
//! [`generate`], one call with a [`Budget`] (limits and deadline) and a progress report,
//! and come out as a [`Project`] ready to [`export()`]. Its stages are the crates below:
//!
//! 1. [`wakey_motion`] decodes the GIF and tracks motion key points;
//! 2. [`wakey_text`] shapes the text into glyph control points;
//! 3. [`wakey_core`] aligns the control points to the key points and optimises them;
//! 4. [`wakey_render`] draws and encodes the frames.
//!
//! Every parameter is declared once, in [`settings::PARAMS`]; [`Settings`] takes them by
//! name from JSON ([`Settings::set`], [`Settings::from_json`]), which is how the CLI, the
//! server, the wasm build and Python pass them.
//!
//! ```
//! use wakey::{export, generate, Format, Motion, RunOptions, Settings, Source};
//!
//! let gif_bytes = wakey::sample::gif()?; // or the bytes of any GIF
//! let gif = wakey::Limits::default().decode_gif(&gif_bytes)?;
//! let settings = Settings::from_json(&serde_json::json!({"alpha": 4, "color": "tomato"}))?;
//! let settings = Settings { text: wakey::TextSettings { text: "Hello".into(), ..settings.text }, ..settings };
//! let g = generate(&Source::bundled_text("inter")?, Motion::Tracker, &settings, &gif, RunOptions::default())?;
//! let out = export(&g.project, Format::Gif)?;
//! assert_eq!(wakey::Limits::default().decode_gif(&out)?.frames.len(), gif.frames.len());
//! # Ok::<(), wakey::Error>(())
//! ```
#![warn(missing_docs)]

pub mod color;
pub mod error;
pub mod export;
pub mod ffmpeg;
#[cfg(feature = "fomm")]
pub mod fomm;
mod json;
pub mod limits;
pub mod pipeline;
pub mod project;
pub mod quality;
pub mod sample;
pub mod settings;
mod webp_lossy;

pub use wakey_core as core;
pub use wakey_motion as motion;
pub use wakey_render as render;
/// SVG input ([`shapes::svg_outline`]) and word clouds ([`shapes::wordcloud`]); see
/// `docs/wordcloud.md`. They reach [`generate`] as a [`Source`].
pub use wakey_shapes as shapes;
pub use wakey_text as text;

pub use error::{Error, Limit, LimitExceeded};
pub use export::{export, export_output, export_with, Composition, ExportOptions, Exported, Format};
pub use limits::{Budget, Limits};
pub use pipeline::{
    generate, gif_delays, gif_frames, track, track_reporting, Generated, Job, Motion, Progress, RunOptions, Source,
    TextMotion,
};
pub use project::{apply_point_offsets, FontRef, GifRef, PointOffset, Project};
pub use settings::{OutputSettings, Param, ParamError, Params, Settings, StyleSettings, TextSettings, PARAMS};
pub use wakey_text::Align;

/// The optional features this build of the facade has, by their Cargo feature names, in
/// alphabetical order (what `wakey --version` lists). Read off the facade itself, so a
/// feature that another crate of the build turned on is reported as on.
pub const FEATURES: [(&str, bool); 4] = [
    ("fomm", cfg!(feature = "fomm")),
    ("lossy-webp", cfg!(feature = "lossy-webp")),
    ("system-fonts", cfg!(feature = "system-fonts")),
    ("video", cfg!(feature = "video")),
];
