//! Which font the user asked for: a file, a bundled font or a system family.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use wakey::text::{bundled, Font};
use wakey::FontRef;

use crate::io::read_input;

/// The primary font plus the bundled fallbacks, and how to name it in a project.
pub fn resolve(path: Option<&Path>, family: Option<&str>) -> Result<(Vec<Font>, FontRef)> {
    let (primary, source) = match (path, family) {
        (Some(p), _) => {
            let (file, index) = face_of(p);
            let bytes = read_input(&file, "font")?;
            let font =
                Font::from_bytes(bytes, index).with_context(|| format!("cannot use the font '{}'", p.display()))?;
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

/// `fonts.ttc#2` names face 2 of a collection (0 when there is no `#N`); a file whose
/// name really ends in `#N` is taken as it is.
fn face_of(p: &Path) -> (PathBuf, u32) {
    let s = p.to_string_lossy();
    if let Some((file, n)) = s.rsplit_once('#') {
        if let Ok(i) = n.parse::<u32>() {
            if !p.exists() {
                return (PathBuf::from(file), i);
            }
        }
    }
    (p.to_path_buf(), 0)
}

#[cfg(feature = "system-fonts")]
fn system_font(name: &str) -> Result<Font> {
    Ok(wakey::text::system_font(name)?)
}

#[cfg(not(feature = "system-fonts"))]
fn system_font(name: &str) -> Result<Font> {
    anyhow::bail!("'{name}' is not a bundled font ({}), and this build has no system fonts", bundled::NAMES.join(", "))
}
