//! Wakey: animate text by mimicking a character in a GIF.
//!
//! This crate ties the stages together, the way the CLI, the server and the browser
//! build use them:
//!
//! 1. [`wakey_motion`] decodes the GIF and tracks motion key points;
//! 2. [`wakey_text`] shapes the text into glyph control points;
//! 3. [`wakey_core`] aligns the control points to the key points and optimises them;
//! 4. [`wakey_render`] draws and encodes the frames.
//!
//! ```no_run
//! use wakey::{export, Format, FontRef, GifRef, Job, Project};
//!
//! let gif = wakey::motion::decode_gif(&std::fs::read("dog.gif")?, &Default::default())?;
//! let job = Job::new("Hello");
//! let result = job.run(&gif, &[wakey::text::bundled::sans()], None, &mut |_, _, _| {})?;
//! let project = Project::new(
//!     job.text.clone(),
//!     FontRef { family: "Inter".into(), source: "bundled:inter".into() },
//!     job.params.clone(),
//!     Default::default(),
//!     GifRef { name: Some("dog.gif".into()), width: gif.width, height: gif.height, frames: gif.frames.len() },
//!     &result.tracks,
//!     result.animation,
//! );
//! std::fs::write("hello.gif", export(&project, Format::Gif)?)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod color;
pub mod export;
pub mod ffmpeg;
pub mod limits;
pub mod pipeline;
pub mod project;
pub mod quality;
mod webp_lossy;

pub use wakey_core as core;
pub use wakey_motion as motion;
pub use wakey_render as render;
/// SVG input ([`shapes::svg_outline`]) and word clouds ([`shapes::wordcloud`]); see
/// `docs/wordcloud.md`. Their outlines go through [`Job::run_with_tracks`] like text.
pub use wakey_shapes as shapes;
pub use wakey_text as text;

pub use pipeline::{Error, Job, JobResult, Params, Progress, TextSettings};
pub use export::{export, export_with, Composition, ExportOptions, Format};
pub use project::{FontRef, GifRef, PointOffset, Project, StyleSettings};
pub use limits::{Budget, Limit, LimitExceeded, Limits};
