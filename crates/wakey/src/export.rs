//! Output formats, chosen by file extension: the same code serves the CLI and the server.

use std::path::Path;

use wakey_core::Animation;
use wakey_render::{Background, Canvas, GifOptions, Rgba, Style};

use crate::color::parse_color;
use crate::pipeline::Error;
use crate::project::{Project, StyleSettings};

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Animated GIF, as the paper had.
    Gif,
    /// Animated SVG (SMIL), one file that plays in a browser.
    Svg,
    /// The project file, which can be reopened.
    Json,
    /// A PNG contact sheet of every frame.
    Png,
}

impl Format {
    pub const ALL: [Format; 4] = [Format::Gif, Format::Svg, Format::Json, Format::Png];

    pub fn extension(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Svg => "svg",
            Format::Json => "json",
            Format::Png => "png",
        }
    }

    pub fn mime(self) -> &'static str {
        match self {
            Format::Gif => "image/gif",
            Format::Svg => "image/svg+xml",
            Format::Json => "application/json",
            Format::Png => "image/png",
        }
    }

    pub fn from_name(name: &str) -> Result<Format, Error> {
        let n = name.trim().trim_start_matches('.').to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.extension() == n).ok_or_else(|| {
            Error::Invalid(format!("unknown output format '{name}': use one of gif, svg, json, png"))
        })
    }

    pub fn from_path(path: &Path) -> Result<Format, Error> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(ext) => Format::from_name(ext),
            None => Err(Error::Invalid(format!(
                "'{}' has no extension to pick the format from: end it in .gif, .svg, .json or .png",
                path.display()
            ))),
        }
    }
}

/// Parsed drawing style.
pub fn style_of(s: &StyleSettings) -> Result<Style, Error> {
    let color = parse_color(&s.color)?;
    let bg = parse_color(&s.background)?;
    Ok(Style { color, background: if bg[3] == 0 { Background::Transparent } else { Background::Color(bg) } })
}

/// The canvas every frame shares.
pub fn canvas_of(anim: &Animation, s: &StyleSettings) -> Result<Canvas, Error> {
    if !(s.margin.is_finite() && (0.0..=2000.0).contains(&s.margin)) {
        return Err(Error::Invalid(format!("margin must be from 0 to 2000 px, got {}", s.margin)));
    }
    Ok(Canvas::fit(anim, s.margin, 1.0))
}

/// Every frame as pixels.
pub fn render_frames(anim: &Animation, s: &StyleSettings) -> Result<Vec<Rgba>, Error> {
    let style = style_of(s)?;
    let canvas = canvas_of(anim, s)?;
    Ok(wakey_render::render_all(anim, &style, &canvas)?)
}

/// Encodes a project in a format.
pub fn export(project: &Project, format: Format) -> Result<Vec<u8>, Error> {
    let anim = &project.animation;
    let s = &project.style;
    Ok(match format {
        Format::Json => project.to_json().into_bytes(),
        Format::Svg => {
            let style = style_of(s)?;
            wakey_render::encode_svg(anim, &style, &canvas_of(anim, s)?, &project.text.text)?.into_bytes()
        }
        Format::Gif => {
            let style = style_of(s)?;
            let frames = render_frames(anim, s)?;
            wakey_render::encode_gif(&frames, &anim.delays_ms, &GifOptions::for_style(&style))?
        }
        Format::Png => {
            let frames = render_frames(anim, s)?;
            let columns = (frames.len() as f64).sqrt().ceil().max(1.0) as u32;
            wakey_render::contact_sheet(&frames, columns)?
        }
    })
}
