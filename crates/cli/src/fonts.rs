//! Which font the user asked for: a file, a bundled font or a system family.

use std::path::Path;

use anyhow::{Context, Result};
use wakey::text::{bundled, Font};
use wakey::FontRef;

use crate::io::read_input;

/// The primary font plus the bundled fallbacks, and how to name it in a project.
pub fn resolve(path: Option<&Path>, family: Option<&str>) -> Result<(Vec<Font>, FontRef)> {
    let (primary, source) = match (path, family) {
        (Some(p), _) => {
            let bytes = read_input(p, "font")?;
            let font = Font::from_bytes(bytes, 0).with_context(|| format!("cannot use the font '{}'", p.display()))?;
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            (font, format!("file:{name}"))
        }
        (None, Some(name)) => match bundled::by_name(name) {
            Some(f) => (f, format!("bundled:{name}")),
            None => (system_font(name)?, format!("system:{name}")),
        },
        (None, None) => (bundled::sans(), "bundled:inter".to_string()),
    };
    let family = primary.family_name();
    let fonts = vec![primary, bundled::sans(), bundled::fallback()];
    Ok((fonts, FontRef { family, source }))
}

#[cfg(feature = "system-fonts")]
fn system_font(name: &str) -> Result<Font> {
    Ok(wakey::text::system_font(name)?)
}

#[cfg(not(feature = "system-fonts"))]
fn system_font(name: &str) -> Result<Font> {
    anyhow::bail!("'{name}' is not a bundled font ({}), and this build has no system fonts", bundled::NAMES.join(", "))
}
