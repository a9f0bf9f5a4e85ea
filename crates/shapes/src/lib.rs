//! Shapes other than a line of text, as [`wakey_core::Outline`]s the pipeline can deform.
//!
//! - [`svg`]: the paths of any SVG, with their fills and strokes ([`svg_outline`]);
//! - [`wordcloud`]: word frequencies, a collision-free spiral layout of the words, and the
//!   motion that carries each word's anchor along with a GIF's key points (the paper's
//!   "emordle").
//!
//! Everything here is pure computation on bytes and values; reading files is the caller's job.
//!
//! ```
//! use wakey_shapes::wordcloud::{build_cloud, count_words, CloudParams};
//! use wakey_shapes::{svg_outline, SvgOptions};
//!
//! // An SVG rectangle becomes one part, scaled so its longer side is `size` (360 by default).
//! let svg = br#"<svg xmlns="http://www.w3.org/2000/svg" width="40" height="40">
//!     <rect x="10" y="10" width="20" height="10" fill="red"/></svg>"#;
//! let shape = svg_outline(svg, &SvgOptions::default())?;
//! assert_eq!(shape.outline.parts.len(), 1);
//! let max_x = shape.outline.points.iter().map(|p| p.x).fold(f64::MIN, f64::max);
//! assert!((max_x - 360.0).abs() < 1e-6);
//!
//! // Word counts (stop words dropped), then a cloud of them in the bundled font.
//! let words = count_words("The cat sat. The cat ran. A dog ran.", 10);
//! assert_eq!((words[0].word.as_str(), words[0].weight), ("cat", 2.0));
//! let cloud = build_cloud(&words, &[wakey_text::bundled::sans()], &CloudParams::default())?;
//! assert_eq!(cloud.words.len() + cloud.unplaced.len(), words.len());
//! # Ok::<(), wakey_shapes::ShapeError>(())
//! ```

#![warn(missing_docs)]

pub mod svg;
pub mod wordcloud;

pub use svg::{svg_outline, SvgOptions, SvgShape};

use thiserror::Error;

/// What can go wrong with a shape, in words a user can act on.
#[derive(Debug, Error)]
pub enum ShapeError {
    /// The SVG is refused: too big, not parseable, or too many control points.
    #[error("{0}")]
    Svg(String),
    /// Bad word-cloud input: weights, CSV lines or layout settings.
    #[error("{0}")]
    Words(String),
    /// Setting a word in its font failed.
    #[error(transparent)]
    Text(#[from] wakey_text::TextError),
    /// The core refused the outline or the key point tracks, or the alignment failed.
    #[error(transparent)]
    Core(#[from] wakey_core::CoreError),
}
