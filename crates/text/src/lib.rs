//! Fonts to shaped glyph outlines: the control points Wakey deforms.
//!
//! Fonts load from TTF, OTF (CFF), TTC collections and WOFF/WOFF2. Text is shaped with
//! rustybuzz (GPOS kerning, ligatures), laid out on several lines, and every glyph
//! becomes a [`wakey_core::Part`] whose contours keep their quadratic or cubic segments.
//!
//! ```
//! use wakey_text::{bundled, layout, LayoutOptions};
//! let outline = layout("Hello", &[bundled::sans()], &LayoutOptions::default()).unwrap();
//! assert_eq!(outline.parts.len(), 5);
//! ```
//!
//! The library does no I/O except [`system_font`] (feature `system-fonts`).

#![warn(missing_docs)]

pub mod bundled;
mod error;
mod font;
mod layout;
#[cfg(feature = "system-fonts")]
mod system;
mod tables;

pub use error::TextError;
pub use font::{Font, FontFormat};
pub use layout::{layout, layout_with_max, Align, LayoutOptions, MAX_CHARS, MAX_SIZE};
#[cfg(feature = "system-fonts")]
pub use system::system_font;
