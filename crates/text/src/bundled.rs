//! Fonts compiled into the crate (all SIL Open Font License 1.1, see `assets/fonts`).

use crate::Font;

static INTER_BOLD: &[u8] = include_bytes!("../../../assets/fonts/Inter-Bold.ttf");
static AKRONIM: &[u8] = include_bytes!("../../../assets/fonts/Akronim-Regular.ttf");
static NOTO_SANS: &[u8] = include_bytes!("../../../assets/fonts/NotoSans-Regular.ttf");

/// Short names [`by_name`] accepts, default first.
pub const NAMES: &[&str] = &["inter", "akronim", "noto-sans"];

/// Inter Bold: the default clean sans.
pub fn sans() -> Font {
    load(INTER_BOLD)
}

/// Akronim: the display font of the paper's user study. Latin only.
pub fn akronim() -> Font {
    load(AKRONIM)
}

/// Noto Sans Regular: wide coverage (Latin, Greek, Cyrillic), for fallback.
pub fn fallback() -> Font {
    load(NOTO_SANS)
}

/// A bundled font by short name (see [`NAMES`]), family name or full name, ignoring
/// case, spaces, `-` and `_`: "inter", "Inter Bold", "noto_sans", "Akronim Regular".
pub fn by_name(name: &str) -> Option<Font> {
    let key: String = name
        .chars()
        .filter(|c| !matches!(c, ' ' | '-' | '_'))
        .flat_map(char::to_lowercase)
        .collect();
    match key.as_str() {
        "inter" | "interbold" | "sans" | "default" => Some(sans()),
        "akronim" | "akronimregular" => Some(akronim()),
        "notosans" | "notosansregular" | "noto" | "fallback" => Some(fallback()),
        _ => None,
    }
}

/// The default font list for [`crate::layout`]: `primary`, then Noto Sans for what it lacks.
pub fn with_fallback(primary: Font) -> Vec<Font> {
    vec![primary, fallback()]
}

fn load(bytes: &'static [u8]) -> Font {
    Font::from_static(bytes, 0).expect("bundled fonts are valid")
}
