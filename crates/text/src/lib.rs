//! Fonts to shaped glyph outlines: the control points Wakey deforms.
//!
//! Fonts load from TTF, OTF (CFF), TTC collections and WOFF/WOFF2. Text is shaped with
//! rustybuzz (GPOS kerning, ligatures), laid out on several lines, and every glyph
//! becomes a [`wakey_core::Part`] whose contours keep their quadratic or cubic segments.

// INTERFACE (implemented by the text stage):
//
// pub struct Font { .. }                        // parsed, decompressed font data + face index
// impl Font {
//     pub fn from_bytes(bytes: Vec<u8>, index: u32) -> Result<Font, TextError>; // sniff TTF/OTF/TTC/WOFF/WOFF2
//     pub fn family_name(&self) -> String;
//     pub fn has_char(&self, c: char) -> bool;
// }
// pub mod bundled { pub fn sans() -> Font; pub fn akronim() -> Font; pub fn fallback() -> Font;
//                   pub fn by_name(name: &str) -> Option<Font>; pub const NAMES: &[&str]; }
// #[cfg(feature = "system-fonts")] pub fn system_font(family: &str) -> Result<Font, TextError>;
// pub enum Align { Left, Center, Right }
// pub struct LayoutOptions { pub size: f64 /*px per em*/, pub line_height: f64 /*× size*/,
//                            pub align: Align, pub letter_spacing: f64 /*px*/ }
// pub fn layout(text: &str, fonts: &[Font] /*primary first, then fallbacks*/, opts: &LayoutOptions)
//     -> Result<wakey_core::Outline, TextError>;
// pub enum TextError { Empty, MissingGlyph { ch: char, .. }, InvalidFont(String), .. }
