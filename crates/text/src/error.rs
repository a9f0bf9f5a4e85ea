use std::fmt;

/// Everything that can go wrong between font bytes and an outline.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TextError {
    /// The text has nothing to draw: empty, or only whitespace and control characters.
    #[error("the text is empty or only whitespace: there is nothing to animate")]
    Empty,
    /// No font in the list has a glyph for `ch`.
    #[error("{}", missing_glyph_message(*.ch, .fonts))]
    MissingGlyph {
        /// The character no font could draw.
        ch: char,
        /// Family names of the fonts that were tried, primary first.
        fonts: Vec<String>,
    },
    /// The text has more characters than [`crate::MAX_CHARS`].
    #[error("the text has {len} characters, more than the limit of {max}")]
    TooLong {
        /// Characters in the text (Unicode scalar values).
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The bytes are not a font this crate can read.
    #[error("invalid font: {0}")]
    InvalidFont(String),
    /// [`crate::layout`] was given an empty font list.
    #[error("no font was given to lay the text out with")]
    NoFonts,
    /// A [`crate::LayoutOptions`] value is out of range.
    #[error("invalid layout options: {0}")]
    InvalidOptions(String),
    /// [`crate::system_font`] found no family of that name.
    #[error("{}", font_not_found_message(.family, .available))]
    FontNotFound {
        /// The family name asked for.
        family: String,
        /// A few of the families that are installed, sorted.
        available: Vec<String>,
    },
}

fn missing_glyph_message(ch: char, fonts: &[String]) -> String {
    let mut m = format!("no font has a glyph for {ch:?} (U+{:04X})", ch as u32);
    if !fonts.is_empty() {
        m += &format!("; tried {}", fonts.join(", "));
    }
    m
}

fn font_not_found_message(family: &str, available: &[String]) -> String {
    let mut m = format!("no installed font family is named {family:?}");
    if available.is_empty() {
        m += "; no system fonts were found at all";
    } else {
        m += &format!("; some that are installed: {}", List(available));
    }
    m
}

struct List<'a>(&'a [String]);

impl fmt::Display for List<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{s:?}")?;
        }
        Ok(())
    }
}
