//! Shapes other than a line of text, as [`wakey_core::Outline`]s the pipeline can deform.
//!
//! - [`svg`]: the paths of any SVG, with their fills and strokes ([`svg_outline`]);
//! - [`wordcloud`]: word frequencies, a collision-free spiral layout of the words, and the
//!   motion that carries each word's anchor along with a GIF's key points (the paper's
//!   "emordle").
//!
//! Everything here is pure computation on bytes and values; reading files is the caller's job.

pub mod svg;
pub mod wordcloud;

pub use svg::{svg_outline, SvgOptions, SvgShape};

use thiserror::Error;

/// What can go wrong with a shape, in words a user can act on.
#[derive(Debug, Error)]
pub enum ShapeError {
    #[error("{0}")]
    Svg(String),
    #[error("{0}")]
    Words(String),
    #[error(transparent)]
    Text(#[from] wakey_text::TextError),
    #[error(transparent)]
    Core(#[from] wakey_core::CoreError),
}
