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
//! let gif = wakey::motion::decode_gif(&std::fs::read("dog.gif")?, &Default::default())?;
//! let font = wakey::text::bundled::sans();
//! let job = wakey::Job::new("Hello");
//! let result = job.run(&gif, &[font], None, &mut |_, _| {})?;
//! std::fs::write("out.gif", result.encode_gif(&Default::default())?)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod color;
pub mod export;
pub mod pipeline;
pub mod project;

pub use wakey_core as core;
pub use wakey_motion as motion;
pub use wakey_render as render;
pub use wakey_text as text;

pub use pipeline::{Error, Job, JobResult, Params, Progress, TextSettings};
pub use export::{export, Format};
pub use project::{FontRef, GifRef, Project, StyleSettings};
